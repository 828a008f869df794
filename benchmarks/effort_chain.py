# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The controller side of a ros2_control robot in one process: the effort chain composed.

``effort_chain.py [--intra-process] --ros-args --params-file config/ros2_control/robot.yaml
[-p ...]``: reference_cart, kinematic_commander, dynamic_controller and wheel_odometry on one
executor (the file's ``executor``, the EventsExecutor by default), as a robot's bring-up
composes them: ``joint_states`` -> wheel_odometry -> ``odom`` -> commander -> ``cmd_vel`` ->
controller -> ``effort_controller/commands``. ``--intra-process``: the four nodes hand each
other their messages without the middleware, as ``bringup --intra-process`` does
(``nodes/local_bus.py``); the joint states and the efforts cross it still. Runs until
SIGINT or SIGTERM.
"""

import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
from mobile_robot_control.nodes.executor import executor_kind, make_executor, set_priority
from mobile_robot_control.nodes.kinematic_commander import KinematicCommanderNode
from mobile_robot_control.nodes.local_bus import LocalBus
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode
from mobile_robot_control.nodes.wheel_odometry import WheelOdometryNode


def main():
    """Compose the four nodes on one executor and spin until stopped."""
    signal.signal(signal.SIGTERM, signal.default_int_handler)   # SIGTERM ends it as SIGINT
    intra = '--intra-process' in sys.argv
    rclpy.init(args=[a for a in sys.argv if a != '--intra-process'],
               signal_handler_options=SignalHandlerOptions.NO)
    nodes = []
    executor = None
    bus = LocalBus() if intra else None
    try:
        nodes = [ReferenceCartNode(bus=bus), KinematicCommanderNode(bus=bus),
                 DynamicControllerNode(bus=bus), WheelOdometryNode(bus=bus)]
        executor = make_executor(executor_kind(nodes[0]))
        if bus is not None:
            bus.start(executor)
        for node in nodes:
            executor.add_node(node)
        executor.spin_once(timeout_sec=0.0)
        set_priority(nodes[0])
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
            if bus is not None:
                bus.raise_if_failed()   # what a callback the bus delivered raised
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
