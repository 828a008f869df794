# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The MuJoCo plant: the robot it builds, and how close it is to eq. 12.

The robot is that of ``config/uncertain.yaml`` (the paper's scenario with the true plant off
the nominal one: friction, a sinusoidal disturbance with noise, 20 N m motors). Open loop,
where nothing slips, MuJoCo follows eq. 12 within 3 %: what is left is physics eq. 12
neglects (the wheels' spin inertia, soft contacts). A wide wheel scrubs when the robot turns
on the spot (a cylinder touches the floor along its width), so the turn is measured on a
thin one, and the scrub of the wide one is a test of its own.
"""

import ast
import copy
from dataclasses import replace
import math
import os

import mujoco
import numpy as np
import pytest

from conftest import CONFIG, REPO
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.model import Disturbance, Friction, generalized_force, Plant, \
    wheel_speeds, wheel_torques
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.physics import check_config, make_plant
from mobile_robot_control.physics.mjcf import layout, robot_mjcf
from mobile_robot_control.physics.mujoco_plant import MujocoPlant

DT = 0.01  # the control period of the scenarios
UNCERTAIN = os.path.join(CONFIG, 'uncertain.yaml')


def _config(**changes):
    """Return the uncertain scenario's plant on MuJoCo, with ``changes``."""
    return replace(load_scenario(UNCERTAIN).plant(), engine='mujoco', **changes)


def _run(config, command, seconds=2.0):
    """Hold ``command`` for ``seconds``; return the plant and its odometry per period."""
    plant = make_plant(config)
    rows = [plant.step(command, DT) for _ in range(int(round(seconds / DT)))]
    return plant, np.array(rows)


def _agreement(config, command, channel):
    """Return the largest gap of ``channel`` (3: v, 4: w) MuJoCo - eq. 12, relative."""
    mj, a = _run(config, command)
    eq, b = _run(replace(config, engine='eq12'), command)
    assert isinstance(mj, MujocoPlant) and isinstance(eq, Plant)
    return np.max(np.abs(a[:, channel] - b[:, channel])) / np.max(np.abs(b[:, channel])), a, mj


def _measured(model):
    """Mass, centre of mass (base_link frame) and yaw inertia about it, of a compiled model."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, 'base_link')
    com = data.subtree_com[base] - data.xpos[base]
    izz = 0.0
    for b in range(1, model.nbody):
        rot = data.ximat[b].reshape(3, 3)
        izz += (rot @ np.diag(model.body_inertia[b]) @ rot.T)[2, 2]
        off = data.xipos[b] - data.subtree_com[base]
        izz += model.body_mass[b] * (off[0] ** 2 + off[1] ** 2)
    return model.body_subtreemass[base], com, izz


def test_the_generated_robot_has_the_parameters_mass_centre_and_inertia():
    """Total mass m, centre of mass d ahead of the axle at com_height, inertia I about it."""
    cfg = _config()
    rob = cfg.robot
    model = mujoco.MjModel.from_xml_string(robot_mjcf(cfg))
    mass, com, izz = _measured(model)
    assert mass == pytest.approx(rob.mass, rel=1e-12)
    # base_link sits at the wheel centres' height: the centre of mass is com_height - r above
    np.testing.assert_allclose(com, (rob.com_offset, 0.0, cfg.com_height - rob.wheel_radius),
                               atol=1e-12)
    assert izz == pytest.approx(rob.inertia, rel=1e-9)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert model.opt.timestep == pytest.approx(1.0 / cfg.physics_rate_hz)
    # the motors are limited to the wheel torque limit; none without one
    np.testing.assert_array_equal(model.actuator_ctrlrange, [[-20.0, 20.0], [-20.0, 20.0]])
    free = mujoco.MjModel.from_xml_string(robot_mjcf(replace(cfg, wheel_torque_limit=0.0)))
    assert not free.actuator_ctrllimited.any()


def test_a_positive_torque_on_both_wheels_drives_forward_and_right_over_left_turns_left():
    """The sign of the wheel hinges (the mistake is silent in closed loop): ctrl of the MJCF."""
    cfg = _config(wheel_torque_limit=0.0)
    model = mujoco.MjModel.from_xml_string(robot_mjcf(cfg))
    right, left = (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n)
                   for n in ('right_wheel_motor', 'left_wheel_motor'))
    for ctrl, moves in (((5.0, 5.0), 'forward'), ((3.0, -3.0), 'left')):
        data = mujoco.MjData(model)
        mujoco.mj_step(model, data, 300)  # down on its wheels
        x0 = data.qpos[0]
        data.ctrl[right], data.ctrl[left] = ctrl
        mujoco.mj_step(model, data, 500)
        if moves == 'forward':
            assert data.qpos[0] - x0 > 0.05 and abs(data.qpos[1]) < 1e-6
            assert all(data.qvel[model.jnt_dofadr[j]] > 0.0 for j in (1, 2))  # wheels forward
        else:
            qw, qz = data.qpos[3], data.qpos[6]
            assert 2.0 * math.atan2(qz, qw) > 0.05  # counter-clockwise: yaw grows


def test_the_plant_maps_the_wrench_to_wheel_torques_with_the_true_bbar():
    """(F, N) -> Bbar^-1 with the true r, R; the torques applied are the limited ones."""
    cfg = _config(friction=Friction(), disturbance=Disturbance())
    rob = cfg.robot
    plant = make_plant(cfg)
    plant.step((100.0, 5.0), DT)  # 8.25 +- 2.95 N m: inside the 20 N m limit
    want = wheel_torques(100.0, 5.0, rob.wheel_radius, rob.half_axle_length)
    np.testing.assert_allclose(plant.joint_state()[2], want, rtol=1e-12)
    np.testing.assert_allclose(plant.applied, (100.0, 5.0), rtol=1e-12)
    plant.step((1000.0, -200.0), DT)  # beyond the limit on both wheels
    _, _, efforts = plant.joint_state()
    np.testing.assert_allclose(efforts, (20.0, 20.0), rtol=1e-12)
    np.testing.assert_allclose(plant.applied, generalized_force(*efforts, rob.wheel_radius,
                                                                rob.half_axle_length))


def test_open_loop_forward_force_follows_eq12_within_3_percent():
    """A constant forward force, friction, disturbance and noise: v within 3 % over 2 s."""
    gap, odom, plant = _agreement(_config(), (100.0, 0.0), 3)
    assert gap < 0.03, f'v differs by {gap:.2%}'
    assert odom[-1, 3] > 2.0, 'the robot did speed up'
    assert abs(plant.slip()[0]) < 0.01, 'nothing slips'
    # the remaining gap is the wheels' spin inertia: 2 (m_w r^2 / 2) / r^2 = m_w more mass
    assert gap > 0.005


def test_open_loop_turn_in_place_follows_eq12_within_3_percent_on_thin_wheels():
    """Opposite wheel torques, friction, disturbance and noise: w within 3 % over 2 s."""
    rob = _config().robot
    turn = 2.0 * rob.half_axle_length * 3.0 / rob.wheel_radius  # +-3 N m on the wheels
    gap, odom, plant = _agreement(_config(wheel_width=1e-3), (0.0, turn), 4)
    assert gap < 0.03, f'w differs by {gap:.2%}'
    assert odom[-1, 4] > 1.0, 'the robot did turn'
    assert abs(plant.slip()[0]) < 0.01, 'nothing slips sideways'


def test_a_wide_wheel_scrubs_when_the_robot_turns_on_the_spot():
    """The 4 cm wheel touches along its width: the same turn is much slower than eq. 12's."""
    rob = _config().robot
    turn = 2.0 * rob.half_axle_length * 3.0 / rob.wheel_radius
    gap, odom, _ = _agreement(_config(), (0.0, turn), 4)
    _, thin = _run(_config(wheel_width=1e-3), (0.0, turn))
    assert odom[-1, 4] < 0.8 * thin[-1, 4] and gap > 0.2


def test_a_turn_beyond_the_tyres_skids_and_the_plant_reports_it():
    """A yaw torque that asks m d w^2 beyond mu m g of the wheels: the axle slides sideways."""
    cfg = _config(wheel_torque_limit=0.0, friction=Friction(), disturbance=Disturbance())
    rob = cfg.robot
    plant, odom = _run(cfg, (0.0, 2.0 * rob.half_axle_length * 25.0 / rob.wheel_radius))
    lateral, ratios = plant.slip()
    assert abs(lateral) > 0.3
    assert max(abs(r) for r in ratios) > 0.3, 'the wheels spin faster than they travel'
    eq, _ = _run(replace(cfg, engine='eq12'), (0.0, 0.0), 0.01)
    assert eq.slip() == (0.0, (0.0, 0.0))


def test_the_noise_stream_is_drawn_as_the_eq12_plant_draws_it():
    """One pair per physics step from the same seeded generator: the streams stay equal."""
    cfg = _config()
    mj, eq = make_plant(cfg), make_plant(replace(cfg, engine='eq12'))
    for plant in (mj, eq):
        for _ in range(7):
            plant.step((10.0, 1.0), DT)
        plant.step((10.0, 1.0), 0.0035)  # a step of 4 physics steps
    assert mj._rng.bit_generator.state == eq._rng.bit_generator.state


def test_the_robot_rests_where_it_is_put_and_moves_as_it_is_set_off():
    cfg = _config(friction=Friction(), disturbance=Disturbance())
    plant = make_plant(cfg, pose=(1.0, -2.0, 0.7))
    for _ in range(50):
        plant.step((0.0, 0.0), DT)
    np.testing.assert_allclose(plant.odometry(), (1.0, -2.0, 0.7, 0.0, 0.0), atol=1e-6)
    plant.reset((0.0, 0.0, -0.5), (0.8, 0.2))
    np.testing.assert_allclose(plant.odometry(), (0.0, 0.0, -0.5, 0.8, 0.2), atol=1e-6)
    rob = cfg.robot
    np.testing.assert_allclose(plant.joint_state()[1],
                               wheel_speeds(0.8, 0.2, rob.wheel_radius, rob.half_axle_length),
                               rtol=1e-9)
    assert plant.t == 0.0 and plant.applied == (0.0, 0.0)


def test_snapshot_and_restore_put_the_plant_back():
    """What the node does with a diverged step: the same state, the same next step."""
    plant = make_plant(_config())
    plant.step((50.0, 2.0), DT)
    snap, rng = plant.snapshot(), copy.deepcopy(plant._rng)
    first = plant.step((80.0, -3.0), DT), plant.joint_state(), plant.t, plant.applied
    plant.restore(snap)
    plant._rng = rng  # the noise stream goes on after a restore: replayed here
    assert plant.t == pytest.approx(DT)
    assert (plant.step((80.0, -3.0), DT), plant.joint_state(), plant.t, plant.applied) == first


def test_impossible_robots_are_one_parameter_error_each():
    """No inertia or mass left for the chassis, a centre of mass outside its support."""
    cases = [(dict(robot=replace(_config().robot, inertia=0.1)), 'inertia'),
             (dict(wheel_mass=40.0), 'wheel_mass'),
             (dict(caster_positions=(-0.3, 0.0)), 'caster_positions'),
             (dict(caster_positions=(0.5, 0.0, 0.4)), 'caster_positions')]
    for changes, name in cases:
        cfg = _config(**changes)
        for attempt in (layout, check_config, make_plant):
            with pytest.raises(ParameterError) as err:
                attempt(cfg)
            assert err.value.name == name
            assert '\n' not in str(err.value)
            odd = len(cfg.caster_positions) == 3  # not pairs: not a robot at all
            assert ('impossible robot: ' in str(err.value)) != odd


def test_kinematic_mode_and_the_default_factory_are_refused_for_mujoco():
    with pytest.raises(ValueError, match='needs mode dynamic'):
        make_plant(_config(mode='kinematic'))
    scenario = load_scenario(UNCERTAIN).with_values('plant_simulator', engine='mujoco')
    with pytest.raises(ParameterError, match="'engine'.*plant factory"):
        simulate(scenario, 0.1)


def test_a_model_file_is_the_robot_and_its_parameters_are_measured(tmp_path):
    """The generated MJCF given as a file: the same motion, and r, R, m, I, d read back."""
    cfg = _config()
    path = tmp_path / 'robot.xml'
    path.write_text(robot_mjcf(cfg))
    given = replace(cfg, model_file=str(path), robot=replace(cfg.robot, mass=1.0))
    from_file, generated = make_plant(given), make_plant(cfg)
    rob, got = cfg.robot, from_file.config.robot
    assert got.mass == pytest.approx(rob.mass, rel=1e-12)
    assert got.inertia == pytest.approx(rob.inertia, rel=1e-6)  # at rest: tilted a little
    assert got.com_offset == pytest.approx(rob.com_offset, abs=1e-4)
    assert got.half_axle_length == pytest.approx(rob.half_axle_length, rel=1e-9)
    assert got.wheel_radius == pytest.approx(rob.wheel_radius, abs=1e-3)  # soft contact
    for plant in (from_file, generated):
        for _ in range(100):
            plant.step((60.0, 4.0), DT)
    np.testing.assert_allclose(from_file.odometry(), generated.odometry(), atol=1e-3)
    with pytest.raises(ParameterError, match="'mass'.*model_file"):
        from_file.set_config(replace(given, robot=replace(given.robot, mass=2.0)))
    from_file.set_config(replace(given, friction=Friction()))  # not the robot's: taken


@pytest.mark.parametrize('text, says', [
    ('<mujoco><worldbody>', 'XML'),
    ('<mujoco><worldbody><body><geom size="0.1"/></body></worldbody></mujoco>',
     'free joint'),
    ('<mujoco><worldbody><body name="base_link"><freejoint/><geom size="0.1"/>'
     '<body><joint name="right_wheel_joint"/><geom size="0.1"/></body>'
     '<body><joint name="left_wheel_joint"/><geom size="0.1"/></body>'
     '</body></worldbody></mujoco>', "0 actuators on joint 'right_wheel_joint'"),
    ('<mujoco><worldbody><body name="base_link"><freejoint/><geom size="0.1"/>'
     '<body><joint name="right_wheel_joint" type="slide"/><geom size="0.1"/></body>'
     '</body></worldbody></mujoco>', "joint 'right_wheel_joint' (a wheel) is not a "
                                     'hinge'),
    ('<mujoco><worldbody><body name="base_link"><freejoint/><geom size="0.1"/>'
     '</body></worldbody></mujoco>', "no joint 'right_wheel_joint'"),
])
def test_a_bad_model_file_is_one_line_naming_what_is_missing(tmp_path, text, says):
    path = tmp_path / 'bad.xml'
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        make_plant(_config(model_file=str(path)))
    assert err.value.name == 'model_file' and '\n' not in str(err.value)
    assert says in str(err.value)
    with pytest.raises(ParameterError, match='model_file.*no_such.xml'):
        make_plant(_config(model_file=str(tmp_path / 'no_such.xml')))


def test_a_new_robot_at_run_time_is_rebuilt_where_the_old_one_was():
    """set_config of a generated robot: a new MJCF, the motion and the time go on."""
    cfg = _config()
    plant = make_plant(cfg)
    for _ in range(50):
        plant.step((80.0, 3.0), DT)
    before = plant.odometry()
    angles = plant.joint_state()[0]
    plant.set_config(replace(cfg, robot=replace(cfg.robot, mass=80.0), wheel_width=0.02))
    np.testing.assert_allclose(plant.odometry(), before, atol=1e-9)
    np.testing.assert_allclose(plant.joint_state()[0], angles, atol=1e-12)
    assert plant.t == pytest.approx(0.5)
    assert plant.model.body_subtreemass[1] == pytest.approx(80.0)
    with pytest.raises(ParameterError, match='impossible robot'):
        plant.set_config(replace(cfg, robot=replace(cfg.robot, inertia=0.1)))
    with pytest.raises(ParameterError, match='disturbance.seed'):
        plant.set_config(replace(cfg, disturbance=replace(cfg.disturbance, seed=7)))


def test_the_eq12_plant_reports_its_wheels():
    """eq. 12's wheels roll: angles the trapezoid of their speeds, efforts the applied torques."""
    cfg = replace(load_scenario(UNCERTAIN).plant(), wheel_torque_limit=5.0)
    rob = cfg.robot
    plant = Plant(cfg)
    angle = np.zeros(2)
    for k in range(30):
        s0 = np.array(wheel_speeds(*plant.odometry()[3:], rob.wheel_radius,
                                   rob.half_axle_length))
        plant.step((200.0, 10.0), DT)
        s1 = np.array(wheel_speeds(*plant.odometry()[3:], rob.wheel_radius,
                                   rob.half_axle_length))
        angle += 0.5 * (s0 + s1) * DT
    pos, vel, eff = plant.joint_state()
    np.testing.assert_allclose(pos, angle, rtol=1e-12)
    np.testing.assert_allclose(vel, s1, rtol=1e-12)
    np.testing.assert_allclose(eff, wheel_torques(*plant.applied, rob.wheel_radius,
                                                  rob.half_axle_length))
    assert max(abs(e) for e in eff) == pytest.approx(5.0)


def test_the_offline_loop_runs_on_mujoco_and_records_what_the_wheels_did():
    """Simulate with physics.make_plant: applied torques within the limit, slip recorded."""
    scenario = load_scenario(UNCERTAIN).with_values('plant_simulator', engine='mujoco')
    result = simulate(scenario, 2.0, plant_factory=make_plant)
    assert result.applied_torque.shape == (201, 2) and result.slip.shape == (201,)
    assert np.max(np.abs(result.applied_torque)) == pytest.approx(20.0)
    assert np.max(np.abs(result.wheel_torque)) <= 20.0 + 1e-9
    assert 0.0 < np.max(np.abs(result.slip)) < 0.05
    eq12 = simulate(load_scenario(UNCERTAIN), 2.0)
    assert not np.any(eq12.slip) and not np.any(eq12.wheel_slip)
    np.testing.assert_allclose(eq12.applied_torque[1:], np.clip(eq12.wheel_torque[:-1], -20, 20))


def test_mujoco_is_imported_by_the_mujoco_plants_only():
    """The MuJoCo plants' modules import mujoco; core and the eq. 12 path never load it."""
    importers = []
    for folder, _, files in os.walk(os.path.join(REPO, 'mobile_robot_control')):
        for name in files:
            if name.endswith('.py'):
                path = os.path.join(folder, name)
                with open(path, encoding='utf-8') as f:
                    tree = ast.parse(f.read())
                for node in ast.walk(tree):
                    names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                             [node.module or ''] if isinstance(node, ast.ImportFrom) and
                             node.level == 0 else [])
                    if any(n.split('.')[0] == 'mujoco' for n in names):
                        importers.append(os.path.relpath(path, REPO))
    physics = os.path.join('mobile_robot_control', 'physics')
    assert sorted(set(importers)) == [os.path.join(physics, name) for name in (
        'mujoco_batch.py', 'mujoco_compiled.py', 'mujoco_plant.py')]


def test_simulate_takes_the_engine_and_says_a_bad_robot_in_one_line(capsys, tmp_path):
    """``simulate --engine``: the scenario's unless given; an impossible robot exits 2."""
    import json
    from mobile_robot_control.cli import simulate_main
    args = ['uncertain', '--duration', '1', '--json', '--controller', 'computed_torque']
    assert simulate_main(args + ['--engine', 'mujoco']) == 0
    on_mujoco = json.loads(capsys.readouterr().out)
    assert simulate_main(args) == 0
    on_eq12 = json.loads(capsys.readouterr().out)
    assert on_mujoco != on_eq12
    assert simulate_main(args + ['--set', "plant_simulator.engine='mujoco'"]) == 0
    assert json.loads(capsys.readouterr().out) == on_mujoco
    assert simulate_main(args + ['--engine', 'mujoco', '--set',
                                 'plant_simulator.inertia=0.1']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'inertia': impossible robot: " in err[0]
    assert simulate_main(args + ['--engine', 'mujoco', '--set',
                                 f'plant_simulator.model_file={tmp_path / "none.xml"}']) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'model_file'" in err[0]


def test_a_relative_model_file_is_the_scenario_folders(tmp_path):
    """Offline, as waypoints_file: a relative model_file is found beside the scenario file."""
    cfg = _config()
    (tmp_path / 'robot.xml').write_text(robot_mjcf(cfg))
    scenario = tmp_path / 'scenario.yaml'
    scenario.write_text('/**:\n  ros__parameters:\n    engine: mujoco\n'
                        '    model_file: robot.xml\n')
    plant = make_plant(load_scenario(str(scenario)).plant())
    assert plant.config.model_file == str(tmp_path / 'robot.xml')
    assert plant.config.robot.mass == pytest.approx(cfg.robot.mass)
