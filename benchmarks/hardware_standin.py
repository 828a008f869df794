# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A stand-in for a ros2_control robot's hardware side: joint_states out, wheel efforts in.

What ``joint_state_broadcaster`` and ``JointGroupEffortController`` do for the loop, in one
process of its own: on a wall timer (the steady clock) at ``--rate`` it publishes
``joint_states`` (sensor_msgs/JointState: the two wheels' position, velocity and effort,
stamped now), and it takes ``Float64MultiArray`` efforts on ``--effort-topic``, whose layout
carries the stamp of the state they answer (``nodes/effort.py``); the wheels follow the
efforts as two inertias (``--inertia`` each, no friction), so that the loop has a robot to
close on. Measured over ``--seconds`` after ``--warmup``, from the first answer on:

* latency: receive time of an effort minus the stamp of the joint state it answers (the
  first answer to each state; the system clock on both sides, one machine);
* missed periods: ticks at which the state of the tick before has no answer yet.

Prints one JSON line on stdout (``periods``, ``missed``, ``latencies_ms``, ``tick_ms``: the
tick intervals) and exits 0; 1 when no answer came within ``--timeout`` seconds. The line
``measuring`` on stderr marks the start of the measured window.
Usage: ``hardware_standin.py --rate 500 --seconds 10 [--warmup 2] [--effort-topic T]``.
"""

import argparse
import json
import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from mobile_robot_control.nodes.effort import effort_stamp_ns
from mobile_robot_control.nodes.qos import LOOP_QOS, REALTIME_INPUT_QOS

JOINTS = ('right_wheel_joint', 'left_wheel_joint')
KEEP_STAMPS = 64   # states remembered for late answers


class HardwareStandIn(Node):
    """The timer, the state out, the efforts in, and what was measured."""

    def __init__(self, rate_hz, effort_topic, inertia, **kw):
        super().__init__('hardware_standin', **kw)
        self.period_s = 1.0 / rate_hz
        self.inertia = inertia
        self.pub = self.create_publisher(JointState, 'joint_states', LOOP_QOS)
        self.create_subscription(Float64MultiArray, effort_topic, self._on_effort,
                                 REALTIME_INPUT_QOS)
        self.msg = JointState(name=list(JOINTS), position=[0.0, 0.0], velocity=[0.0, 0.0],
                              effort=[0.0, 0.0])
        self.torques = [0.0, 0.0]
        self.sent = {}           # stamp [ns] -> answered
        self.order = []
        self.last = None         # stamp of the last state sent
        self.measuring = False
        self.answers = 0
        self.periods = self.missed = 0
        self.latencies_ns = []
        self.ticks_ns = []
        self.create_timer(self.period_s, self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _tick(self):
        if self.measuring:
            self.ticks_ns.append(time.monotonic_ns())
            self.periods += 1
            if self.last is not None and not self.sent.get(self.last, True):
                self.missed += 1
        msg = self.msg
        h = self.period_s
        for i in (0, 1):   # the wheels: inertias driven by the efforts held since the last tick
            msg.velocity[i] += h * self.torques[i] / self.inertia
            msg.position[i] += h * msg.velocity[i]
            msg.effort[i] = self.torques[i]
        now = self.get_clock().now()
        stamp = now.nanoseconds
        msg.header.stamp = now.to_msg()
        self.sent[stamp] = False
        self.order.append(stamp)
        if len(self.order) > KEEP_STAMPS:
            self.sent.pop(self.order.pop(0), None)
        self.last = stamp
        self.pub.publish(msg)

    def _on_effort(self, msg):
        stamp = effort_stamp_ns(msg)
        if stamp is None or self.sent.get(stamp, True):
            return   # not an answer to a state (the controller's own zeros), or a repeat
        self.sent[stamp] = True
        self.answers += 1
        if len(msg.data) == 2:
            self.torques = [float(msg.data[0]), float(msg.data[1])]
        if self.measuring:
            self.latencies_ns.append(self.get_clock().now().nanoseconds - stamp)


def main(argv=None):
    """Run the stand-in; print what it measured as one JSON line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--rate', type=float, required=True, help='joint_states rate [Hz]')
    ap.add_argument('--seconds', type=float, default=10.0, help='measured time [s]')
    ap.add_argument('--warmup', type=float, default=2.0, help='unmeasured time first [s]')
    ap.add_argument('--timeout', type=float, default=60.0, help='wait for a first answer [s]')
    ap.add_argument('--effort-topic', default='effort_controller/commands')
    ap.add_argument('--inertia', type=float, default=0.7, help='each wheel [kg m^2]')
    args, ros = ap.parse_known_args(argv)
    rclpy.init(args=ros, signal_handler_options=SignalHandlerOptions.NO)
    from rclpy.experimental import EventsExecutor
    node = HardwareStandIn(args.rate, args.effort_topic, args.inertia)
    ex = EventsExecutor()
    ex.add_node(node)
    rc = 0
    try:
        deadline = time.monotonic() + args.timeout
        while node.answers < 10:
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline:
                print(json.dumps({'error': f'no answer within {args.timeout:g} s'}))
                return 1
        end = time.monotonic() + args.warmup
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        node.measuring = True
        print('measuring', file=sys.stderr, flush=True)   # the window starts (bench_effort)
        end = time.monotonic() + args.seconds
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        node.measuring = False
        ticks = node.ticks_ns
        print(json.dumps({
            'periods': node.periods, 'missed': node.missed,
            'latencies_ms': [round(x * 1e-6, 4) for x in node.latencies_ns],
            'tick_ms': [round((b - a) * 1e-6, 4) for a, b in zip(ticks, ticks[1:])]}))
    except (KeyboardInterrupt, ExternalShutdownException):
        rc = 1
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    sys.exit(main())
