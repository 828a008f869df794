# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The node executables' entry points: the stop signals are taken before anything else loads.

A node's modules (numpy, rclpy, the core) take a second or more to load on a loaded
machine. A launch that ends at once (one of its nodes refused its parameters) sends SIGINT
to nodes that are still loading: with Python's own handler each printed a
``KeyboardInterrupt`` traceback and died of the signal (exit -2), and launch reported it
failed. Each entry here installs :func:`~.signals.interrupt_once` first (this module and
:mod:`.signals` load only the standard library), then loads the node's module and runs its
``main()``, which ends at once, as a stopped node does, if a signal came meanwhile. The
interpreter's own start, before this module, stays Python's (some tens of milliseconds).
``python -m mobile_robot_control.nodes.<name>`` runs the module directly, without this.
"""

import importlib

from .signals import interrupt_once


def _entry(name):
    def main():
        interrupt_once()
        return importlib.import_module(f'mobile_robot_control.nodes.{name}').main()
    main.__name__ = main.__qualname__ = name
    main.__doc__ = f'Run ``mobile_robot_control.nodes.{name}.main()``, signals taken first.'
    return main


reference_cart = _entry('reference_cart')
kinematic_commander = _entry('kinematic_commander')
dynamic_controller = _entry('dynamic_controller')
plant_simulator = _entry('plant_simulator')
wheel_odometry = _entry('wheel_odometry')
bringup = _entry('bringup')
recorder = _entry('recorder')
player = _entry('player')
path_visualizer = _entry('path_visualizer')
viewer = _entry('viewer')
