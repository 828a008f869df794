# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Properties of the robust adaptive law (paper eqs. 17-20) and the comparisons it must win."""

from dataclasses import replace
import math
import os

from hypothesis import given, settings, strategies as st
from mobile_robot_control.core.dynamic import (
    control_law, ControllerConfig, DynamicController, DynamicGains, NominalParams,
)
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.model import plant_rhs
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate, SimulationDiverged
import numpy as np
import pytest

CONFIG = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'config')
PROPERTY = settings(derandomize=True, database=None, deadline=None, max_examples=300)
NOMINAL = NominalParams()
GAINS = DynamicGains()
# Divergence shows up as overflow in the plant before SimulationDiverged is raised.
OVERFLOW_OK = pytest.mark.filterwarnings('ignore::RuntimeWarning')

vel = st.floats(-20.0, 20.0)
acc = st.floats(-100.0, 100.0)
mu_value = st.floats(0.0, 1000.0)


@pytest.fixture(scope='module')
def uncertain():
    return load_scenario(os.path.join(CONFIG, 'uncertain.yaml'))


@pytest.fixture(scope='module')
def paper():
    return load_scenario(os.path.join(CONFIG, 'paper.yaml'))


@pytest.fixture(scope='module')
def uncertain_runs(uncertain):
    return {c: simulate(uncertain, 30.0, controller=c)
            for c in ('robust_adaptive', 'computed_torque', 'oracle')}


def _vel_err(scenario, duration_s, **changes):
    """Return ``vel_err_rms_steady`` of a run, ``inf`` when it diverges."""
    try:
        res = simulate(scenario.with_values('dynamic_controller', **changes), duration_s)
    except SimulationDiverged:
        return math.inf
    value = metrics_of(res)['vel_err_rms_steady']
    return value if math.isfinite(value) else math.inf


@pytest.mark.slow
@PROPERTY
@given(v_c=vel, w_c=vel, vdot_c=acc, wdot_c=acc, v=vel, w=vel, a=st.floats(0.0, 200.0),
       mu=st.tuples(mu_value, mu_value, mu_value, mu_value),
       dt=st.floats(1e-4, 0.1), law=st.sampled_from(['proof', 'printed_sign', 'printed']),
       factor=st.sampled_from([0.0, 1.0, 5.0]))
def test_control_law_is_finite_and_keeps_mu_in_bounds(v_c, w_c, vdot_c, wdot_c, v, w, a, mu,
                                                      dt, law, factor):
    gains = replace(GAINS, law=law, boundary_layer_factor=factor)
    out = control_law(v_c, w_c, vdot_c, wdot_c, v, w, a, mu, NOMINAL, gains, dt, True)
    force, torque, mu_next, rho, eps_eff, _ = out
    assert all(math.isfinite(x) for x in (force, torque, rho, eps_eff, *mu_next))
    assert all(0.0 <= m <= hi for m, hi in zip(mu_next, gains.mu_max))
    assert rho >= 0.0 and eps_eff >= gains.eps


@pytest.mark.slow
@PROPERTY
@given(v_c=vel, w_c=vel, v=vel, w=vel, rho_mu=mu_value, dt=st.floats(1e-4, 0.1))
def test_boundary_layer_keeps_the_sampled_gain_bounded(v_c, w_c, v, w, rho_mu, dt):
    """eps_eff >= dt rho_hat / min(Mbar_o), so rho_hat / eps_eff <= min(Mbar_o) / dt."""
    mu = (rho_mu, 0.0, 0.0, 0.0)  # rho_hat = mu_1
    _, _, _, rho, eps_eff, _ = control_law(v_c, w_c, 0.0, 0.0, v, w, 0.0, mu, NOMINAL, GAINS, dt,
                                           True)
    assert rho == rho_mu
    m_min = min(NOMINAL.mbar_diag)
    assert rho / eps_eff <= m_min / dt * (1 + 1e-12)


@pytest.mark.slow
@PROPERTY
@given(v_c=vel, w_c=vel, vdot_c=acc, wdot_c=acc, v=vel, w=vel,
       mu=st.tuples(mu_value, mu_value, mu_value, mu_value))
def test_robust_term_pushes_along_the_error(v_c, w_c, vdot_c, wdot_c, v, w, mu):
    """
    The proof's (25) needs +rho_hat W e / chi; the printed (18)-(19) have the opposite sign.

    With ``robust_weighting='inertia'``, ``W = diag(Mbar_o) / min(Mbar_o) >= I``, so the work of
    the robust term along ``e`` is at least ``rho_hat ||e||^2 / chi``: what eq. 26 needs.
    """
    args = (v_c, w_c, vdot_c, wdot_c, v, w, 1.0, mu, NOMINAL)
    f0, n0, _, _, _, _ = control_law(*args, GAINS, 0.01, False)
    e = (v_c - v, w_c - w)
    mbar_o = NOMINAL.mbar_diag
    for weighting, weights in (('identity', (1.0, 1.0)),
                               ('inertia', tuple(x / min(mbar_o) for x in mbar_o))):
        for law, sign in (('proof', 1.0), ('printed_sign', -1.0)):
            gains = replace(GAINS, law=law, robust_weighting=weighting)
            f, n, _, rho, eps_eff, _ = control_law(*args, gains, 0.01, True)
            k = rho / (math.hypot(*e) + eps_eff)
            assert f - f0 == pytest.approx(sign * k * weights[0] * e[0], rel=1e-9, abs=1e-6)
            assert n - n0 == pytest.approx(sign * k * weights[1] * e[1], rel=1e-9, abs=1e-6)
            if law == 'proof':
                work = (f - f0) * e[0] + (n - n0) * e[1]
                assert work >= k * (e[0] ** 2 + e[1] ** 2) * (1.0 - 1e-9) - 1e-6


def test_computed_torque_is_exact_inverse_dynamics_with_the_true_model():
    """With v = v_c and the true model, eq. 17 without the robust term gives vdot = vdot_c."""
    m, inertia, d = 50.0, 6.0, 0.1
    rng = np.random.default_rng(3)
    for _ in range(100):
        v, w, vdot_c, wdot_c = rng.uniform(-2, 2, 4)
        f, n, mu_next, rho, _, _ = control_law(v, w, vdot_c, wdot_c, v, w, 0.0, (1.0,) * 4,
                                               NominalParams(m, inertia, d), GAINS, 0.01, False)
        assert mu_next == (1.0,) * 4 and rho == 0.0
        _, _, _, vdot, wdot = plant_rhs(m, inertia + m * d * d, d)(0.0, v, w, f, n)
        assert (vdot, wdot) == pytest.approx((vdot_c, wdot_c), abs=1e-12)


def test_adaptation_grows_with_error_and_leaks_without():
    gains = replace(GAINS, sigma=1e-3)
    mu = (10.0, 10.0, 10.0, 10.0)
    _, _, up, _, _, _ = control_law(1.0, 0.5, 0.0, 0.0, 0.5, 0.2, 1.0, mu, NOMINAL, gains, 0.01,
                                    True)
    assert all(b > a for a, b in zip(mu, up))
    _, _, down, _, _, _ = control_law(0.5, 0.2, 0.0, 0.0, 0.5, 0.2, 1.0, mu, NOMINAL, gains, 0.01,
                                      True)
    # e = 0: only the sigma-modification acts, mu' = -Gamma sigma mu (Euler, projected at 0).
    assert down == pytest.approx(tuple(10.0 - 0.01 * 500.0 * 1e-3 * 10.0
                                       for _ in range(4)))


def test_projection_caps_mu_at_mu_max():
    gains = replace(GAINS, gamma=(1e9,) * 4, mu_max=(5.0, 6.0, 7.0, 8.0))
    _, _, mu_next, _, _, _ = control_law(5.0, 2.0, 3.0, 1.0, 0.0, 1.0, 3.0, (0.0,) * 4, NOMINAL,
                                         gains, 0.01, True)
    assert mu_next == (5.0, 6.0, 7.0, 8.0)


def test_controller_state_and_measured_acceleration():
    cfg = ControllerConfig(gains=replace(GAINS, psi3_source='measured', accel_filter_hz=1e3))
    ctrl = DynamicController(cfg)
    ctrl.step((0.5, 0.1), (0.0, 0.0), (0.0, 0.0), 0.01)
    first = ctrl.mu_hat
    assert any(m > 0.0 for m in first)
    ctrl.step((0.5, 0.1), (0.0, 0.0), (0.1, 0.0), 0.01)
    assert ctrl._accel[0] == pytest.approx(10.0, rel=1e-3)  # (0.1 - 0) / 0.01 at a high cut-off
    ctrl.set_config(replace(cfg, gains=replace(cfg.gains, mu_max=(0.0,) * 4)))
    assert ctrl.mu_hat == (0.0,) * 4
    ctrl.reset()
    assert ctrl.mu_hat == cfg.gains.mu_init


@pytest.mark.parametrize('build, name', [
    (lambda: DynamicGains(k4=(60.0, -1.0)), 'k4'),
    (lambda: DynamicGains(k4=(60.0,) * 3), 'k4'),
    (lambda: DynamicGains(gamma=(1.0, 2.0)), 'gamma'),
    (lambda: DynamicGains(gamma=(1.0, 2.0, float('nan'), 4.0)), 'gamma'),
    (lambda: DynamicGains(sigma=-1e-3), 'sigma'),
    (lambda: DynamicGains(eps=0.0), 'eps'),
    (lambda: DynamicGains(mu_init=(2.0, 0.0, 0.0, 0.0), mu_max=(1.0,) * 4), 'mu_init'),
    (lambda: DynamicGains(boundary_layer_factor=-1.0), 'boundary_layer_factor'),
    (lambda: DynamicGains(psi3_source='guessed'), 'psi3_source'),
    (lambda: DynamicGains(law='misprinted'), 'law'),
    (lambda: ControllerConfig(kind='pid'), 'controller'),
    (lambda: NominalParams(mass=0.0), 'nominal.mass'),
    (lambda: NominalParams(inertia=-6.0), 'nominal.inertia'),
])
def test_invalid_controller_settings_name_themselves(build, name):
    with pytest.raises(ParameterError) as err:
        build()
    assert err.value.name == name and f"'{name}'" in str(err.value)


@pytest.mark.slow
def test_robust_adaptive_beats_computed_torque_under_uncertainty(uncertain_runs):
    """config/uncertain.yaml: +30 % mass and inertia, friction, a sinusoidal disturbance."""
    m = {c: metrics_of(r) for c, r in uncertain_runs.items()}
    robust, ct = m['robust_adaptive'], m['computed_torque']
    assert robust['vel_err_rms_steady'] <= ct['vel_err_rms_steady'] / 5.0
    assert robust['pos_err_rms_steady'] < ct['pos_err_rms_steady']
    # Knowing m and I helps computed torque a little; friction and disturbance still act.
    oracle = m['oracle']
    assert oracle['vel_err_rms_steady'] <= ct['vel_err_rms_steady']
    assert oracle['pos_err_rms_steady'] <= ct['pos_err_rms_steady']
    assert robust['vel_err_rms_steady'] <= oracle['vel_err_rms_steady'] / 5.0


@pytest.mark.slow
def test_runs_are_finite_and_mu_hat_stays_projected(uncertain_runs):
    mu_max = np.array(DynamicGains().mu_max)
    for name, res in uncertain_runs.items():
        for key, series in res.series.items():
            assert np.all(np.isfinite(series)), (name, key)
        assert np.all(res.mu_hat >= 0.0) and np.all(res.mu_hat <= mu_max)
    robust = uncertain_runs['robust_adaptive']
    assert np.all(robust.eps_eff >= DynamicGains().eps)
    assert robust.rho_hat[-1] > 0.0  # the adaptation did something


def test_oracle_equals_computed_torque_when_the_model_is_exact(paper):
    """The paper scenario's nominal model is the true one: the oracle adds nothing."""
    ct = simulate(paper, 5.0, controller='computed_torque')
    oracle = simulate(paper, 5.0, controller='oracle')
    assert np.array_equal(ct.pose, oracle.pose)
    assert np.array_equal(ct.wrench, oracle.wrench)


@pytest.mark.slow
@OVERFLOW_OK
@pytest.mark.parametrize('law', ['printed_sign', 'printed'])
@pytest.mark.parametrize('scenario_name', ['paper', 'uncertain'])
def test_printed_law_is_worse(scenario_name, law):
    """The printed paper's sign (and adaptation law) diverge, or track >= 10x worse."""
    scenario = load_scenario(os.path.join(CONFIG, f'{scenario_name}.yaml'))
    proof = _vel_err(scenario, 10.0, law='proof')
    assert math.isfinite(proof)
    assert _vel_err(scenario, 10.0, law=law) >= 10.0 * proof


@pytest.mark.slow
@OVERFLOW_OK
@pytest.mark.parametrize('scenario_name', ['paper', 'uncertain'])
def test_boundary_layer_safeguard_is_needed_at_100_hz(scenario_name):
    """
    Why ``boundary_layer_factor`` exists: without it the robust term destabilises the loop.

    For ``||e|| << eps`` the robust term ``rho_hat e / chi`` is a linear gain
    ``rho_hat / eps``; sampled at ``dt`` = 10 ms it makes the discrete loop unstable once
    ``dt (K4 + rho_hat / eps) / min(Mbar_o)`` nears 2, which the adaptation reaches within a
    fraction of a second. Widening the boundary layer to ``dt rho_hat / min(Mbar_o)``
    (factor 1, the default) keeps it stable. With the shipped wheel torque limit the
    saturation bounds the unstable loop: it then chatters between the limits instead of
    diverging, still several times worse (measured: 5.6x on uncertain). Should a change make
    factor 0 as good, this test fails, and whether the safeguard is still needed must be
    measured again.
    """
    scenario = load_scenario(os.path.join(CONFIG, f'{scenario_name}.yaml'))
    assert scenario.control_rate_hz == 100.0
    assert scenario.values['dynamic_controller']['wheel_torque_limit'] > 0.0
    for limit, worse in ((0.0, 10.0), (None, 3.0)):
        sc = scenario if limit is None else scenario.with_values(
            'dynamic_controller', wheel_torque_limit=limit).with_values(
            'plant_simulator', wheel_torque_limit=limit)
        safe = _vel_err(sc, 10.0, boundary_layer_factor=1.0)
        assert math.isfinite(safe)
        assert _vel_err(sc, 10.0, boundary_layer_factor=0.0) >= worse * safe, limit


def _pos_err_delayed(scenario, duration_s, delay_periods, compensate):
    """Return ``pos_err_rms_steady`` of a run whose commands act late, ``inf`` if it diverges."""
    try:
        res = simulate(scenario, duration_s, delay_periods=delay_periods,
                       compensate_delay=compensate)
    except SimulationDiverged:
        return math.inf
    value = metrics_of(res)['pos_err_rms_steady']
    return value if math.isfinite(value) else math.inf


@OVERFLOW_OK
@pytest.mark.slow
@pytest.mark.parametrize('delay_periods', [2, 4])
def test_dead_time_widens_the_boundary_layer(paper, delay_periods):
    """
    Why the boundary layer counts dead time: a real-time loop that answers late diverges.

    At 1 kHz the two hops odom -> commander -> controller take 2-4 periods here
    (``make bench``, (d)), so the wrench acts ``d`` periods after the odometry it answers.
    The robust term's per-period gain then acts on a ``d``-periods-old error; the layer
    sized for one period (``dead_time = 0``) lets the loop diverge, the layer widened to
    ``(dt + dead_time) rho_hat / min(Mbar_o)`` tracks as well as the loop without delay
    (the uncompensated loop diverges or ends at least 10x worse).
    Computed torque (no robust term) is unaffected, which locates the cause. Unlimited wheel
    torques here: the shipped 20 N m limit bounds the divergence (the loop then chatters at
    the limits, hidden in the start-up transient of a 5 s run).
    """
    # the paper's loop: the command envelope keeps the start-up transient, and with it rho_hat,
    # too small to show the cause within 5 s
    fast = paper.without_envelope().with_values(
        'plant_simulator', control_rate_hz=1000.0, wheel_torque_limit=0.0).with_values(
        'dynamic_controller', wheel_torque_limit=0.0)
    undelayed = _pos_err_delayed(fast, 5.0, 0, True)
    assert math.isfinite(undelayed)
    assert _pos_err_delayed(fast, 5.0, delay_periods, False) >= 10.0 * undelayed
    assert _pos_err_delayed(fast, 5.0, delay_periods, True) <= 1.5 * undelayed
    ct = simulate(fast, 5.0, controller='computed_torque', delay_periods=delay_periods)
    assert math.isfinite(metrics_of(ct)['pos_err_rms_steady'])


def test_no_delay_is_the_plain_loop(paper):
    """``delay_periods = 0`` (the default) is exactly the loop the lockstep graph runs."""
    a = simulate(paper, 2.0)
    b = simulate(paper, 2.0, delay_periods=0, compensate_delay=False)
    assert np.array_equal(a.pose, b.pose) and np.array_equal(a.wrench, b.wrench)


# --- stopping a robot: hold, predict, brake, open-loop stop ----------------------

def _paper_controller():
    """Return the controller of paper.yaml's robot: 20 N m motors, the envelope of them."""
    return DynamicController(ControllerConfig(gains=replace(GAINS, wheel_torque_limit=20.0)))


def _nominal_rhs(ctrl):
    nom = ctrl.config.nominal
    return plant_rhs(nom.mass, nom.inertia + nom.mass * nom.com_offset ** 2, nom.com_offset)


def _drive(ctrl, wrench_of, twist, dt, steps):
    """Integrate the nominal robot (RK4 of eq. 12) under ``wrench_of(twist, t)``; its twists."""
    f = _nominal_rhs(ctrl)
    out = [twist]
    for k in range(steps):
        force, torque = wrench_of(twist, k * dt)

        def acc(v, w):
            return f(0.0, v, w, force, torque)[3:]
        v, w = twist
        k1 = acc(v, w)
        k2 = acc(v + 0.5 * dt * k1[0], w + 0.5 * dt * k1[1])
        k3 = acc(v + 0.5 * dt * k2[0], w + 0.5 * dt * k2[1])
        k4 = acc(v + dt * k3[0], w + dt * k3[1])
        twist = (v + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
                 w + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]))
        out.append(twist)
    return np.array(out)


def test_hold_wrench_keeps_the_nominal_robot_at_its_velocity_and_predict_is_eq_12():
    ctrl = _paper_controller()
    f = _nominal_rhs(ctrl)
    rng = np.random.default_rng(5)
    for _ in range(50):
        v, w = rng.uniform(-1.0, 1.0), rng.uniform(-1.5, 1.5)
        force, torque = ctrl.hold_wrench((v, w))
        assert f(0.0, v, w, force, torque)[3:] == pytest.approx((0.0, 0.0), abs=1e-12)
        wrench = tuple(rng.uniform(-50.0, 50.0, 2))
        vdot, wdot = f(0.0, v, w, *wrench)[3:]
        assert ctrl.predict((v, w), wrench, 0.02) == pytest.approx(
            (v + 0.02 * vdot, w + 0.02 * wdot), abs=1e-12)
    assert ctrl.hold_wrench((0.0, 0.0)) == (0.0, 0.0)


@pytest.mark.parametrize('twist', [(1.0, 0.0), (-0.5, 1.5), (0.5, -0.125), (0.0, -1.5)])
def test_the_brake_decelerates_at_the_envelope_limit_and_rests_within_its_bound(twist):
    """
    Closed loop at 100 Hz on the nominal robot: at rest (|v|, |w| < 0.05) in time.

    By ``|x| / a`` plus 0.25 s, never reversing; the deceleration not above the envelope's
    limit ``a``.
    """
    ctrl = _paper_controller()
    lin, ang = ctrl.envelope.linear, ctrl.envelope.angular
    dt = 0.01
    run = _drive(ctrl, lambda tw, t: ctrl.brake(tw, dt), twist, dt, 300)
    bound = max(abs(twist[0]) / lin.decel, abs(twist[1]) / ang.decel) + 0.25
    rest = np.all(np.abs(run) < 0.05, axis=1)
    k = int(np.argmax(rest))
    assert rest[k] and np.all(rest[k:]) and k * dt <= bound, (k * dt, bound)
    for i, x0 in enumerate(twist):
        if x0 == 0.0:   # the other axis's coupling, compensated (hold_wrench)
            assert np.abs(run[:, i]).max() < 1e-3
        else:
            assert np.all(run[:, i] * math.copysign(1.0, x0) >= -1e-9), 'no reversal'
    # (the coupling m d v w changes within the period the wrench is held: 1 % at most here)
    decel = np.abs(np.diff(run, axis=0)) / dt
    assert decel[:, 0].max() <= lin.decel * 1.01 and decel[:, 1].max() <= ang.decel * 1.01


@pytest.mark.parametrize('twist', [(1.0, 0.0), (-0.5, 1.5), (0.5, -0.125), (0.0, 0.0)])
def test_the_open_loop_stop_brings_the_nominal_robot_to_rest_then_is_exactly_zero(twist):
    ctrl = _paper_controller()
    lin, ang = ctrl.envelope.linear, ctrl.envelope.angular
    dt = 0.001
    run = _drive(ctrl, lambda tw, t: ctrl.stop_wrench(twist, t), twist, dt, 1500)
    t_stop = max(abs(twist[0]) / lin.decel, abs(twist[1]) / ang.decel)
    end = int(math.ceil(t_stop / dt)) + 1
    assert np.abs(run[end:]).max() < 0.01, run[end]
    assert ctrl.stop_wrench(twist, t_stop + 1e-9) == (0.0, 0.0)
    assert ctrl.stop_wrench(twist, 10.0) == (0.0, 0.0)
