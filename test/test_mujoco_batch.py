# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The MuJoCo plant of N robots (physics/mujoco_batch.py) and eq. 12's forces inside MuJoCo.

Robot ``i`` of a batch takes the very steps of the scalar MuJoCo plant of its parameters,
bit for bit, open and closed loop, whatever the number of threads; the forces the compiled
callback puts on the base are those the package's one wrench function gives in Python.
"""

import math
import os

import mujoco
import numpy as np
import pytest

from conftest import CONFIG
from mobile_robot_control.analysis.montecarlo import draw_plants, scaled_ranges
from mobile_robot_control.core.batch import PlantBatch, simulate_batch
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.model import disturbance_at, dynamics
from mobile_robot_control.core.params import plant_config
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.physics import batch_plant, make_plant
from mobile_robot_control.physics import mujoco_forces as forces
from mobile_robot_control.physics.mujoco_batch import MujocoBatchPlant
from mobile_robot_control.physics.mujoco_plant import MujocoPlant

DT = 0.01


def _scenario():
    return load_scenario(os.path.join(CONFIG, 'uncertain.yaml')).with_values(
        'plant_simulator', engine='mujoco')


def _plants(n=4, seed=3):
    """Plants of the Monte Carlo's ranges (and floors); robot 1 without noise or friction."""
    sc = _scenario()
    plants = draw_plants(sc.values['plant_simulator'], n, seed, scaled_ranges(sc))
    a = plants.arrays
    a['disturbance.noise_bound'][1] = 0.0
    a['friction.viscous'][1] = 0.0
    a['friction.coulomb'][1] = 0.0
    return plants


def _scalar(plants, i):
    v = plants.values(i)
    return MujocoPlant(plant_config(v), pose=v['initial_pose'], twist=v['initial_twist'])


@pytest.mark.parametrize('dt', [DT, 0.025])   # 25 physics steps: more than a call's
def test_each_robot_takes_the_steps_of_its_scalar_plant(dt):
    """Open loop, random wheel commands: odometry, wheels, applied wrench and slip, bit for bit."""
    plants = _plants()
    sub = int(round(dt * 1000))
    batch = MujocoBatchPlant(plants, total_steps=150 * sub, sub=sub)
    scalar = [_scalar(plants, i) for i in range(plants.n)]
    assert len(set(plants.arrays['floor_friction'])) == plants.n   # each its own floor
    rng = np.random.default_rng(0)
    for _ in range(150):
        f, n = rng.uniform(-150.0, 150.0, plants.n), rng.uniform(-30.0, 30.0, plants.n)
        got = np.array(batch.step((f, n), dt))
        want = np.array([p.step((f[i], n[i]), dt) for i, p in enumerate(scalar)]).T
        assert np.array_equal(got, want)
    assert np.array_equal(np.array(batch.applied).T, np.array([p.applied for p in scalar]))
    joints = batch.joint_state()
    for j in range(3):
        assert np.array_equal(np.array(joints[j]).T, np.array([p.joint_state()[j]
                                                               for p in scalar]))
    lateral, ratios = batch.slip()
    assert np.array_equal(lateral, [p.slip()[0] for p in scalar])
    assert np.array_equal(np.array(ratios).T, [p.slip()[1] for p in scalar])
    assert np.max(np.abs(lateral)) > 0.0   # the robots do slip a little: MuJoCo, not eq. 12
    assert not batch.diverged().any()


@pytest.mark.slow
def test_the_closed_loop_batch_equals_simulate_on_mujoco_robot_for_robot():
    """simulate_batch on the MuJoCo batch and simulate() of each robot: the same run."""
    sc, plants = _scenario(), _plants(3)
    keep = ['pose', 'twist', 'wheel_torque', 'applied_torque', 'slip']
    res = simulate_batch(sc, 3.0, plants, record=keep, plant_factory=batch_plant)
    for i in range(plants.n):
        one = simulate(sc.with_values('plant_simulator', **plants.values(i)), 3.0,
                       plant_factory=make_plant)
        for key in keep:
            assert np.array_equal(res.robot(i).series[key], one.series[key]), (i, key)


def test_the_batch_does_not_depend_on_the_number_of_threads():
    """One thread or two: every robot's state, bit for bit."""
    plants = _plants(5)
    runs = [MujocoBatchPlant(plants, total_steps=600, sub=10, threads=t) for t in (1, 2)]
    rng = np.random.default_rng(1)
    for _ in range(50):
        u = (rng.uniform(-100.0, 100.0, plants.n), rng.uniform(-20.0, 20.0, plants.n))
        out = [np.array(b.step(u, DT)) for b in runs]
        assert np.array_equal(out[0], out[1])
    assert runs[0].batch.nthread == 1 and runs[1].batch.nthread == 2


@pytest.mark.parametrize('n', [10, 25])   # one call of the callback's, and three
def test_the_forces_inside_mujocos_step_are_the_wrench_function_in_python(n):
    """The compiled callback's forces equal eq. 12's wrench evaluated in Python, step by step."""
    cfg = _scenario().plant()
    a, b = make_plant(cfg), make_plant(cfg)
    wrench = forces.wrench_function(dynamics)
    h = a._h
    rng = np.random.default_rng(2)
    for _ in range(30):
        command = (rng.uniform(-100.0, 100.0), rng.uniform(-20.0, 20.0))
        a.step(command, n * h)
        # b: the same step, with the forces computed here and the callback switched off
        noise = b._rng.uniform(-1.0, 1.0, (n, 2)) * b._bound
        b.data.ctrl[:] = a.data.ctrl   # the wheel torques a held
        qa, da = b._qadr, b._dadr
        for k in range(n):
            fd, nd = disturbance_at(b._c, b.t + k * h)
            b._xfrc[0], b._xfrc[1], b._xfrc[5] = wrench(
                b.data.qpos[qa + 3:qa + 7].tolist(), b.data.qvel[da:da + 6].tolist(), b._unit,
                not b._frictionless, fd, nd, noise[k][0], noise[k][1])
            assert b._block[forces.AT_ON] == 0.0
            mujoco.mj_step(b.model, b.data)
        b.t += n * h
        assert np.array_equal(a.data.qpos, b.data.qpos)
        assert np.array_equal(a.data.qvel, b.data.qvel)
    assert np.max(np.abs(a._xfrc)) > 0.0 and math.isfinite(a.t)


def test_a_robot_that_blows_up_is_flagged_and_the_others_go_on():
    """One robot's state made absurd: MuJoCo resets it, diverged() names it alone."""
    plants = _plants(3)
    batch = MujocoBatchPlant(plants, total_steps=300, sub=10)
    batch.step((np.zeros(3), np.zeros(3)), DT)
    batch.batch.bind('qvel')[1, 0] = 1e30
    batch.step((np.zeros(3), np.zeros(3)), DT)
    assert batch.diverged().tolist() == [False, True, False]


def test_a_batch_of_a_model_files_robot_is_refused_in_one_parameter_error(tmp_path):
    """Its mass and geometry are the file's: they cannot be drawn per robot."""
    sc = _scenario().with_values('plant_simulator', model_file=str(tmp_path / 'robot.xml'))
    with pytest.raises(ParameterError, match='model_file'):
        batch_plant(PlantBatch(sc.values['plant_simulator'], 2))


def test_montecarlo_on_mujoco_refuses_the_kinematic_baseline_in_one_line(tmp_path, capsys):
    """Its ideal velocity plant is eq. 12's: asked for on mujoco, one line and exit 2."""
    from mobile_robot_control.analysis import montecarlo
    rc = montecarlo.main(['--n', '2', '--duration', '0.1', '--engine', 'mujoco',
                          '--controllers', 'kinematic', '--no-dask', '--out', str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and 'kinematic' in err[0] and 'mujoco' in err[0]
