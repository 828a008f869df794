# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The ``excitation`` reference shape: a multi-sine to record a run for identification."""

import math
import os

from conftest import CONFIG
from mobile_robot_control.core import reference as R
from mobile_robot_control.core.reference import ReferenceCart, ReferenceConfig
from mobile_robot_control.core.scenario import load_scenario
import numpy as np
import pytest

RATE_HZ = 100.0


def _profile(cfg, duration_s, rate_hz=RATE_HZ):
    cart = ReferenceCart(cfg)
    t = np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz
    return t, np.array([cart.profile(tk) for tk in t])


def test_the_stored_peaks_are_the_multisines_peaks():
    """The normalising constants are the peaks of the two sums (a grid bounds them below)."""
    for harmonics, peak in zip((R.EXCITATION_SPEED_HARMONICS, R.EXCITATION_YAW_HARMONICS),
                               R.EXCITATION_PEAKS):
        grid = R.multisine_peak(harmonics, samples=40000)
        assert grid <= peak < grid + 1e-5


@pytest.mark.slow
def test_excitation_is_bounded_by_its_amplitudes_and_reaches_them():
    cfg = ReferenceConfig(shape='excitation', v_r=0.1, speed_amplitude=0.6,
                          yaw_rate_amplitude=0.8, period_s=60.0)
    _, prof = _profile(cfg, 60.0, rate_hz=1000.0)
    v, w = prof[:, 0], prof[:, 1]
    assert np.max(np.abs(v - 0.1)) <= 0.6 + 1e-12
    assert np.max(np.abs(v - 0.1)) > 0.6 * 0.999
    assert np.max(np.abs(w)) <= 0.8 + 1e-12
    assert np.max(np.abs(w)) > 0.8 * 0.999
    assert np.mean(v) == pytest.approx(0.1, abs=1e-6)


def test_excitation_has_both_signs_and_starts_at_rest():
    cfg = ReferenceConfig(shape='excitation', v_r=0.0)
    _, prof = _profile(cfg, cfg.period_s)
    assert prof[0, :2] == pytest.approx((0.0, 0.0), abs=1e-12)
    for column in range(2):
        assert np.min(prof[:, column]) < -0.3 and np.max(prof[:, column]) > 0.3


def test_excitation_accelerations_are_the_derivatives():
    cfg = ReferenceConfig(shape='excitation', v_r=0.0, period_s=40.0)
    cart = ReferenceCart(cfg)
    h = 1e-5
    for t in (0.0, 3.3, 17.1, 39.0):
        after, before = cart.profile(t + h), cart.profile(t - h)
        _, _, dv, dw = cart.profile(t)
        assert dv == pytest.approx((after[0] - before[0]) / (2 * h), abs=1e-6)
        assert dw == pytest.approx((after[1] - before[1]) / (2 * h), abs=1e-6)


@pytest.mark.slow
def test_excitation_path_closes_after_each_period():
    """Odd harmonics in v, even ones in w: the second half-period retraces the first."""
    cfg = ReferenceConfig(shape='excitation', v_r=0.0, period_s=30.0,
                          initial_pose_r=(1.0, -2.0, 0.5))
    cart = ReferenceCart(cfg)
    poses = np.array([cart.advance(t)[0] for t in np.arange(0.0, 60.0 + 1e-9, 0.01)])
    for end in (3000, 6000):
        x, y, th = poses[end]
        assert (x, y) == pytest.approx((1.0, -2.0), abs=1e-6)
        assert math.atan2(math.sin(th - 0.5), math.cos(th - 0.5)) == pytest.approx(0.0,
                                                                                   abs=1e-9)
    # and it goes somewhere in between, within a few metres
    extent = np.hypot(poses[:, 0] - 1.0, poses[:, 1] + 2.0)
    assert 0.5 < extent.max() < 5.0


def test_harmonics_are_orthogonal_over_whole_periods():
    """Over whole periods a disturbance at another harmonic projects to nothing on v, w."""
    cfg = ReferenceConfig(shape='excitation', v_r=0.0, period_s=60.0)
    t, prof = _profile(cfg, 120.0)
    t, prof = t[:-1], prof[:-1]
    disturbance = np.sin(2 * math.pi * 0.2 * t)   # harmonic 12: the uncertain plant's
    for column in range(4):
        x = prof[:, column]
        assert abs(np.mean(x * disturbance)) < 1e-9 * np.sqrt(np.mean(x * x))
    w = prof[:, 1]
    assert abs(np.mean(w * w * disturbance)) < 1e-9   # no w harmonics pair up to 12


def test_excitation_scenario_is_the_uncertain_plant_driven_along_the_shape():
    exc = load_scenario(os.path.join(CONFIG, 'excitation.yaml'))
    unc = load_scenario(os.path.join(CONFIG, 'uncertain.yaml'))
    assert exc.reference().shape == 'excitation'
    plant, base = exc.plant(), unc.plant()
    assert plant.robot == base.robot
    assert plant.friction == base.friction
    assert plant.disturbance == base.disturbance
    assert exc.values['plant_simulator']['duration_s'] == 2 * exc.reference().period_s
