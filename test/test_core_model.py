# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Properties of the robot model (paper eqs. 4 and 12) and of its RK4 plant."""

from dataclasses import replace
import math

from hypothesis import given, settings, strategies as st
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.model import (
    base_link_pose, bbar, bbar_inv, Disturbance, Friction, generalized_force, kinetic_energy,
    mbar, Plant, plant_rhs, PlantConfig, point_c, RobotParams, saturate_wrench, vbar,
    wheel_torques, wrap_angle,
)
import numpy as np
import pytest

PROPERTY = settings(derandomize=True, database=None, deadline=None, max_examples=200)

positive = st.floats(min_value=1e-2, max_value=1e3, allow_nan=False, allow_infinity=False)
offset = st.floats(min_value=0.0, max_value=2.0, allow_nan=False, allow_infinity=False)
speed = st.floats(min_value=-20.0, max_value=20.0, allow_nan=False, allow_infinity=False)
force = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)
angle = st.floats(min_value=-10.0, max_value=10.0, allow_nan=False, allow_infinity=False)


@pytest.mark.slow
@PROPERTY
@given(m=positive, inertia=positive, d=offset)
def test_mbar_symmetric_positive_definite(m, inertia, d):
    mb = mbar(m, inertia, d)
    assert np.array_equal(mb, mb.T)
    assert np.all(np.linalg.eigvalsh(mb) > 0.0)
    assert mb[1, 1] == pytest.approx(inertia + m * d * d)


@pytest.mark.slow
@PROPERTY
@given(m=positive, d=offset, w=speed)
def test_mbar_dot_minus_two_vbar_is_skew(m, d, w):
    # Mbar is constant, so Mbar_dot - 2 Vbar = -2 Vbar: skew-symmetric, x^T (.) x = 0.
    n = -2.0 * vbar(m, d, w)
    assert np.array_equal(n, -n.T)
    x = np.array([1.3, -0.7])
    assert x @ n @ x == pytest.approx(0.0, abs=1e-9 * (1.0 + abs(m * d * w)))


@pytest.mark.slow
@PROPERTY
@given(r=st.floats(1e-3, 5.0), half_axle=st.floats(1e-3, 5.0), f=force, n=force)
def test_bbar_inverse_round_trip(r, half_axle, f, n):
    assert np.allclose(bbar_inv(r, half_axle) @ bbar(r, half_axle), np.eye(2),
                       rtol=0.0, atol=1e-12)
    tr, tl = wheel_torques(f, n, r, half_axle)
    assert np.allclose([tr, tl], bbar_inv(r, half_axle) @ [f, n], rtol=1e-12, atol=1e-9)
    f2, n2 = generalized_force(tr, tl, r, half_axle)
    assert f2 == pytest.approx(f, rel=1e-9, abs=1e-9)
    assert n2 == pytest.approx(n, rel=1e-9, abs=1e-9)


@pytest.mark.slow
@PROPERTY
@given(m=positive, inertia=positive, d=offset, th=angle, v=speed, w=speed, f=force, n=force)
def test_derivative_is_eq_12_and_eq_4(m, inertia, d, th, v, w, f, n):
    ic = inertia + m * d * d
    dx, dy, dth, dv, dw = plant_rhs(m, ic, d)(th, v, w, f, n)
    # Eq. 12 without friction and disturbance: Mbar vdot + Vbar(w) v = taubar.
    lhs = mbar(m, inertia, d) @ [dv, dw] + vbar(m, d, w) @ [v, w]
    assert np.allclose(lhs, [f, n], rtol=1e-9, atol=1e-6)
    # Eq. 4: qdot = S(q) v.
    s = np.array([[math.cos(th), -d * math.sin(th)], [math.sin(th), d * math.cos(th)],
                  [0.0, 1.0]])
    assert np.allclose([dx, dy, dth], s @ [v, w], rtol=1e-12, atol=1e-12)


@PROPERTY
@given(x=force, y=force, th=angle, d=offset)
def test_base_link_and_point_c_are_inverse(x, y, th, d):
    xc, yc, thc = point_c(x, y, th, d)
    assert math.hypot(xc - x, yc - y) == pytest.approx(d, abs=1e-9)
    xb, yb, thb = base_link_pose(xc, yc, thc, d)
    assert (xb, yb, thb) == pytest.approx((x, y, th), abs=1e-9)


@PROPERTY
@given(v=speed, w=speed, bv=st.floats(0.0, 100.0), bw=st.floats(0.0, 100.0),
       cv=st.floats(0.0, 100.0), cw=st.floats(0.0, 100.0))
def test_friction_dissipates(v, w, bv, bw, cv, cw):
    """Friction in eq. 12 takes power out: (Mbar vdot + Vbar v) . v <= 0 without input."""
    m, ic, d = 50.0, 6.5, 0.1
    _, _, _, dv, dw = plant_rhs(m, ic, d, (bv, bw), (cv, cw), 0.01)(0.3, v, w, 0.0, 0.0)
    fv, fw = -(m * (dv - d * w * w)), -(ic * dw + m * d * v * w)
    assert fv * v + fw * w >= -1e-9 * (1.0 + abs(v) + abs(w)) * (1.0 + bv + bw + cv + cw)


@PROPERTY
@given(f=force, n=force, limit=st.floats(0.1, 100.0))
def test_saturate_wrench_bounds_each_wheel(f, n, limit):
    r, half_axle = 0.165, 0.28
    fs, ns = saturate_wrench(f, n, r, half_axle, limit)
    tr, tl = wheel_torques(fs, ns, r, half_axle)
    assert abs(tr) <= limit * (1 + 1e-12) and abs(tl) <= limit * (1 + 1e-12)
    assert saturate_wrench(f, n, r, half_axle, 0.0) == (f, n)


@PROPERTY
@given(a=st.floats(-1e3, 1e3))
def test_wrap_angle_range(a):
    b = wrap_angle(a)
    assert -math.pi < b <= math.pi
    assert math.cos(b) == pytest.approx(math.cos(a), abs=1e-9)
    assert math.sin(b) == pytest.approx(math.sin(a), abs=1e-9)


def _energy(plant):
    rob = plant.config.robot
    return kinetic_energy(plant.state[3], plant.state[4], rob.mass, rob.inertia,
                          rob.com_offset)


def test_energy_conserved_without_input_and_friction():
    """0.5 v^T Mbar v is a first integral of eq. 12 when taubar = 0 and Fbar = 0."""
    cfg = PlantConfig(robot=RobotParams(com_offset=0.2), physics_rate_hz=1000.0)
    plant = Plant(cfg, pose=(1.0, 2.0, 0.3), twist=(1.0, 0.8))
    e0 = _energy(plant)
    drift = 0.0
    for _ in range(100):  # 10 s
        plant.step((0.0, 0.0), 0.1)
        drift = max(drift, abs(_energy(plant) - e0) / e0)
    assert drift < 1e-9
    # The offset d couples the channels: the test is not trivially a constant twist.
    assert abs(plant.state[4] - 0.8) > 0.1


def test_energy_decreases_with_friction():
    cfg = PlantConfig(robot=RobotParams(com_offset=0.2),
                      friction=Friction(viscous=(5.0, 1.0), coulomb=(10.0, 2.0)))
    plant = Plant(cfg, twist=(1.0, 0.8))
    energies = [_energy(plant)]
    for _ in range(100):
        plant.step((0.0, 0.0), 0.01)
        energies.append(_energy(plant))
    assert all(b < a for a, b in zip(energies, energies[1:]))
    assert energies[-1] < 0.9 * energies[0]


def test_published_pose_is_base_link():
    d = 0.25
    plant = Plant(PlantConfig(robot=RobotParams(com_offset=d)), pose=(1.0, -2.0, 0.6),
                  twist=(0.5, 0.3))
    xc, yc, th, _, _, _ = plant.state
    assert (xc, yc) == pytest.approx((1.0 + d * math.cos(0.6), -2.0 + d * math.sin(0.6)))
    assert plant.odometry()[:3] == pytest.approx((1.0, -2.0, 0.6))
    for _ in range(5):
        plant.step((3.0, 1.0), 0.7)
        xc, yc, th, v, w, _ = plant.state
        x, y, yaw, v2, w2 = plant.odometry()
        assert (x, y) == pytest.approx((xc - d * math.cos(th), yc - d * math.sin(th)),
                                       abs=1e-12)
        assert yaw == pytest.approx(wrap_angle(th), abs=1e-12)
        assert -math.pi < yaw <= math.pi
        assert (v2, w2) == (v, w)


def test_forward_wrench_from_rest_moves_straight_ahead():
    m, f, t_end, yaw = 40.0, 12.0, 2.0, 0.7
    plant = Plant(PlantConfig(robot=RobotParams(mass=m, com_offset=0.15)),
                  pose=(1.0, 1.0, yaw))
    for _ in range(20):
        plant.step((f, 0.0), t_end / 20)
    x, y, th, v, w = plant.odometry()
    dist = 0.5 * f / m * t_end ** 2
    assert v == pytest.approx(f / m * t_end, rel=1e-12)
    assert w == 0.0 and th == pytest.approx(yaw, abs=1e-15)
    assert (x, y) == pytest.approx((1.0 + dist * math.cos(yaw), 1.0 + dist * math.sin(yaw)),
                                   rel=1e-12)


def test_yaw_torque_without_offset_turns_in_place():
    inertia, n, t_end = 4.0, 2.0, 1.5
    plant = Plant(PlantConfig(robot=RobotParams(inertia=inertia, com_offset=0.0)),
                  pose=(0.5, 0.5, 0.0))
    plant.step((0.0, n), t_end)
    x, y, th, v, w = plant.odometry()
    assert w == pytest.approx(n / inertia * t_end, rel=1e-12)
    assert th == pytest.approx(0.5 * n / inertia * t_end ** 2, rel=1e-12)
    assert (x, y, v) == pytest.approx((0.5, 0.5, 0.0), abs=1e-15)


def test_step_count_follows_physics_rate():
    plant = Plant(PlantConfig(physics_rate_hz=1000.0))
    plant.step((1.0, 0.0), 0.01)
    assert plant.t == pytest.approx(0.01)
    coarse = Plant(PlantConfig(physics_rate_hz=10.0))
    coarse.step((1.0, 0.0), 0.01)  # at least one RK4 step, never zero
    assert coarse.state[3] == pytest.approx(plant.state[3], rel=1e-12)


def test_torque_limit_saturates_applied_wrench():
    rob = RobotParams()
    plant = Plant(PlantConfig(robot=rob, wheel_torque_limit=5.0))
    plant.step((1000.0, 300.0), 0.01)
    tr, tl = wheel_torques(*plant.applied, rob.wheel_radius, rob.half_axle_length)
    assert max(abs(tr), abs(tl)) == pytest.approx(5.0)


def test_disturbance_terms():
    dist = Disturbance(constant=(1.0, 0.1), amplitude=(2.0, 0.2), frequency_hz=0.25,
                       step=(3.0, 0.3), step_time_s=5.0)
    assert dist.deterministic(0.0) == pytest.approx((1.0, 0.1))
    assert dist.deterministic(1.0) == pytest.approx((3.0, 0.3))  # sin(pi / 2) = 1
    assert dist.deterministic(2.0) == pytest.approx((1.0, 0.1), abs=1e-12)  # sin(pi) = 0
    assert dist.deterministic(5.0) == pytest.approx((6.0, 0.6))  # sin(5 pi / 2) = 1, step on
    assert not dist.has_noise


def test_constant_disturbance_decelerates_like_a_force():
    plant = Plant(PlantConfig(disturbance=Disturbance(constant=(10.0, 0.0))), twist=(1.0, 0.0))
    plant.step((0.0, 0.0), 1.0)
    assert plant.state[3] == pytest.approx(1.0 - 10.0 / 50.0, rel=1e-12)


def test_noise_is_reproducible_and_bounded():
    cfg = PlantConfig(disturbance=Disturbance(noise_bound=(5.0, 1.0), seed=7))

    def run():
        plant = Plant(cfg)
        for _ in range(50):
            plant.step((0.0, 0.0), 0.01)
        return plant.state

    a, b = run(), run()
    assert a == b
    # |F_d| <= 5 N over 0.5 s from rest: |v| <= 5 * 0.5 / 50.
    assert 0.0 < abs(a[3]) <= 0.05


def test_kinematic_mode_follows_the_command_exactly():
    d, v, w, t_end = 0.1, 0.4, 0.5, 2.0
    plant = Plant(PlantConfig(robot=RobotParams(com_offset=d), mode='kinematic'))
    plant.step((v, w), t_end)
    x, y, th, v2, w2 = plant.odometry()
    # base_link moves on the arc of radius v / w from the origin, heading 0.
    radius = v / w
    assert th == pytest.approx(w * t_end, abs=1e-12)
    assert (x, y) == pytest.approx((radius * math.sin(w * t_end),
                                    radius * (1.0 - math.cos(w * t_end))), abs=1e-9)
    assert (v2, w2) == (v, w)


@pytest.mark.parametrize('kwargs, name', [
    ({'mass': -1.0}, 'mass'),
    ({'mass': 0.0}, 'mass'),
    ({'mass': float('nan')}, 'mass'),
    ({'inertia': -2.0}, 'inertia'),
    ({'wheel_radius': 0.0}, 'wheel_radius'),
    ({'wheel_radius': float('inf')}, 'wheel_radius'),
    ({'half_axle_length': -0.1}, 'wheel_separation'),
    ({'com_offset': -0.1}, 'com_offset'),
    ({'mass': 'heavy'}, 'mass'),
])
def test_invalid_robot_params_name_themselves(kwargs, name):
    with pytest.raises(ParameterError) as err:
        RobotParams(**kwargs)
    assert err.value.name == name
    assert f"'{name}'" in str(err.value)
    assert '\n' not in str(err.value)


@pytest.mark.parametrize('build, name', [
    (lambda: Friction(viscous=(1.0, -1.0)), 'friction.viscous'),
    (lambda: Friction(coulomb=(1.0, 2.0, 3.0)), 'friction.coulomb'),
    (lambda: Friction(coulomb_speed=0.0), 'friction.coulomb_speed'),
    (lambda: Disturbance(amplitude=(1.0,)), 'disturbance.amplitude'),
    (lambda: Disturbance(noise_bound=(-1.0, 0.0)), 'disturbance.noise_bound'),
    (lambda: Disturbance(frequency_hz=float('nan')), 'disturbance.frequency_hz'),
    (lambda: Disturbance(seed=-1), 'disturbance.seed'),
    (lambda: Disturbance(seed=1.5), 'disturbance.seed'),
    (lambda: PlantConfig(physics_rate_hz=0.0), 'physics_rate_hz'),
    (lambda: PlantConfig(wheel_torque_limit=-1.0), 'wheel_torque_limit'),
    (lambda: PlantConfig(mode='teleport'), 'mode'),
])
def test_invalid_plant_settings_name_themselves(build, name):
    with pytest.raises(ParameterError) as err:
        build()
    assert err.value.name == name
    assert name in str(err.value)


def test_plant_set_config_keeps_motion_and_noise_refuses_mode_and_seed():
    """A run-time change keeps base_link, the twist, the time and the noise stream."""
    noisy = Disturbance(noise_bound=(10.0, 1.0), seed=3)
    cfg = PlantConfig(disturbance=noisy)
    a, b = Plant(cfg, pose=(1.0, 2.0, 0.5), twist=(0.3, 0.1)), Plant(cfg, pose=(1.0, 2.0, 0.5),
                                                                     twist=(0.3, 0.1))
    for p in (a, b):
        p.step((20.0, 1.0), 0.01)
    before = a.odometry()
    a.set_config(replace(cfg, robot=replace(cfg.robot, com_offset=0.3)))
    assert a.odometry() == pytest.approx(before, abs=1e-12)
    assert a.t == b.t
    assert a._rng.bit_generator.state == b._rng.bit_generator.state
    for bad in (replace(cfg, mode='kinematic'), replace(cfg, disturbance=replace(noisy, seed=4))):
        with pytest.raises(ValueError, match='fixed when the plant is made'):
            a.set_config(bad)
