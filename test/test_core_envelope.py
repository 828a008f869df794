# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The command envelope (core/envelope.py): limits that hold, the derivative of what is sent."""

from dataclasses import replace
import math

from hypothesis import given, settings, strategies as st
from mobile_robot_control.core import envelope as E
from mobile_robot_control.core.dynamic import ControllerConfig, control_law, DynamicController, \
    NominalParams
import numpy as np
import pytest

PROPERTY = settings(derandomize=True, database=None, deadline=None, max_examples=200)
LIM = E.Limits(v_max=1.0, v_min=-0.5, accel=2.0, decel=3.0, jerk=50.0)
DT = 0.01


@PROPERTY
@given(st.lists(st.floats(-5.0, 5.0), min_size=2, max_size=60))
def test_limit_axis_keeps_velocity_and_acceleration_limits(targets):
    """Whatever is asked, the sent command stays in [v_min, v_max], its change in accel dt."""
    v1 = v0 = 0.0
    for target in targets:
        v = E.limit_axis(target, v0, v1, DT, LIM)
        assert LIM.v_min <= v <= LIM.v_max
        grows = v0 * (v - v0) >= 0.0
        assert abs(v - v0) <= (LIM.accel if grows else LIM.decel) * DT + 1e-12
        v1, v0 = v0, v


def test_jerk_limit_ramps_the_acceleration():
    """A step asked of a robot at rest: the acceleration grows by jerk dt per period."""
    lim = replace(LIM, v_max=100.0, jerk=10.0)
    v1 = v0 = 0.0
    rates = []
    for _ in range(30):
        v = E.limit_axis(50.0, v0, v1, DT, lim)
        rates.append((v - v0) / DT)
        v1, v0 = v0, v
    steps = np.diff([0.0] + rates)
    assert np.all(steps <= lim.jerk * DT + 1e-9)
    assert rates[-1] == pytest.approx(lim.accel)  # then the acceleration limit holds


def test_deceleration_has_its_own_limit():
    """Slowing down (|v| shrinks) is limited by decel, speeding up by accel."""
    lim = replace(LIM, jerk=math.inf)
    assert E.limit_axis(0.0, 0.5, 0.5, DT, lim) == pytest.approx(0.5 - lim.decel * DT)
    assert E.limit_axis(1.0, 0.5, 0.5, DT, lim) == pytest.approx(0.5 + lim.accel * DT)
    assert E.limit_axis(-1.0, -0.2, -0.2, DT, lim) == pytest.approx(-0.2 - lim.accel * DT)


def test_lateral_acceleration_is_bounded():
    for v in (-2.0, -0.3, 0.0, 0.4, 1.5):
        for w in (-3.0, -0.1, 0.0, 2.0):
            w_out = E.limit_lateral(v, w, 0.5)
            assert abs(v * w_out) <= 0.5 + 1e-12
            assert abs(w_out) <= abs(w) and w_out * w >= 0.0


def test_derived_limits_follow_traction_and_motors():
    """Limits left NaN: margin times the smaller of mu g and what half the motors give."""
    nominal = NominalParams(mass=50.0, inertia=6.0, com_offset=0.1, wheel_radius=0.165,
                            half_axle_length=0.28)
    cfg = E.EnvelopeConfig(friction_coefficient=0.5, envelope_margin=0.5)
    lin, ang, lat = E.resolve(cfg, nominal, 0.0)
    mi = 6.0 + 50.0 * 0.01
    assert lin.accel == pytest.approx(0.5 * 0.5 * E.G)
    assert ang.accel == pytest.approx(0.5 * 0.28 * 0.5 * 50.0 * E.G / mi)
    assert lat == pytest.approx(0.5 * 0.5 * E.G)
    assert lin.decel == lin.accel and lin.v_min == -lin.v_max and lin.jerk == math.inf
    lin, ang, _ = E.resolve(cfg, nominal, 20.0)  # motors weaker than traction here
    assert lin.accel == pytest.approx(0.5 * 20.0 / (0.165 * 50.0))
    assert ang.accel == pytest.approx(0.5 * 0.28 * 20.0 / (0.165 * mi))
    # both axes at their derived limits ask half the motor torque of a wheel, no more
    a = 0.5 * 0.165 * 50.0 * lin.accel
    b = 0.5 * 0.165 * mi * ang.accel / 0.28
    assert a + b == pytest.approx(0.5 * 20.0)
    given_ = replace(cfg, linear=replace(cfg.linear, max_acceleration=0.7,
                                         max_deceleration=-1.1, min_velocity=-0.2))
    lin, _, _ = E.resolve(given_, nominal, 20.0)
    assert (lin.accel, lin.decel, lin.v_min) == (0.7, 1.1, -0.2)


def _envelope(**limits):
    cfg = E.EnvelopeConfig(linear=E.LinearLimits(**limits))
    return E.Envelope(cfg, NominalParams(), 20.0)


def test_a_command_within_the_limits_passes_as_it_came():
    """Inside the envelope the command and the commander's analytic vdot_c are unchanged."""
    env = _envelope()
    env.limit((0.3, 0.1), (0.0, 0.0), (0.3, 0.1), DT)
    for k in range(1, 50):
        v_c = (0.3 + 0.001 * k + 1e-17, 0.1 - 0.0005 * k)
        vdot_c = (0.1, -0.05)
        u, udot, limited = env.limit(v_c, vdot_c, (0.0, 0.0), DT)
        assert u == v_c and udot == vdot_c and limited == (False, False)


def test_a_limited_command_feeds_forward_its_own_rate():
    """Where the envelope changed the command, vdot is the rate of what was sent."""
    env = _envelope(max_acceleration=1.0)
    u0 = (0.0, 0.0)
    for _ in range(20):
        u, udot, limited = env.limit((5.0, 0.0), (0.0, 0.0), (0.0, 0.0), DT)
        assert limited[0]
        assert udot[0] == pytest.approx((u[0] - u0[0]) / DT) == pytest.approx(1.0)
        u0 = u


def test_the_first_command_starts_from_the_measured_velocity():
    env = _envelope(max_acceleration=1.0)
    u, _, _ = env.limit((0.9, 0.0), (0.0, 0.0), (0.6, 0.0), DT)
    assert u[0] == pytest.approx(0.6 + 1.0 * DT)


def test_a_command_without_acceleration_gets_the_filtered_rate():
    """nav2's cmd_vel has no acceleration: the filtered rate of the limited command."""
    env = _envelope(max_acceleration=0.5)
    rates = [env.limit((0.8, 0.0), None, (0.0, 0.0), DT)[1][0] for _ in range(300)]
    # the ramp's 0.5 m/s^2, reached through the first-order filter (5 Hz: lag 32 ms)
    assert rates[0] < 0.5 * 0.5 and rates[40] == pytest.approx(0.5, rel=1e-3)
    # at 0.8 m/s the ramp ends and the rate decays to zero
    assert abs(rates[-1]) < 0.01


def test_the_batch_envelope_equals_the_scalar_one():
    """xp=numpy: robot i's commands are the scalar envelope's, bit for bit."""
    rng = np.random.default_rng(3)
    cmds = rng.uniform(-3.0, 3.0, (40, 2, 5))
    scalars = [_envelope(max_jerk=30.0) for _ in range(5)]
    cfg = E.EnvelopeConfig(linear=E.LinearLimits(max_jerk=30.0))
    batch = E.Envelope(cfg, NominalParams(), 20.0, xp=np)
    zero = np.zeros(5)
    for k in range(40):
        u_b, udot_b, _ = batch.limit((cmds[k, 0], cmds[k, 1]), (zero, zero), (zero, zero), DT)
        for i, env in enumerate(scalars):
            u, udot, _ = env.limit((cmds[k, 0, i], cmds[k, 1, i]), (0.0, 0.0), (0.0, 0.0), DT)
            assert (u_b[0][i], u_b[1][i]) == u and (udot_b[0][i], udot_b[1][i]) == udot


def test_without_limits_the_controller_is_the_papers_law():
    """With every limit off (E.unlimited) the controller evaluates eqs. 17-20 on v_c itself."""
    cfg = ControllerConfig()
    cfg = replace(cfg, envelope=E.unlimited(cfg.envelope))
    ctrl = DynamicController(cfg)
    mu = ctrl.mu_hat
    rng = np.random.default_rng(1)
    for _ in range(50):
        v_c, vdot_c, twist = (tuple(rng.uniform(-8.0, 8.0, 2)) for _ in range(3))
        out = ctrl.step(v_c, vdot_c, twist, DT)
        law = control_law(*v_c, *vdot_c, *twist, math.hypot(*vdot_c), mu, cfg.nominal,
                          cfg.gains, DT, True)
        assert out.wrench == law[:2] and out.command == v_c
        mu = law[2]
