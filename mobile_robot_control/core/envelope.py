# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The command envelope: what a robot's tyres and motors can follow (not in the paper).

The paper's ``V_max = 10 m/s``, ``W_max = 5 rad/s`` and its instantaneous ``v_c`` let a
start-up transient ask more of the tyres than friction gives: on a robot whose wheels can
slip (a physics engine, a real floor) the base skids, and the robust term, fed by the error
that skid makes, keeps the wheels saturated (docs/theory.md, "The command envelope"). The
envelope limits the velocity command ``v_c = (v_c, w_c)`` before the dynamic controller
follows it, per axis as ros2_controllers' ``diff_drive_controller`` speed limiter does, and
under its parameter names (``linear.x.*``, ``angular.z.*``): each sample, the velocity is
clamped, then its change over the period by the jerk limit, then by the acceleration (or
deceleration) limit, then the velocity again. One coupling that the speed limiter lacks: the
lateral acceleration ``|v w|`` of a turn is bounded too (the tyres' side force).

``vdot_c``, which eq. 17 feeds forward (``Mbar_o vdot_c``) and eq. 19's regressor reads
(``psi_3``), must be the derivative of the command actually sent: where the envelope passes
the command unchanged, the commander's analytic derivative is kept (capped to the
acceleration limits); where it changed it, the derivative is the envelope's own rate over the
period. A command that comes without an acceleration (a nav2 controller's ``cmd_vel``) gets the
low-pass filtered rate of the limited command (:class:`Envelope`, ``rate_filter_hz``).

Limits left ``NaN`` are derived from the robot: the friction coefficient ``mu`` of its tyres
bounds the acceleration along the heading, ``mu g``, and across it, ``|v w| <= mu g``, and the
wheels' traction ``mu m g / 2`` each bounds the yaw acceleration ``R mu m g / (I + m d^2)``;
the motors' ``wheel_torque_limit`` bounds both through ``Bbar``. The derived limit is
``margin`` (``envelope_margin``) times the smaller of traction and motors: with a margin of
0.5 the longitudinal and lateral demands together stay inside the friction circle
(``0.5 sqrt(2) < 1``). ``inf`` disables a limit.

The functions take plain floats (``xp=math``) or numpy arrays (``xp=numpy``, the batch).
"""

from dataclasses import dataclass, replace
import math

from .model import yaw_inertia
from .spec import spec_dataclass

G = 9.80665   # standard gravity [m/s^2]
_C = 'dynamic_controller'
AXES = ('linear.x.', 'angular.z.')


@spec_dataclass(_C, ('max_velocity', 'min_velocity', 'max_acceleration', 'max_deceleration',
                     'max_jerk'), prefix='linear.x.')
class LinearLimits:
    """Limits of the forward speed command ``v_c`` (``linear.x.*``); NaN: derived."""


@spec_dataclass(_C, ('max_velocity', 'min_velocity', 'max_acceleration', 'max_deceleration',
                     'max_jerk'), prefix='angular.z.')
class AngularLimits:
    """Limits of the yaw rate command ``w_c`` (``angular.z.*``); NaN: derived."""


@spec_dataclass(_C, ('friction_coefficient', 'envelope_margin', 'max_lateral_acceleration',
                     'rate_filter_hz'))
class EnvelopeConfig:
    """The envelope's parameters: per-axis limits, the tyres' friction, the margin."""

    linear: LinearLimits = LinearLimits()
    angular: AngularLimits = AngularLimits()


@dataclass(frozen=True)
class Limits:
    """
    The envelope's resolved limits (every one a number; ``inf``: none), for :func:`limit_axis`.

    ``v_min <= 0 <= v_max``; ``accel``, ``decel`` and ``jerk`` > 0.
    """

    v_max: float
    v_min: float
    accel: float
    decel: float
    jerk: float


def _given(x):
    return not math.isnan(x)


def resolve(cfg, nominal, wheel_torque_limit, xp=math):
    """
    Return ``(linear, angular, lateral)``: the :class:`Limits` of both axes and ``|v w|``'s.

    NaN limits are derived from ``nominal`` (the controller's ``m_o, I_o, d_o, r_o, R_o``:
    per-robot arrays with ``xp=numpy``, the oracle of a batch),
    ``cfg.friction_coefficient`` and ``wheel_torque_limit`` (0: no motor limit), times
    ``cfg.envelope_margin`` (module docstring). A deceleration left NaN is the acceleration's;
    a ``min_velocity`` left NaN is ``-max_velocity``; a jerk left NaN is no limit.

    >>> from mobile_robot_control.core.dynamic import NominalParams
    >>> lin, ang, lat = resolve(EnvelopeConfig(), NominalParams(), 0.0)
    >>> round(lin.accel, 3), round(lat, 3)
    (2.452, 2.452)
    """
    mu, margin = cfg.friction_coefficient, cfg.envelope_margin
    m, d, r, half = nominal.mass, nominal.com_offset, nominal.wheel_radius, \
        nominal.half_axle_length
    mi = yaw_inertia(m, nominal.inertia, d)
    accel = mu * G
    yaw_accel = half * mu * m * G / mi
    if wheel_torque_limit > 0.0:
        # a wheel's torque is the sum of the two axes' shares (tau = r F / 2 +- r N / (2 R)):
        # each axis may ask half of the motor, so that both at once still fit
        smaller = min if xp is math else xp.minimum
        accel = smaller(accel, wheel_torque_limit / (r * m))
        yaw_accel = smaller(yaw_accel, half * wheel_torque_limit / (r * mi))
    out = []
    for lim, derived in ((cfg.linear, margin * accel), (cfg.angular, margin * yaw_accel)):
        a = lim.max_acceleration if _given(lim.max_acceleration) else derived
        dec = abs(lim.max_deceleration) if _given(lim.max_deceleration) else a
        v_min = lim.min_velocity if _given(lim.min_velocity) else -lim.max_velocity
        jerk = lim.max_jerk if _given(lim.max_jerk) else math.inf
        out.append(Limits(lim.max_velocity, min(v_min, 0.0), a, dec, jerk))
    lateral = cfg.max_lateral_acceleration if _given(cfg.max_lateral_acceleration) \
        else margin * mu * G
    return out[0], out[1], lateral


def _clamp(x, lo, hi, xp):
    if xp is math:
        return min(max(x, lo), hi)
    return xp.clip(x, lo, hi)


def limit_axis(v, v0, v1, dt, lim, xp=math):
    """
    Return the command ``v`` limited by ``lim`` given the two sent before, ``v0`` and ``v1``.

    As diff_drive_controller's speed limiter: the velocity to ``[v_min, v_max]``; then the
    change of the change, ``(v - v0) - (v0 - v1)``, to ``jerk dt^2``; then the change
    ``v - v0`` to ``accel dt`` while ``|v|`` grows (``v0 (v - v0) >= 0``) and to ``decel dt``
    while it shrinks; then the velocity again (a limit that always holds).

    >>> limit_axis(1.0, 0.0, 0.0, 0.01, Limits(2.0, -2.0, 1.0, 3.0, math.inf))
    0.01
    """
    target = _clamp(v, lim.v_min, lim.v_max, xp)
    change = target - v0
    j = lim.jerk * dt * dt
    dv = _clamp(change, v0 - v1 - j, v0 - v1 + j, xp)
    growing = v0 * dv >= 0.0
    if xp is math:
        a = (lim.accel if growing else lim.decel) * dt
    else:
        a = xp.where(growing, lim.accel, lim.decel) * dt
    dv = _clamp(dv, -a, a, xp)
    # a command the rate limits pass is sent as it came (v0 + (v - v0) may differ in its last
    # bit): without an active limit the loop is the paper's to the last bit
    if xp is math:
        return target if dv == change else _clamp(v0 + dv, lim.v_min, lim.v_max, xp)
    return xp.where(dv == change, target, _clamp(v0 + dv, lim.v_min, lim.v_max, xp))


def limit_lateral(v, w, lateral, xp=math):
    """Return ``w`` clamped so that ``|v w| <= lateral`` (the turn's side acceleration)."""
    if xp is math:
        if lateral == math.inf or v == 0.0:
            return w
        cap = lateral / abs(v)
        return min(max(w, -cap), cap)
    cap = lateral / xp.maximum(abs(v), 1e-300)
    return xp.clip(w, -cap, cap)


class Envelope:
    """
    The envelope with its state: the last two commands sent and the filtered rate.

    ``limit(v_c, vdot_c, twist, dt)`` returns ``(u, udot, limited)``: the command to follow,
    its derivative (the module docstring) and whether the envelope changed it (per axis).
    ``vdot_c=None`` (a command without acceleration): ``udot`` is the filtered rate of ``u``.
    The first command starts from the measured ``twist`` (the robot's velocity then).
    """

    def __init__(self, cfg, nominal, wheel_torque_limit, xp=math):
        self.xp = xp
        self.configure(cfg, nominal, wheel_torque_limit)
        self.reset()

    def configure(self, cfg, nominal, wheel_torque_limit):
        """Resolve the limits again (a parameter changed); the state goes on."""
        self.cfg = cfg
        self.linear, self.angular, self.lateral = resolve(cfg, nominal, wheel_torque_limit,
                                                          self.xp)

    def reset(self):
        """Forget the commands sent: the next one starts from the measured velocity."""
        self._sent = None
        self._rate = (0.0, 0.0)

    def limit(self, v_c, vdot_c, twist, dt):
        """Limit one command; see the class docstring."""
        xp = self.xp
        if self._sent is None:
            start = (twist[0] + 0.0 * v_c[0], twist[1] + 0.0 * v_c[1])
            self._sent = (start, start)
        (v0, w0), (v1, w1) = self._sent
        v = limit_axis(v_c[0], v0, v1, dt, self.linear, xp)
        w = limit_axis(limit_lateral(v, v_c[1], self.lateral, xp), w0, w1, dt, self.angular,
                       xp)
        limited = (v != v_c[0], w != v_c[1])
        rate = ((v - v0) / dt, (w - w0) / dt)
        if vdot_c is None:
            alpha = 1.0 - math.exp(-2.0 * math.pi * self.cfg.rate_filter_hz * dt)
            udot = tuple(f + alpha * (r - f) for f, r in zip(self._rate, rate))
        else:
            udot = []
            for i, lim in enumerate((self.linear, self.angular)):
                cap = max(lim.accel, lim.decel) if xp is math else \
                    xp.maximum(lim.accel, lim.decel)
                a = _clamp(vdot_c[i], -cap, cap, xp)
                udot.append(xp.where(limited[i], rate[i], a) if xp is not math else
                            (rate[i] if limited[i] else a))
            udot = tuple(udot)
        self._rate = udot
        self._sent = ((v, w), (v0, w0))
        return (v, w), udot, limited


def unlimited(cfg):
    """Return ``cfg`` with every limit off (``inf``): the paper's loop without an envelope."""
    inf = math.inf
    off = dict(max_velocity=inf, min_velocity=-inf, max_acceleration=inf,
               max_deceleration=inf, max_jerk=inf)
    return replace(cfg, linear=replace(cfg.linear, **off),
                   angular=replace(cfg.angular, **off), max_lateral_acceleration=inf)
