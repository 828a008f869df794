# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Kinematic tracking law: the velocity command ``v_c`` (paper eqs. 8-9) and its derivative.

Both poses are of ``base_link`` (the axle midpoint), which moves as a unicycle; the
reference cart is a unicycle too.

The functions take plain floats (``xp=math``, the default) or numpy arrays (``xp=numpy``):
the vectorised batch simulator calls the very same equations for N robots at once.
"""

from dataclasses import dataclass
import math

from .model import wrap_angle
from .spec import spec_dataclass

_K = 'kinematic_commander'


@spec_dataclass(_K, ('max_velocity', 'min_velocity'), prefix='linear.x.')
class _Speed:
    """``linear.x.max_velocity``, ``linear.x.min_velocity``: eq. 9's ``V_max``."""


@spec_dataclass(_K, ('max_velocity', 'min_velocity'), prefix='angular.z.')
class _YawRate:
    """``angular.z.max_velocity``, ``angular.z.min_velocity``: eq. 9's ``W_max``."""


@spec_dataclass(_K, ('k1', 'k2', 'k3', 'kinematic_law'))
class KinematicGains:
    """
    Gains and limits of eqs. 8-9; the gains' defaults are the paper's values.

    The saturation ``|v_c| <= V_max``, ``|w_c| <= W_max`` takes the envelope's velocity limits
    (``linear.x.max_velocity``, ``angular.z.max_velocity``, and their ``min_velocity``, NaN:
    the negated maximum), whose defaults are not the paper's 10 m/s and 5 rad/s: those are
    more than a robot's tyres can follow (docs/theory.md, "The command envelope").
    """

    speed: _Speed = _Speed()
    yaw_rate: _YawRate = _YawRate()

    @classmethod
    def with_limits(cls, v_max, w_max, **gains):
        """Return gains (the paper's unless given) limited to ``|v_c| <= v_max``, ``w_max``."""
        return cls(speed=_Speed(max_velocity=v_max), yaw_rate=_YawRate(max_velocity=w_max),
                   **gains)

    @classmethod
    def from_parameters(cls, values):
        """Build the gains from ``kinematic_commander`` parameter values."""
        return cls.from_values(values, speed=_Speed.from_values(values),
                               yaw_rate=_YawRate.from_values(values))

    @property
    def v_max(self):
        """Return ``V_max`` of eq. 9 [m/s]."""
        return self.speed.max_velocity

    @property
    def w_max(self):
        """Return ``W_max`` of eq. 9 [rad/s]."""
        return self.yaw_rate.max_velocity

    @property
    def v_min(self):
        """Return the most negative ``v_c`` [m/s] (``-V_max`` unless set)."""
        lo = self.speed.min_velocity
        return -self.speed.max_velocity if math.isnan(lo) else lo

    @property
    def w_min(self):
        """Return the most negative ``w_c`` [rad/s] (``-W_max`` unless set)."""
        lo = self.yaw_rate.min_velocity
        return -self.yaw_rate.max_velocity if math.isnan(lo) else lo


def tracking_error(pose, ref_pose, xp=math):
    """
    Return the robot-frame error ``(e1, e2, e3)`` of ``ref_pose`` relative to ``pose`` (eq. 8).

    ``e1 = cos th dx + sin th dy``, ``e2 = -sin th dx + cos th dy``, ``e3 = wrap(th_r - th)``.

    >>> tracking_error((0.0, 0.0, 0.0), (1.0, 2.0, 0.5))
    (1.0, 2.0, 0.5)
    """
    x, y, th = pose
    xr, yr, thr = ref_pose
    c, s = xp.cos(th), xp.sin(th)
    dx, dy = xr - x, yr - y
    e3 = wrap_angle(thr - th)
    return c * dx + s * dy, -s * dx + c * dy, e3


def error_rates(e, v, w, v_r, w_r, xp=math):
    """Return ``(e1', e2', e3')``: ``(w e2 - v + v_r cos e3, -w e1 + v_r sin e3, w_r - w)``."""
    e1, e2, e3 = e
    return (w * e2 - v + v_r * xp.cos(e3), -w * e1 + v_r * xp.sin(e3), w_r - w)


def _clip(x, lo, hi, xp=math):
    if xp is not math:
        return xp.clip(x, lo, hi), (x > hi) | (x < lo)
    if x > hi:
        return hi, True
    if x < lo:
        return lo, True
    return x, False


def _damping_speed(v_r, gains):
    """Return the speed of eq. 9's ``k3`` term: ``|v_r|`` (reversible) or ``v_r`` (printed)."""
    return abs(v_r) if gains.kinematic_law == 'reversible' else v_r


def velocity_command(e, v_r, w_r, gains, xp=math):
    """
    Return the saturated command ``(v_c, w_c)`` of eq. 9 and the saturation flags.

    ``v_c = v_r cos e3 + k1 e1``, ``w_c = w_r + k2 v_r e2 + k3 |v_r| sin e3``, then
    ``v_min <= v_c <= v_max``, ``w_min <= w_c <= w_max``. With ``xp=numpy`` the flags are
    boolean arrays.

    ``|v_r|`` in the ``k3`` term is a deviation from the printed eq. 9 (``k3 v_r sin e3``,
    ``kinematic_law='printed'``): linearised, the lateral error obeys
    ``e2'' + k3 v_r e2' + k2 v_r^2 e2 = 0``, whose damping changes sign with ``v_r``, so a
    reference driven backwards is unstable with the printed law; with ``|v_r|`` the damping is
    ``k3 |v_r|`` for either sign (``v_c`` needs no change: ``e1' = -k1 e1 + w e2`` either way).
    At ``v_r = 0`` (turning in place) the lateral error is not controllable by this law.
    """
    e1, e2, e3 = e
    vc = v_r * xp.cos(e3) + gains.k1 * e1
    wc = w_r + gains.k2 * v_r * e2 + gains.k3 * _damping_speed(v_r, gains) * xp.sin(e3)
    vc, sat_v = _clip(vc, gains.v_min, gains.v_max, xp)
    wc, sat_w = _clip(wc, gains.w_min, gains.w_max, xp)
    return (vc, wc), (sat_v, sat_w)


def command_derivative(e, v, w, v_r, w_r, vdot_r, wdot_r, gains, saturated=(False, False),
                       xp=math):
    """
    Return ``(vdot_c, wdot_c)``, the analytic time derivative of eq. 9.

    Uses the error dynamics with the robot's measured ``(v, w)`` and the reference
    accelerations ``(vdot_r, wdot_r)``; a saturated component has zero derivative
    (``xp=numpy``: ``saturated`` holds boolean arrays, applied with ``xp.where``).
    """
    e1, e2, e3 = e
    de1, de2, de3 = error_rates(e, v, w, v_r, w_r, xp)
    c3, s3 = xp.cos(e3), xp.sin(e3)
    # d|v_r|/dt = sign(v_r) vdot_r (the reversible law's k3 term)
    v3 = _damping_speed(v_r, gains)
    vdot3 = vdot_r if gains.kinematic_law == 'printed' else \
        (vdot_r if v_r > 0 else -vdot_r if v_r < 0 else 0.0)
    dvc = vdot_r * c3 - v_r * s3 * de3 + gains.k1 * de1
    dwc = (wdot_r + gains.k2 * (vdot_r * e2 + v_r * de2)
           + gains.k3 * (vdot3 * s3 + v3 * c3 * de3))
    if xp is math:
        return (0.0 if saturated[0] else dvc), (0.0 if saturated[1] else dwc)
    return xp.where(saturated[0], 0.0, dvc), xp.where(saturated[1], 0.0, dwc)


@dataclass(frozen=True)
class CommanderOutput:
    """What the commander computes at one sample."""

    e: tuple
    v_c: tuple
    vdot_c: tuple
    saturated: tuple


def commander_step(pose, twist, ref_pose, ref_twist, ref_accel, gains, xp=math):
    """
    Compute eqs. 8-9 and ``vdot_c`` for one sample.

    ``pose = (x, y, th)`` and ``twist = (v, w)`` of the robot, ``ref_pose``, ``ref_twist =
    (v_r, w_r)``, ``ref_accel = (vdot_r, wdot_r)`` of the reference cart. With ``xp=numpy``
    the robot's values may be arrays (one per robot) and the reference shared.
    """
    e = tracking_error(pose, ref_pose, xp)
    v_r, w_r = ref_twist
    v_c, sat = velocity_command(e, v_r, w_r, gains, xp)
    vdot_c = command_derivative(e, twist[0], twist[1], v_r, w_r, ref_accel[0], ref_accel[1],
                                gains, sat, xp)
    return CommanderOutput(e=e, v_c=v_c, vdot_c=vdot_c, saturated=sat)
