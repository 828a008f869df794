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

from .errors import ParameterError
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
        """
        Return ``t -> (F_d, N_d)``, the noise-free part (:func:`disturbance_at`).

        >>> Disturbance(constant=(1.0, 0.0), step=(2.0, 0.0), step_time_s=1.0).function()(1.5)
        (3.0, 0.0)
        """
        return partial(disturbance_at, self.params())

    def params(self):
        """Return the tuple ``c`` of :func:`disturbance_at` (:func:`disturbance_params`)."""
        return disturbance_params(self.constant, self.amplitude, self.frequency_hz,
                                  self.step, self.step_time_s)

    @property
    def varies(self):
        """Whether the noise-free part changes with time (:func:`disturbance_varies`)."""
        return bool(disturbance_varies(self.params()))


@spec_dataclass(_P, ('wheel_torque_limit', 'physics_rate_hz', 'mode', 'engine', 'model_file',
                     'wheel_width', 'wheel_mass', 'com_height', 'caster_positions',
                     'floor_friction', 'wheel_joints'))
class PlantConfig:
    """
    Everything the plant simulator needs; none of it is known to the controller.

    ``mode='kinematic'`` is the ideal velocity plant (the "perfect velocity tracking"
    assumption): the input is ``v_c`` and the robot moves at exactly that velocity.
    ``wheel_torque_limit`` [N m] saturates each wheel (0 = no limit). ``engine`` chooses the
    physics (:func:`mobile_robot_control.physics.make_plant`); ``model_file`` to
    ``floor_friction`` describe the MuJoCo robot (:mod:`mobile_robot_control.physics.mjcf`),
    ``wheel_joints`` its wheels.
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


def disturbance_varies(c):
    """
    Whether the disturbance ``c`` (:func:`disturbance_params`) changes with time.

    A sinusoid (``omega > 0``) or a step; elementwise for per-robot arrays.
    """
    return (c[4] > 0.0) | (c[5] != 0.0) | (c[6] != 0.0)


def disturbance_params(constant, amplitude, frequency_hz, step, step_time_s):
    """Return the tuple ``c`` of :func:`disturbance_at` (elements may be per-robot arrays)."""
    return (constant[0], constant[1], amplitude[0], amplitude[1],
            2.0 * math.pi * frequency_hz, step[0], step[1], step_time_s)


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
    :func:`integrator`'s loop calls it in Python (:data:`RK4_DYNAMICS`, :data:`RK4_UNICYCLE`),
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


def held(u, t):
    """Return ``u``: an input held over the steps of :func:`integrator` (any ``t``)."""
    return u


def called(u, t):
    """Return ``u(t)``: an input given as a function of time (a velocity profile; Python)."""
    return u(t)


def net_input(disturbance):
    """
    Return ``inputs(a, t) = (F - F_d(t), N - N_d(t))`` of ``a = (F, N, c)``: eq. 12's input.

    ``(F, N)`` is the held command, ``c`` the disturbance of :func:`disturbance_params` and
    ``disturbance(c, t)`` is :func:`disturbance_at` (compiled, in :mod:`.kernels`).
    """
    def inputs(a, t):
        d0, d1 = disturbance(a[2], t)
        return a[0] - d0, a[1] - d1
    return inputs


def integrator(step, inputs):
    """
    Return ``integrate(p, x, t_start, h, n, args, varies, noise)``: ``n`` RK4 steps of ``h``.

    The one stepping loop of the package: ``step`` is an RK4 step of :func:`rk4`
    (:data:`RK4_DYNAMICS`, :data:`RK4_UNICYCLE`), ``inputs(args, t)`` the input pair at time
    ``t`` (:func:`net_input`, :func:`held`, :func:`called`). ``integrate`` starts from
    ``x = (x_c, y_c, th, v, w)`` at ``t_start`` and returns the new state; ``p`` is the tuple
    of :func:`rhs_params`. With ``varies``, the input is evaluated at the start, the middle
    and the end of each step, else once, at ``t_start``, and held. ``noise`` has a row
    ``(n_F, n_N)`` per step, subtracted from the input and held over its step (no rows: no
    noise). The scalar plant, the plant node and the reference cart call it in Python
    (:data:`INTEGRATE_DYNAMICS`, :data:`INTEGRATE_UNICYCLE`, :data:`INTEGRATE_PROFILE`); the
    batch plant compiles the same function, with the compiled ``step`` and ``inputs``, and
    runs it robot by robot (:mod:`.kernels`).
    """
    def integrate(p, x, t_start, h, n, args, varies, noise):
        hh = 0.5 * h
        u = inputs(args, t_start)
        u0 = u1 = u2 = u
        noisy = len(noise) > 0
        xc, yc, th, v, w = x
        for k in range(n):
            if varies:
                t0 = t_start + k * h
                u0, u1, u = u, inputs(args, t0 + hh), inputs(args, t0 + h)
                u2 = u
            if noisy:
                nf, nt = noise[k][0], noise[k][1]
                if varies:
                    u0, u1, u2 = ((u0[0] - nf, u0[1] - nt), (u1[0] - nf, u1[1] - nt),
                                  (u2[0] - nf, u2[1] - nt))
                else:
                    u0 = u1 = u2 = (u[0] - nf, u[1] - nt)
            xc, yc, th, v, w = step(p, xc, yc, th, v, w, u0, u1, u2, h)
        return xc, yc, th, v, w
    return integrate


INTEGRATE_DYNAMICS = integrator(RK4_DYNAMICS, net_input(disturbance_at))
INTEGRATE_UNICYCLE = integrator(RK4_UNICYCLE, held)
INTEGRATE_PROFILE = integrator(RK4_UNICYCLE, called)
NO_NOISE = ()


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

    The steps are :func:`integrator`'s, the loop the batch plant runs compiled (:mod:`.kernels`).
    """

    def __init__(self, config, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
        self._rng = np.random.default_rng(config.disturbance.seed)
        self._configure(config)
        self.reset(pose, twist, t)

    def _configure(self, config):
        self.config = config
        rob, fr, dist = config.robot, config.friction, config.disturbance
        m, d = rob.mass, rob.com_offset
        self._p = rhs_params(m, rob.inertia + m * d * d, d, fr.viscous, fr.coulomb,
                             fr.coulomb_speed)
        self._c, self._varies = dist.params(), dist.varies
        self._bound = np.array(dist.noise_bound, dtype=float)

    def check_config(self, config):
        """Raise :class:`ParameterError` if ``config`` changes a start-up field."""
        for name, old, new in (('mode', self.config.mode, config.mode),
                               ('engine', self.config.engine, config.engine),
                               ('disturbance.seed', self.config.disturbance.seed,
                                config.disturbance.seed)):
            if new != old:
                raise ParameterError(name, f'fixed when the plant is made ({old!r}, '
                                           f'not {new!r})')

    def set_config(self, config):
        """
        Change the robot, friction, disturbance or rates, keeping the motion and the noise.

        The ``base_link`` pose and the twist (a new ``com_offset`` moves point C, not the
        axle), the time, the applied wrench and the noise generator's stream go on as they
        were: a change never re-seeds or restarts the plant. ``mode``, ``engine`` and
        ``disturbance.seed`` are the start-up ones: a different value is refused
        (:meth:`check_config`, a ``ValueError``).
        """
        self.check_config(config)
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
        self.wheel_angle = (0.0, 0.0)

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
        v0, w0 = self.state[3], self.state[4]
        if cfg.mode == 'kinematic':
            u = (float(command[0]), float(command[1]))
            xc, yc, th, _, _ = INTEGRATE_UNICYCLE(self._p, self.state, self.t, h, n, u, False,
                                                  NO_NOISE)
            self.state = (xc, yc, th) + u
            self.applied = (0.0, 0.0)
            self.t += duration
            self._turn_wheels(v0, w0, duration)
            return self.odometry()
        force, torque = saturate_wrench(float(command[0]), float(command[1]), rob.wheel_radius,
                                        rob.half_axle_length, cfg.wheel_torque_limit)
        self.applied = (force, torque)
        noise = NO_NOISE
        if cfg.disturbance.has_noise:
            # the same stream as n draws of uniform(-1, 1, 2), one per physics step
            noise = (self._rng.uniform(-1.0, 1.0, (n, 2)) * self._bound).tolist()
        self.state = INTEGRATE_DYNAMICS(self._p, self.state, self.t, h, n,
                                        (force, torque, self._c), self._varies, noise)
        self.t = self.t + duration
        self._turn_wheels(v0, w0, duration)
        return self.odometry()

    def _turn_wheels(self, v0, w0, duration):
        # the wheel angles: the trapezoid of the wheel speeds before and after the step
        rob = self.config.robot
        r, big_r = rob.wheel_radius, rob.half_axle_length
        s0 = wheel_speeds(v0, w0, r, big_r)
        s1 = wheel_speeds(self.state[3], self.state[4], r, big_r)
        a = self.wheel_angle
        self.wheel_angle = (a[0] + 0.5 * (s0[0] + s1[0]) * duration,
                            a[1] + 0.5 * (s0[1] + s1[1]) * duration)

    def joint_state(self):
        """
        Return the wheels' ``(positions, velocities, efforts)``, each ``(right, left)``.

        Eq. 12's wheels roll: their speeds are :func:`wheel_speeds` of ``(v, w)``, their
        angles the trapezoid of those speeds over each step, their efforts the torques of
        :attr:`applied` (``Bbar^-1``: after the wheel torque limit).
        """
        rob = self.config.robot
        r, big_r = rob.wheel_radius, rob.half_axle_length
        return (self.wheel_angle, wheel_speeds(self.state[3], self.state[4], r, big_r),
                wheel_torques(self.applied[0], self.applied[1], r, big_r))

    def slip(self):
        """Return ``(lateral, (ratio_right, ratio_left))``: all 0, eq. 12's wheels roll."""
        return 0.0, (0.0, 0.0)

    def snapshot(self):
        """Return what :meth:`restore` needs to put the plant back as it is now."""
        return self.state, self.t, self.applied, self.wheel_angle

    def restore(self, snap):
        """Put the plant back as :meth:`snapshot` found it (the noise stream goes on)."""
        self.state, self.t, self.applied, self.wheel_angle = snap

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
