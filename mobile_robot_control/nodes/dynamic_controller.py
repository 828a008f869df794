# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
dynamic_controller: the robust adaptive torque law (paper eqs. 17-20) and its baselines.

Subscribes ``cmd_vel`` (TwistStamped ``v_c``), ``cmd_accel`` (AccelStamped ``vdot_c``) and
``odom``; publishes ``cmd_wrench`` (WrenchStamped in ``base_link``: ``force.x = F`` [N],
``torque.z = N`` [N m]) and ``controller_state`` (sensor_msgs/JointState used as a stamped,
named vector: names ``e_v, e_w, mu_hat_0..3, rho_hat, eps_eff, torque_demand, saturated``
in ``position``; ``torque_demand`` is the largest wheel torque the law asked for over
``wheel_torque_limit``, ``saturated`` 1 when above 1, i.e. when the command was shaped).
With ``command_interface: effort`` (or ``both``) it publishes the wheel torques
``Bbar_o^-1 taubar`` on ``effort_topic`` instead of (or beside) the wrench: a
``std_msgs/Float64MultiArray`` in the ``effort_joints`` order, what a ros2_control
``JointGroupEffortController`` takes.

Lockstep: one control step per stamp once the three inputs of that stamp have arrived; a
repeated stamp (the plant re-sent its state) re-sends the same wrench without adapting
twice (the effort command too: it carries the stamp in its layout, ``nodes/effort.py``).
Realtime: a step on each new ``cmd_vel``; a zero wrench when ``odom`` or ``cmd_vel``
is older than ``input_timeout_s``.
"""

from collections import deque
import math
import sys

from geometry_msgs.msg import AccelStamped, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from .conversions import finite, ns_to_stamp, odom_to_tuple, stamp_ns
from .effort import EffortInterface
from .executor import run
from .inputs import MAX_ACCEL, MAX_SPEED, odom_groups, StampSync
from .loop_node import LoopNode
from .parameters import ParamBinding
from .qos import input_qos, LOOP_QOS
from ..core import params as P
from ..core.dynamic import DynamicController
from ..core.model import wheel_torques

MAX_DEAD_PERIODS = 10  # realtime: the boundary layer counts at most this much dead time
STATS_WINDOW_S = 5.0  # diagnostics report latency percentiles over this last window
STATE_NAMES = ['e_v', 'e_w', 'mu_hat_0', 'mu_hat_1', 'mu_hat_2', 'mu_hat_3', 'rho_hat',
               'eps_eff', 'torque_demand', 'saturated']


class DynamicControllerNode(LoopNode):
    """Thin adapter over :class:`mobile_robot_control.core.dynamic.DynamicController`."""

    def __init__(self, name='dynamic_controller', **kwargs):
        super().__init__(name, **kwargs)
        self.params = ParamBinding(self, 'dynamic_controller', P.CONTROLLER,
                                   builder=P.controller_config, apply=self._apply)
        values = self.params.values
        self.controller = DynamicController(P.controller_config(values))
        self.lockstep = values['time_mode'] == 'lockstep'
        self.sync = StampSync(['cmd_vel', 'cmd_accel', 'odom'])
        interface = values['command_interface']
        self.pub_wrench = self.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS) \
            if interface in ('wrench', 'both') else None
        self.effort = self.pub_effort = None
        if interface in ('effort', 'both'):
            self.effort = EffortInterface(values)
            self.pub_effort = self.create_publisher(Float64MultiArray, self.effort.topic,
                                                    LOOP_QOS)
        self.pub_state = self.create_publisher(JointState, 'controller_state', LOOP_QOS)
        inputs = input_qos(self.lockstep)
        self.create_subscription(TwistStamped, 'cmd_vel', self._on_cmd, inputs)
        self.create_subscription(AccelStamped, 'cmd_accel', self._on_accel, inputs)
        self.create_subscription(Odometry, 'odom', self._on_odom, inputs)
        self.latest = {}
        self.last_step_ns = None
        self.cached = None
        self.steps = 0
        self.saturated_steps = 0
        self.watchdog_active = False
        # realtime: (steady time, odometry stamp -> wrench publish latency) [ns]
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.latencies_ns = deque(maxlen=100_000)
        self.diagnostics.status = self._status
        if values['controller'] == 'kinematic':
            self.get_logger().info('controller: kinematic: the plant follows cmd_vel '
                                   'directly; this node publishes no wrench')
        if not self.lockstep:
            self.create_timer(0.05, self._watchdog,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _status(self):
        st = {'steps': self.steps, 'watchdog_zero_wrench': self.watchdog_active,
              'saturated_steps': self.saturated_steps,
              'saturated': bool(self.cached and self.cached[1][-1] > 0.0)}
        now = self._steady.now().nanoseconds
        window = [lat for t, lat in self.latencies_ns if now - t < STATS_WINDOW_S * 1e9]
        if window:
            lat = sorted(window)
            st['latency_p50_ms'] = f'{lat[len(lat) // 2] * 1e-6:.3f}'
            st['latency_p99_ms'] = f'{lat[min(len(lat) - 1, int(0.99 * len(lat)))] * 1e-6:.3f}'
            st['latency_samples'] = len(lat)
        return st

    @property
    def period_s(self):
        """Nominal control period [s]."""
        return 1.0 / self.params.values['control_rate_hz']

    def _apply(self, values):
        self.controller.set_config(P.controller_config(values))

    def _body_frames(self):
        return (self.params.values['base_frame_id'], '')

    def _on_cmd(self, msg):
        v = (msg.twist.linear.x, msg.twist.angular.z)
        self._input('cmd_vel', msg, [(v, MAX_SPEED)], self._body_frames(), v)

    def _on_accel(self, msg):
        a = (msg.accel.linear.x, msg.accel.angular.z)
        self._input('cmd_accel', msg, [(a, MAX_ACCEL)], self._body_frames(), a)

    def _on_odom(self, msg):
        self._input('odom', msg, odom_groups(msg),
                    (self.params.values['world_frame_id'],), odom_to_tuple(msg)[1])

    def _input(self, topic, msg, groups, frames, value):
        if not self.drops.accept(topic, msg.header, groups, frames,
                                 realtime=not self.lockstep):
            return
        stamp = stamp_ns(msg.header.stamp)
        self.latest[topic] = (stamp, value)
        if self.params.values['controller'] == 'kinematic':
            return
        if self.lockstep:
            self.sync.add(topic, stamp, value)
            ready = self.sync.ready()
            if ready is not None:
                stamp, vals = ready
                self._step(stamp, vals['cmd_vel'], vals['cmd_accel'], vals['odom'],
                           self.period_s)
        elif topic == 'cmd_vel':
            self._step_realtime(stamp)

    def _step_realtime(self, stamp):
        if 'odom' not in self.latest or self._stale(self.get_clock().now().nanoseconds):
            return
        dt = self.period_s
        if self.last_step_ns is not None and stamp > self.last_step_ns:
            dt = min(max((stamp - self.last_step_ns) * 1e-9, 0.2 * dt), 5.0 * dt)
        accel = self.latest.get('cmd_accel', (0, (0.0, 0.0)))[1]
        # The plant holds this wrench from its first tick after it arrives: whole periods of
        # latency beyond the first are dead time, which widens the boundary layer (core).
        late_s = (self.get_clock().now().nanoseconds - stamp) * 1e-9
        periods_late = min(max(math.floor(late_s / self.period_s), 0), MAX_DEAD_PERIODS)
        self._step(stamp, self.latest['cmd_vel'][1], accel, self.latest['odom'][1], dt,
                   periods_late * self.period_s)

    def _stale(self, now):
        timeout = self.params.values['input_timeout_s']
        if timeout <= 0.0:
            return False
        for topic in ('cmd_vel', 'odom'):
            if topic not in self.latest or now - self.latest[topic][0] > timeout * 1e9:
                return True
        return False

    def _watchdog(self):
        if self.params.values['controller'] == 'kinematic' or not self.latest:
            return
        now = self.get_clock().now().nanoseconds
        self.watchdog_active = self._stale(now)
        if self.watchdog_active:
            self.get_logger().warning('inputs older than input_timeout_s: zero wrench',
                                      throttle_duration_sec=5.0)
            self._publish(now, (0.0, 0.0), None)

    def _step(self, stamp, v_c, vdot_c, twist, dt, dead_time=0.0):
        if self.last_step_ns is not None and stamp == self.last_step_ns and self.cached:
            self._publish(stamp, *self.cached)  # a re-sent step: same wrench, no adaptation
            return
        out = self.controller.step(v_c, vdot_c, twist, dt, dead_time)
        saturated = out.demand > 1.0
        state = [*out.e, *out.mu_hat, out.rho_hat, out.eps_eff, out.demand, float(saturated)]
        if not finite(*out.wrench, *state):
            self.drops.drop('cmd_wrench', 'non-finite result withheld')
            return
        self.last_step_ns = stamp
        self.steps += 1
        self.saturated_steps += int(saturated)
        self.cached = (out.wrench, state)
        self._publish(stamp, out.wrench, state, measure=not self.lockstep)

    def _publish(self, t_ns, wrench, state, measure=False):
        stamp = ns_to_stamp(t_ns)
        msg = WrenchStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self.params.values['base_frame_id']
        msg.wrench.force.x = float(wrench[0])
        msg.wrench.torque.z = float(wrench[1])
        if self.pub_wrench is not None:
            self.pub_wrench.publish(msg)  # first: the plant waits for it
        if self.pub_effort is not None:
            nominal = self.controller.config.nominal
            self.pub_effort.publish(self.effort.message(*wheel_torques(
                float(wrench[0]), float(wrench[1]), nominal.wheel_radius,
                nominal.half_axle_length), t_ns))
        if measure:  # real time: odometry stamp -> wrench publish
            self.latencies_ns.append((self._steady.now().nanoseconds,
                                      self.get_clock().now().nanoseconds - t_ns))
        if state is not None:
            st = JointState()
            st.header = msg.header
            st.name = STATE_NAMES
            st.position = [float(x) for x in state]
            self.pub_state.publish(st)


def main(args=None):
    """Run the dynamic_controller node."""
    return run(DynamicControllerNode, args)


if __name__ == '__main__':
    sys.exit(main())
