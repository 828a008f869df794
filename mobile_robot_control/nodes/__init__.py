# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Thin rclpy adapters over the core: one module per executable, and what they share.

Shared, by responsibility: ``qos`` (profiles and compatibility rules), ``parameters``
(declaring and checking from ``core/spec.py``), ``inputs`` (input checks, accepted and
dropped counts, stamp sync), ``diagnostics`` (``/diagnostics``), ``watchdog`` (the input
watchdogs' state, lines and status), ``loop_node`` (the base of the loop's four nodes: the
node's time, its start-up line), ``conversions`` (messages <-> numbers), ``effort`` (the
ros2_control effort command of the controller and the plant: joint order, the step's stamp
in the layout) and ``executor`` (``run()``).
"""

import importlib as _importlib

from ..signals import signals_to_the_main_thread as _signals_to_the_main_thread

with _signals_to_the_main_thread():  # the threads that numpy (OpenBLAS's workers) and rclpy
    for _library in ('numpy', 'rclpy'):  # (the middleware's) start as they load: see signals
        _importlib.import_module(_library)
