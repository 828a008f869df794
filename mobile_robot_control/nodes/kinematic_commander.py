# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
kinematic_commander: the velocity command ``v_c`` of paper eqs. 8-9 and its derivative.

Subscribes ``reference`` (any publisher: nav_msgs/Odometry), ``reference/accel`` and
``odom``; publishes ``cmd_vel`` (TwistStamped ``v_c``), ``cmd_accel`` (AccelStamped
``vdot_c``) and ``tracking_error`` (geometry_msgs/Vector3Stamped: ``x = e1`` [m],
``y = e2`` [m], ``z = e3`` [rad], the reference relative to the robot in ``base_link``).

Lockstep: computes once ``reference`` and ``odom`` of the same stamp have arrived (and
``reference/accel`` too when ``reference_accel_required``), stamping outputs with it.
Realtime: computes on each ``odom`` with the newest reference. Its watchdog
(``reference_timeout``): with ``reference`` older than that, each ``odom`` gets a zero
``v_c``; with ``odom`` older than that (the plant or its link gone), a zero ``v_c`` goes out
20 times a second, stamped now. One warning when it fires, WARN on ``/diagnostics`` until
the inputs are back.
"""

import sys

from geometry_msgs.msg import AccelStamped, TwistStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType

from ..bag.cdr import odometry_from_cdr, vectors_from_cdr, VectorsWriter, Writers
from .conversions import finite, set_stamp
from .diagnostics import merge_status
from .executor import run
from .inputs import MAX_ACCEL, StampSync, view_groups
from .loop_node import LoopNode, timing
from .parameters import ParamBinding
from .qos import input_qos, LOOP_QOS
from .watchdog import Watchdog
from ..core import params as P
from ..core.kinematic import commander_step


class KinematicCommanderNode(LoopNode):
    """Thin adapter over :func:`mobile_robot_control.core.kinematic.commander_step`."""

    def __init__(self, name='kinematic_commander', **kwargs):
        super().__init__(name, **kwargs)
        self.params = ParamBinding(self, 'kinematic_commander', P.COMMANDER,
                                   builder=P.commander_gains, apply=self._apply)
        self.gains = P.commander_gains(self.params.values)
        self.lockstep = self.params.values['time_mode'] == 'lockstep'
        required = ['reference', 'odom']
        optional = []
        (required if self.params.values['reference_accel_required'] else optional) \
            .append('accel')
        self.sync = StampSync(required, optional)
        self.pub_cmd = self.create_publisher(TwistStamped, 'cmd_vel', LOOP_QOS)
        self.pub_accel = self.create_publisher(AccelStamped, 'cmd_accel', LOOP_QOS)
        self.pub_err = self.create_publisher(Vector3Stamped, 'tracking_error', LOOP_QOS)
        # cmd_vel and cmd_accel: CDR bytes from one template of the frame (same layout);
        # tracking_error (while subscribed): a kept message
        self._writers = Writers(VectorsWriter)
        self._err = Vector3Stamped()
        inputs = input_qos(self.lockstep)
        # raw: the numbers read from the CDR bytes, no message objects (bag/cdr.py)
        self.create_subscription(Odometry, 'reference', self._on_reference, inputs, raw=True)
        self.create_subscription(AccelStamped, 'reference/accel', self._on_accel, inputs,
                                 raw=True)
        self.create_subscription(Odometry, 'odom', self._on_odom, inputs, raw=True)
        self.latest = {}
        self.computed = 0
        self.watchdog = Watchdog(self.get_logger(), 'reference and odom')
        self.diagnostics.status = self._status
        if not self.lockstep:
            self.create_timer(0.05, self._check_watchdog,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.announce(timing(self.params.values), self._describe(self.params.values))

    def _describe(self, values):
        g = self.gains
        text = (f'eq. 9 ({g.kinematic_law} law): k1 = {g.k1:g}, k2 = {g.k2:g}, k3 = {g.k3:g}, '
                f'|v_c| <= {g.v_max:g} m/s, |w_c| <= {g.w_max:g} rad/s')
        if self.lockstep:
            return text + ('; waits for reference/accel' if values['reference_accel_required']
                           else '; reference/accel optional')
        timeout = values['reference_timeout']
        return text + (f'; input timeout {timeout:g} s' if timeout > 0.0
                       else '; no input timeout')

    def _status(self):
        st = {'commands': self.computed}
        if not self.lockstep:
            merge_status(st, self.watchdog.status())
        return st

    def _apply(self, values):
        self.gains = P.commander_gains(values)

    def _accept(self, topic, stamp, frame_id, groups, frames):
        """Input rules of :meth:`.inputs.DropCounter.accept`; lockstep repeats of a stamp pass."""
        return self.drops.accept_stamped(topic, stamp, frame_id, groups, frames,
                                         realtime=not self.lockstep)

    def _on_reference(self, data):
        view = self.read_cdr('reference', odometry_from_cdr, data)
        if view is None or not self._accept('reference', view.stamp_ns, view.frame_id,
                                            view_groups(view),
                                            (self.params.values['odom_frame_id'],)):
            return
        self._input('reference', view.stamp_ns, (view.pose2d, view.twist))

    def _on_accel(self, data):
        got = self.read_cdr('reference/accel', vectors_from_cdr, data)
        if got is None:
            return
        stamp, frame_id, linear, angular = got
        a = (linear[0], angular[2])
        if not self._accept('reference/accel', stamp, frame_id, [(a, MAX_ACCEL)], None):
            return
        self._input('accel', stamp, a)

    def _on_odom(self, data):
        view = self.read_cdr('odom', odometry_from_cdr, data)
        if view is None or not self._accept('odom', view.stamp_ns, view.frame_id,
                                            view_groups(view),
                                            (self.params.values['odom_frame_id'],)):
            return
        self._input('odom', view.stamp_ns, (view.pose2d, view.twist))
        if not self.lockstep:
            self._compute_realtime()

    def _input(self, name, stamp, value):
        self.latest[name] = (stamp, value)
        if self.lockstep:
            self.sync.add(name, stamp, value)
            ready = self.sync.ready()
            if ready is not None:
                stamp, vals = ready
                self._compute(stamp, vals['odom'], vals['reference'], vals.get('accel'))

    def _stale(self, now):
        """Return the inputs (of reference, odom) older than ``reference_timeout``."""
        timeout = self.params.values['reference_timeout']
        if timeout <= 0.0:
            return ()
        return tuple(t for t in ('reference', 'odom')
                     if t in self.latest and now - self.latest[t][0] > timeout * 1e9)

    def _check_watchdog(self):
        now = self.now_ns()
        stale = self._stale(now)
        timeout = self.params.values['reference_timeout']
        reason = None
        if 'odom' in stale:
            reason = f'odom older than {timeout:g} s (reference_timeout): zero v_c, 20 Hz'
            self._publish_zero(now)  # no odometry comes to answer
        elif 'reference' in stale:
            reason = f'reference older than {timeout:g} s (reference_timeout): zero v_c'
        self.watchdog.update(reason, now)

    def _compute_realtime(self):
        now = self.now_ns()
        if 'reference' not in self.latest:
            return
        ref_stamp, ref = self.latest['reference']
        odom_stamp, odom = self.latest['odom']
        accel = self.latest.get('accel', (None, None))[1]
        if self._stale(now):
            self._publish_zero(now)
            return
        # stamped with the odometry it answers, so that latency is measurable downstream
        self._compute(odom_stamp, odom, ref, accel)

    def _compute(self, stamp, odom, ref, accel):
        (pose, twist), (ref_pose, ref_twist) = odom, ref
        out = commander_step(pose, twist, ref_pose, ref_twist, accel or (0.0, 0.0), self.gains)
        if not finite(*out.v_c, *out.vdot_c, *out.e):
            self.drops.drop('cmd_vel', 'non-finite result withheld')
            return
        self.computed += 1
        if self.lockstep:
            self.sim_time_ns = stamp
        self._publish(stamp, out.v_c, out.vdot_c, out.e)

    def _publish_zero(self, stamp):
        self._publish(stamp, (0.0, 0.0), (0.0, 0.0), None)

    def _publish(self, t_ns, v_c, vdot_c, e):
        frame = self.params.values['base_frame_id']
        out = self._writers.get(frame)
        # cmd_accel first: the controller waits for both of the same stamp.
        self.pub_accel.publish(out.pack(t_ns, (float(vdot_c[0]), 0.0, 0.0,
                                               0.0, 0.0, float(vdot_c[1]))))
        self.pub_cmd.publish(out.pack(t_ns, (float(v_c[0]), 0.0, 0.0, 0.0, 0.0, float(v_c[1]))))
        if e is not None and self.pub_err.get_subscription_count() > 0:  # only if heard
            err = self._err
            err.header.frame_id = frame
            set_stamp(err.header.stamp, t_ns)
            err.vector.x, err.vector.y, err.vector.z = float(e[0]), float(e[1]), float(e[2])
            self.pub_err.publish(err)


def main(args=None):
    """Run the kinematic_commander node."""
    return run(KinematicCommanderNode, args)


if __name__ == '__main__':
    sys.exit(main())
