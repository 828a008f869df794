# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Pure numpy core: model, controllers, references, metrics, scenarios, offline simulator.

Nothing here imports ROS (``test_core_pure.py`` checks it).
"""
