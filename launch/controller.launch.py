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
        [use_sim_time:=false]

``odom``, ``joint_states`` and the effort topic are the robot's: ``odom`` is remapped on
the commander, the controller and wheel_odometry (``wheel_odometry:=false`` when the robot
has its own odometry on that topic), ``joint_states`` on wheel_odometry, and
``effort_topic`` (empty: the file's) is the controller's parameter of that name.
``use_sim_time:=true`` in Gazebo. Runs until shut down (Ctrl-C).
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'mobile_robot_control'
ARGUMENTS = ('params_file', 'namespace', 'odom', 'effort_topic', 'joint_states',
             'wheel_odometry', 'reference_cart', 'use_sim_time')


def _true(name, text):
    value = text.strip().lower()
    if value not in ('true', 'false', '1', '0', 'yes', 'no'):
        raise ValueError(f'{name}: expected true or false, got {text!r}')
    return value in ('true', '1', 'yes')


def _nodes(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    namespace = arg['namespace'].strip('/')
    extra = {'use_sim_time': _true('use_sim_time', arg['use_sim_time'])}
    odom = [('odom', arg['odom'])] if arg['odom'] != 'odom' else []

    def node(name, more=None, remappings=()):
        return Node(package=PACKAGE, executable=name, name=name, namespace=namespace,
                    parameters=[arg['params_file'], {**extra, **(more or {})}],
                    remappings=list(remappings), output='screen', emulate_tty=True)
    controller = {'effort_topic': arg['effort_topic']} if arg['effort_topic'] else {}
    actions = []
    if _true('reference_cart', arg['reference_cart']):
        actions.append(node('reference_cart'))
    actions += [node('kinematic_commander', remappings=odom),
                node('dynamic_controller', controller, remappings=odom)]
    if _true('wheel_odometry', arg['wheel_odometry']):
        joints = [('joint_states', arg['joint_states'])] \
            if arg['joint_states'] != 'joint_states' else []
        actions.append(node('wheel_odometry', remappings=odom + joints))
    return actions


def generate_launch_description():
    """Return the launch description of the controller pair."""
    config = os.path.join(get_package_share_directory(PACKAGE), 'config', 'ros2_control',
                          'robot.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=config,
                              description='parameter file of the nodes'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the nodes'),
        DeclareLaunchArgument('odom', default_value='odom',
                              description='the odometry topic the loop closes on'),
        DeclareLaunchArgument('effort_topic', default_value='',
                              description="the wheel efforts' topic (the "
                              "JointGroupEffortController's <name>/commands); empty: the "
                              "file's"),
        DeclareLaunchArgument('joint_states', default_value='joint_states',
                              description="the joint_state_broadcaster's topic"),
        DeclareLaunchArgument('wheel_odometry', default_value='true',
                              description='run wheel_odometry (odom from joint_states)'),
        DeclareLaunchArgument('reference_cart', default_value='true',
                              description='run reference_cart (false: another node publishes '
                              'reference)'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='true in Gazebo (its /clock)'),
        OpaqueFunction(function=_nodes),
    ])
