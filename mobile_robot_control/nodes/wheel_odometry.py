# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
wheel_odometry: ``nav_msgs/Odometry`` (and ``/tf``) from the wheel joints' ``joint_states``.

What diff_drive_controller's odometry does, for a robot whose wheels a torque controller
drives (a ros2_control robot with a ``JointGroupEffortController`` and a
``joint_state_broadcaster``, or the plant simulator in ``effort`` mode), so that the loop
closes on any such robot. Subscribes ``joint_states`` (sensor_msgs/JointState: the joints
of ``left_wheel_names`` and ``right_wheel_names`` are picked by name, other joints are
ignored); publishes ``odom``
(``odom_frame_id`` -> ``base_frame_id``, twist in ``base_frame_id``, stamped with the
joint state it answers) and, when ``enable_odom_tf`` and ``tf2_msgs`` is installed, the same
transform on ``/tf``. The integration (exact arc, trapezoid of the wheel speeds or the
change of the wheel angles) is :class:`~mobile_robot_control.core.wheels.WheelOdometry`.

A repeated stamp (a lockstep plant re-sent its state) is answered with the same odometry,
without integrating again. The joint state is read from its CDR bytes and the odometry
written as bytes into a template of its frames (``bag/cdr.py``): at a ros2_control rate
(500 Hz, 1 kHz) building message objects was most of this node's cost per step
(benchmarks/RESULTS.md, the effort chain).
"""

import sys

from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from ..bag.cdr import joint_state_from_cdr, OdometryWriter, Writers
from ..core.frames import yaw_to_quaternion
from .executor import run
from .loop_node import LoopNode
from .parameters import ParamBinding
from .qos import input_qos, LOOP_QOS
from .tf import TfPublisher
from ..core.spec import WHEEL_ODOMETRY, wheel_joints
from ..core.wheels import WheelOdometry

# Magnitudes beyond these are not a wheel's: such a joint state is dropped as absurd.
MAX_WHEEL_SPEED = 1e4   # rad/s
MAX_WHEEL_ANGLE = 1e12  # rad (a wheel angle grows without bound)


class WheelOdometryNode(LoopNode):
    """Thin adapter over :class:`mobile_robot_control.core.wheels.WheelOdometry`."""

    def __init__(self, name='wheel_odometry', **kwargs):
        super().__init__(name, **kwargs)
        self.params = ParamBinding(self, 'wheel_odometry', WHEEL_ODOMETRY, apply=self._apply)
        values = self.params.values
        self.odometry = WheelOdometry(values['wheel_radius'], 0.5 * values['wheel_separation'],
                                      values['initial_pose'], values['position_feedback'])
        self.lockstep = values['time_mode'] == 'lockstep'
        self.wheel_joints = list(wheel_joints(values))
        self.published = 0
        self.pub_odom = self.create_publisher(Odometry, 'odom', LOOP_QOS)
        self._writers = Writers(OdometryWriter)
        self.tf_publisher = TfPublisher(self, values['enable_odom_tf'])
        # raw: the numbers read from the CDR bytes, no message objects (bag/cdr.py)
        self.create_subscription(JointState, 'joint_states', self._on_joints,
                                 input_qos(self.lockstep), raw=True)
        self.diagnostics.status = lambda: {'odometry_updates': self.odometry.samples,
                                           'published': self.published,
                                           'tf': self.tf_publisher.active}
        self.announce(values['time_mode'], self._describe(values))

    def _describe(self, values):
        x, y, yaw = values['initial_pose']
        right, left = self.wheel_joints
        feedback = 'wheel angles' if values['position_feedback'] else 'wheel speeds'
        return (f'odom ({values["odom_frame_id"]} -> {values["base_frame_id"]}'
                f'{", and /tf" if self.tf_publisher.active else ""}) from the {feedback} of '
                f'{right} (right) and {left} (left) on joint_states; r = '
                f'{values["wheel_radius"]:g} m, wheel separation '
                f'{values["wheel_separation"]:g} m; from '
                f'({x:g}, {y:g}, {yaw:g})')

    def _apply(self, values):
        od = self.odometry
        od.r, od.half_axle = values['wheel_radius'], 0.5 * values['wheel_separation']
        od.position_feedback = values['position_feedback']

    def _on_joints(self, data):
        topic = 'joint_states'
        msg = self.read_cdr(topic, joint_state_from_cdr, data)
        if msg is None:
            return
        try:
            idx = [list(msg.name).index(j) for j in self.wheel_joints]
        except ValueError:
            self.drops.drop(topic, f'no joint {" or ".join(self.wheel_joints)}')
            return
        n = len(msg.name)
        feedback = self.odometry.position_feedback
        if len(msg.velocity) != n or (feedback and len(msg.position) != n):
            field = 'position' if len(msg.velocity) == n else 'velocity'
            self.drops.drop(topic, f'no {field} for each joint')
            return
        speeds = [float(msg.velocity[i]) for i in idx]
        angles = [float(msg.position[i]) for i in idx] if len(msg.position) == n else None
        groups = [(speeds, MAX_WHEEL_SPEED)]
        if angles is not None:
            groups.append((angles, MAX_WHEEL_ANGLE))
        if not self.drops.accept_stamped(topic, msg.stamp_ns, msg.frame_id, groups,
                                         realtime=not self.lockstep):
            return
        self.odometry.update(msg.stamp_ns, speeds, angles)
        self._publish(msg.stamp_ns)

    def _publish(self, stamp):
        values = self.params.values
        (x, y, yaw), (v, w) = self.odometry.pose, self.odometry.twist
        world, base = values['odom_frame_id'], values['base_frame_id']
        writer = self._writers.get(world, base, tuple(values['pose_covariance_diagonal']),
                                   tuple(values['twist_covariance_diagonal']))
        pose = (float(x), float(y), 0.0, *yaw_to_quaternion(yaw))
        self.pub_odom.publish(writer.pack(stamp, pose, (float(v), 0.0, 0.0, 0.0, 0.0,
                                                        float(w))))
        self.published += 1
        self.tf_publisher.publish_pose(stamp, world, base, pose)


def main(args=None):
    """Run the wheel_odometry node."""
    return run(WheelOdometryNode, args)


if __name__ == '__main__':
    sys.exit(main())
