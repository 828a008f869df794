# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Thin rclpy adapters over the core: one module per node."""
