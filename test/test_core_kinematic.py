# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Properties of the kinematic law (paper eqs. 8-9), its derivative, and its convergence."""

from dataclasses import replace
import math
import os

from hypothesis import given, settings, strategies as st
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.kinematic import (
    command_derivative, commander_step, error_rates, KinematicGains, tracking_error,
    velocity_command,
)
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
import numpy as np
import pytest

CONFIG = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'config')
PROPERTY = settings(derandomize=True, database=None, deadline=None, max_examples=200)
GAINS = KinematicGains.with_limits(10.0, 5.0)  # the paper's k1..k3 and V_max = 10, W_max = 5

coord = st.floats(-50.0, 50.0)
angle = st.floats(-10.0, 10.0)


def _unicycle(pose, v0, w0, dv, dw, h):
    """Advance a unicycle by ``h`` (may be < 0) with v = v0 + dv t, w = w0 + dw t (RK4)."""
    def f(t, th):
        v = v0 + dv * t
        return v * math.cos(th), v * math.sin(th), w0 + dw * t

    x, y, th = pose
    k1 = f(0.0, th)
    k2 = f(0.5 * h, th + 0.5 * h * k1[2])
    k3 = f(0.5 * h, th + 0.5 * h * k2[2])
    k4 = f(h, th + h * k3[2])
    return (x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            y + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]),
            th + h / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2]))


def _command_at(h, pose, v, w, ref_pose, v_r, w_r, vdot_r, wdot_r, gains=GAINS):
    """Return ``v_c`` and its saturation flags after both unicycles moved for ``h``."""
    robot = _unicycle(pose, v, w, 0.0, 0.0, h)
    ref = _unicycle(ref_pose, v_r, w_r, vdot_r, wdot_r, h)
    e = tracking_error(robot, ref)
    return velocity_command(e, v_r + vdot_r * h, w_r + wdot_r * h, gains)


def _random_states(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        pose = (rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-math.pi, math.pi))
        ref = (pose[0] + rng.uniform(-0.6, 0.6), pose[1] + rng.uniform(-0.6, 0.6),
               rng.uniform(-math.pi, math.pi))
        yield (pose, rng.uniform(-2, 2), rng.uniform(-2, 2), ref, rng.uniform(-1, 1),
               rng.uniform(-0.5, 0.5), rng.uniform(-1, 1), rng.uniform(-1, 1))


def test_tracking_error_of_known_poses():
    assert tracking_error((0.0, 0.0, 0.0), (1.0, 2.0, 0.5)) == pytest.approx((1.0, 2.0, 0.5))
    # Robot facing +y: a reference ahead on +y is e1 > 0; one on -x (the robot's left) e2 > 0.
    e = tracking_error((1.0, 1.0, math.pi / 2), (1.0, 3.0, math.pi / 2))
    assert e == pytest.approx((2.0, 0.0, 0.0), abs=1e-12)
    e = tracking_error((1.0, 1.0, math.pi / 2), (0.0, 1.0, -math.pi))
    assert e == pytest.approx((0.0, 1.0, math.pi / 2), abs=1e-12)


@PROPERTY
@given(x=coord, y=coord, th=angle, xr=coord, yr=coord, thr=angle)
def test_tracking_error_is_the_distance_in_the_robot_frame(x, y, th, xr, yr, thr):
    e1, e2, e3 = tracking_error((x, y, th), (xr, yr, thr))
    assert math.hypot(e1, e2) == pytest.approx(math.hypot(xr - x, yr - y), rel=1e-9,
                                               abs=1e-9)
    assert -math.pi <= e3 <= math.pi
    assert math.cos(e3) == pytest.approx(math.cos(thr - th), abs=1e-9)


def test_command_on_the_reference_is_the_reference_twist():
    (vc, wc), sat = velocity_command((0.0, 0.0, 0.0), 0.5, 0.125, GAINS)
    assert (vc, wc) == (0.5, 0.125) and sat == (False, False)


@PROPERTY
@given(e1=st.floats(-100, 100), e2=st.floats(-100, 100), e3=angle,
       v_r=st.floats(-5, 5), w_r=st.floats(-5, 5))
def test_command_respects_the_limits(e1, e2, e3, v_r, w_r):
    (vc, wc), (sv, sw) = velocity_command((e1, e2, e3), v_r, w_r, GAINS)
    assert abs(vc) <= GAINS.v_max and abs(wc) <= GAINS.w_max
    raw_v = v_r * math.cos(e3) + GAINS.k1 * e1
    assert sv == (abs(raw_v) > GAINS.v_max)
    if not sv:
        assert vc == pytest.approx(raw_v)


@pytest.mark.parametrize('law', ['reversible', 'printed'])
def test_command_derivative_equals_central_difference(law):
    """vdot_c of the error dynamics equals d/dt v_c along the robot and reference motion."""
    h = 1e-5
    checked = 0
    gains = replace(GAINS, kinematic_law=law)
    for pose, v, w, ref, v_r, w_r, vdot_r, wdot_r in _random_states(600, seed=1):
        args = (pose, v, w, ref, v_r, w_r, vdot_r, wdot_r)
        if abs(v_r) < 2 * h * abs(vdot_r):
            continue   # |v_r| has no derivative where v_r crosses 0
        vc_p, sat_p = _command_at(h, *args, gains)
        vc_m, sat_m = _command_at(-h, *args, gains)
        _, sat_0 = _command_at(0.0, *args, gains)
        if any(sat_p + sat_m + sat_0):
            continue
        e = tracking_error(pose, ref)
        analytic = command_derivative(e, v, w, v_r, w_r, vdot_r, wdot_r, gains)
        fd = [(a - b) / (2 * h) for a, b in zip(vc_p, vc_m)]
        assert analytic == pytest.approx(fd, rel=1e-6, abs=1e-6), (args, analytic, fd)
        checked += 1
    assert checked > 200  # about half the random states are unsaturated: not vacuous


def test_saturated_component_has_zero_derivative():
    h = 1e-5
    # e1 = 3 m: v_c = v_r cos e3 + 30 > V_max, and stays saturated over +-h.
    pose, ref = (0.0, 0.0, 0.0), (3.0, 0.05, 0.1)
    args = (pose, 0.3, 0.1, ref, 0.5, 0.125, 0.2, 0.1)
    (vc_p, sat_p), (vc_m, sat_m) = _command_at(h, *args), _command_at(-h, *args)
    assert sat_p == sat_m == (True, False)
    assert vc_p[0] == vc_m[0] == GAINS.v_max
    e = tracking_error(pose, ref)
    cmd = commander_step(pose, (0.3, 0.1), ref, (0.5, 0.125), (0.2, 0.1), GAINS)
    assert cmd.saturated == (True, False)
    assert cmd.vdot_c[0] == 0.0
    unsat = command_derivative(e, 0.3, 0.1, 0.5, 0.125, 0.2, 0.1, GAINS)
    assert cmd.vdot_c[1] == unsat[1] != 0.0
    assert cmd.vdot_c[1] == pytest.approx((vc_p[1] - vc_m[1]) / (2 * h), rel=1e-6)
    both = command_derivative(e, 0.3, 0.1, 0.5, 0.125, 0.2, 0.1, GAINS, (True, True))
    assert both == (0.0, 0.0)


def test_error_rates_vanish_on_the_reference():
    assert error_rates((0.0, 0.0, 0.0), 0.5, 0.125, 0.5, 0.125) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize('kwargs, name', [
    ({'k1': -1.0}, 'k1'), ({'k2': float('nan')}, 'k2'), ({'k3': -0.1}, 'k3'),
    ({'v_max': 0.0}, 'linear.x.max_velocity'), ({'w_max': -5.0}, 'angular.z.max_velocity'),
    ({'k1': None}, 'k1'),
])
def test_invalid_gains_name_themselves(kwargs, name):
    with pytest.raises(ParameterError) as err:
        if 'v_max' in kwargs or 'w_max' in kwargs:
            KinematicGains.with_limits(kwargs.get('v_max', 1.0), kwargs.get('w_max', 1.0))
        else:
            KinematicGains(**kwargs)
    assert err.value.name == name and f"'{name}'" in str(err.value)


@pytest.mark.parametrize('reference', [
    {'shape': 'circle'},
    {'shape': 'figure_eight', 'period_s': 30.0},
])
def test_kinematic_law_converges_on_the_ideal_velocity_plant(reference):
    """
    Eqs. 8-9 on a plant that moves at exactly v_c (the paper's kinematic premise).

    The paper's gains make the lateral mode slow (a root near -0.2 1/s), so the test allows
    30 s from the paper scenario's initial error of 0.71 m.
    """
    scenario = load_scenario(os.path.join(CONFIG, 'paper.yaml'))
    scenario = scenario.with_values('reference_cart', **reference)
    res = simulate(scenario, 30.0, controller='kinematic')
    err = np.hypot(res.ref_pose[:, 0] - res.pose[:, 0], res.ref_pose[:, 1] - res.pose[:, 1])
    assert err[0] > 0.5
    assert err[-1] < 0.01
    assert err[-1] < 0.1 * err[1000]  # still decaying at 10 s: convergence, not luck
    heading = np.arctan2(np.sin(res.ref_pose[:, 2] - res.pose[:, 2]),
                         np.cos(res.ref_pose[:, 2] - res.pose[:, 2]))
    assert abs(heading[-1]) < 0.01
