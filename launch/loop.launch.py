# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The simulated loop: reference_cart, kinematic_commander, dynamic_controller, plant_simulator.

One process per node, each with the scenario file (``params_file``, default the installed
``config/paper.yaml``) and the launch arguments on top of it::

    ros2 launch mobile_robot_control loop.launch.py [params_file:=FILE] [namespace:=robot_0]
        [time_mode:=lockstep|realtime] [duration_s:=60.0] [record:=true] [bag:=run.mcap]
        [publish_tf:=true|false]

``time_mode``, ``duration_s`` and ``publish_tf`` are left to the file when empty (the
default). With ``duration_s`` (> 0) the launch ends by itself when the plant has reached it:
the plant's exit shuts the others down, and ``ros2 launch`` exits 0. A node that fails (a
bad parameter, a bag that exists) ends the launch with exit status 1. ``record:=true`` adds
the ``recorder`` (every topic of the graph, ``/tf`` too, to ``bag``), and the lockstep plant
then waits for it to subscribe to ``odom`` before ``t = 0``. A ``namespace`` puts the robot
and its lockstep ``/clock`` (``<namespace>/clock``) in it, as ``bringup``'s namespaces do.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction, \
    RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'mobile_robot_control'
LOOP_NODES = ('reference_cart', 'kinematic_commander', 'dynamic_controller')
# the plant's odom subscribers in the loop: kinematic_commander and dynamic_controller
LOOP_ODOM_SUBSCRIBERS = 2
# The recorder subscribes to nothing before each node's last-created publisher is there
# (then its others are: discovery announces a node's endpoints in order), and to odom last:
# the lockstep plant, waiting for the recorder's subscription of odom, starts once every
# topic of the loop is recorded.
RECORDER_GATE = ('reference/accel', 'tracking_error', 'controller_state', '/clock', 'odom')


def _true(name, text):
    value = text.strip().lower()
    if value not in ('true', 'false', '1', '0', 'yes', 'no'):
        raise ValueError(f'{name}: expected true or false, got {text!r}')
    return value in ('true', '1', 'yes')


def _nodes(context):
    arg = {name: LaunchConfiguration(name).perform(context)
           for name in ('params_file', 'namespace', 'time_mode', 'duration_s', 'record', 'bag',
                        'publish_tf')}
    record = _true('record', arg['record'])
    extra = {}
    if arg['time_mode']:
        extra['time_mode'] = arg['time_mode']
    if arg['publish_tf']:
        extra['publish_tf'] = _true('publish_tf', arg['publish_tf'])
    namespace = arg['namespace'].strip('/')
    # each robot keeps its own lockstep time, as bringup's namespaces do
    remappings = [('/clock', 'clock')] if namespace else []
    common = dict(namespace=namespace, output='screen', emulate_tty=True,
                  remappings=remappings)
    params = [arg['params_file'], extra] if extra else [arg['params_file']]
    plant_extra = dict(extra)
    if arg['duration_s']:
        plant_extra['duration_s'] = float(arg['duration_s'])
    actions = [Node(package=PACKAGE, executable=name, name=name, parameters=params, **common)
               for name in LOOP_NODES]
    if record:
        # the recorder is one more subscriber of odom, which the plant waits for
        plant_extra['start_min_subscribers'] = LOOP_ODOM_SUBSCRIBERS + 1
        actions.append(Node(package=PACKAGE, executable='recorder', name='recorder',
                            parameters=[{'output': os.path.abspath(arg['bag']),
                                         'discovery_period_s': 0.01,
                                         'wait_for_topics': list(RECORDER_GATE)}], **common))
    plant = Node(package=PACKAGE, executable='plant_simulator', name='plant_simulator',
                 parameters=[arg['params_file'], plant_extra], **common)
    handlers = [RegisterEventHandler(OnProcessExit(target_action=node, on_exit=_failed))
                for node in actions]
    handlers.append(RegisterEventHandler(OnProcessExit(target_action=plant,
                                                       on_exit=_plant_exited)))
    return actions + [plant] + handlers


def _failed(event, context):
    """End the launch with exit 1 when a node fails (a bad parameter, an existing bag)."""
    if event.returncode != 0:
        # an exception in a handler makes launch shut everything down and exit 1; without
        # this a lockstep plant would wait for the missing node for ever
        raise RuntimeError(f'{event.action.name} failed (exit status {event.returncode})')
    return None


def _plant_exited(event, context):
    """End the launch with the plant: exit 0 after its duration, 1 when it failed."""
    _failed(event, context)
    return [LogInfo(msg='plant_simulator has finished: shutting the loop down'),
            EmitEvent(event=Shutdown(reason='plant_simulator finished'))]


def generate_launch_description():
    """Return the launch description of the simulated loop."""
    config = os.path.join(get_package_share_directory(PACKAGE), 'config', 'paper.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=config,
                              description='scenario: a ROS parameter file of the four nodes'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the robot (its /clock too)'),
        DeclareLaunchArgument('time_mode', default_value='',
                              description="lockstep or realtime; empty: the file's"),
        DeclareLaunchArgument('duration_s', default_value='',
                              description='simulated seconds the plant runs, then the launch '
                              "ends; empty: the file's (0: until shut down)"),
        DeclareLaunchArgument('record', default_value='false',
                              description='record every topic to bag (MCAP)'),
        DeclareLaunchArgument('bag', default_value='run.mcap',
                              description='the MCAP file record writes (must not exist)'),
        DeclareLaunchArgument('publish_tf', default_value='',
                              description="publish /tf (true or false); empty: the file's"),
        OpaqueFunction(function=_nodes),
    ])
