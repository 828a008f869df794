# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Metrics (DESIGN section 7) on synthetic series whose answers are known."""

import math

from mobile_robot_control.core.metrics import compute_metrics, format_table, metrics_of, ROWS
from mobile_robot_control.core.scenario import default_scenario
from mobile_robot_control.core.simulate import simulate
import numpy as np
import pytest

T_END = 10.0
K = 1001


def _series(pos_err=(0.3, 0.4), vel_err=(0.06, 0.08), torque=(2.0, -1.0)):
    t = np.linspace(0.0, T_END, K)
    ref = np.column_stack([0.5 * t, np.zeros(K), np.zeros(K)])
    pose = ref - [pos_err[0], pos_err[1], 0.0]
    v_c = np.column_stack([np.full(K, 0.5), np.full(K, 0.1)])
    twist = v_c - vel_err
    tau = np.tile(torque, (K, 1))
    return t, pose, ref, twist, v_c, tau


def test_constant_errors():
    t, pose, ref, twist, v_c, tau = _series()
    m = compute_metrics(t, pose, ref, twist, v_c, tau)
    e = 0.5  # hypot(0.3, 0.4)
    assert m['duration_s'] == T_END and m['steady_from_s'] == 0.5 * T_END
    for key in ('pos_err_rms_steady', 'pos_err_final', 'pos_err_max'):
        assert m[key] == pytest.approx(e, rel=1e-12)
    assert m['vel_err_rms_steady'] == pytest.approx(0.1, rel=1e-12)
    assert m['v_err_rms_steady'] == pytest.approx(0.06, rel=1e-12)
    assert m['w_err_rms_steady'] == pytest.approx(0.08, rel=1e-12)
    assert m['iae'] == pytest.approx(e * T_END, rel=1e-12)
    assert m['ise'] == pytest.approx(e * e * T_END, rel=1e-12)
    assert m['effort'] == pytest.approx((4.0 + 1.0) * T_END, rel=1e-12)
    assert m['torque_rms'] == pytest.approx(math.sqrt(5.0), rel=1e-12)
    assert m['torque_peak'] == 2.0
    assert 'mu_hat_final' not in m and 'rho_hat_final' not in m


def test_linear_error_has_known_integrals():
    t, pose, ref, twist, v_c, _ = _series(pos_err=(0.0, 0.0))
    ramp = 0.1 * t  # e(t) = 0.1 t
    pose = pose.copy()
    pose[:, 1] = ref[:, 1] - ramp
    m = compute_metrics(t, pose, ref, twist, v_c)
    assert m['iae'] == pytest.approx(0.05 * T_END ** 2, rel=1e-9)
    # The trapezoid rule on t^2 overestimates by h^2 T / 6 (h = 0.01): well inside 1e-5.
    assert m['ise'] == pytest.approx(0.01 * T_END ** 3 / 3.0, rel=1e-5)
    assert m['pos_err_final'] == pytest.approx(1.0) and m['pos_err_max'] == pytest.approx(1.0)
    # RMS of 0.1 t over [5, 10]: sqrt(0.01 (10^3 - 5^3) / (3 * 5)).
    assert m['pos_err_rms_steady'] == pytest.approx(math.sqrt(0.01 * 875.0 / 15.0), rel=1e-3)
    assert 'effort' not in m


def test_steady_window_excludes_the_transient():
    t, pose, ref, twist, v_c, _ = _series(vel_err=(0.0, 0.0))
    twist = twist.copy()
    twist[t < 2.0, 0] -= 3.0  # a large transient in the first 2 s only
    m = compute_metrics(t, pose, ref, twist, v_c, steady_from_s=2.0)
    assert m['vel_err_rms_steady'] == 0.0 and m['steady_from_s'] == 2.0
    m_all = compute_metrics(t, pose, ref, twist, v_c, steady_from_s=0.0)
    assert m_all['vel_err_rms_steady'] == pytest.approx(3.0 * math.sqrt(200 / K), rel=1e-12)
    # A window past the end falls back to the whole run rather than to NaN.
    m_late = compute_metrics(t, pose, ref, twist, v_c, steady_from_s=99.0)
    assert m_late['vel_err_rms_steady'] == m_all['vel_err_rms_steady']


def test_adaptation_state_is_the_last_sample():
    t, pose, ref, twist, v_c, tau = _series()
    mu = np.outer(t, [1.0, 2.0, 3.0, 4.0])
    m = compute_metrics(t, pose, ref, twist, v_c, tau, mu_hat=mu, rho_hat=2.0 * t)
    assert m['mu_hat_final'] == [10.0, 20.0, 30.0, 40.0]
    assert m['rho_hat_final'] == 20.0


def test_metrics_of_a_run_and_the_table():
    res = simulate(default_scenario(), 2.0)
    m = metrics_of(res)
    assert m == compute_metrics(res.t, res.pose, res.ref_pose, res.twist, res.v_c,
                                res.wheel_torque, res.mu_hat, res.rho_hat)
    assert all(math.isfinite(v) for v in m.values() if isinstance(v, float))
    table = format_table({'a': m, 'b': {'iae': 1.5}})
    lines = table.splitlines()
    assert lines[0] == '| metric | unit | a | b |'
    assert len(lines) == 2 + len(ROWS)
    assert all(line.count('|') == 5 for line in lines)
    assert '| IAE | m s | ' + f"{m['iae']:.4g} | 1.5 |" in lines
    assert lines[-1].endswith(' | - |')  # rho_hat_final missing from b
