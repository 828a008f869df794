# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Differential-drive robot dynamics (paper eqs. 1-12).

Configuration ``q = (x_c, y_c, theta)`` of the paper's point C, a distance ``d`` ahead of the
axle midpoint (``base_link``), where the mass ``m`` sits; ``I`` is the inertia about C. With
``v = (v, w)`` the forward speed and yaw rate, ``qdot = S(q) v`` (eq. 4) and the reduced
dynamics (eq. 12) are::

    Mbar vdot + Vbar(w) v + Fbar(v) + taubar_d = taubar,   taubar = Bbar tau

The functions below take plain floats (``xp=math``) or numpy arrays of any shape
(``xp=numpy``), so that one set of equations serves the scalar simulator, the nodes and the
vectorised batch simulator.
"""

from dataclasses import dataclass, field, replace
import math

import numpy as np

from .spec import check_fields, default, PLANT_MODES  # noqa: F401 (PLANT_MODES re-exported)

_P = 'plant_simulator'


@dataclass(frozen=True)
class RobotParams:
    """
    Physical parameters of the robot (SI units).

    Defaults describe a mid-size outdoor platform (about a Clearpath Husky: 50 kg, 1 m long);
    the paper gives no numbers. ``com_offset`` is the paper's ``d``, ``half_axle_length`` its
    ``R``, ``inertia`` is about C.
    """

    mass: float = default(_P, 'mass')
    inertia: float = default(_P, 'inertia')
    com_offset: float = default(_P, 'com_offset')
    wheel_radius: float = default(_P, 'wheel_radius')
    half_axle_length: float = default(_P, 'half_axle_length')

    def __post_init__(self):
        check_fields(self, _P, ('mass', 'inertia', 'com_offset', 'wheel_radius',
                                'half_axle_length'))

    @property
    def mbar_diag(self):
        """Diagonal of ``Mbar = diag(m, I + m d^2)`` (eq. 12)."""
        return (self.mass, self.inertia + self.mass * self.com_offset ** 2)


@dataclass(frozen=True)
class Friction:
    """
    Viscous plus smooth Coulomb friction, per channel of ``taubar = (F, N)``.

    ``Fbar_i(v_i) = viscous_i v_i + coulomb_i tanh(v_i / coulomb_speed)``: [N s/m, N m s] and
    [N, N m]; ``coulomb_speed`` [m/s or rad/s] smooths the sign function.
    """

    viscous: tuple = default(_P, 'friction.viscous')
    coulomb: tuple = default(_P, 'friction.coulomb')
    coulomb_speed: float = default(_P, 'friction.coulomb_speed')

    def __post_init__(self):
        check_fields(self, _P, ('viscous', 'coulomb', 'coulomb_speed'), prefix='friction.')


@dataclass(frozen=True)
class Disturbance:
    """
    Additive disturbance ``taubar_d(t) = (F_d, N_d)`` [N, N m] of eq. 12.

    Sum of a constant, a sinusoid ``amplitude sin(2 pi frequency_hz t)``, a step of ``step``
    from ``step_time_s`` on, and uniform noise in ``[-noise_bound, noise_bound]`` drawn once
    per physics step from ``numpy.random.default_rng(seed)``.
    """

    constant: tuple = default(_P, 'disturbance.constant')
    amplitude: tuple = default(_P, 'disturbance.amplitude')
    frequency_hz: float = default(_P, 'disturbance.frequency_hz')
    step: tuple = default(_P, 'disturbance.step')
    step_time_s: float = default(_P, 'disturbance.step_time_s')
    noise_bound: tuple = default(_P, 'disturbance.noise_bound')
    seed: int = default(_P, 'disturbance.seed')

    def __post_init__(self):
        check_fields(self, _P, ('constant', 'amplitude', 'frequency_hz', 'step', 'step_time_s',
                                'noise_bound', 'seed'), prefix='disturbance.')

    @property
    def has_noise(self):
        """Whether the noise term is active."""
        return self.noise_bound[0] > 0.0 or self.noise_bound[1] > 0.0

    def deterministic(self, t):
        """Return the noise-free part ``(F_d, N_d)`` at time ``t`` [s]."""
        s = math.sin(2.0 * math.pi * self.frequency_hz * t) if self.frequency_hz > 0 else 0.0
        on = 1.0 if (t >= self.step_time_s and (self.step[0] or self.step[1])) else 0.0
        return (self.constant[0] + self.amplitude[0] * s + on * self.step[0],
                self.constant[1] + self.amplitude[1] * s + on * self.step[1])


@dataclass(frozen=True)
class PlantConfig:
    """
    Everything the plant simulator needs; none of it is known to the controller.

    ``mode='kinematic'`` is the ideal velocity plant (the "perfect velocity tracking"
    assumption): the input is ``v_c`` and the robot moves at exactly that velocity.
    ``wheel_torque_limit`` [N m] saturates each wheel (0 = no limit).
    """

    robot: RobotParams = field(default_factory=RobotParams)
    friction: Friction = field(default_factory=Friction)
    disturbance: Disturbance = field(default_factory=Disturbance)
    wheel_torque_limit: float = default(_P, 'wheel_torque_limit')
    physics_rate_hz: float = default(_P, 'physics_rate_hz')
    mode: str = default(_P, 'mode')

    def __post_init__(self):
        check_fields(self, _P, ('wheel_torque_limit', 'physics_rate_hz', 'mode'))

    def with_robot(self, **changes):
        """Return a copy with some robot parameters changed."""
        return replace(self, robot=replace(self.robot, **changes))


# --- matrices of eq. 12 ------------------------------------------------------------------

def mbar(m, inertia, d):
    """Return ``Mbar = diag(m, I + m d^2)`` (eq. 12), symmetric positive definite."""
    return np.array([[m, 0.0], [0.0, inertia + m * d * d]])


def vbar(m, d, w):
    """Return ``Vbar(w) = [[0, -m d w], [m d w, 0]]`` (eq. 12); ``Mbar_dot - 2 Vbar`` is skew."""
    return np.array([[0.0, -m * d * w], [m * d * w, 0.0]])


def bbar(r, half_axle):
    """Return ``Bbar = (1/r) [[1, 1], [R, -R]]``, mapping ``(tau_right, tau_left)`` to (F, N)."""
    return np.array([[1.0, 1.0], [half_axle, -half_axle]]) / r


def bbar_inv(r, half_axle):
    """Return ``Bbar^-1 = (r/2) [[1, 1/R], [1, -1/R]]``."""
    return 0.5 * r * np.array([[1.0, 1.0 / half_axle], [1.0, -1.0 / half_axle]])


def wheel_torques(force, torque, r, half_axle):
    """Return wheel torques ``(tau_right, tau_left) = Bbar^-1 (F, N)`` [N m]."""
    a = 0.5 * r * force
    b = 0.5 * r * torque / half_axle
    return a + b, a - b


def generalized_force(tau_right, tau_left, r, half_axle):
    """Return ``(F, N) = Bbar (tau_right, tau_left)``."""
    return (tau_right + tau_left) / r, half_axle * (tau_right - tau_left) / r


def saturate_wrench(force, torque, r, half_axle, limit, xp=math):
    """Clip each wheel torque of ``(F, N)`` to ``[-limit, limit]`` (0 = no limit)."""
    if not limit:
        return force, torque
    tr, tl = wheel_torques(force, torque, r, half_axle)
    if xp is math:
        tr, tl = min(max(tr, -limit), limit), min(max(tl, -limit), limit)
    else:
        tr, tl = xp.clip(tr, -limit, limit), xp.clip(tl, -limit, limit)
    return generalized_force(tr, tl, r, half_axle)


def friction_force(v, w, viscous, coulomb, speed, xp=math):
    """Return ``Fbar(v) = (b_v v + c_v tanh(v/s), b_w w + c_w tanh(w/s))``."""
    return (viscous[0] * v + coulomb[0] * xp.tanh(v / speed),
            viscous[1] * w + coulomb[1] * xp.tanh(w / speed))


def kinetic_energy(v, w, m, inertia, d):
    """Return ``0.5 v^T Mbar v`` [J]."""
    return 0.5 * (m * v * v + (inertia + m * d * d) * w * w)


def derivative(state, force, torque, m, inertia_c, d, xp=math):
    """
    Right-hand side of eqs. 4 and 12 for ``state = (x_c, y_c, theta, v, w)``.

    ``force, torque`` is the net generalised force (input minus friction and disturbance).
    ``m (vdot - d w^2) = F`` and ``(I + m d^2) wdot + m d v w = N``.
    """
    x, y, th, v, w = state
    c, s = xp.cos(th), xp.sin(th)
    return (v * c - d * w * s,
            v * s + d * w * c,
            w,
            force / m + d * w * w,
            (torque - m * d * v * w) / inertia_c)


def base_link_pose(x_c, y_c, th, d, xp=math):
    """Return the ``base_link`` (axle midpoint) pose from point C: ``C - d (cos, sin)``."""
    return x_c - d * xp.cos(th), y_c - d * xp.sin(th), th


def point_c(x, y, th, d, xp=math):
    """Return point C from the ``base_link`` pose: ``base_link + d (cos, sin)``."""
    return x + d * xp.cos(th), y + d * xp.sin(th), th


def wrap_angle(a):
    """Wrap an angle to ``(-pi, pi]``."""
    return math.pi - (math.pi - a) % (2.0 * math.pi)


class Plant:
    """
    RK4 simulator of the robot with the input held between control updates (eq. 12).

    State is of point C internally; :meth:`odometry` reports the ``base_link`` pose and the
    body twist ``(v, w)``. ``step(F, N, duration)`` integrates over ``duration`` seconds in
    ``ceil(duration * physics_rate_hz)`` equal RK4 steps. Friction and the deterministic
    disturbance are evaluated at every RK4 stage; noise is held over a physics step.
    """

    def __init__(self, config, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
        self.config = config
        self._rng = np.random.default_rng(config.disturbance.seed)
        self.reset(pose, twist, t)

    def reset(self, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
        """Place the ``base_link`` at ``pose = (x, y, yaw)`` moving at ``twist = (v, w)``."""
        d = self.config.robot.com_offset
        xc, yc, th = point_c(float(pose[0]), float(pose[1]), float(pose[2]), d)
        self.state = (xc, yc, th, float(twist[0]), float(twist[1]))
        self.t = float(t)
        self.applied = (0.0, 0.0)

    def odometry(self):
        """Return ``(x, y, yaw, v, w)`` of ``base_link`` (yaw wrapped to (-pi, pi])."""
        xc, yc, th, v, w = self.state
        x, y, _ = base_link_pose(xc, yc, th, self.config.robot.com_offset)
        return x, y, wrap_angle(th), v, w

    def step(self, command, duration):
        """
        Advance ``duration`` seconds holding ``command``; return the new odometry.

        ``command`` is ``(F, N)`` [N, N m] in ``dynamic`` mode, ``(v_c, w_c)`` in
        ``kinematic`` mode.
        """
        cfg = self.config
        rob = cfg.robot
        n = max(1, int(math.ceil(duration * cfg.physics_rate_hz - 1e-9)))
        h = duration / n
        if cfg.mode == 'kinematic':
            self._step_kinematic(float(command[0]), float(command[1]), h, n)
            return self.odometry()
        force, torque = saturate_wrench(float(command[0]), float(command[1]), rob.wheel_radius,
                                        rob.half_axle_length, cfg.wheel_torque_limit)
        self.applied = (force, torque)
        dist = cfg.disturbance
        if dist.has_noise:
            # the same stream as n draws of uniform(-1, 1, 2), one per physics step
            b0, b1 = dist.noise_bound
            noise = [(a * b0, b * b1) for a, b in self._rng.uniform(-1.0, 1.0, (n, 2)).tolist()]
        else:
            noise = None
        self.state = self._integrate(self.state, self.t, h, n, force, torque, noise)
        self.t = self.t + duration
        return self.odometry()

    def _integrate(self, x, t_start, h, n, force, torque, noise):
        """
        Take ``n`` RK4 steps of eqs. 4 and 12 from ``x`` at ``t_start``; return the state.

        The arithmetic of :func:`derivative`, :func:`friction_force` and
        :meth:`Disturbance.deterministic`, inlined in the same order (so the results are
        identical to calling them; ``test_batch.py`` checks it): the scalar loop is the
        simulator's hot path.
        """
        cfg = self.config
        rob = cfg.robot
        m, d = rob.mass, rob.com_offset
        ic = rob.inertia + m * d * d
        md = m * d
        fr = cfg.friction
        bv, bw = fr.viscous
        cv, cw = fr.coulomb
        sp = fr.coulomb_speed
        dist = cfg.disturbance
        det = dist.deterministic
        varies = dist.frequency_hz > 0.0 or dist.step[0] or dist.step[1]
        cos, sin, tanh = math.cos, math.sin, math.tanh
        hh, h6 = 0.5 * h, h / 6.0
        xc, yc, th, v, w = x
        if not varies:
            dd0 = dd1 = dd2 = det(t_start)
        n0 = n1 = 0.0
        for k in range(n):
            if noise is not None:
                n0, n1 = noise[k]
            t0 = t_start + k * h
            if varies:
                dd0, dd1, dd2 = det(t0), det(t0 + hh), det(t0 + h)
            # stage 1
            c, s = cos(th), sin(th)
            dw = d * w
            f1 = force - (bv * v + cv * tanh(v / sp)) - dd0[0] - n0
            g1 = torque - (bw * w + cw * tanh(w / sp)) - dd0[1] - n1
            k1 = (v * c - dw * s, v * s + dw * c, w, f1 / m + dw * w, (g1 - md * v * w) / ic)
            # stage 2
            th2, v2, w2 = th + hh * k1[2], v + hh * k1[3], w + hh * k1[4]
            c, s = cos(th2), sin(th2)
            dw = d * w2
            f2 = force - (bv * v2 + cv * tanh(v2 / sp)) - dd1[0] - n0
            g2 = torque - (bw * w2 + cw * tanh(w2 / sp)) - dd1[1] - n1
            k2 = (v2 * c - dw * s, v2 * s + dw * c, w2, f2 / m + dw * w2,
                  (g2 - md * v2 * w2) / ic)
            # stage 3
            th3, v3, w3 = th + hh * k2[2], v + hh * k2[3], w + hh * k2[4]
            c, s = cos(th3), sin(th3)
            dw = d * w3
            f3 = force - (bv * v3 + cv * tanh(v3 / sp)) - dd1[0] - n0
            g3 = torque - (bw * w3 + cw * tanh(w3 / sp)) - dd1[1] - n1
            k3 = (v3 * c - dw * s, v3 * s + dw * c, w3, f3 / m + dw * w3,
                  (g3 - md * v3 * w3) / ic)
            # stage 4
            th4, v4, w4 = th + h * k3[2], v + h * k3[3], w + h * k3[4]
            c, s = cos(th4), sin(th4)
            dw = d * w4
            f4 = force - (bv * v4 + cv * tanh(v4 / sp)) - dd2[0] - n0
            g4 = torque - (bw * w4 + cw * tanh(w4 / sp)) - dd2[1] - n1
            k4 = (v4 * c - dw * s, v4 * s + dw * c, w4, f4 / m + dw * w4,
                  (g4 - md * v4 * w4) / ic)
            xc = xc + h6 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            yc = yc + h6 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            th = th + h6 * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
            v = v + h6 * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
            w = w + h6 * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4])
        return (xc, yc, th, v, w)

    def _step_kinematic(self, v, w, h, n):
        d = self.config.robot.com_offset
        xc, yc, th, _, _ = self.state
        x = (xc, yc, th)

        def f(s):
            c, sn = math.cos(s[2]), math.sin(s[2])
            return (v * c - d * w * sn, v * sn + d * w * c, w)

        for _ in range(n):
            k1 = f(x)
            k2 = f(tuple(a + 0.5 * h * b for a, b in zip(x, k1)))
            k3 = f(tuple(a + 0.5 * h * b for a, b in zip(x, k2)))
            k4 = f(tuple(a + h * b for a, b in zip(x, k3)))
            x = tuple(a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                      for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))
        self.state = (x[0], x[1], x[2], v, w)
        self.applied = (0.0, 0.0)
        self.t += n * h


def braking_wrench(v, w, robot, time_constant_s=0.5):
    """
    Return the wrench ``(F, N) = -Mbar (v, w) / time_constant_s`` that brakes the robot.

    Used by the plant's command watchdog (``timeout_action: brake``): the robot's own
    drives decelerate it to rest with the given time constant.
    """
    m, mi = robot.mbar_diag
    return -m * v / time_constant_s, -mi * w / time_constant_s


def wheel_speeds(v, w, r, half_axle):
    """Return wheel angular speeds ``(right, left) = ((v + R w) / r, (v - R w) / r)`` [rad/s]."""
    return (v + half_axle * w) / r, (v - half_axle * w) / r
