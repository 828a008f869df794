# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A lockstep step whose command never comes is reported, not waited for forever.

The plant runs in-process with ``step_timeout_s = 0.3``; a probe answers every odometry
with a ``cmd_wrench`` of the same stamp, then falls silent. The plant must keep publishing
(it re-sends its state every ``step_timeout_s / 4``), report the step on ``/diagnostics``
(level WARN, ``timed_out_steps >= 1``, a message that says so) and, once wrenches of the
right stamp come back, step on. A wrench stamped ahead of the simulation is not one.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ros_helpers import spin_until
from mobile_robot_control.nodes.conversions import ns_to_stamp, stamp_ns
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import LOOP_QOS

pytestmark = pytest.mark.ros

STEP_TIMEOUT_S = 0.3
STEPS_BEFORE = 20  # answered steps before the probe falls silent
STEPS_AFTER = 20   # answered steps after it speaks again


class Probe(Node):
    """Answers odometry with a wrench of its stamp while ``answering``; keeps diagnostics."""

    def __init__(self, **kwargs):
        super().__init__('probe', **kwargs)
        self.answering = True
        self.odom_stamps = []
        self.plant_status = []
        self.pub = self.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
        self.create_subscription(Odometry, 'odom', self._on_odom, LOOP_QOS)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, 10)

    def _on_odom(self, msg):
        self.odom_stamps.append(stamp_ns(msg.header.stamp))
        if self.answering:
            self.send(self.odom_stamps[-1])

    def send(self, stamp):
        """Publish a small forward wrench stamped ``stamp`` [ns]."""
        w = WrenchStamped()
        w.header.stamp = ns_to_stamp(stamp)
        w.header.frame_id = 'base_link'
        w.wrench.force.x = 5.0
        self.pub.publish(w)

    def _on_diag(self, msg):
        for st in msg.status:
            if st.name == '/plant_simulator':
                self.plant_status.append(st)


def _level(status):
    """Return a ``DiagnosticStatus`` level as an int (the field is a byte)."""
    level = status.level
    return level[0] if isinstance(level, bytes) else int(level)


def _value(status, key):
    return {kv.key: kv.value for kv in status.values}.get(key)


def _timed_out_report(probe, since):
    """Return the first plant status after index ``since`` that reports a timed-out step."""
    for st in probe.plant_status[since:]:
        if _level(st) == _level(DiagnosticStatus(level=DiagnosticStatus.WARN)) \
                and int(_value(st, 'timed_out_steps')) >= 1:
            return st
    return None


@pytest.mark.slow
def test_silent_controller_is_reported_and_stepping_resumes(ros_context):
    """A silent cmd_wrench: WARN with timed_out_steps >= 1, state re-sent; answers resume it."""
    plant = PlantSimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('time_mode', value='lockstep'),
        Parameter('step_timeout_s', value=STEP_TIMEOUT_S),
        Parameter('initial_pose', value=[0.0, 0.0, 0.0])])
    probe = Probe(context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(plant)
    ex.add_node(probe)
    try:
        assert spin_until(ex, lambda: plant.k >= STEPS_BEFORE, 20.0), 'lockstep runs'
        # the first report comes within a second of the start: no timed-out step yet
        assert spin_until(ex, lambda: probe.plant_status, 5.0)
        assert _value(probe.plant_status[-1], 'timed_out_steps') == '0'

        probe.answering = False
        spin_until(ex, lambda: False, STEP_TIMEOUT_S / 3)  # the last answer is taken
        k_stop = plant.k
        stuck_ns = plant.t_ns
        seen = len(probe.plant_status)
        # a report is published once per second: at most ~1.3 s after the silence began
        assert spin_until(ex, lambda: _timed_out_report(probe, seen) is not None, 10.0), \
            'the plant reports the timed-out step on /diagnostics'
        report = _timed_out_report(probe, seen)
        assert 'timed out' in report.message
        assert plant.k == k_stop, 'no step without a command'
        resent = sum(1 for s in probe.odom_stamps if s == stuck_ns)
        assert resent >= 3, f'the state of the stuck step was re-sent ({resent} times)'

        # a wrench stamped ahead of the simulation does not step it
        probe.send(stuck_ns + 1_000_000_000)
        spin_until(ex, lambda: False, 3 * STEP_TIMEOUT_S)
        assert plant.k == k_stop

        # wrenches with the stuck step's stamp: the loop goes on
        probe.answering = True
        probe.send(stuck_ns)
        assert spin_until(ex, lambda: plant.k >= k_stop + STEPS_AFTER, 20.0), \
            'stepping resumes once wrenches of the right stamp arrive'
        assert plant.timeouts == 1, 'the one stuck step was counted once'
    finally:
        plant.destroy_node()
        probe.destroy_node()
        ex.shutdown()
