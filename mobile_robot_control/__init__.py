# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Robust adaptive torque-level control of a nonholonomic mobile robot, over ROS 2."""

__version__ = '0.1.0'
