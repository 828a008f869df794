# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Identification of eq. 12 (``core/identify.py``) as functions, on data with a known theta.

The data here are open-loop runs of the plant (``core.model.Plant``) under a multi-sine
wrench, sampled as the control loop samples them: the wrench held over each period, the
twist at the period's start.
"""

import math
import os

from conftest import CONFIG
from mobile_robot_control.core import identify as ID
from mobile_robot_control.core.model import Disturbance, Friction, Plant, PlantConfig, \
    RobotParams, wheel_torques
from mobile_robot_control.core.param_file import load_scenarios
from mobile_robot_control.core.scenario import load_scenario
import numpy as np
import pytest

RATE_HZ = 100.0
ROBOT = RobotParams(mass=65.0, inertia=7.8, com_offset=0.1)
FRICTION = Friction(viscous=(5.0, 1.0), coulomb=(10.0, 2.0))


def _truth(robot=ROBOT, friction=FRICTION, constant=(0.0, 0.0)):
    m, d = robot.mass, robot.com_offset
    return dict(zip(ID.NAMES, (m, m * d, robot.inertia + m * d * d, friction.viscous[0],
                               friction.coulomb[0], constant[0], friction.viscous[1],
                               friction.coulomb[1], constant[1])))


def _multisine(t, freqs, amplitude, phase=0.0):
    return amplitude * sum(math.sin(2 * math.pi * f * t + phase + i * 1.3)
                           for i, f in enumerate(freqs)) / len(freqs)


def open_loop_run(duration_s=60.0, yaw=True, disturbance=None, rate_hz=RATE_HZ, limit=0.0):
    """
    Return ``t, twist, wrench`` of the plant driven by a multi-sine wrench (held).

    ``limit``: the plant's motors clip each wheel there; ``wrench`` is what was commanded.
    """
    plant = Plant(PlantConfig(robot=ROBOT, friction=FRICTION, physics_rate_hz=500.0,
                              disturbance=disturbance or Disturbance(),
                              wheel_torque_limit=limit))
    n = int(round(duration_s * rate_hz))
    dt = 1.0 / rate_hz
    t = np.arange(n) * dt
    twist, wrench = np.zeros((n, 2)), np.zeros((n, 2))
    for k in range(n):
        force = _multisine(t[k], (0.11, 0.27, 0.53, 0.97, 1.41), 80.0)
        torque = _multisine(t[k], (0.07, 0.19, 0.41, 0.83, 1.33), 14.0, 0.4) if yaw else 0.0
        twist[k] = plant.odometry()[3:]
        wrench[k] = (force, torque)
        plant.step((force, torque), dt)
    return t, twist, wrench


@pytest.fixture(scope='module')
def clean_run():
    return open_loop_run()


def _errors(ident, truth):
    return {k: ident.value(k) - v for k, v in truth.items()}


# --- the pieces ---------------------------------------------------------------------------

def test_held_average_of_a_forward_and_a_backward_hold():
    t_u = np.array([0.0, 1.0, 2.0, 3.0])
    u = np.array([1.0, 2.0, 4.0, 8.0])
    t = np.array([0.5, 1.5, 2.5])
    mean, covered = ID.held_average(t, t_u, u, 'forward')
    assert mean == pytest.approx([1.5, 3.0])            # halves of 1 and 2, of 2 and 4
    assert covered.tolist() == [True, True]
    mean, covered = ID.held_average(t, t_u, u, 'backward')
    assert mean == pytest.approx([3.0, 6.0])            # u_i acted over (t_i-1, t_i]
    mean, covered = ID.held_average(np.array([-0.5, 0.5, 4.5]), t_u, u, 'forward')
    assert covered.tolist() == [False, False]           # before the first, past the last


def test_sign_mean_is_the_interval_mean_of_the_smoothed_sign():
    x = np.array([-0.03, -0.004, 0.006, 0.05, 0.05])
    c = 0.01
    mean = ID.sign_mean(x, c)
    for i in range(len(x) - 1):
        s = np.linspace(0.0, 1.0, 200001)
        exact = np.mean(np.tanh((x[i] + s * (x[i + 1] - x[i])) / c))
        assert mean[i] == pytest.approx(exact, abs=1e-5)
    # blurred: the mean over Gaussian noise of that std (Monte Carlo)
    rng = np.random.default_rng(3)
    noise = rng.normal(0.0, 0.008, 400000)
    blurred = ID.sign_mean(np.array([0.004, 0.004]), c, blur=0.008)[0]
    assert blurred == pytest.approx(np.mean(np.tanh((0.004 - noise) / c)), abs=3e-3)


@pytest.mark.parametrize('dof, expected', [(5, 2.5706), (11, 2.2010), (30, 2.0423),
                                           (1, 12.706), (2, 4.3027)])
def test_t_quantile_matches_the_table(dof, expected):
    assert ID.t_quantile(0.975, dof) == pytest.approx(expected, abs=2e-3)


def test_noise_std_of_white_noise():
    rng = np.random.default_rng(1)
    x = np.sin(np.linspace(0.0, 20.0, 20000)) + rng.normal(0.0, 0.01, 20000)
    assert ID.noise_std(x) == pytest.approx(0.01, rel=0.03)


@pytest.mark.slow
def test_correlated_residuals_block_intervals_cover_iid_ones_do_not():
    """Residuals correlated over ~50 rows: the textbook interval is optimistic, blocks not."""
    rng = np.random.default_rng(7)
    n, reps = 2000, 150
    hits = {'iid': 0, 'blocks': 0}
    x = np.column_stack([np.ones(n), np.sin(np.arange(n) * 0.01), np.arange(n) / n])
    groups = np.arange(n) // 100
    truth = np.array([1.0, 2.0, -1.0])
    for _ in range(reps):
        e = rng.normal(0.0, 1.0, n)
        r = np.empty(n)
        r[0] = e[0]
        for i in range(1, n):   # AR(1), correlation time 50 rows
            r[i] = 0.98 * r[i - 1] + e[i]
        y = x @ truth + r
        for kind in hits:
            fit = ID.least_squares(x, y, groups, kind)
            half = fit.quantile * math.sqrt(fit.cov[1, 1])
            hits[kind] += abs(fit.theta[1] - truth[1]) <= half
    assert hits['blocks'] / reps > 0.85
    assert hits['iid'] / reps < 0.7


def test_a_zero_column_is_undetermined_not_an_error():
    rng = np.random.default_rng(2)
    x = np.column_stack([np.ones(500), rng.normal(size=500), np.zeros(500)])
    y = x[:, 1] * 3.0 + 1.0 + rng.normal(0.0, 0.1, 500)
    fit = ID.least_squares(x, y, np.arange(500) // 50, 'blocks')
    assert fit.undetermined.tolist() == [False, False, True]
    assert fit.theta[:2] == pytest.approx([1.0, 3.0], abs=0.05)
    assert math.isinf(fit.cov[2, 2])


# --- identification ----------------------------------------------------------------------------

def test_exact_recovery_from_noise_free_data(clean_run):
    t, twist, wrench = clean_run
    ident = ID.identify(t, twist, t, wrench)
    truth = _truth()
    for name, err in _errors(ident, truth).items():
        scale = abs(truth[name]) or 1.0
        assert abs(err) < 2e-3 * scale, name
        assert ident[name].covers(truth[name]), name
        assert ident[name].identified, (name, ident[name].flags)
    assert ident.value('d') == pytest.approx(0.1, rel=2e-3)
    assert ident.value('I') == pytest.approx(7.8, rel=2e-3)
    assert not ident.components and not ident.warnings
    assert ident.condition_number < 100.0


def test_the_input_may_be_sampled_after_the_period(clean_run):
    """A wheel effort reports the period that ends at its stamp: ``hold='backward'``."""
    t, twist, wrench = clean_run
    t_u = t[1:]       # the effort stamped t_k+1 is what acted over [t_k, t_k+1]
    ident = ID.identify(t, twist, t_u, wrench[:-1], hold='backward')
    for name, value in _truth().items():
        assert ident.value(name) == pytest.approx(value, rel=2e-3, abs=2e-3), name


@pytest.mark.slow
def test_steps_and_sinusoids_of_the_residual_are_found_and_modelled():
    dist = Disturbance(constant=(3.0, -0.5), amplitude=(15.0, 2.0), frequency_hz=0.37,
                       step=(20.0, 3.0), step_time_s=25.0)
    t, twist, wrench = open_loop_run(disturbance=dist)
    ident = ID.identify(t, twist, t, wrench)
    truth = _truth(constant=(3.0, -0.5))
    for name, value in truth.items():
        assert ident.value(name) == pytest.approx(value, rel=5e-3, abs=5e-3), name
        assert ident[name].covers(value), name
    kinds = sorted((c.kind, round(c.at, 2)) for c in ident.components)
    assert kinds == [('sinusoid', 0.37), ('step', 25.0)]
    for c in ident.components:
        size = (15.0, 2.0) if c.kind == 'sinusoid' else (20.0, 3.0)
        assert (c.force.value, c.torque.value) == pytest.approx(size, rel=5e-3)
    # without them, eq. 12 alone is biased: the disturbance is in the residual
    alone = ID.identify(t, twist, t, wrench, disturbances='none')
    assert abs(alone.value('f_c1') - 10.0) > 10 * abs(ident.value('f_c1') - 10.0)


@pytest.mark.slow
def test_measurement_noise_estimate_and_recovery():
    """
    White noise on the twist: estimated from what the input does not explain; tolerances.

    Open loop, the regression calibration of the smoothed sign (made for a closed loop,
    where the true twist carries the noise the controller follows) over-corrects: friction
    is within its tolerance, not always inside its interval (measured: f_v2 -6 % against an
    interval of +-4 %; uncalibrated -3 %).
    """
    t, twist, wrench = open_loop_run(duration_s=120.0)
    rng = np.random.default_rng(5)
    noisy = twist + rng.normal(0.0, 1.0, twist.shape) * (0.005, 0.01)
    ident = ID.identify(t, noisy, t, wrench)
    assert ident.twist_noise == pytest.approx((0.005, 0.01), rel=0.1)
    truth = _truth()
    for name, tol in (('m', 0.01), ('I + m d^2', 0.02), ('f_v1', 0.15), ('f_c1', 0.15),
                      ('f_v2', 0.15), ('f_c2', 0.15)):
        assert ident.value(name) == pytest.approx(truth[name], rel=tol), name
    for name in ('m', 'I + m d^2', 'f_v1', 'f_c1'):
        assert ident[name].covers(truth[name]), name
    plain = ID.identify(t, noisy, t, wrench, sign_calibration=False)
    for name in ('f_v2', 'f_c2'):
        assert plain.value(name) == pytest.approx(truth[name], rel=0.05), name


@pytest.mark.slow
def test_without_yaw_excitation_the_yaw_inertia_is_flagged_not_answered():
    t, twist, wrench = open_loop_run(yaw=False)
    ident = ID.identify(t, twist, t, wrench)
    assert not ident['I + m d^2'].identified
    assert 'not excited' in ident['I + m d^2'].flags
    assert any(w.startswith('warning: I + m d^2 is not identified') for w in ident.warnings)
    assert ident['m'].identified
    assert ident.value('m') == pytest.approx(65.0, rel=2e-3)
    # the yaw columns are zero: no number from a singular problem, and what did not move
    for name in ('I + m d^2', 'm d', 'f_v2', 'f_c2'):
        assert math.isnan(ident.value(name)), name
    assert any('the yaw acceleration wdot did not move' in w for w in ident.warnings)
    nominal = ident.nominal()
    assert set(nominal) == {'nominal.mass'}
    text = ID.parameter_file(ident)
    assert 'inertia:' not in text.split('dynamic_controller:')[1]
    assert 'not identified, left to the scenario: nominal.inertia, nominal.com_offset' in text


def test_commands_beyond_the_motors_are_left_out_not_taken_for_what_acted():
    """The commanded wrench at the samples where a wheel is clipped is not what acted."""
    limit = 5.0   # 8 % of the multi-sine's samples ask more of a wheel
    t, twist, commanded = open_loop_run(duration_s=30.0, limit=limit)
    tau = np.column_stack(wheel_torques(commanded[:, 0], commanded[:, 1],
                                        ROBOT.wheel_radius, ROBOT.half_axle_length))
    at_limit = np.max(np.abs(tau), axis=1) >= limit
    assert 0.05 < np.mean(at_limit) < 0.3
    taken = ID.identify(t, twist, t, commanded, disturbances='none')
    assert abs(taken.value('m') / 65.0 - 1.0) > 0.02, 'commands taken for what acted: biased'
    ident = ID.identify(t, twist, t, commanded, saturated=at_limit, disturbances='none')
    assert ident.left_out['saturated'] > 0 and ident.left_out['transient'] > 0
    assert ident.samples + sum(ident.left_out.values()) == ident.rows
    assert 'saturated' in ident.table() and 'left out:' in ident.table()
    for name, value in _truth().items():
        assert ident.value(name) == pytest.approx(value, rel=5e-3, abs=5e-3), name


def test_the_wheels_slip_where_their_rims_do_not_move_with_the_body():
    """``slipping``: a slip ratio above the bound and beyond the two twists' noise."""
    t = np.arange(200) * 0.01
    body = np.column_stack([np.sin(t), 0.5 * np.cos(t)])
    wheels = body.copy()
    assert not ID.slipping(t, t, wheels, t, body, 0.28).any(), 'the same wheels never slip'
    noisy = body + np.random.default_rng(1).normal(0.0, 0.01, body.shape)
    assert not ID.slipping(t, t, noisy, t, body, 0.28).any(), 'noise is not slip'
    wheels[50:60, 1] += 2.0   # the wheels spin apart: the body turns less
    wheels[120:125, 0] *= 1.2   # a 20 % skid forward
    found = ID.slipping(t, t, wheels, t, body, 0.28)
    assert np.flatnonzero(found).tolist() == list(range(50, 60)) + list(range(120, 125))
    # the body's twist at other times is interpolated; outside it nothing is known
    half = ID.slipping(t, t, wheels, t[::2][:60], body[::2][:60], 0.28)
    assert np.flatnonzero(half).tolist() == list(range(50, 60))


@pytest.mark.slow
def test_slipping_samples_are_left_out_not_taken_for_rolling():
    """Wheel speeds that are not the body's motion bias the fit; left out, they do not."""
    t, twist, wrench = open_loop_run(duration_s=30.0)
    wheels = twist.copy()
    rng = np.random.default_rng(2)
    skids = np.zeros(len(t), dtype=bool)
    for start in rng.choice(len(t) - 40, 12, replace=False):
        wheels[start:start + 30] *= 1.3   # the wheels turn 30 % faster than the body goes
        skids[start:start + 30] = True
    taken = ID.identify(t, wheels, t, wrench, disturbances='none')
    assert abs(taken.value('m') / 65.0 - 1.0) > 0.02, 'slipping wheels taken for rolling'
    found = ID.slipping(t, t, wheels, t, twist, ROBOT.half_axle_length)
    # all but where the speeds are too small for a 30 % difference to count
    assert not found[~skids].any() and found.sum() > 0.8 * skids.sum()
    ident = ID.identify(t, wheels, t, wrench, slipping=found, disturbances='none')
    assert ident.left_out['slipping'] > 0 and ident.left_out['transient'] > 0
    assert ident.samples + sum(ident.left_out.values()) == ident.rows
    assert 'slipping' in ident.table()
    for name, value in _truth().items():
        assert ident.value(name) == pytest.approx(value, rel=5e-3, abs=5e-3), name


def test_a_loose_m_d_leaves_the_yaw_inertia_to_its_own_interval():
    """``I`` is mostly ``I + m d^2``: an uncertain ``m d`` widens its interval, no more."""
    from mobile_robot_control.core.identify.estimates import _derived

    def est(name, value, std, flags=()):
        return ID.Estimate(name, value, std, value - 2 * std, value + 2 * std, '', flags)

    cov = np.diag([0.05, 1.5, 0.01, 0, 0, 0, 0, 0, 0]) ** 2
    e = {'m': est('m', 66.0, 0.05), 'm d': est('m d', 6.5, 1.5, ('uncertain',)),
         'I + m d^2': est('I + m d^2', 8.5, 0.01)}
    derived = _derived(e, cov, 2.0, 0.2)
    assert derived['I'].flags == () and derived['I'].value == pytest.approx(8.5 - 6.5 ** 2 / 66)
    assert derived['I'].high - derived['I'].low > 2 * 2.0 * 0.2   # m d's share is in it
    assert derived['d'].flags == ('uncertain',)
    # not excited (or collinear, non-physical): no number to use at all
    e['m d'] = est('m d', 6.5, 1.5, ('not excited',))
    derived = _derived(e, cov, 2.0, 0.2)
    assert 'from unidentified' in derived['I'].flags and 'from unidentified' in derived['d'].flags


def test_the_docstring_examples():
    import doctest
    from mobile_robot_control.core.identify import signals, statistics
    for module in (signals, statistics):
        failed, tried = doctest.testmod(module)
        assert tried and not failed, module.__name__


def test_a_robot_standing_still_is_one_line():
    t = np.arange(2000) * 0.01
    with pytest.raises(ID.IdentificationError, match='of 1945 intervals .1945 standing still'):
        ID.identify(t, np.zeros((2000, 2)), t, np.zeros((2000, 2)))


def test_the_rank_test_names_the_columns_that_move_together():
    """Before a solve: a zero column did not move; collinear ones move only with each other."""
    rng = np.random.default_rng(4)
    x = rng.normal(size=(400, 9))
    x[:, 2] = 0.0                      # I + m d^2: wdot did not move
    x[:, 4] = 3.0 * x[:, 5]            # f_c1 with the constant c_1
    assert ID.singular_columns(x) == {'I + m d^2': [], 'f_c1': ['c_1'], 'c_1': ['f_c1']}
    x[:, 0] = 0.0                      # and m: nothing of the inertias moved
    with pytest.raises(ID.IdentificationError, match='does not excite the model'):
        ID.singular_columns(x)


def test_bad_data_is_one_line():
    t = np.arange(100) * 0.01
    twist, wrench = np.ones((100, 2)), np.zeros((100, 2))
    with pytest.raises(ID.IdentificationError, match='too short'):
        ID.identify(t, twist, t, wrench)
    twist[5, 0] = math.nan
    with pytest.raises(ID.IdentificationError, match='not finite'):
        ID.identify(t, twist, t, wrench)
    with pytest.raises(ID.IdentificationError, match='covers no interval'):
        ID.identify(t, np.zeros((100, 2)), t + 100.0, wrench)


# --- the parameter file ----------------------------------------------------------------------

def test_parameter_file_is_read_by_the_offline_loader_with_a_scenario(clean_run, tmp_path):
    t, twist, wrench = clean_run
    ident = ID.identify(t, twist, t, wrench)
    path = tmp_path / 'identified.yaml'
    path.write_text(ID.parameter_file(ident, source='run.mcap'))
    text = path.read_text()
    assert '# from run.mcap' in text
    alone = load_scenario(str(path))
    nominal = alone.controller().nominal
    assert nominal.mass == pytest.approx(65.0, rel=2e-3)
    assert nominal.inertia == pytest.approx(7.8, rel=2e-3)
    assert nominal.com_offset == pytest.approx(0.1, rel=2e-3)
    # after a scenario, as `--params-file scenario.yaml --params-file identified.yaml`
    merged = load_scenarios([os.path.join(CONFIG, 'uncertain.yaml'), str(path)])
    assert merged.controller().nominal == nominal
    assert merged.plant() == load_scenario(os.path.join(CONFIG, 'uncertain.yaml')).plant()
    # doubles as doubles: an integer would be refused by rcl for a double parameter
    for line in text.split('nominal:')[1].splitlines()[1:]:
        value = line.split(':')[1].strip()
        assert '.' in value or 'e' in value, line


def test_parameter_file_in_a_namespace(clean_run):
    t, twist, wrench = clean_run
    text = ID.parameter_file(ID.identify(t, twist, t, wrench), namespace='/robot_0')
    assert '\n/robot_0/dynamic_controller:\n  ros__parameters:\n    nominal:\n' in text
