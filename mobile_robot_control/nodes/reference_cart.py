# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
reference_cart: publishes the moving reference (a unicycle) on ``reference``.

And its pose on ``/tf``, ``odom`` -> ``child_frame_id`` (``enable_odom_tf``, when tf2_msgs is
installed: ``nodes/tf.py``).

Lockstep: on every new ``/clock`` time the cart is advanced to it and published with that
stamp. Realtime: a timer at ``control_rate_hz`` advances it by the node clock. In ``teleop``
shape the cart integrates the velocity arriving on ``reference/cmd_vel``; when none came for
``teleop_timeout_s`` it stops (one warning, WARN on ``/diagnostics`` until commands return).
"""

import sys

from geometry_msgs.msg import AccelStamped, Twist, TwistStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

from ..bag.cdr import clock_from_cdr, OdometryWriter, VectorsWriter, Writers
from .diagnostics import merge_status
from .executor import run
from .inputs import MAX_SPEED
from .loop_node import LoopNode, timing
from .parameters import ParamBinding, STARTUP_ONLY
from .qos import CLOCK_QOS, LOOP_QOS
from .tf import TfPublisher
from .watchdog import Watchdog
from ..core import params as P
from ..core.errors import ParameterError
from ..core.frames import yaw_to_quaternion
from ..core.reference import load_waypoints, ReferenceCart


# lockstep: a /clock further ahead of the cart than this is dropped: integrating to it would
# take the node for ever (RK4 sub-steps of at most 10 ms; the clock ends in year 2038)
MAX_CLOCK_JUMP_S = 10.0


class ReferenceCartNode(LoopNode):
    """The reference-cart publisher (DESIGN section 4)."""

    def __init__(self, name='reference_cart', **kwargs):
        super().__init__(name, **kwargs)
        self.params = ParamBinding(self, 'reference_cart', P.REFERENCE,
                                   builder=self._build, apply=self._apply,
                                   runtime_check=self._runtime_check)
        self.cart = ReferenceCart(self._build(self.params.values))
        self.tf_publisher = TfPublisher(self, self.params.values['enable_odom_tf'])
        self.pub_ref = self.create_publisher(Odometry, 'reference', LOOP_QOS)
        self.pub_accel = self.create_publisher(AccelStamped, 'reference/accel',
                                               LOOP_QOS)
        # reference and reference/accel: CDR bytes from templates of the frames (bag/cdr.py)
        self._ref_writers = Writers(OdometryWriter)
        self._accel_writers = Writers(VectorsWriter)
        stamped = self.params.values['teleop_stamped']
        self.create_subscription(TwistStamped if stamped else Twist, 'reference/cmd_vel',
                                 self._on_teleop, LOOP_QOS)
        self._last_teleop_ns = None
        self.watchdog = Watchdog(self.get_logger(), 'reference/cmd_vel',
                                 period_s=1.0 / self.params.values['control_rate_hz'])
        self.diagnostics.status = lambda: merge_status({}, self.watchdog.status())
        self._last_ns = None
        self._t0_ns = None
        values = self.params.values
        if values['time_mode'] == 'lockstep':
            self.create_subscription(Clock, '/clock', self._on_clock, CLOCK_QOS, raw=True)
        else:
            self.create_timer(1.0 / values['control_rate_hz'], self._on_timer)
        self.announce('lockstep, on each /clock' if values['time_mode'] == 'lockstep'
                      else timing(values), self._describe(values))

    def _describe(self, values):
        cfg = self.cart.config
        x, y, yaw = self.cart.pose
        if cfg.shape == 'teleop':
            kind = 'TwistStamped' if values['teleop_stamped'] else 'Twist'
            timeout = values['teleop_timeout_s']
            what = f'teleop from reference/cmd_vel ({kind}' + (
                f', timeout {timeout:g} s)' if timeout > 0.0 else ')')
        elif cfg.shape == 'waypoints':
            what = (f'waypoints: {len(cfg.waypoints) // 2} points at v_r = {cfg.v_r:g} m/s, '
                    f'turning at {cfg.turn_rate:g} rad/s')
        else:
            what = f'{cfg.shape}: v_r = {cfg.v_r:g} m/s'
            if cfg.shape in ('circle', 'spiral'):
                unit = 'rad/s' if cfg.shape == 'circle' else 'rad/s^2'
                what += f', w_r = {cfg.w_r:g} {unit}'
            if cfg.shape in ('figure_eight', 'lane_change'):
                what += f', period {cfg.period_s:g} s'
        return f'{what}; from ({x:g}, {y:g}, {yaw:g})'

    @property
    def _body_frames(self):
        return (self.params.values['child_frame_id'], self.params.values['base_frame_id'], '')

    def _build(self, values):
        wp = None
        if values['shape'] == 'waypoints' and values['waypoints_file']:
            try:
                wp = load_waypoints(values['waypoints_file'])
            except OSError as e:
                raise ParameterError('waypoints_file',
                                     f"cannot read {values['waypoints_file']}: {e.strerror}") \
                    from None
        return P.reference_config(values, wp)

    def _apply(self, values):
        # A new shape or speed goes on from the current pose, time and teleop command.
        cfg = self._build(values)
        old = self.cart
        self.cart = ReferenceCart(cfg)
        self.cart.pose, self.cart.t = old.pose, old.t
        self.cart.set_command(*old.command)

    @staticmethod
    def _runtime_check(old, new):
        # a waypoints path is planned from t = 0 at start-up: v_r and the shape stay
        if 'waypoints' not in (old['shape'], new['shape']):
            return
        for name in ('shape', 'v_r'):
            if new[name] != old[name]:
                raise ParameterError(name, f'the waypoints path is planned at start-up: '
                                     f'{STARTUP_ONLY}')

    def _on_teleop(self, msg):
        twist = msg.twist if isinstance(msg, TwistStamped) else msg
        v, w = twist.linear.x, twist.angular.z
        groups = [((v, twist.linear.y, w), MAX_SPEED)]
        if isinstance(msg, TwistStamped):
            ok = self.drops.accept('reference/cmd_vel', msg.header, groups,
                                   frames=self._body_frames,
                                   realtime=self.params.values['time_mode'] == 'realtime')
        else:
            ok = self.drops.accept_stamped('reference/cmd_vel', 0, '', groups)  # unstamped
        if not ok:
            return
        self.cart.set_command(v, w)
        self._last_teleop_ns = self.now_ns()

    def _teleop_watchdog(self, now_ns):
        timeout = self.params.values['teleop_timeout_s']
        stale = (self.cart.config.shape == 'teleop' and timeout > 0.0
                 and self._last_teleop_ns is not None
                 and now_ns - self._last_teleop_ns > timeout * 1e9)
        if stale:
            self.cart.set_command(0.0, 0.0)
        self.watchdog.update(f'no reference/cmd_vel for {timeout:g} s (teleop_timeout_s): '
                             'the reference stops' if stale else None, now_ns)

    def _on_clock(self, data):
        t_ns = self.read_cdr('/clock', clock_from_cdr, data)
        if t_ns is None:
            return
        if t_ns * 1e-9 - self.cart.t > MAX_CLOCK_JUMP_S:
            self.drops.drop('/clock', f'time jumped ahead (> {MAX_CLOCK_JUMP_S:g} s)')
            return
        if not self.drops.accept_stamped('/clock', t_ns, '', []):
            return  # time went backwards
        self._teleop_watchdog(self.now_ns())
        self.sim_time_ns = t_ns
        self._publish(t_ns)

    def _on_timer(self):
        now = self.now_ns()
        if self._t0_ns is None:
            self._t0_ns = now
        self._teleop_watchdog(now)
        self._publish(now, t_rel_ns=now - self._t0_ns)

    def _publish(self, t_ns, t_rel_ns=None):
        t = (t_ns if t_rel_ns is None else t_rel_ns) * 1e-9
        pose, twist, accel = self.cart.advance(t)
        self._last_ns = t_ns
        values = self.params.values
        world, child = values['odom_frame_id'], values['child_frame_id']
        # accel first: a commander waiting for both finds it when the reference arrives.
        quaternion = yaw_to_quaternion(pose[2])
        self.pub_accel.publish(self._accel_writers.get(child).pack(
            t_ns, (float(accel[0]), 0.0, 0.0, 0.0, 0.0, float(accel[1]))))
        odom_pose = (float(pose[0]), float(pose[1]), 0.0, *quaternion)
        self.pub_ref.publish(self._ref_writers.get(world, child).pack(
            t_ns, odom_pose, (float(twist[0]), 0.0, 0.0, 0.0, 0.0, float(twist[1]))))
        self.tf_publisher.publish_pose(t_ns, world, child, odom_pose)


def main(args=None):
    """Run the reference_cart node."""
    return run(ReferenceCartNode, args)


if __name__ == '__main__':
    sys.exit(main())
