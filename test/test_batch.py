# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The batch simulator equals the scalar one, robot by robot.

Tolerance: 1e-9 absolute plus 1e-9 relative on every recorded series. The batch calls the
same equation functions in the same arithmetic order; only numpy's and ``math``'s
``sin``/``cos``/``hypot`` may round differently in the last bit (measured ~1e-11 on
``rho_hat``, ~1e-13 elsewhere). Noise streams are identical (per-robot generators).
"""

import os

import numpy as np
import pytest

from conftest import CONFIG
from mobile_robot_control.core.batch import PlantBatch, simulate_batch
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import SERIES, simulate

pytestmark = pytest.mark.slow

TOL = 1e-9
DURATION = 3.0


def _scenario(name):
    return load_scenario(os.path.join(CONFIG, name + '.yaml'))


def _plants(scenario):
    """Four different plants: mass, inertia, d, friction, disturbance, noise, torque limit."""
    base = scenario.values['plant_simulator']
    return PlantBatch(
        base, 4,
        mass=[50.0, 65.0, 100.0, 42.0],
        inertia=[6.0, 7.8, 12.0, 5.0],
        com_offset=[0.1, 0.1, 0.05, 0.15],
        friction__viscous=[[0.0, 0.0], [5.0, 1.0], [10.0, 2.0], [2.0, 0.5]],
        friction__coulomb=[[0.0, 0.0], [10.0, 2.0], [20.0, 4.0], [5.0, 0.0]],
        disturbance__amplitude=[[0.0, 0.0], [20.0, 3.0], [0.0, 0.0], [10.0, -2.0]],
        disturbance__frequency_hz=[0.0, 0.2, 0.0, 0.5],
        disturbance__step=[[0.0, 0.0], [0.0, 0.0], [40.0, 6.0], [-10.0, 0.0]],
        disturbance__step_time_s=[0.0, 0.0, 1.0, 2.0],
        disturbance__noise_bound=[[0.0, 0.0], [5.0, 1.0], [0.0, 0.0], [2.0, 2.0]],
        disturbance__seed=[0, 1, 0, 7],
        wheel_torque_limit=[0.0, 0.0, 20.0, 8.0],
        initial_pose=[[-0.5, -0.5, 0.0], [0.0, -1.0, 0.3], [0.2, 0.1, -0.2], [-1.0, 0.0, 1.0]],
    )


def _assert_robot_equals_scalar(scenario, batch, plants, i, controller):
    scalar = simulate(scenario.with_values('plant_simulator', **plants.values(i)), DURATION,
                      controller=controller)
    robot = batch.robot(i)
    assert set(robot.series) == set(scalar.series)
    for key, ref in scalar.series.items():
        np.testing.assert_allclose(robot.series[key], ref, atol=TOL, rtol=TOL,
                                   err_msg=f'{controller}, robot {i}, series {key}')
    m = metrics_of(scalar)
    for key, value in m.items():
        np.testing.assert_allclose(batch.metrics[key][i] if isinstance(value, (float, list))
                                   and key not in ('duration_s', 'steady_from_s')
                                   else batch.metrics[key], value, atol=1e-12, rtol=1e-9,
                                   err_msg=f'{controller}, robot {i}, metric {key}')


@pytest.mark.parametrize('controller', ['robust_adaptive', 'computed_torque', 'oracle',
                                        'kinematic'])
def test_each_robot_equals_its_scalar_simulation(controller):
    """Every robot of a 4-robot batch reproduces simulate() of its own plant to 1e-9."""
    scenario = _scenario('uncertain')
    plants = _plants(scenario)
    batch = simulate_batch(scenario, DURATION, plants, controller=controller, record=True)
    assert not batch.diverged.any()
    for i in range(plants.n):
        _assert_robot_equals_scalar(scenario, batch, plants, i, controller)


def test_measured_acceleration_and_other_references_match_too():
    """psi3_source: measured (the filter state per robot) and the figure-eight reference."""
    scenario = _scenario('figure_eight').with_values('dynamic_controller',
                                                     psi3_source='measured')
    plants = _plants(scenario)
    batch = simulate_batch(scenario, DURATION, plants, record=True)
    for i in (1, 2):
        _assert_robot_equals_scalar(scenario, batch, plants, i, None)


def test_shapes_finiteness_and_metrics_only_mode():
    """Series are (K, N, w), shared ones (K, w); the metrics-only run gives the same metrics."""
    scenario = _scenario('severe')
    n = 5
    rng = np.random.default_rng(3)
    plants = PlantBatch(scenario.values['plant_simulator'], n,
                        mass=rng.uniform(80.0, 120.0, n), inertia=rng.uniform(9.0, 15.0, n))
    full = simulate_batch(scenario, 1.0, plants, record=True)
    k = 101
    for key, width in SERIES.items():
        arr = full.series[key]
        shared = key in ('t', 'ref_pose', 'ref_twist', 'ref_accel')
        expected = (k,) + (() if shared else (n,)) + ((width,) if width > 1 else ())
        assert arr.shape == expected, key
        assert np.all(np.isfinite(arr)), key
    lean = simulate_batch(scenario, 1.0, plants, record=False)
    assert lean.series == {}
    for key, value in full.metrics.items():
        np.testing.assert_array_equal(lean.metrics[key], value)
        assert np.all(np.isfinite(value)), key
    assert full.metrics['mu_hat_final'].shape == (n, 4)
    assert full.metrics['pos_err_rms_steady'].shape == (n,)


def test_plant_batch_round_trip_and_validation():
    """values(i) gives back each robot's parameters; bad values name the parameter and robot."""
    base = _scenario('uncertain').values['plant_simulator']
    b = PlantBatch(base, 3, mass=[40.0, 50.0, 60.0])
    again = PlantBatch.from_values([b.values(i) for i in range(3)])
    for name, arr in b.arrays.items():
        np.testing.assert_array_equal(again.arrays[name], arr)
    assert b.values(2)['mass'] == 60.0 and b.values(2)['inertia'] == base['inertia']
    with pytest.raises(ParameterError, match="'mass'.*robot 1"):
        PlantBatch(base, 3, mass=[40.0, -1.0, 60.0])
    with pytest.raises(ParameterError, match='friction.viscous'):
        PlantBatch(base, 3, friction__viscous=[1.0, 2.0, 3.0])
    with pytest.raises(ParameterError, match='k4'):
        PlantBatch(base, 3, k4=[1.0, 2.0])


def _reference_plant_steps(cfg, state, t, command, duration, rng):
    """
    Integrate eqs. 4 and 12 by a textbook RK4 in matrix form, independent of the core.

    ``rng``: the noise generator of this reference plant (its own, seeded as the plant's).
    """
    import math
    from mobile_robot_control.core.model import bbar, bbar_inv, mbar, vbar
    rob, fr, dist = cfg.robot, cfg.friction, cfg.disturbance
    tau = bbar_inv(rob.wheel_radius, rob.half_axle_length) @ np.asarray(command)
    if cfg.wheel_torque_limit:
        tau = np.clip(tau, -cfg.wheel_torque_limit, cfg.wheel_torque_limit)
    taubar = bbar(rob.wheel_radius, rob.half_axle_length) @ tau
    m, inertia, d = rob.mass, rob.inertia, rob.com_offset
    mb_inv = np.linalg.inv(mbar(m, inertia, d))
    n = max(1, int(math.ceil(duration * cfg.physics_rate_hz - 1e-9)))
    h = duration / n
    x = np.array(state)
    for k in range(n):
        noise = rng.uniform(-1.0, 1.0, 2) * dist.noise_bound if dist.has_noise else 0.0
        t0 = t + k * h

        def f(tt, s):
            th, vel = s[2], s[3:]
            sq = np.array([[math.cos(th), -d * math.sin(th)], [math.sin(th), d * math.cos(th)],
                           [0.0, 1.0]])
            friction = np.asarray(fr.viscous) * vel \
                + np.asarray(fr.coulomb) * np.tanh(vel / fr.coulomb_speed)
            rhs = taubar - vbar(m, d, vel[1]) @ vel - friction \
                - np.asarray(dist.deterministic(tt)) - noise
            return np.concatenate((sq @ vel, mb_inv @ rhs))

        k1 = f(t0, x)
        k2 = f(t0 + 0.5 * h, x + 0.5 * h * k1)
        k3 = f(t0 + 0.5 * h, x + 0.5 * h * k2)
        k4 = f(t0 + h, x + h * k3)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return tuple(x)


@pytest.mark.parametrize('name', ['uncertain', 'severe', 'spiral'])
def test_scalar_plant_is_rk4_of_eqs_4_and_12(name):
    """Plant.step equals a textbook RK4 of the matrix form of eqs. 4, 12 to rounding."""
    from mobile_robot_control.core.model import Plant
    cfg = _scenario(name).plant()
    plant = Plant(cfg, pose=(0.1, -0.2, 0.3), twist=(0.4, 0.2))
    state, t = plant.state[:5], plant.t   # and v_y = 0, eq. 12's constraint
    rng = np.random.default_rng(0)
    # a generator of the reference's own: one kept in a table by id(cfg) was, when a config
    # of an earlier case had been freed and the new one got its address, that case's stream
    noise = np.random.default_rng(cfg.disturbance.seed)
    for _ in range(300):
        command = tuple(float(c) for c in rng.uniform(-200.0, 200.0, 2))
        plant.step(command, 0.01)
        state = _reference_plant_steps(cfg, state, t, command, 0.01, noise)
        t = t + 0.01
        assert plant.state[:5] == pytest.approx(state, rel=1e-12, abs=1e-12)
        assert plant.state[5] == 0.0
        state = plant.state[:5]   # compare one control period at a time
