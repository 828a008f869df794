# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Differential-drive robot dynamics (paper eqs. 1-12).

Configuration ``q = (x_c, y_c, theta)`` of the paper's point C, a distance ``d`` ahead of the
axle midpoint (``base_link``), where the mass ``m`` sits; ``I`` is the inertia about C. With
``v = (v, w)`` the forward speed and yaw rate, ``qdot = S(q) v`` (eq. 4) and the reduced
dynamics (eq. 12) are::

    Mbar vdot + Vbar(w) v + Fbar(v) + taubar_d = taubar,   taubar = Bbar tau

Each equation is written once. The model (:func:`dynamics`, :func:`unicycle`), the
disturbance (:func:`disturbance_at`) and the RK4 step (:func:`rk4`) take plain floats:
the scalar simulator, the nodes and the reference cart call them in Python, the batch
simulator compiles the same functions with numba and calls them robot by robot
(:mod:`.kernels`). The others take plain floats (``xp=math``) or numpy arrays of any shape
(``xp=numpy``).
"""

from dataclasses import field, replace
from functools import partial
import math
from math import cos, sin, tanh

import numpy as np

from .spec import PLANT_MODES, spec_dataclass  # noqa: F401 (PLANT_MODES re-exported)

_P = 'plant_simulator'


@spec_dataclass(_P, ('mass', 'inertia', 'com_offset', 'wheel_radius', 'half_axle_length'))
class RobotParams:
    """
    Physical parameters of the robot (SI units).

    Defaults describe a mid-size outdoor platform (about a Clearpath Husky: 50 kg, 1 m long);
    the paper gives no numbers. ``com_offset`` is the paper's ``d``, ``half_axle_length`` its
    ``R``, ``inertia`` is about C.
    """

    @property
    def mbar_diag(self):
        """Diagonal of ``Mbar = diag(m, I + m d^2)`` (eq. 12)."""
        return (self.mass, self.inertia + self.mass * self.com_offset ** 2)


@spec_dataclass(_P, ('viscous', 'coulomb', 'coulomb_speed'), prefix='friction.')
class Friction:
    """
    Viscous plus smooth Coulomb friction, per channel of ``taubar = (F, N)``.

    ``Fbar_i(v_i) = viscous_i v_i + coulomb_i tanh(v_i / coulomb_speed)``: [N s/m, N m s] and
    [N, N m]; ``coulomb_speed`` [m/s or rad/s] smooths the sign function.
    """


@spec_dataclass(_P, ('constant', 'amplitude', 'frequency_hz', 'step', 'step_time_s',
                     'noise_bound', 'seed'), prefix='disturbance.')
class Disturbance:
    """
    Additive disturbance ``taubar_d(t) = (F_d, N_d)`` [N, N m] of eq. 12.

    Sum of a constant, a sinusoid ``amplitude sin(2 pi frequency_hz t)``, a step of ``step``
    from ``step_time_s`` on, and uniform noise in ``[-noise_bound, noise_bound]`` drawn once
    per physics step from ``numpy.random.default_rng(seed)``.
    """

    @property
    def has_noise(self):
        """Whether the noise term is active."""
        return self.noise_bound[0] > 0.0 or self.noise_bound[1] > 0.0

    def deterministic(self, t):
        """Return the noise-free part ``(F_d, N_d)`` at time ``t`` [s]."""
        return self.function()(t)

    def function(self):
        """Return ``t -> (F_d, N_d)``, the noise-free part (:func:`disturbance_function`)."""
        return disturbance_function(self.constant, self.amplitude, self.frequency_hz,
                                    self.step, self.step_time_s)

    @property
    def varies(self):
        """Whether the noise-free part changes with time (a sinusoid or a step)."""
        return self.frequency_hz > 0.0 or bool(self.step[0] or self.step[1])


@spec_dataclass(_P, ('wheel_torque_limit', 'physics_rate_hz', 'mode'))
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
    """
    Clip each wheel torque of ``(F, N)`` to ``[-limit, limit]`` (a limit of 0 = no limit).

    With ``xp=numpy`` every argument may be a per-robot array; robots whose limit is 0 keep
    their wrench exactly.
    """
    if xp is math:
        if not limit:
            return force, torque
        tr, tl = wheel_torques(force, torque, r, half_axle)
        return generalized_force(min(max(tr, -limit), limit), min(max(tl, -limit), limit),
                                 r, half_axle)
    limited = xp.asarray(limit) > 0.0
    if not xp.any(limited):
        return force, torque
    tr, tl = wheel_torques(force, torque, r, half_axle)
    sf, st = generalized_force(xp.clip(tr, -limit, limit), xp.clip(tl, -limit, limit),
                               r, half_axle)
    return xp.where(limited, sf, force), xp.where(limited, st, torque)


def disturbance_at(c, t):
    """
    Return ``taubar_d(t) = (F_d, N_d)`` (eq. 12) of the disturbance ``c`` at time ``t`` [s].

    ``c = (F_const, N_const, F_amp, N_amp, omega, F_step, N_step, step_time_s)`` with
    ``omega = 2 pi frequency_hz``: ``constant + amplitude sin(omega t) + step [t >= step_time]``
    (no sinusoid for ``omega = 0``, no step when both steps are 0). The one definition of the
    deterministic disturbance: the scalar plant calls it in Python, the batch plant compiled
    (:mod:`.kernels`).
    """
    c0, c1, a0, a1, omega, s0, s1, ts = c
    s = sin(omega * t) if omega > 0.0 else 0.0
    on = 1.0 if ((s0 != 0.0 or s1 != 0.0) and t >= ts) else 0.0
    return c0 + a0 * s + on * s0, c1 + a1 * s + on * s1


def disturbance_params(constant, amplitude, frequency_hz, step, step_time_s):
    """Return the tuple ``c`` of :func:`disturbance_at` (elements may be per-robot arrays)."""
    return (constant[0], constant[1], amplitude[0], amplitude[1],
            2.0 * math.pi * frequency_hz, step[0], step[1], step_time_s)


def disturbance_function(constant, amplitude, frequency_hz, step, step_time_s):
    """
    Return ``t -> taubar_d(t) = (F_d, N_d)``, the deterministic disturbance of eq. 12 [N, N m].

    ``constant + amplitude sin(2 pi frequency_hz t) + step [t >= step_time_s]``
    (:func:`disturbance_at`).

    >>> disturbance_function((1.0, 0.0), (0.0, 0.0), 0.0, (2.0, 0.0), 1.0)(1.5)
    (3.0, 0.0)
    """
    c = disturbance_params(constant, amplitude, frequency_hz, step, step_time_s)
    return partial(disturbance_at, c)


def kinetic_energy(v, w, m, inertia, d):
    """Return ``0.5 v^T Mbar v`` [J]."""
    return 0.5 * (m * v * v + (inertia + m * d * d) * w * w)


def dynamics(p, th, v, w, force, torque):
    """
    Return ``(x_c', y_c', th', v', w')``: the right-hand side of eqs. 4 and 12 (the model).

    ``p = (m, I + m d^2, d, viscous_F, viscous_N, coulomb_F, coulomb_N, coulomb_speed)``
    (:func:`rhs_params`); ``(force, torque)`` is the generalised force acting on the robot
    before friction (input minus disturbance)::

        x_c' = v cos th - d w sin th,   y_c' = v sin th + d w cos th,   th' = w      (eq. 4)
        m (v' - d w^2) = F - Fbar_1(v),   (I + m d^2) w' + m d v w = N - Fbar_2(w)  (eq. 12)

    with ``Fbar_i(s) = viscous_i s + coulomb_i tanh(s / coulomb_speed)``. Plain floats: the
    scalar plant calls it in Python, the batch plant compiled, robot by robot (:mod:`.kernels`).
    """
    m, inertia_c, d, bv, bw, cv, cw, sp = p
    dw = d * w
    c, s = cos(th), sin(th)
    return (v * c - dw * s, v * s + dw * c, w,
            (force - (bv * v + cv * tanh(v / sp))) / m + dw * w,
            (torque - (bw * w + cw * tanh(w / sp)) - m * d * v * w) / inertia_c)


def unicycle(p, th, v, w, v_in, w_in):
    """
    Return the derivative of the ideal velocity plant: eq. 4 alone at the input velocity.

    The robot moves at ``(v_in, w_in)`` (``v' = w' = 0``; ``d = p[2]``): the ``kinematic``
    mode (the "perfect velocity tracking" assumption driven by ``v_c``) and, with ``d = 0``,
    the reference cart. Same signature as :func:`dynamics`.
    """
    dw = p[2] * w_in
    c, s = cos(th), sin(th)
    return v_in * c - dw * s, v_in * s + dw * c, w_in, 0.0, 0.0


def rhs_params(m, inertia_c, d, viscous=(0.0, 0.0), coulomb=(0.0, 0.0), coulomb_speed=0.01):
    """Return the tuple ``p`` of :func:`dynamics` (elements may be per-robot arrays)."""
    return (m, inertia_c, d, viscous[0], viscous[1], coulomb[0], coulomb[1], coulomb_speed)


def plant_rhs(m, inertia_c, d, viscous=(0.0, 0.0), coulomb=(0.0, 0.0), coulomb_speed=0.01,
              velocity_plant=False):
    """
    Return ``f(th, v, w, F, N)``: :func:`dynamics` (or :func:`unicycle`) of one robot.

    >>> f = plant_rhs(50.0, 6.5, 0.1)
    >>> f(0.0, 1.0, 0.0, 50.0, 0.0)
    (1.0, 0.0, 0.0, 1.0, 0.0)
    """
    p = rhs_params(m, inertia_c, d, viscous, coulomb, coulomb_speed)
    return partial(unicycle if velocity_plant else dynamics, p)


def rk4(f):
    """
    Return ``step(p, xc, yc, th, v, w, u0, u1, u2, h)``: one classical RK4 step of ``f``.

    The one RK4 of the package. ``f(p, th, v, w, input_0, input_1)`` is :func:`dynamics` or
    :func:`unicycle` (it depends on ``th, v, w`` only); ``u0``, ``u1``, ``u2`` are the input
    pairs at the start, the middle and the end of the step; ``step`` returns the new state.
    :func:`integrate` calls it in Python (:data:`RK4_DYNAMICS`, :data:`RK4_UNICYCLE`),
    :func:`.kernels.integrate_batch` compiled, with the compiled ``f``.
    """
    def step(p, xc, yc, th, v, w, u0, u1, u2, h):
        hh = 0.5 * h
        a1, b1, c1, d1, e1 = f(p, th, v, w, u0[0], u0[1])
        a2, b2, c2, d2, e2 = f(p, th + hh * c1, v + hh * d1, w + hh * e1, u1[0], u1[1])
        a3, b3, c3, d3, e3 = f(p, th + hh * c2, v + hh * d2, w + hh * e2, u1[0], u1[1])
        a4, b4, c4, d4, e4 = f(p, th + h * c3, v + h * d3, w + h * e3, u2[0], u2[1])
        h6 = h / 6.0
        return (xc + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
                yc + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
                th + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4),
                v + h6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4),
                w + h6 * (e1 + 2.0 * e2 + 2.0 * e3 + e4))
    return step


RK4_DYNAMICS = rk4(dynamics)
RK4_UNICYCLE = rk4(unicycle)


def integrate(step, p, x, t_start, h, n, inputs, noise=None):
    """
    Take ``n`` RK4 steps of ``h`` from ``x`` at ``t_start``; return the new state.

    ``x = (x_c, y_c, th, v, w)`` floats; ``step`` is :data:`RK4_DYNAMICS` or
    :data:`RK4_UNICYCLE` (:func:`rk4`), ``p`` the tuple of :func:`rhs_params`. ``inputs`` is a pair
    (held over the steps) or a function ``t -> pair``: the generalised force on the robot
    (command minus disturbance), or a velocity for a velocity plant, evaluated at the start,
    the middle and the end of each step. ``noise`` is ``None`` or a function returning the
    next pair, subtracted from the input, drawn once per step and held over it. The scalar
    plant, the plant node and the reference cart integrate with it; the batch plant with its
    compiled twin :func:`.kernels.integrate_batch`.
    """
    varies = callable(inputs)
    hh = 0.5 * h
    u0 = u1 = u2 = u = inputs(t_start) if varies else inputs
    xc, yc, th, v, w = x
    for k in range(n):
        if varies:
            t0 = t_start + k * h
            u0, u1, u = u, inputs(t0 + hh), inputs(t0 + h)
            u2 = u
        if noise is not None:
            nf, nt = noise()
            if varies:
                u0, u1, u2 = ((u0[0] - nf, u0[1] - nt), (u1[0] - nf, u1[1] - nt),
                              (u2[0] - nf, u2[1] - nt))
            else:
                u0 = u1 = u2 = (inputs[0] - nf, inputs[1] - nt)
        xc, yc, th, v, w = step(p, xc, yc, th, v, w, u0, u1, u2, h)
    return (xc, yc, th, v, w)


def net_input(force, torque, disturbance):
    """
    Return the input of :func:`integrate` for a held command and a disturbance.

    ``disturbance`` is the pair ``(F_d, N_d)`` of a time-invariant disturbance, or a
    function ``t -> (F_d, N_d)``; the result is ``(F - F_d, N - N_d)``, or its function of t.
    """
    if not callable(disturbance):
        return force - disturbance[0], torque - disturbance[1]

    def u(t):
        d0, d1 = disturbance(t)
        return force - d0, torque - d1
    return u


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
        self._rng = np.random.default_rng(config.disturbance.seed)
        self._configure(config)
        self.reset(pose, twist, t)

    def _configure(self, config):
        self.config = config
        rob, fr, dist = config.robot, config.friction, config.disturbance
        m, d = rob.mass, rob.com_offset
        self._step = RK4_UNICYCLE if config.mode == 'kinematic' else RK4_DYNAMICS
        self._p = rhs_params(m, rob.inertia + m * d * d, d, fr.viscous, fr.coulomb,
                             fr.coulomb_speed)
        fn = dist.function()
        self._disturbance = fn if dist.varies else fn(0.0)

    def set_config(self, config):
        """
        Change the robot, friction, disturbance or rates, keeping the motion and the noise.

        The ``base_link`` pose and the twist (a new ``com_offset`` moves point C, not the
        axle), the time, the applied wrench and the noise generator's stream go on as they
        were: a change never re-seeds or restarts the plant. ``mode`` and
        ``disturbance.seed`` are the start-up ones: a different value is refused.
        """
        for name, old, new in (('mode', self.config.mode, config.mode),
                               ('disturbance.seed', self.config.disturbance.seed,
                                config.disturbance.seed)):
            if new != old:
                raise ValueError(f'{name} is fixed when the plant is made ({old!r}, '
                                 f'not {new!r})')
        d_old, d_new = self.config.robot.com_offset, config.robot.com_offset
        self._configure(config)
        if d_new != d_old:
            xc, yc, th, v, w = self.state
            x, y, _ = base_link_pose(xc, yc, th, d_old)
            self.state = (*point_c(x, y, th, d_new), v, w)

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
            u = (float(command[0]), float(command[1]))
            xc, yc, th, _, _ = integrate(self._step, self._p, self.state, self.t, h, n, u)
            self.state = (xc, yc, th) + u
            self.applied = (0.0, 0.0)
            self.t += duration
            return self.odometry()
        force, torque = saturate_wrench(float(command[0]), float(command[1]), rob.wheel_radius,
                                        rob.half_axle_length, cfg.wheel_torque_limit)
        self.applied = (force, torque)
        dist = cfg.disturbance
        noise = None
        if dist.has_noise:
            # the same stream as n draws of uniform(-1, 1, 2), one per physics step
            b0, b1 = dist.noise_bound
            noise = iter([(a * b0, b * b1) for a, b in
                          self._rng.uniform(-1.0, 1.0, (n, 2)).tolist()]).__next__
        self.state = integrate(self._step, self._p, self.state, self.t, h, n,
                               net_input(force, torque, self._disturbance), noise)
        self.t = self.t + duration
        return self.odometry()

    def diverged(self):
        """Whether the state is no longer finite, or the speed beyond any physical robot's."""
        return not all(math.isfinite(s) for s in self.state) or abs(self.state[3]) > 1e6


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
