# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A controller one can put on a robot: actuator limits, reverse driving, any size.

Each test reproduces a finding against the printed paper or the earlier controller (the
option that restores it is still selectable) and shows the remedy.
"""

from dataclasses import replace
import math
import os

from hypothesis import given, settings, strategies as st
from mobile_robot_control.core.dynamic import control_law, DynamicGains, NominalParams, \
    shape_wrench
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.model import wheel_torques
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
import numpy as np
import pytest

from conftest import CONFIG

# the property tests are fast; every closed-loop study is marked slow
PROPERTY = settings(derandomize=True, database=None, deadline=None, max_examples=300)
big = st.floats(-1e4, 1e4)
R_WHEEL, HALF_AXLE = 0.165, 0.28


def _scenario(name, **changes):
    sc = load_scenario(os.path.join(CONFIG, f'{name}.yaml'))
    for node, values in changes.items():
        sc = sc.with_values(node, **values)
    return sc


def _both_limits(sc, limit):
    return sc.with_values('plant_simulator', wheel_torque_limit=limit).with_values(
        'dynamic_controller', wheel_torque_limit=limit)


@pytest.mark.slow
@PROPERTY
@given(force=big, torque=big, limit=st.floats(0.01, 100.0),
       mode=st.sampled_from(['scale', 'turn_priority']))
def test_shaped_command_never_exceeds_the_wheel_torque_limit(force, torque, limit, mode):
    """Whatever taubar the law asks for, each wheel torque is within the limit."""
    f, n, demand = shape_wrench(force, torque, R_WHEEL, HALF_AXLE, limit, mode)
    tr, tl = wheel_torques(f, n, R_WHEEL, HALF_AXLE)
    assert max(abs(tr), abs(tl)) <= limit * (1.0 + 1e-12)
    raw = max(abs(x) for x in wheel_torques(force, torque, R_WHEEL, HALF_AXLE))
    assert demand == pytest.approx(raw / limit)
    if demand <= 1.0:
        assert (f, n) == (force, torque)          # an admissible command is not touched
    elif mode == 'scale':
        # scaled: the direction of (F, N) is kept
        assert f * torque == pytest.approx(n * force, rel=1e-9, abs=1e-9)
        assert f * force >= 0.0 and n * torque >= 0.0
    else:
        # turn priority: the yaw torque is kept whenever the wheels can give it alone
        b = 0.5 * R_WHEEL * torque / HALF_AXLE
        if abs(b) <= limit:
            assert n == pytest.approx(torque, rel=1e-9, abs=1e-9)


@pytest.mark.slow
@PROPERTY
@given(v_c=st.floats(-3, 3), w_c=st.floats(-3, 3), v=st.floats(-3, 3), w=st.floats(-3, 3),
       vdot_c=st.floats(-50, 50), wdot_c=st.floats(-50, 50),
       mu=st.tuples(*[st.floats(0.0, 1000.0)] * 4), robust=st.booleans())
def test_every_controller_respects_the_limit(v_c, w_c, v, w, vdot_c, wdot_c, mu, robust):
    """Computed torque and the robust adaptive law alike command at most the limit."""
    gains = DynamicGains(wheel_torque_limit=20.0)
    f, n, mu_next, _, _, demand = control_law(v_c, w_c, vdot_c, wdot_c, v, w, 1.0, mu,
                                              NominalParams(), gains, 0.01, robust)
    assert max(abs(x) for x in wheel_torques(f, n, R_WHEEL, HALF_AXLE)) <= 20.0 * (1 + 1e-12)
    if robust and demand > 1.0:
        # saturated: conditional integration leaves only the sigma leak
        assert all(b <= a for a, b in zip(mu, mu_next))


def _far_start(anti_windup, envelope=False):
    """
    Run the finding: a start 5 m away, facing away (heading error pi), 16 N m motors.

    The paper's loop (no command envelope) unless ``envelope``: the envelope keeps the
    transient from saturating the motors for long, so that conditional integration has
    little to do (test_sigma_alone_... shows what it does without it).
    """
    sc = _both_limits(_scenario('uncertain'), 16.0)
    if not envelope:
        sc = sc.without_envelope()
    sc = sc.with_values('plant_simulator', initial_pose=[-5.0, 0.0, math.pi])
    sc = sc.with_values('dynamic_controller', anti_windup=anti_windup)
    return simulate(sc, 60.0, controller='robust_adaptive')


@pytest.mark.slow
def test_sigma_alone_lets_mu_hat_wind_up_and_conditional_integration_does_not():
    """
    Saturated for seconds, eq. 20 integrates an error the motors cannot reduce.

    The sigma leak (sigma = 1e-4) is far too weak to stop it: every component of mu_hat
    reaches mu_max = 1000. With conditional integration (only the leak while saturated)
    mu_hat stays well inside its bounds, and the error still converges.
    """
    wound = _far_start(anti_windup=False)
    held = _far_start(anti_windup=True)
    mu_max = DynamicGains().mu_max
    assert np.all(np.max(wound.mu_hat, axis=0) >= np.array(mu_max) * (1 - 1e-9))
    assert np.all(np.max(held.mu_hat, axis=0) < 0.5 * np.array(mu_max))
    for res in (wound, held):
        assert np.max(np.abs(res.wheel_torque)) <= 16.0 * (1 + 1e-12)
        assert np.mean(res.torque_demand > 1.0) > 0.05      # it was saturated for a while
        assert np.all(res.torque_demand[res.t > 40.0] < 1.0)  # and then no longer
    m = metrics_of(held)
    assert m['pos_err_final'] < 0.01 and m['pos_err_rms_steady'] < 0.01


@pytest.mark.slow
def test_the_envelope_keeps_a_far_start_from_saturating_and_mu_hat_small():
    """
    The same far start with the shipped command envelope: saturation brief, rho_hat small.

    The motors saturate for a fraction of the time the paper's loop saturates them, and
    rho_hat stays far below what conditional integration alone leaves (bounded by what the
    envelope lets the transient demand).
    """
    paper = _far_start(anti_windup=True)
    shipped = _far_start(anti_windup=True, envelope=True)
    assert np.mean(shipped.torque_demand > 1.0) < 0.2 * np.mean(paper.torque_demand > 1.0)
    assert np.max(shipped.rho_hat) < 0.2 * np.max(paper.rho_hat)
    assert metrics_of(shipped)['pos_err_rms_steady'] < 0.01


@pytest.mark.slow
def test_start_up_peak_no_longer_grows_with_the_control_rate():
    """
    The finding: 294 N m at 100 Hz, 1286 N m at 1 kHz; now the limit, at every rate.

    In the paper's loop (no command envelope): the shipped envelope asks no such transient.
    """
    for rate in (100.0, 1000.0):
        sc = _scenario('uncertain').without_envelope()
        for node in sc.values:
            sc = sc.with_values(node, control_rate_hz=rate)
        res = simulate(sc, 3.0, controller='robust_adaptive')
        limit = sc.values['dynamic_controller']['wheel_torque_limit']
        assert np.max(np.abs(res.wheel_torque)) <= limit * (1 + 1e-12)
        unlimited = simulate(_both_limits(sc, 0.0), 3.0, controller='robust_adaptive')
        assert np.max(np.abs(unlimited.wheel_torque)) > 5.0 * limit


def _pos_rms(sc, controller, duration=60.0, steady_from_s=None):
    return metrics_of(simulate(sc, duration, controller=controller),
                      steady_from_s)['pos_err_rms_steady']


@pytest.mark.slow
@pytest.mark.parametrize('shape', ['circle', 'lane_change'])
def test_printed_eq_9_cannot_drive_backwards_and_the_reversible_law_can(shape):
    """
    The finding: with v_r < 0 even the ideal velocity plant, started on the reference, drifts.

    Linearised, the lateral error obeys e2'' + k3 v_r e2' + k2 v_r^2 e2 = 0: negative
    damping for v_r < 0. With k3 |v_r| it is damped for either sign.
    """
    changes = {'reference_cart': {'shape': shape, 'v_r': -0.5, 'period_s': 20.0},
               'plant_simulator': {'initial_pose': [0.0, 0.0, 0.0]}}
    printed = _scenario('uncertain', kinematic_commander={'kinematic_law': 'printed'},
                        **changes)
    reversible = _scenario('uncertain', **changes)
    assert reversible.values['kinematic_commander']['kinematic_law'] == 'reversible'
    drift = metrics_of(simulate(printed, 60.0, controller='kinematic'))
    assert drift['pos_err_max'] > 1.0
    assert metrics_of(simulate(reversible, 60.0, controller='kinematic'))['pos_err_max'] < 1e-3
    assert _pos_rms(reversible, 'robust_adaptive') < 0.01


@pytest.mark.slow
@pytest.mark.parametrize('name', ['reverse', 'reverse_lane_change', 'three_point_turn'])
def test_reverse_paths_track_within_twice_the_same_path_forward(name):
    """Reverse tracking: position-error RMS within 2x the same path driven forward."""
    sc = _scenario(name)
    ref = sc.values['reference_cart']
    if ref['shape'] == 'waypoints':
        forward = sc.with_values('reference_cart', segment_directions=[1.0])
        duration, steady = 30.0, 0.0     # the whole path: it ends after about 22 s
    else:
        forward = sc.with_values('reference_cart', v_r=abs(ref['v_r']))
        duration, steady = 60.0, None
        assert ref['v_r'] < 0.0
    back = _pos_rms(sc, 'robust_adaptive', duration, steady)
    ahead = _pos_rms(forward, 'robust_adaptive', duration, steady)
    assert back <= 2.0 * ahead
    # the printed eq. 9 fails, in the paper's loop (the envelope's velocity limits hold its
    # growing lateral error down, and hide the cause)
    paper = sc.without_envelope()
    printed = paper.with_values('kinematic_commander', kinematic_law='printed')
    assert _pos_rms(printed, 'robust_adaptive', duration, steady) > \
        5.0 * _pos_rms(paper, 'robust_adaptive', duration, steady)


def _channel_ratios(sc, **controller_changes):
    sc = sc.with_values('dynamic_controller', **controller_changes)
    ra = metrics_of(simulate(sc, 60.0, controller='robust_adaptive'))
    ct = metrics_of(simulate(sc, 60.0, controller='computed_torque'))
    return {k: ra[k] / ct[k] for k in ('vel_err_rms_steady', 'v_err_rms_steady',
                                       'w_err_rms_steady')}


@pytest.mark.slow
def test_one_scalar_robust_gain_leaves_the_heavy_channel_without_gain():
    """
    The finding on a TurtleBot-class robot: Mbar_o = diag(1, 0.0104), a ratio of 100.

    With W = I the boundary layer caps rho_hat / eps_eff at min(Mbar_o) / dt, which the
    force channel barely feels (robust / computed torque 0.85 there); with
    W = diag(Mbar_o) / min(Mbar_o) both channels gain.
    """
    sc = _scenario('indoor')
    identity = _channel_ratios(sc, robust_weighting='identity')
    inertia = _channel_ratios(sc, robust_weighting='inertia')
    assert identity['v_err_rms_steady'] > 0.5
    assert inertia['v_err_rms_steady'] < 0.2 and inertia['w_err_rms_steady'] < 0.2


@pytest.mark.slow
@pytest.mark.parametrize('name,rate', [('uncertain', 100.0), ('severe', 100.0),
                                       ('indoor', 100.0), ('heavy', 100.0),
                                       ('reverse', 100.0), ('uncertain', 50.0)])
def test_robust_adaptive_beats_computed_torque_five_times(name, rate):
    """The goal: robust adaptive / computed torque <= 1/5, within the limits."""
    sc = _scenario(name)
    for node in sc.values:
        sc = sc.with_values(node, control_rate_hz=rate)
    limit = sc.values['dynamic_controller']['wheel_torque_limit']
    assert limit > 0.0 and limit == sc.values['plant_simulator']['wheel_torque_limit']
    ra = simulate(sc, 60.0, controller='robust_adaptive')
    ct = simulate(sc, 60.0, controller='computed_torque')
    q = metrics_of(ra)['vel_err_rms_steady'] / metrics_of(ct)['vel_err_rms_steady']
    assert q <= 0.2
    assert np.max(np.abs(ra.wheel_torque)) <= limit * (1 + 1e-12)
    assert max(metrics_of(ra)['mu_hat_final']) < 0.5 * min(
        sc.values['dynamic_controller']['mu_max'])


def test_defaults_are_the_remedies_and_the_printed_forms_stay_selectable():
    """The deviations are defaults; the printed forms can still be chosen (comparisons)."""
    g = DynamicGains()
    assert (g.robust_weighting, g.anti_windup, g.saturation) == ('inertia', True, 'scale')
    assert replace(g, robust_weighting='identity').robust_weighting == 'identity'
    sc = _scenario('paper')
    for name in ('paper', 'uncertain', 'severe', 'spiral', 'figure_eight', 'indoor', 'heavy',
                 'reverse', 'reverse_lane_change', 'three_point_turn'):
        values = _scenario(name).values
        assert values['plant_simulator']['wheel_torque_limit'] > 0.0, name
        assert values['dynamic_controller']['wheel_torque_limit'] > 0.0, name
    assert sc.values['kinematic_commander']['kinematic_law'] == 'reversible'
