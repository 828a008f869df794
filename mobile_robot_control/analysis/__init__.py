# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Figures, reports and comparison studies built on the core and the bag reader."""
