# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Traction in the fast plant: eq. 12 with a friction circle per wheel.

``traction_limit`` replaces eq. 12 by a planar rigid body on two tyres (a sixth state, the
lateral speed ``v_y`` of the axle midpoint): while the tyres grip it is eq. 12 (to rounding),
beyond ``mu N`` a wheel skids. Without the limit the plant's steps are those of the
five-state RK4 of eq. 12, bit for bit. The batch plant takes the scalar plant's steps.
MuJoCo's agreement on which shipped manoeuvres skid: test_traction_mujoco.py.
"""

from dataclasses import replace
import math
import os

from conftest import CONFIG
from mobile_robot_control.core import model as M
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.model import Disturbance, Friction, Plant, PlantConfig, \
    RobotParams, wheel_loads, wheel_speeds, wheel_torques
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
import numpy as np
import pytest

UNCERTAIN = os.path.join(CONFIG, 'uncertain.yaml')
DT = 0.01


def _clean(config, **changes):
    """``config`` without friction, disturbance and motor limit (and with ``changes``)."""
    return replace(config, friction=Friction(), disturbance=Disturbance(),
                   wheel_torque_limit=0.0, **changes)


def _uncertain(**changes):
    return replace(load_scenario(UNCERTAIN).plant(), **changes)


def _five_state_rk4(p, x, t0, h, n, force, torque, c, varies):
    """Eq. 12's RK4 as it was before the sixth state: five states, the same arithmetic."""
    def f(th, v, w, u):
        return M.dynamics(p, th, v, w, 0.0, u[0], u[1])[:5]

    def inputs(t):
        fd, nd = M.disturbance_at(c, t)
        return force - fd, torque - nd

    xc, yc, th, v, w = x
    u = inputs(t0)
    u0 = u1 = u2 = u
    hh = 0.5 * h
    for k in range(n):
        if varies:
            tk = t0 + k * h
            u0, u1, u = u, inputs(tk + hh), inputs(tk + h)
            u2 = u
        a1, b1, c1, d1, e1 = f(th, v, w, u0)
        a2, b2, c2, d2, e2 = f(th + hh * c1, v + hh * d1, w + hh * e1, u1)
        a3, b3, c3, d3, e3 = f(th + hh * c2, v + hh * d2, w + hh * e2, u1)
        a4, b4, c4, d4, e4 = f(th + h * c3, v + h * d3, w + h * e3, u2)
        h6 = h / 6.0
        xc, yc, th, v, w = (xc + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
                            yc + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
                            th + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4),
                            v + h6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4),
                            w + h6 * (e1 + 2.0 * e2 + 2.0 * e3 + e4))
    return xc, yc, th, v, w


def test_without_the_limit_the_plant_takes_the_five_state_steps_bit_for_bit():
    """traction_limit false: every step is the five-state RK4 of eq. 12, v_y stays 0."""
    cfg = replace(_uncertain(), disturbance=Disturbance(amplitude=(20.0, 3.0),
                                                        frequency_hz=0.2))
    assert not cfg.traction_limit, 'the default'
    plant = Plant(cfg, pose=(0.1, -0.2, 0.3), twist=(0.4, 0.2))
    rng = np.random.default_rng(0)
    p = M.rhs_params(65.0, 7.8 + 65.0 * 0.01, 0.1, (5.0, 1.0), (10.0, 2.0), 0.01)
    c = cfg.disturbance.params()
    for k in range(100):
        command = tuple(float(x) for x in rng.uniform(-200.0, 200.0, 2))
        force, torque = M.saturate_wrench(*command, 0.165, 0.28, 20.0)
        want = _five_state_rk4(p, plant.state[:5], plant.t, 1e-3, 10, force, torque, c, True)
        plant.step(command, DT)
        assert plant.state == want + (0.0,), f'step {k}'
    assert plant.slip() == (0.0, (0.0, 0.0))


def test_the_wheel_loads_balance_the_weight_and_move_with_the_ground_force():
    """Static tripod loads, and the pitch and roll balance of a braking, turning robot."""
    m, d, big_r, h, g = 50.0, 0.1, 0.28, 0.2, M.GRAVITY
    caster = (d + big_r, 0.0)
    (n_r, n_l), ((xr, yr), (xl, yl)) = wheel_loads(m, d, big_r, [caster], h)
    n_c = m * g * d / caster[0]
    assert (n_r, n_l) == pytest.approx((0.5 * (m * g - n_c),) * 2, rel=1e-12)
    # braking (F_x < 0) unloads the wheels onto the front caster; a left turn (F_y > 0)
    # loads the right (outer) wheel
    assert xr == pytest.approx(h / (2.0 * caster[0])) and xl == pytest.approx(xr)
    assert yr == pytest.approx(h / (2.0 * big_r)) and yl == pytest.approx(-yr)
    # more casters: the loads still carry the weight and its moment
    casters = [(0.4, 0.2), (0.4, -0.2), (-0.3, 0.0)]
    (a, b), _ = wheel_loads(m, d, big_r, casters, h)
    assert a == pytest.approx(b) and 0.0 < a < 0.5 * m * g
    with pytest.raises(ParameterError, match='caster_positions.*tip'):
        wheel_loads(m, 0.5, big_r, [caster], h)   # the centre of mass beyond the caster


def _hold(plant, command, seconds):
    """Hold ``command``; return the odometry and the slip of every period."""
    rows = []
    for _ in range(int(round(seconds / DT))):
        odom = plant.step(command, DT)
        rows.append((*odom, plant.slip()[0], *plant.slip()[1]))
    return np.array(rows)


def test_inside_the_grip_the_six_state_model_is_eq_12():
    """
    A gentle manoeuvre (60 N, 8 N m, within the tyres): traction equals eq. 12 to 1e-12.

    The lateral force is the constraint's own while it fits in the friction circles
    (M.tyre_forces): v_y stays 0 to rounding and the motion is eq. 12's.
    """
    cfg = _uncertain(wheel_torque_limit=0.0)
    eq12 = Plant(cfg, twist=(0.5, 0.0))
    grip = Plant(replace(cfg, traction_limit=True), twist=(0.5, 0.0))
    gap = lateral = 0.0
    for k in range(500):
        command = (60.0 * math.sin(0.01 * k), 8.0 * math.cos(0.013 * k))
        a, b = eq12.step(command, DT), grip.step(command, DT)
        gap = max(gap, max(abs(x - y) for x, y in zip(a, b)))
        lateral = max(lateral, abs(grip.slip()[0]))
        assert grip.slip()[1] == (0.0, 0.0), 'the tyres give what is asked'
    assert gap < 1e-12
    assert lateral < 1e-15


@pytest.mark.slow
def test_the_shipped_closed_loop_on_the_traction_plant_is_the_eq_12_one():
    """uncertain.yaml's loop, 5 s: pose and twist series within 1e-9 of eq. 12, no slip."""
    scenario = load_scenario(UNCERTAIN)
    a = simulate(scenario, 5.0)
    b = simulate(scenario.with_values('plant_simulator', traction_limit=True), 5.0)
    for key in ('pose', 'twist', 'wrench'):
        np.testing.assert_allclose(b.series[key], a.series[key], atol=1e-9, rtol=0.0)
    assert np.max(np.abs(b.slip)) < 1e-12


def _kinetic_energy(plant):
    """``0.5 m |v_C|^2 + 0.5 I w^2``, with C's body velocity ``(v, v_y + d w)``."""
    rob = plant.config.robot
    _, _, _, v, w, vy = plant.state
    lat = vy + rob.com_offset * w
    return 0.5 * rob.mass * (v * v + lat * lat) + 0.5 * rob.inertia * w * w


def test_kinetic_energy_is_conserved_without_input_under_the_traction_limit():
    """No input, no friction, the tyres grip: 0.5 m |v_C|^2 + 0.5 I w^2 drifts < 1e-9."""
    cfg = PlantConfig(robot=RobotParams(com_offset=0.2), traction_limit=True)
    plant = Plant(cfg, pose=(1.0, 2.0, 0.3), twist=(1.0, 0.8))
    e0 = _kinetic_energy(plant)
    drift = 0.0
    for _ in range(100):   # 10 s
        plant.step((0.0, 0.0), 0.1)
        drift = max(drift, abs(_kinetic_energy(plant) - e0) / e0)
    assert drift < 1e-9
    assert abs(plant.slip()[0]) < 1e-12


@pytest.mark.parametrize('mu', [1.0, 0.3])
def test_a_turn_beyond_mu_g_skids_and_one_inside_does_not(mu):
    """
    Moving at 2 m/s and turning with |v w| = 1.2 mu g: the axle slides, ever faster at first.

    At |v w| = 0.3 mu g the tyres hold it (v_y stays 0). The default robot with no input
    (the lateral force of the turn is all the constraint asks of the tyres).
    """
    cfg = PlantConfig(floor_friction=mu, traction_limit=True)
    g = M.GRAVITY
    inside = _hold(Plant(cfg, twist=(2.0, 0.3 * mu * g / 2.0)), (0.0, 0.0), 1.0)
    assert np.max(np.abs(inside[:, 5])) < 1e-12
    beyond = _hold(Plant(cfg, twist=(2.0, 1.2 * mu * g / 2.0)), (0.0, 0.0), 1.0)
    lateral = np.abs(beyond[:, 5])
    assert lateral[9] > 0.05, 'the robot skids within 0.1 s'
    assert np.all(np.diff(lateral[:10]) > 0.0), 'and the side speed grows'
    # eq. 12 of the same robot turns on as if on rails
    eq12 = _hold(Plant(replace(cfg, traction_limit=False), twist=(2.0, 1.2 * mu * g / 2.0)),
                 (0.0, 0.0), 1.0)
    assert np.max(np.abs(eq12[:, 5])) == 0.0


def test_the_slip_ratio_is_the_share_of_the_asked_force_the_tyre_could_not_give():
    """
    Beyond the grip: + driving, - braking; joint_state stays the rolling wheels' view.

    Straight on the uncertain robot (friction circle mu N_w = 235 N per wheel at rest):
    asked 400 N a wheel forward, a tyre gives 319 N (the whole weight on the wheels: the
    caster lifts), asked 300 N braking, 154 N (the load moves onto the caster); the ratio
    is the rest, efforts are the motors' torques.
    """
    cfg = _clean(_uncertain(), traction_limit=True)
    rob = cfg.robot
    r, big_r = rob.wheel_radius, rob.half_axle_length
    for force, sign, ratio in ((800.0, 1.0, 1.0 - 0.5 * 65.0 * M.GRAVITY / 400.0),
                               (-600.0, -1.0, 1.0 - 235.0 / 1.526 / 300.0)):
        plant = Plant(cfg, twist=(2.0, 0.0))
        plant.step((force, 0.0), DT)
        lateral, ratios = plant.slip()
        assert lateral == pytest.approx(0.0, abs=1e-12)
        assert ratios[0] == pytest.approx(ratios[1], rel=1e-9)
        assert sign * ratios[0] == pytest.approx(ratio, rel=2e-3)
        # the tyre's force: what the robot's acceleration shows
        x0 = plant.state[3]
        plant.step((force, 0.0), DT)
        given = rob.mass * (plant.state[3] - x0) / DT
        assert given == pytest.approx(force * (1.0 - sign * ratios[0]), rel=0.02)
        angles, speeds, efforts = plant.joint_state()
        _, _, _, v, w, _ = plant.state
        assert speeds == pytest.approx(wheel_speeds(v, w, r, big_r), rel=1e-12)
        assert efforts == pytest.approx(wheel_torques(force, 0.0, r, big_r), rel=1e-12)
    plant = Plant(cfg, twist=(2.0, 0.0))
    plant.step((100.0, 0.0), DT)
    assert plant.slip()[1] == (0.0, 0.0), 'inside the grip'


def test_the_limit_can_be_switched_at_run_time_and_floor_friction_changed():
    """set_config: friction circles follow floor_friction; without the limit v_y is 0."""
    cfg = PlantConfig(traction_limit=True)
    plant = Plant(cfg, twist=(2.0, 6.0))   # |v w| = 12 m/s^2: skids on mu = 1
    plant.step((0.0, 0.0), 0.05)
    assert abs(plant.slip()[0]) > 0.05
    plant.set_config(replace(cfg, floor_friction=3.0))
    before = abs(plant.slip()[0])
    plant.step((0.0, 0.0), 0.2)
    assert abs(plant.slip()[0]) < 0.01 * before, 'a grippier floor holds it again'
    plant.set_config(replace(cfg, traction_limit=False))
    assert plant.state[5] == 0.0 and plant.slip() == (0.0, (0.0, 0.0))


def test_the_kinematic_mode_ignores_the_limit():
    """The kinematic mode is the ideal velocity plant: traction_limit changes nothing."""
    cfg = PlantConfig(mode='kinematic')
    a, b = Plant(cfg), Plant(replace(cfg, traction_limit=True))
    for _ in range(10):
        assert a.step((1.0, 5.0), DT) == b.step((1.0, 5.0), DT)
    assert b.slip() == (0.0, (0.0, 0.0))


def _traction_case(seed, n=40):
    """Random robots, states and commands for the traction kernels (some beyond the grip)."""
    rng = np.random.default_rng(seed)
    m, inertia = rng.uniform(1.0, 100.0, n), rng.uniform(0.01, 10.0, n)
    d, big_r = rng.uniform(0.0, 0.2, n), rng.uniform(0.05, 0.4, n)
    loads = (rng.uniform(0.2, 0.5, n) * m * 9.81, rng.uniform(0.2, 0.5, n) * m * 9.81)
    transfer = ((rng.uniform(0.0, 0.5, n), rng.uniform(0.0, 0.5, n)),
                (rng.uniform(0.0, 0.5, n), -rng.uniform(0.0, 0.5, n)))
    p = np.array(M.traction_params(
        m, inertia, d, (rng.uniform(0.0, 5.0, n), rng.uniform(0.0, 1.0, n)),
        (rng.uniform(0.0, 5.0, n), rng.uniform(0.0, 1.0, n)), rng.uniform(0.005, 0.1, n),
        big_r, 2e-3, rng.uniform(0.2, 1.5, n), loads, transfer))
    state = np.vstack([rng.normal(size=(3, n)), rng.uniform(-3.0, 3.0, (2, n)),
                       rng.normal(scale=0.05, size=(1, n))])
    dist = np.zeros((8, n))
    dist[2:4] = rng.normal(size=(2, n)) * 5.0
    dist[4] = rng.uniform(0.5, 3.0, n)
    command = rng.normal(size=(2, n)) * m * 5.0
    noise = rng.normal(size=(n, 10, 2))
    return state, p, dist, command, noise


@pytest.mark.parametrize('seed', [0, 1])
def test_the_batch_kernel_takes_the_scalar_traction_steps_bit_for_bit(seed):
    """integrate_batch(traction=True) equals INTEGRATE_TRACTION robot by robot; slip too."""
    from mobile_robot_control.core.kernels import integrate_batch, slip_batch
    state, p, dist, command, noise = _traction_case(seed)
    out = state.copy()
    integrate_batch(out, p, dist, True, command, noise, 0.004, 1e-3, 10, False, True)
    ratios = np.empty((2, state.shape[1]))
    slip_batch(out, p, dist, 0.014, command[0], command[1], ratios)
    skids = 0
    for i in range(state.shape[1]):
        pi, ci = tuple(p[:, i].tolist()), tuple(dist[:, i].tolist())
        args = (float(command[0, i]), float(command[1, i]), ci)
        ref = M.INTEGRATE_TRACTION(pi, tuple(state[:, i].tolist()), 0.004, 1e-3, 10, args,
                                   True, noise[i].tolist())
        assert tuple(out[:, i]) == ref, f'robot {i}'
        want = M.SLIP_RATIOS(pi, ref, ci, 0.014, args[0], args[1])
        assert tuple(ratios[:, i]) == want, f'robot {i}'
        skids += any(want)
    assert 0 < skids < state.shape[1], 'some robots beyond their grip, some inside'


@pytest.mark.slow
def test_each_robot_of_a_traction_batch_equals_its_scalar_simulation():
    """
    The paper's loop on four floors (mu 1, 0.3, 0.5, 2): batch = simulate() to 1e-9.

    Every series, the lateral slip and the wheels' slip ratios too; the low-friction robots
    skid (lateral_slip_peak, the batch's metric of it).
    """
    from mobile_robot_control.core.batch import PlantBatch, simulate_batch
    scenario = load_scenario(os.path.join(CONFIG, 'paper.yaml')).without_envelope() \
        .with_values('plant_simulator', traction_limit=True)
    mus = [1.0, 0.3, 0.5, 2.0]
    plants = PlantBatch(scenario.values['plant_simulator'], 4, floor_friction=mus,
                        mass=[50.0, 50.0, 60.0, 45.0], com_offset=[0.1, 0.1, 0.05, 0.15])
    batch = simulate_batch(scenario, 3.0, plants, record=True)
    assert not batch.diverged.any()
    peak = batch.metrics['lateral_slip_peak']
    for i in range(plants.n):
        scalar = simulate(scenario.with_values('plant_simulator', **plants.values(i)), 3.0)
        robot = batch.robot(i)
        for key, ref in scalar.series.items():
            np.testing.assert_allclose(robot.series[key], ref, atol=1e-9, rtol=1e-9,
                                       err_msg=f'robot {i}, series {key}')
        assert peak[i] == pytest.approx(np.max(np.abs(scalar.slip)), abs=1e-9)
    assert peak[1] > 0.05 and peak[2] > 0.05, 'on mu 0.3 and 0.5 the paper loop skids'
    assert peak[3] < 1e-9, 'on mu 2 it does not'


def test_a_traction_robot_that_would_tip_is_refused_and_the_plant_kept():
    """No wheel loads >= 0 (C behind the wheels, caster behind too): ParameterError, no change."""
    cfg = PlantConfig(traction_limit=True)
    tipping = replace(cfg, caster_positions=(-0.3, 0.0))
    with pytest.raises(ParameterError, match='caster_positions'):
        Plant(tipping)
    plant = Plant(cfg, twist=(1.0, 0.0))
    with pytest.raises(ParameterError, match='caster_positions'):
        plant.check_config(tipping)
    with pytest.raises(ParameterError, match='caster_positions'):
        plant.set_config(tipping)
    assert plant.config == cfg
    Plant(replace(tipping, traction_limit=False))   # eq. 12 alone stands on no wheel loads


@pytest.mark.slow
def test_the_plant_node_refuses_it_with_one_line_and_exit_2():
    """plant_simulator with traction_limit and such casters: exit 2, one line, no traceback."""
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.nodes.plant_simulator',
                           '--ros-args', '-p', 'traction_limit:=true',
                           '-p', 'caster_positions:=[-0.3, 0.0]'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "invalid parameter 'caster_positions'" in lines[0] and 'tip' in lines[0]
    assert 'Traceback' not in proc.stderr
