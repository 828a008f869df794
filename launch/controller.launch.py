# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The controller pair for a real or Gazebo ros2_control robot: commander and dynamic controller.

kinematic_commander and dynamic_controller (wheel efforts for a JointGroupEffortController),
with ``wheel_odometry`` (odom from the robot's joint_states) and ``reference_cart``, each
optional; every node with ``params_file`` (default the installed
``config/ros2_control/robot.yaml``: real time, effort interface)::

    ros2 launch mobile_robot_control controller.launch.py [params_file:=FILE]
        [namespace:=robot] [odom:=wheel_odom] [effort_topic:=effort_controller/commands]
        [joint_states:=/joint_states] [wheel_odometry:=true] [reference_cart:=true]
        [use_sim_time:=false] [enclave:=/mobile_robot_control] [respawn:=false]

``odom``, ``joint_states`` and the effort topic are the robot's: ``odom`` is remapped on
the commander, the controller and wheel_odometry (``wheel_odometry:=false`` when the robot
has its own odometry on that topic), ``joint_states`` on wheel_odometry, and
``effort_topic`` (empty: the file's) is the controller's parameter of that name.
``use_sim_time:=true`` in Gazebo. Each node runs in the SROS2 enclave ``<enclave>/<node>``
(docs/security.md). ``respawn:=true`` starts a node that died again after
:data:`RESPAWN_DELAY_S` (the controller's adaptation then starts from ``mu_init``; what
protects the robot meanwhile is the hardware interface's own command timeout: docs/usage.md).
Runs until shut down (Ctrl-C).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node, SetParameter, SetParametersFromFile

PACKAGE = 'mobile_robot_control'
RESPAWN_DELAY_S = 1.0   # a node that died starts again after this (respawn:=true)
ARGUMENTS = {
    'params_file': (os.path.join(get_package_share_directory(PACKAGE), 'config',
                                 'ros2_control', 'robot.yaml'), 'parameter file of the nodes'),
    'namespace': ('', 'namespace of the nodes'),
    'odom': ('odom', 'the odometry topic the loop closes on'),
    'effort_topic': ('', "the wheel efforts' topic (the JointGroupEffortController's "
                     "<name>/commands); empty: the file's"),
    'joint_states': ('joint_states', "the joint_state_broadcaster's topic"),
    'wheel_odometry': ('true', 'run wheel_odometry (odom from joint_states)'),
    'reference_cart': ('true', 'run reference_cart (false: another node publishes '
                       'reference)'),
    'use_sim_time': ('false', 'true in Gazebo (its /clock)'),
    'enclave': ('/mobile_robot_control', 'SROS2 enclave root: each node runs in '
                '<enclave>/<node>'),
    'respawn': ('false', f'start a node that died again after {RESPAWN_DELAY_S:g} s'),
}


def _node(name, **kwargs):
    """Return the launch action of node ``name`` (its namespace, enclave, output)."""
    return Node(package=PACKAGE, executable=name, name=name,
                namespace=LaunchConfiguration('namespace'),
                ros_arguments=['--enclave', [LaunchConfiguration('enclave'), '/', name]],
                respawn=LaunchConfiguration('respawn'), respawn_delay=RESPAWN_DELAY_S,
                output='screen', emulate_tty=True, **kwargs)


def generate_launch_description():
    """Return the launch description of the controller pair."""
    odom = [('odom', LaunchConfiguration('odom'))]
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=text)
         for name, (default, text) in ARGUMENTS.items()]
        + [GroupAction([
            # the file, then what the arguments set on top of it (a SetParameter applies to
            # the nodes after it; only the controller declares effort_topic)
            SetParametersFromFile(LaunchConfiguration('params_file')),
            SetParameter('use_sim_time', LaunchConfiguration('use_sim_time')),
            SetParameter('effort_topic', LaunchConfiguration('effort_topic'),
                         condition=IfCondition(PythonExpression(
                             ["'", LaunchConfiguration('effort_topic'), "' != ''"]))),
            _node('reference_cart',
                  condition=IfCondition(LaunchConfiguration('reference_cart'))),
            _node('kinematic_commander', remappings=odom),
            _node('dynamic_controller', remappings=odom),
            _node('wheel_odometry', remappings=odom + [
                ('joint_states', LaunchConfiguration('joint_states'))],
                condition=IfCondition(LaunchConfiguration('wheel_odometry'))),
        ])])
