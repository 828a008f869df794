# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Differential-drive robot dynamics (paper eqs. 1-12).

Configuration ``q = (x_c, y_c, theta)`` of the paper's point C, a distance ``d`` ahead of the
axle midpoint (``base_link``), where the mass ``m`` sits; ``I`` is the inertia about C. With
``v = (v, w)`` the forward speed and yaw rate, ``qdot = S(q) v`` (eq. 4) and the reduced
dynamics (eq. 12) are::

    Mbar vdot + Vbar(w) v + Fbar(v) + taubar_d = taubar,   taubar = Bbar tau

The state is ``(x_c, y_c, theta, v, w, v_y)``: ``v_y``, the lateral speed of the axle
midpoint, is 0 on eq. 12 (its constraint) and moves under the optional traction limit
(:func:`traction_dynamics`: a friction circle per wheel, beyond which the robot skids).

Each equation is written once. The models (:func:`dynamics`, :func:`traction_dynamics`,
:func:`unicycle`), the tyres (:func:`tyre_forces`), the disturbance (:func:`disturbance_at`)
and the RK4 step (:func:`rk4`) take plain floats:
the scalar simulator, the nodes and the reference cart call them in Python, the batch
simulator compiles the same functions with numba and calls them robot by robot
(:mod:`.kernels`). The others take plain floats (``xp=math``) or numpy arrays of any shape
(``xp=numpy``).
"""

from dataclasses import field, replace
from functools import partial
import math
from math import copysign, cos, sin, sqrt, tanh

import numpy as np

from .errors import ParameterError
from .spec import HALF_AXLE, PLANT_MODES, spec_dataclass, wheel_joints  # noqa: F401 (PLANT_MODES)

_P = 'plant_simulator'


@spec_dataclass(_P, ('mass', 'inertia', 'com_offset', 'wheel_radius', HALF_AXLE))
class RobotParams:
    """
    Physical parameters of the robot (SI units).

    Defaults describe a mid-size outdoor platform (about a Clearpath Husky: 50 kg, 1 m long);
    the paper gives no numbers. ``com_offset`` is the paper's ``d``, ``half_axle_length`` its
    ``R`` (half of the parameter ``wheel_separation``), ``inertia`` is about C.
    """

    @property
    def mbar_diag(self):
        """Diagonal of ``Mbar = diag(m, I + m d^2)`` (eq. 12)."""
        return (self.mass, yaw_inertia(self.mass, self.inertia, self.com_offset))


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
                     'floor_friction', 'left_wheel_names', 'right_wheel_names',
                     'traction_limit'))
class PlantConfig:
    """
    Everything the plant simulator needs; none of it is known to the controller.

    ``mode='kinematic'`` is the ideal velocity plant (the "perfect velocity tracking"
    assumption): the input is ``v_c`` and the robot moves at exactly that velocity.
    ``wheel_torque_limit`` [N m] saturates each wheel (0 = no limit). ``engine`` chooses the
    physics (:func:`mobile_robot_control.physics.make_plant`); ``model_file`` to
    ``floor_friction`` describe the MuJoCo robot (:mod:`mobile_robot_control.physics.mjcf`),
    ``left_wheel_names`` and ``right_wheel_names`` its wheels (:attr:`wheel_joints`).
    ``traction_limit`` gives eq. 12 the friction circle of
    ``floor_friction`` on the loads of the wheels and casters (:class:`Plant`).
    """

    robot: RobotParams = field(default_factory=RobotParams)
    friction: Friction = field(default_factory=Friction)
    disturbance: Disturbance = field(default_factory=Disturbance)

    def __post_init__(self):
        wheel_joints(self.__dict__)

    @property
    def wheel_joints(self):
        """Return ``(right, left)``: the names of the wheel joints."""
        return wheel_joints(self.__dict__)

    def with_robot(self, **changes):
        """Return a copy with some robot parameters changed."""
        return replace(self, robot=replace(self.robot, **changes))


# --- matrices of eq. 12 ------------------------------------------------------------------

def yaw_inertia(m, inertia, d):
    """
    Return ``I + m d^2``: the yaw entry of ``Mbar`` (eq. 12), the inertia about the axle.

    ``inertia`` is ``I`` about C, ``d`` C's distance ahead of the axle. The one place the
    package writes it (floats or numpy arrays).

    >>> yaw_inertia(50.0, 6.0, 0.1)
    6.5
    """
    return inertia + m * d * d


def mbar(m, inertia, d):
    """Return ``Mbar = diag(m, I + m d^2)`` (eq. 12), symmetric positive definite."""
    return np.array([[m, 0.0], [0.0, yaw_inertia(m, inertia, d)]])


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
    return 0.5 * (m * v * v + yaw_inertia(m, inertia, d) * w * w)


def dynamics(p, th, v, w, vy, force, torque):
    """
    Return ``(x_c', y_c', th', v', w', v_y')``: the right-hand side of eqs. 4 and 12 (the model).

    ``p = (m, I + m d^2, d, viscous_F, viscous_N, coulomb_F, coulomb_N, coulomb_speed)``
    (:func:`rhs_params`); ``(force, torque)`` is the generalised force acting on the robot
    before friction (input minus disturbance)::

        x_c' = v cos th - d w sin th,   y_c' = v sin th + d w cos th,   th' = w      (eq. 4)
        m (v' - d w^2) = F - Fbar_1(v),   (I + m d^2) w' + m d v w = N - Fbar_2(w)  (eq. 12)

    with ``Fbar_i(s) = viscous_i s + coulomb_i tanh(s / coulomb_speed)``. The sixth state,
    the lateral speed ``v_y`` of the axle midpoint, is eq. 12's constraint: held (``v_y' =
    0``, and the plant keeps it at 0), never read (:func:`traction_dynamics` is the model in
    which it moves). Plain floats: the scalar plant calls it in Python, the batch plant
    compiled, robot by robot (:mod:`.kernels`).
    """
    m, inertia_c, d, bv, bw, cv, cw, sp = p
    dw = d * w
    c, s = cos(th), sin(th)
    return (v * c - dw * s, v * s + dw * c, w,
            (force - (bv * v + cv * tanh(v / sp))) / m + dw * w,
            (torque - (bw * w + cw * tanh(w / sp)) - m * d * v * w) / inertia_c, 0.0)


def unicycle(p, th, v, w, vy, v_in, w_in):
    """
    Return the derivative of the ideal velocity plant: eq. 4 alone at the input velocity.

    The robot moves at ``(v_in, w_in)`` (``v' = w' = v_y' = 0``; ``d = p[2]``): the
    ``kinematic`` mode (the "perfect velocity tracking" assumption driven by ``v_c``) and,
    with ``d = 0``, the reference cart. Same signature as :func:`dynamics`.
    """
    dw = p[2] * w_in
    c, s = cos(th), sin(th)
    return v_in * c - dw * s, v_in * s + dw * c, w_in, 0.0, 0.0, 0.0


# --- traction: eq. 12 with a friction circle per wheel ---------------------------------------

GRAVITY = 9.81       # m/s^2: MuJoCo's default gravity, that of the robot of physics/mjcf.py
AUTO_CASTER = (0.0,)   # caster_positions' default: one caster, derived from the robot
LATERAL_TAU_STEPS = 2.0  # v_y' = -v_y / tau inside the grip: tau in physics steps
LOAD_PASSES = 60         # fixed-point passes of the tyre forces and the loads they transfer
LOAD_TOLERANCE = 1e-12   # ... until the friction circles move less than this share of mu m g


def caster_points(config):
    """
    Return the casters' ``((x, y), ...)`` in base_link of ``config`` (a :class:`PlantConfig`).

    ``caster_positions`` is a flat list ``x0, y0, x1, y1, ...``; its default ``[0.0]``
    (:data:`AUTO_CASTER`) is one caster on the centre line ``half_axle_length`` ahead of the
    centre of mass. The support geometry of the MuJoCo robot (:mod:`..physics.mjcf`) and of
    the traction limit (:func:`wheel_loads`).
    """
    rob = config.robot
    return casters_at(config.caster_positions, rob.com_offset, rob.half_axle_length)


def casters_at(caster_positions, d, half_axle):
    """Return :func:`caster_points` of a flat ``caster_positions`` list, for ``d`` and ``R``."""
    flat = tuple(caster_positions)
    if flat == AUTO_CASTER:
        return ((d + half_axle, 0.0),)
    if not flat or len(flat) % 2:
        raise ParameterError('caster_positions', f'expected pairs x, y (an even count, or '
                                                 f'[0.0] for the default), got {list(flat)}')
    return tuple((flat[i], flat[i + 1]) for i in range(0, len(flat), 2))


def wheel_loads(mass, d, half_axle, casters, com_height=0.0, gravity=GRAVITY):
    """
    Return the wheels' normal loads: ``((N_R, N_L), ((dN_R/dF_x, dN_R/dF_y), (dN_L/dF_x, ...)))``.

    The robot stands on its wheels at ``(0, -R)`` and ``(0, R)`` and on frictionless casters
    at ``casters`` (base_link) on a level floor, its weight ``m g`` at C ``(d, 0)``, at
    ``com_height`` ``h`` above the floor. ``(N_R, N_L)`` [N] are the static loads; the
    tyres' total ground force ``(F_x, F_y)`` (body frame: ``m`` times the acceleration of
    C) moves load between the contacts, ``N = N_static + dN/dF_x F_x + dN/dF_y F_y``, from
    the pitch and roll balance about C (no pitch or roll motion)::

        sum N_i = m g,   sum x_i N_i = m g d - h F_x,   sum y_i N_i = -h F_y

    Three contacts (a tripod, the default) make it statically determinate: ``N_caster =
    (m g d - h F_x) / x_caster``, the wheels share the rest, the outer wheel of a turn
    gains ``h F_y / (2 R)``. With more, the loads are those of a rigid body on equal
    springs (the least-squares loads that balance, each a linear function of the contact's
    position); a contact whose static load would be negative is lifted off.

    :raises ParameterError: when no static loads >= 0 carry the weight (the centre of mass
        outside the wheels and casters: the robot would tip).
    """
    pts = [(0.0, -half_axle), (0.0, half_axle)] + [tuple(c) for c in casters]
    weight = mass * gravity
    b = np.array([weight, weight * d, 0.0])
    on = list(range(len(pts)))
    while True:
        a = np.array([[1.0] * len(on), [pts[i][0] for i in on], [pts[i][1] for i in on]])
        pinv = np.linalg.pinv(a)
        loads = pinv @ b
        if np.max(np.abs(a @ loads - b)) > 1e-9 * weight * (1.0 + abs(d)):
            raise ParameterError('caster_positions', f'traction_limit: the centre of mass '
                                 f'({d:g}, 0) is not carried by the wheels and casters '
                                 f'{pts} (it would tip)')
        low = int(np.argmin(loads))
        if loads[low] >= 0.0:
            break
        on.pop(low)
    static, transfer = [0.0, 0.0], [(0.0, 0.0), (0.0, 0.0)]
    for row, i in enumerate(on):
        if i < 2:
            static[i] = float(loads[row])
            transfer[i] = (float(-com_height * pinv[row, 1]), float(-com_height * pinv[row, 2]))
    return tuple(static), tuple(transfer)


def traction_config_params(config):
    """Return :func:`traction_params` of a :class:`PlantConfig` (one robot, floats)."""
    rob, fr = config.robot, config.friction
    m, inertia, d = rob.mass, rob.inertia, rob.com_offset
    loads, transfer = wheel_loads(m, d, rob.half_axle_length, caster_points(config),
                                  config.com_height)
    return traction_params(m, inertia, d, fr.viscous, fr.coulomb, fr.coulomb_speed,
                           rob.half_axle_length, LATERAL_TAU_STEPS / config.physics_rate_hz,
                           config.floor_friction, loads, transfer)


def tyre_forces(p, v, w, vy, force, torque):
    """
    Return the two tyres' forces ``(f_R asked, f_L asked, f_R, g_R, f_L, g_L)`` [N].

    ``p`` is the tuple of :func:`traction_params`. The net generalised force, after
    friction (input minus disturbance minus ``Fbar(v)``: everything eq. 12 puts into
    ``taubar`` acts through the tyres), asks each wheel for the longitudinal force
    ``Bbar^-1`` gives it, ``f_R = F/2 + N/(2R)``, ``f_L = F/2 - N/(2R)``. A wheel has no
    inertia: its torque balance fixes its ground force along it while ``|f| <= mu N_w``
    (the friction circle's radius); a torque that asks more spins the wheel up (or locks and
    reverses it) without bound, the slip velocity is then all along the wheel, and the tyre
    gives ``mu N_w`` along it and no lateral grip. What the circle leaves,
    ``sqrt((mu N_w)^2 - f^2)``, is the wheel's lateral grip.

    The lateral force is the constraint's: the force that holds the side speed ``v_y`` of
    the axle (both wheels share it) on ``v_y' = -v_y / tau`` (:func:`traction_dynamics`;
    Baumgarte's stabilisation of ``v_y = 0``, ``tau`` = :data:`LATERAL_TAU_STEPS` physics
    steps)::

        F_y = m_eff (d M / I + w v) - (m_eff / tau) v_y,   1 / m_eff = 1 / m + d^2 / I

    shared between the wheels in proportion to their grip. While it is inside the two
    grips ``v_y`` stays 0 and the motion is eq. 12's; beyond, each wheel gives its grip
    against the slide (Coulomb; the ``v_y / tau`` term, a stiff damper, is the regularised
    sign) and the robot skids. The loads ``N_w`` are those the given forces themselves
    transfer (:func:`wheel_loads`, clipped to ``[0, m g]`` and their sum to ``m g``: a
    wheel or caster lifting off is not modelled), solved with the forces by fixed-point
    passes until the circles no longer move (a contraction of rate about ``mu h / x_caster``
    while a tyre skids; at most :data:`LOAD_PASSES`).
    """
    m, inertia, d, bv, bw, cv, cw, sp, big_r, m_eff, damp = p[:11]
    cap_r, cap_l, xr, yr, xl, yl, cap_all = p[11:18]
    a = 0.5 * (force - (bv * v + cv * tanh(v / sp)))
    b = 0.5 * (torque - (bw * w + cw * tanh(w / sp))) / big_r
    ar, al = a + b, a - b
    base = m_eff * w * v - damp * vy
    c_r, c_l = cap_r, cap_l
    f_r = f_l = g_r = g_l = 0.0
    for _ in range(LOAD_PASSES):
        f_r = min(max(ar, -c_r), c_r)
        f_l = min(max(al, -c_l), c_l)
        room_r = sqrt(max(c_r * c_r - f_r * f_r, 0.0))
        room_l = sqrt(max(c_l * c_l - f_l * f_l, 0.0))
        need = base + m_eff * d * big_r * (f_r - f_l) / inertia
        room = room_r + room_l
        if abs(need) <= room:
            share = need / room if room > 0.0 else 0.0
            g_r, g_l = share * room_r, share * room_l
        else:
            g_r, g_l = copysign(room_r, need), copysign(room_l, need)
        fx, fy = f_r + f_l, g_r + g_l
        n_r = min(max(cap_r + xr * fx + yr * fy, 0.0), cap_all)
        n_l = min(max(cap_l + xl * fx + yl * fy, 0.0), cap_all)
        if n_r + n_l > cap_all:
            scale = cap_all / (n_r + n_l)
            n_r, n_l = n_r * scale, n_l * scale
        if abs(n_r - c_r) + abs(n_l - c_l) <= LOAD_TOLERANCE * cap_all:
            break
        c_r, c_l = n_r, n_l
    return ar, al, f_r, g_r, f_l, g_l


def traction_dynamics(tyres):
    """
    Return ``f(p, th, v, w, vy, F, N)``: the robot as a planar rigid body on two tyres.

    ``tyres`` is :func:`tyre_forces` (compiled, in :mod:`.kernels`), ``p`` the tuple of
    :func:`traction_params`. The state is eq. 12's and the lateral speed ``v_y`` of the
    axle midpoint (``base_link``): the body frame at the axle midpoint, C at ``d`` ahead,
    ``I`` about C, the tyre forces ``F_x = f_R + f_L``, ``F_y = g_R + g_L`` and the yaw
    moment ``M = R (f_R - f_L)`` about the axle midpoint (:func:`tyre_forces`). Newton for
    C, whose body-frame velocity is ``(v, v_y + d w)``, and Euler about C::

        v' = F_x / m + w (v_y + d w),   v_y' = F_y / m - d w' - w v,   I w' = M - d F_y
        x_c' = v cos th - (v_y + d w) sin th,   y_c' = v sin th + (v_y + d w) cos th

    With ``v_y = 0`` held (the ideal constraint) ``F_y = m (d w' + v w)`` and the last line
    gives ``(I + m d^2) w' + m d v w = M``: eq. 12, and eq. 4. While the tyres grip,
    :func:`tyre_forces` gives that ``F_y`` (and ``v_y' = -v_y / tau``); beyond ``mu N``
    they skid.
    """
    def f(p, th, v, w, vy, force, torque):
        m, inertia, d = p[0], p[1], p[2]
        _, _, f_r, g_r, f_l, g_l = tyres(p, v, w, vy, force, torque)
        fy = g_r + g_l
        wdot = (p[8] * (f_r - f_l) - d * fy) / inertia
        lat = vy + d * w
        c, s = cos(th), sin(th)
        return (v * c - lat * s, v * s + lat * c, w, (f_r + f_l) / m + w * lat, wdot,
                fy / m - d * wdot - w * v)
    return f


def slip_ratios(tyres, disturbance):
    """
    Return ``ratios(p, x, c, t, F, N)``: the wheels' ``(f_asked - f_given) / |f_asked|``.

    ``tyres`` is :func:`tyre_forces`, ``disturbance`` :func:`disturbance_at` (compiled, in
    :mod:`.kernels`); ``p`` the tuple of :func:`traction_params`, ``x`` the state, ``c`` the
    disturbance of :func:`disturbance_params` evaluated at ``t``, ``(F, N)`` the applied
    wrench. The share of each wheel's longitudinal force that its tyre could not give (0
    where it is not asked for any): :meth:`Plant.slip`.
    """
    def ratios(p, x, c, t, force, torque):
        fd, nd = disturbance(c, t)
        asked_r, asked_l, f_r, _, f_l, _ = tyres(p, x[3], x[4], x[5], force - fd, torque - nd)
        r = (asked_r - f_r) / abs(asked_r) if asked_r != 0.0 else 0.0
        left = (asked_l - f_l) / abs(asked_l) if asked_l != 0.0 else 0.0
        return r, left
    return ratios


def rhs_params(m, inertia_c, d, viscous=(0.0, 0.0), coulomb=(0.0, 0.0), coulomb_speed=0.01):
    """Return the tuple ``p`` of :func:`dynamics` (elements may be per-robot arrays)."""
    return (m, inertia_c, d, viscous[0], viscous[1], coulomb[0], coulomb[1], coulomb_speed)


def traction_params(m, inertia, d, viscous, coulomb, coulomb_speed, half_axle, tau, mu,
                    loads, transfer, gravity=GRAVITY):
    """
    Return the tuple ``p`` of :func:`traction_dynamics` (elements may be per-robot arrays).

    ``(m, I, d, viscous_F, viscous_N, coulomb_F, coulomb_N, coulomb_speed, R, m_eff,
    m_eff / tau, mu N_R, mu N_L, mu dN_R/dF_x, mu dN_R/dF_y, mu dN_L/dF_x, mu dN_L/dF_y,
    mu m g)``: ``I`` about C (not ``I + m d^2``), ``m_eff = 1 / (1/m + d^2/I)`` the mass a
    lateral force at the axle midpoint moves, ``tau`` [s] the time constant of the
    constraint's stabilisation (:func:`tyre_forces`), ``mu`` the floor's friction
    coefficient, ``loads`` and ``transfer`` those of :func:`wheel_loads`: the radii of the
    friction circles and how the tyres' forces move them.
    """
    (n_r, n_l), ((xr, yr), (xl, yl)) = loads, transfer
    m_eff = 1.0 / (1.0 / m + d * d / inertia)
    return (m, inertia, d, viscous[0], viscous[1], coulomb[0], coulomb[1], coulomb_speed,
            half_axle, m_eff, m_eff / tau, mu * n_r, mu * n_l, mu * xr, mu * yr, mu * xl,
            mu * yl, mu * m * gravity)


def plant_rhs(m, inertia_c, d, viscous=(0.0, 0.0), coulomb=(0.0, 0.0), coulomb_speed=0.01,
              velocity_plant=False):
    """
    Return ``f(th, v, w, F, N)``: :func:`dynamics` (or :func:`unicycle`) of one robot.

    Eq. 12's five states (``v_y = 0``, the constraint), for ODE solvers of the
    constrained model.

    >>> f = plant_rhs(50.0, 6.5, 0.1)
    >>> f(0.0, 1.0, 0.0, 50.0, 0.0)
    (1.0, 0.0, 0.0, 1.0, 0.0)
    """
    p = rhs_params(m, inertia_c, d, viscous, coulomb, coulomb_speed)
    rhs = unicycle if velocity_plant else dynamics

    def f(th, v, w, force, torque):
        return rhs(p, th, v, w, 0.0, force, torque)[:5]
    return f


def rk4(f):
    """
    Return ``step(p, xc, yc, th, v, w, vy, u0, u1, u2, h)``: one classical RK4 step of ``f``.

    The one RK4 of the package. ``f(p, th, v, w, vy, input_0, input_1)`` is :func:`dynamics`,
    :func:`unicycle` or :func:`traction_dynamics`' function (it depends on ``th, v, w, vy``
    only); ``u0``, ``u1``, ``u2`` are the input pairs at the start, the middle and the end
    of the step; ``step`` returns the new state. :func:`integrator`'s loop calls it in
    Python (:data:`RK4_DYNAMICS`, :data:`RK4_UNICYCLE`, :data:`RK4_TRACTION`),
    :func:`.kernels.integrate_batch` compiled, with the compiled ``f``. Where ``f`` holds
    ``v_y`` (``v_y' = 0``: eq. 12, the velocity plant) the other five states take exactly
    the steps of a five-state RK4.
    """
    def step(p, xc, yc, th, v, w, vy, u0, u1, u2, h):
        hh = 0.5 * h
        a1, b1, c1, d1, e1, g1 = f(p, th, v, w, vy, u0[0], u0[1])
        a2, b2, c2, d2, e2, g2 = f(p, th + hh * c1, v + hh * d1, w + hh * e1, vy + hh * g1,
                                   u1[0], u1[1])
        a3, b3, c3, d3, e3, g3 = f(p, th + hh * c2, v + hh * d2, w + hh * e2, vy + hh * g2,
                                   u1[0], u1[1])
        a4, b4, c4, d4, e4, g4 = f(p, th + h * c3, v + h * d3, w + h * e3, vy + h * g3,
                                   u2[0], u2[1])
        h6 = h / 6.0
        return (xc + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
                yc + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
                th + h6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4),
                v + h6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4),
                w + h6 * (e1 + 2.0 * e2 + 2.0 * e3 + e4),
                vy + h6 * (g1 + 2.0 * g2 + 2.0 * g3 + g4))
    return step


TRACTION = traction_dynamics(tyre_forces)
SLIP_RATIOS = slip_ratios(tyre_forces, disturbance_at)
RK4_DYNAMICS = rk4(dynamics)
RK4_UNICYCLE = rk4(unicycle)
RK4_TRACTION = rk4(TRACTION)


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
    (:data:`RK4_DYNAMICS`, :data:`RK4_UNICYCLE`, :data:`RK4_TRACTION`), ``inputs(args, t)``
    the input pair at time ``t`` (:func:`net_input`, :func:`held`, :func:`called`).
    ``integrate`` starts from ``x = (x_c, y_c, th, v, w, v_y)`` at ``t_start`` and returns
    the new state; ``p`` is the tuple of :func:`rhs_params` (:func:`traction_params`). With
    ``varies``, the input is evaluated at the start, the middle and the end of each step,
    else once, at ``t_start``, and held. ``noise`` has a row ``(n_F, n_N)`` per step,
    subtracted from the input and held over its step (no rows: no noise). The scalar plant,
    the plant node and the reference cart call it in Python (:data:`INTEGRATE_DYNAMICS`,
    :data:`INTEGRATE_TRACTION`, :data:`INTEGRATE_UNICYCLE`, :data:`INTEGRATE_PROFILE`); the
    batch plant compiles the same function, with the compiled ``step`` and ``inputs``, and
    runs it robot by robot (:mod:`.kernels`).
    """
    def integrate(p, x, t_start, h, n, args, varies, noise):
        hh = 0.5 * h
        u = inputs(args, t_start)
        u0 = u1 = u2 = u
        noisy = len(noise) > 0
        xc, yc, th, v, w, vy = x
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
            xc, yc, th, v, w, vy = step(p, xc, yc, th, v, w, vy, u0, u1, u2, h)
        return xc, yc, th, v, w, vy
    return integrate


INTEGRATE_DYNAMICS = integrator(RK4_DYNAMICS, net_input(disturbance_at))
INTEGRATE_TRACTION = integrator(RK4_TRACTION, net_input(disturbance_at))
INTEGRATE_UNICYCLE = integrator(RK4_UNICYCLE, held)
INTEGRATE_PROFILE = integrator(RK4_UNICYCLE, called)
NO_NOISE = ()


def uniform_noise(rng, bound, n, out=None):
    """
    Return the disturbance noise of the next ``n`` physics steps: ``(n, 2)``, ``|x| <= bound``.

    Uniform draws from the robot's own ``numpy.random.default_rng(disturbance.seed)``, one
    pair per physics step, the stream going on where it was: the one formula of the eq. 12
    plant, the MuJoCo plant and each robot of the batch plant (``out``: into its buffer), so
    that they draw the same numbers. ``-1 + 2 u`` of ``rng.random``'s ``u`` is numpy's own
    ``uniform(-1, 1)``.
    """
    out = np.empty((n, 2)) if out is None else out
    rng.random(out.shape, out=out)
    out *= 2.0
    out -= 1.0
    out *= bound
    return out


def base_link_pose(x_c, y_c, th, d, xp=math):
    """Return the ``base_link`` (axle midpoint) pose from point C: ``C - d (cos, sin)``."""
    return x_c - d * xp.cos(th), y_c - d * xp.sin(th), th


def point_c(x, y, th, d, xp=math):
    """Return point C from the ``base_link`` pose: ``base_link + d (cos, sin)``."""
    return x + d * xp.cos(th), y + d * xp.sin(th), th


def wrap_angle(a):
    """
    Wrap an angle to ``(-pi, pi]``: the one wrapping of the package (floats or numpy arrays).

    >>> wrap_angle(3.0 * math.pi / 2.0) == -math.pi / 2.0
    True
    """
    return math.pi - (math.pi - a) % (2.0 * math.pi)


class Plant:
    """
    RK4 simulator of the robot with the input held between control updates (eq. 12).

    State is of point C internally, ``(x_c, y_c, th, v, w, v_y)``; :meth:`odometry` reports
    the ``base_link`` pose and the body twist ``(v, w)``. ``step(F, N, duration)`` integrates
    over ``duration`` seconds in ``ceil(duration * physics_rate_hz)`` equal RK4 steps.
    Friction and the deterministic disturbance are evaluated at every RK4 stage; noise is
    held over a physics step.

    ``traction_limit`` (mode dynamic) replaces eq. 12 by :func:`traction_dynamics`: each
    wheel gives at most ``floor_friction`` times its static load (:func:`wheel_loads`), and
    beyond that the robot skids, with a lateral speed ``v_y`` of the axle midpoint
    (:meth:`slip`); without it ``v_y`` is 0, eq. 12's constraint.

    The steps are :func:`integrator`'s, the loop the batch plant runs compiled (:mod:`.kernels`).
    """

    def __init__(self, config, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
        self._rng = np.random.default_rng(config.disturbance.seed)
        self._configure(config)
        self.reset(pose, twist, t)

    def _configure(self, config):
        traction = bool(config.traction_limit) and config.mode == 'dynamic'
        tp = traction_config_params(config) if traction else None   # may refuse the robot
        self.config = config
        self._traction, self._tp = traction, tp
        rob, fr, dist = config.robot, config.friction, config.disturbance
        m, d = rob.mass, rob.com_offset
        self._p = rhs_params(m, yaw_inertia(m, rob.inertia, d), d, fr.viscous, fr.coulomb,
                             fr.coulomb_speed)
        self._c, self._varies = dist.params(), dist.varies
        self._bound = np.array(dist.noise_bound, dtype=float)

    def check_config(self, config):
        """
        Raise :class:`ParameterError` if ``config`` changes a start-up field.

        Or if its traction limit has no wheel loads (:func:`wheel_loads`: the centre of
        mass outside the wheels and casters).
        """
        for name, old, new in (('mode', self.config.mode, config.mode),
                               ('engine', self.config.engine, config.engine),
                               ('disturbance.seed', self.config.disturbance.seed,
                                config.disturbance.seed)):
            if new != old:
                raise ParameterError(name, f'fixed when the plant is made ({old!r}, '
                                           f'not {new!r})')
        if config.traction_limit and config.mode == 'dynamic':
            traction_config_params(config)

    def set_config(self, config):
        """
        Change the robot, friction, disturbance or rates, keeping the motion and the noise.

        The ``base_link`` pose and the twist (a new ``com_offset`` moves point C, not the
        axle), the time, the applied wrench and the noise generator's stream go on as they
        were: a change never re-seeds or restarts the plant. The lateral speed goes on
        under a traction limit; without one it is 0 (the constraint holds again). ``mode``,
        ``engine`` and ``disturbance.seed`` are the start-up ones: a different value is
        refused (:meth:`check_config`, a ``ValueError``).
        """
        self.check_config(config)
        d_old, d_new = self.config.robot.com_offset, config.robot.com_offset
        self._configure(config)
        xc, yc, th, v, w, vy = self.state
        if not self._traction:
            vy = 0.0
        if d_new != d_old:
            x, y, _ = base_link_pose(xc, yc, th, d_old)
            xc, yc, th = point_c(x, y, th, d_new)
        self.state = (xc, yc, th, v, w, vy)

    def reset(self, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
        """Place the ``base_link`` at ``pose = (x, y, yaw)`` moving at ``twist = (v, w)``."""
        d = self.config.robot.com_offset
        xc, yc, th = point_c(float(pose[0]), float(pose[1]), float(pose[2]), d)
        self.state = (xc, yc, th, float(twist[0]), float(twist[1]), 0.0)
        self.t = float(t)
        self.applied = (0.0, 0.0)
        self.wheel_angle = (0.0, 0.0)

    def odometry(self):
        """Return ``(x, y, yaw, v, w)`` of ``base_link`` (yaw wrapped to (-pi, pi])."""
        xc, yc, th, v, w, _ = self.state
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
            xc, yc, th, _, _, _ = INTEGRATE_UNICYCLE(self._p, self.state, self.t, h, n, u,
                                                     False, NO_NOISE)
            self.state = (xc, yc, th) + u + (0.0,)
            self.applied = (0.0, 0.0)
            self.t += duration
            self._turn_wheels(v0, w0, duration)
            return self.odometry()
        force, torque = saturate_wrench(float(command[0]), float(command[1]), rob.wheel_radius,
                                        rob.half_axle_length, cfg.wheel_torque_limit)
        self.applied = (force, torque)
        noise = NO_NOISE
        if cfg.disturbance.has_noise:
            noise = uniform_noise(self._rng, self._bound, n).tolist()
        if self._traction:
            self.state = INTEGRATE_TRACTION(self._tp, self.state, self.t, h, n,
                                            (force, torque, self._c), self._varies, noise)
        else:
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
        :attr:`applied` (``Bbar^-1``: after the wheel torque limit). Under the traction
        limit too: massless wheels turn at the forward speed of their centres (a skid
        sideways, which the wheels do not see, is :meth:`slip`'s lateral speed; the force a
        tyre could not give, its slip ratio).
        """
        rob = self.config.robot
        r, big_r = rob.wheel_radius, rob.half_axle_length
        return (self.wheel_angle, wheel_speeds(self.state[3], self.state[4], r, big_r),
                wheel_torques(self.applied[0], self.applied[1], r, big_r))

    def slip(self):
        """
        Return ``(lateral, (ratio_right, ratio_left))``: how far the wheels are from rolling.

        Eq. 12's wheels roll: all 0. Under the traction limit ``lateral`` [m/s] is the side
        speed ``v_y`` of the axle midpoint (as the MuJoCo plant's), and a wheel's ratio is
        ``(f_asked - f_given) / |f_asked|`` of its longitudinal force (:func:`tyre_forces`)
        at the state now, under the applied wrench and the deterministic disturbance at
        ``t``: 0 while the tyre grips, towards +1 (-1) as it gives less of a forward
        (backward) drive than asked. Massless wheels have no spin of their own, so this is
        the share of the force that was not transmitted, not the kinematic ratio ``(omega r -
        u) / u`` of the MuJoCo plant (whose sign it has: + spinning, - locked).
        """
        if not self._traction:
            return 0.0, (0.0, 0.0)
        return self.state[5], SLIP_RATIOS(self._tp, self.state, self._c, self.t, *self.applied)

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
