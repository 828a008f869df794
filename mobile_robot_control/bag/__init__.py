# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""MCAP recording, reading and replay (rosbag2-compatible); knows nothing of the core."""
