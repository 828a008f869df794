# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The simulated loop: reference_cart, kinematic_commander, dynamic_controller, plant_simulator.

One process per node, each with the scenario file (``params_file``, default the installed
``config/paper.yaml``) and the launch arguments on top of it::

    ros2 launch mobile_robot_control loop.launch.py [params_file:=FILE] [namespace:=robot_0]
        [time_mode:=lockstep|realtime] [duration_s:=60.0] [record:=true] [bag:=run.mcap]
        [enable_odom_tf:=true|false] [enclave:=/mobile_robot_control] [respawn:=false]

``time_mode``, ``duration_s`` and ``enable_odom_tf`` are left to the file when empty (the
default). With ``duration_s`` (> 0) the launch ends by itself when the plant has reached it:
the plant's exit shuts the others down, and ``ros2 launch`` exits 0. A node that fails (a
bad parameter, a bag that exists) ends the launch with exit status 1. ``record:=true`` adds
the ``recorder`` (every topic of the graph, ``/tf`` too, to ``bag``), and every lockstep
node's publishers then hold their messages until they have matched the recorder's
subscription (``wait_for_subscribers``): the bag has every step from ``t = 0``. A
``namespace`` puts the robot and its lockstep ``/clock`` (``<namespace>/clock``) in it, as
``bringup``'s namespaces do.
Each node runs in the SROS2 enclave ``<enclave>/<node>`` (docs/security.md; it matters only
with ``ROS_SECURITY_ENABLE=true``). ``respawn:=true``: a loop node that dies (a SIGKILL, a
crash) is started again after :data:`RESPAWN_DELAY_S`, and the launch goes on (a controller
that comes back starts its adaptation again from ``mu_init``; the lockstep plant re-sends
its state until it is answered, a real-time plant brakes on its command timeout meanwhile);
without it, a node that dies ends the launch with one line naming it.

How it is built: the file and the overrides are ``SetParametersFromFile`` and
``SetParameter`` actions (an override given after the file wins), each override under an
``IfCondition`` on its argument; a ``SetParameter`` applies to the nodes after it in its
group, so each group (the three loop nodes, the plant) sets its own.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, GroupAction, LogInfo, \
    RegisterEventHandler
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PythonExpression
from launch_ros.actions import Node, SetParameter, SetParametersFromFile

PACKAGE = 'mobile_robot_control'
RESPAWN_DELAY_S = 1.0   # a loop node that died starts again after this (respawn:=true)
LOOP_NODES = ('reference_cart', 'kinematic_commander', 'dynamic_controller')
# the plant's odom subscribers in the loop: kinematic_commander and dynamic_controller
LOOP_ODOM_SUBSCRIBERS = 2
RECORDER = 'recorder'
ARGUMENTS = {
    'params_file': (os.path.join(get_package_share_directory(PACKAGE), 'config', 'paper.yaml'),
                    'scenario: a ROS parameter file of the four nodes'),
    'namespace': ('', 'namespace of the robot (its /clock too)'),
    'time_mode': ('', "lockstep or realtime; empty: the file's"),
    'duration_s': ('', 'simulated seconds the plant runs, then the launch ends; empty: '
                   "the file's (0: until shut down)"),
    'record': ('false', 'record every topic to bag (MCAP)'),
    'bag': ('run.mcap', 'the MCAP file record writes (must not exist)'),
    'enable_odom_tf': ('', "publish /tf (true or false); empty: the file's"),
    'enclave': ('/mobile_robot_control', 'SROS2 enclave root: each node runs in '
                '<enclave>/<node>'),
    'respawn': ('false', f'start a loop node that died again after {RESPAWN_DELAY_S:g} s '
                '(false: a node that dies ends the launch)'),
}


def _given(name):
    """Return the condition that the launch argument ``name`` is not empty."""
    return IfCondition(PythonExpression(["'", LaunchConfiguration(name), "' != ''"]))


def _node(name, respawn=True, **kwargs):
    """Return the launch action of node ``name`` (its namespace, enclave, output, respawn)."""
    if respawn:
        kwargs.update(respawn=LaunchConfiguration('respawn'), respawn_delay=RESPAWN_DELAY_S)
    return Node(package=PACKAGE, executable=name, name=name,
                namespace=LaunchConfiguration('namespace'),
                # each robot keeps its own lockstep time, as bringup's namespaces do (in the
                # root namespace this remapping changes nothing)
                remappings=[('/clock', 'clock')],
                ros_arguments=['--enclave', [LaunchConfiguration('enclave'), '/', name]],
                output='screen', emulate_tty=True, **kwargs)


def _scenario():
    """Return the actions that give the nodes after them the file and the overrides."""
    return [SetParametersFromFile(LaunchConfiguration('params_file')),
            SetParameter('time_mode', LaunchConfiguration('time_mode'),
                         condition=_given('time_mode')),
            SetParameter('enable_odom_tf', LaunchConfiguration('enable_odom_tf'),
                         condition=_given('enable_odom_tf')),
            # recorded: each node's messages wait until the recorder is matched
            SetParameter('wait_for_subscribers', f'[{RECORDER}]',
                         condition=IfCondition(LaunchConfiguration('record')))]


def _respawning(context):
    return context.launch_configurations.get('respawn', 'false').lower() in ('true', '1')


def _failed(event, context):
    """End the launch with exit 1 when a node fails (a bad parameter, an existing bag)."""
    # exit status 2: it refused its start-up (one line said why), which respawning repeats
    if event.returncode not in (0, 2) and _respawning(context):
        return [LogInfo(msg=f'{event.action.name} died (exit status {event.returncode}): '
                            f'starting it again in {RESPAWN_DELAY_S:g} s (respawn)')]
    if event.returncode != 0:
        # an exception in a handler makes launch shut everything down and exit 1; without
        # this a lockstep plant would wait for the missing node for ever
        raise RuntimeError(f'{event.action.name} failed (exit status {event.returncode})')
    return None


def _plant_exited(event, context):
    """End the launch with the plant: exit 0 after its duration, 1 when it failed."""
    respawn = _failed(event, context)
    if respawn:
        return respawn
    return [LogInfo(msg='plant_simulator has finished: shutting the loop down'),
            EmitEvent(event=Shutdown(reason='plant_simulator finished'))]


def generate_launch_description():
    """Return the launch description of the simulated loop."""
    loop = [_node(name) for name in LOOP_NODES]
    # the recorder is not respawned: a new one would refuse the bag the first one wrote
    recorder = _node(RECORDER, respawn=False,
                     condition=IfCondition(LaunchConfiguration('record')),
                     parameters=[{'output': LaunchConfiguration('bag'),
                                  'discovery_period_s': 0.01}])
    plant = _node('plant_simulator')
    plant_only = [
        SetParameter('duration_s',
                     PythonExpression(['float(', LaunchConfiguration('duration_s'), ')']),
                     condition=_given('duration_s')),
        # the recorder is one more subscriber of odom, which the plant waits for (with both of
        # the loop's)
        SetParameter('start_min_subscribers', LOOP_ODOM_SUBSCRIBERS + 1,
                     condition=IfCondition(LaunchConfiguration('record'))),
    ]
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=text)
         for name, (default, text) in ARGUMENTS.items()]
        + [GroupAction(_scenario() + loop),
           recorder,
           GroupAction(_scenario() + plant_only + [plant])]
        + [RegisterEventHandler(OnProcessExit(target_action=node, on_exit=_failed))
           for node in loop + [recorder]]
        + [RegisterEventHandler(OnProcessExit(target_action=plant, on_exit=_plant_exited))])
