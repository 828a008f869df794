# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The robot as ros2_control sees it: wheel joints, wheel efforts and wheel odometry.

A ros2_control robot (real, or simulated by gz_ros2_control) offers its wheels as joints with
an effort command interface, commanded by ``effort_controllers/JointGroupEffortController``
(one number per joint, in the order of that controller's ``joints``), and reports them
through ``joint_state_broadcaster`` (name, position, velocity, effort per joint, in any
order). Here:

* :func:`joint_permutation` checks the command's joint order against the right and left
  wheel joints; :func:`efforts_in_order` and :func:`wheel_torques_from_efforts` map wheel
  torques ``tau = Bbar^-1 taubar`` (eq. 12) to the command's order and back;
* :func:`body_twist` inverts :func:`~.model.wheel_speeds` (the diff-drive kinematics);
* :func:`arc_step` and :class:`WheelOdometry` integrate the ``base_link`` pose from wheel
  speeds or wheel angles, as ``diff_drive_controller``'s odometry does (exact arc).
"""

import math

from .errors import ParameterError
from .model import wrap_angle


def joint_permutation(wheel_joints, command_joints, name='effort_joints'):
    """
    Return, for each joint of ``command_joints``, 0 if it is the right wheel and 1 if left.

    ``wheel_joints`` is ``(right, left)``: the names of the two wheel joints;
    ``command_joints`` the joint order of the effort command (a JointGroupEffortController's
    ``joints``). It must name each wheel joint exactly once.

    :raises ParameterError: (for parameter ``name``) when it does not.

    >>> joint_permutation(('r', 'l'), ['l', 'r'])
    (1, 0)
    """
    right, left = wheel_joints
    if right == left:
        raise ParameterError('right_wheel_names', f'the left wheel is joint {right!r} too')
    if sorted(command_joints) != sorted((right, left)):
        raise ParameterError(name, f'must name {right!r} and {left!r} once each, in the order '
                                   f'of the effort controller; got {list(command_joints)}')
    return tuple(0 if j == right else 1 for j in command_joints)


def efforts_in_order(tau_right, tau_left, permutation):
    """
    Return the wheel torques as the effort command's data: a list in the command's order.

    ``permutation`` is what :func:`joint_permutation` returns.

    >>> efforts_in_order(1.0, 2.0, (1, 0))
    [2.0, 1.0]
    """
    tau = (float(tau_right), float(tau_left))
    return [tau[i] for i in permutation]


def wheel_torques_from_efforts(data, permutation):
    """
    Return ``(tau_right, tau_left)`` from an effort command's data in the command's order.

    The inverse of :func:`efforts_in_order`; ``len(data)`` must be ``len(permutation)``.
    """
    tau = [0.0, 0.0]
    for value, i in zip(data, permutation):
        tau[i] = float(value)
    return tau[0], tau[1]


def body_twist(omega_right, omega_left, r, half_axle):
    """
    Return ``(v, w)`` of ``base_link`` from the wheel speeds [rad/s] (inverse of wheel_speeds).

    ``v = r (omega_R + omega_L) / 2``, ``w = r (omega_R - omega_L) / (2 R)``.

    >>> body_twist(10.0, 10.0, 0.1, 0.25)
    (1.0, 0.0)
    """
    return (0.5 * r * (omega_right + omega_left),
            0.5 * r * (omega_right - omega_left) / half_axle)


def arc_step(x, y, th, ds, dth):
    """
    Advance the pose ``(x, y, th)`` along a circular arc of length ``ds`` turning ``dth``.

    Exact for a constant ``(v, w)`` over the step (``ds = v dt``, ``dth = w dt``): the chord
    has length ``ds sin(dth/2) / (dth/2)`` in the direction ``th + dth/2``, which is also
    well defined for a straight step (``dth = 0``). ``base_link`` sits on the wheel axle,
    so it moves as a unicycle: ``x' = v cos th, y' = v sin th, th' = w`` (eq. 4 with
    ``d = 0``).

    >>> [round(c, 12) for c in arc_step(0.0, 0.0, 0.0, math.pi / 2, math.pi / 2)]
    [1.0, 1.0, 1.570796326795]
    """
    h = 0.5 * dth
    chord = ds * (math.sin(h) / h if abs(h) > 1e-8 else 1.0 - h * h / 6.0)
    a = th + h
    return (x + chord * math.cos(a), y + chord * math.sin(a), th + dth)


class WheelOdometry:
    """
    Dead reckoning of ``base_link`` from wheel joint samples, as diff_drive_controller's.

    Each :meth:`update` takes a sample at time ``t_ns`` (integer nanoseconds): the wheel
    speeds ``(omega_R, omega_L)`` [rad/s] and, with ``position_feedback``, the wheel angles
    [rad]. Between two samples the robot is taken to follow one arc (:func:`arc_step`):
    from the change of the wheel angles (``position_feedback``), or from the mean of the
    two samples' speeds (the trapezoid rule: second order, where diff_drive_controller's
    velocity feedback holds the newest speed, first order). The twist is the newest
    sample's (:func:`body_twist`). A repeated stamp changes nothing (a lockstep plant may
    re-send its state); an older stamp is refused.

    ``pose0 = (x, y, yaw)`` is where odometry starts (``odom`` is where the robot started).
    """

    def __init__(self, wheel_radius, half_axle_length, pose0=(0.0, 0.0, 0.0),
                 position_feedback=False):
        self.r = float(wheel_radius)
        self.half_axle = float(half_axle_length)
        self.position_feedback = bool(position_feedback)
        self.reset(pose0)

    def reset(self, pose0=(0.0, 0.0, 0.0)):
        """Start again from ``pose0`` with no sample."""
        self.x, self.y, self.th = (float(p) for p in pose0)
        self.t_ns = None
        self.speeds = None
        self.angles = None
        self.samples = 0

    @property
    def pose(self):
        """Return ``(x, y, yaw)``, yaw wrapped to ``(-pi, pi]``."""
        return self.x, self.y, wrap_angle(self.th)

    @property
    def twist(self):
        """Return ``(v, w)`` of the newest sample (zero before the first)."""
        if self.speeds is None:
            return 0.0, 0.0
        return body_twist(self.speeds[0], self.speeds[1], self.r, self.half_axle)

    def update(self, t_ns, speeds, angles=None):
        """
        Take the sample at ``t_ns``; return whether it moved the odometry on.

        :raises ValueError: for a stamp older than the last one, or ``position_feedback``
            without ``angles``. (With ``position_feedback`` switched on after a sample
            without angles, the next step uses the speeds.)
        """
        if self.position_feedback and angles is None:
            raise ValueError('position_feedback needs the wheel angles')
        if self.t_ns is not None:
            if t_ns == self.t_ns:
                return False
            if t_ns < self.t_ns:
                raise ValueError(f'sample at {t_ns} ns is older than the last ({self.t_ns} ns)')
            r, half_axle = self.r, self.half_axle
            if self.position_feedback and self.angles is not None:
                d_right = r * (angles[0] - self.angles[0])
                d_left = r * (angles[1] - self.angles[1])
            else:
                dt = (t_ns - self.t_ns) * 1e-9
                d_right = 0.5 * r * (speeds[0] + self.speeds[0]) * dt
                d_left = 0.5 * r * (speeds[1] + self.speeds[1]) * dt
            ds = 0.5 * (d_right + d_left)
            dth = 0.5 * (d_right - d_left) / half_axle
            self.x, self.y, self.th = arc_step(self.x, self.y, self.th, ds, dth)
        self.t_ns = int(t_ns)
        self.speeds = (float(speeds[0]), float(speeds[1]))
        self.angles = None if angles is None else (float(angles[0]), float(angles[1]))
        self.samples += 1
        return True
