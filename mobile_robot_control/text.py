# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Text shared by every layer: an error message on one line (what the executables print)."""


def one_line(text):
    """
    Return ``str(text)`` with every run of white space, newlines included, as one space.

    A multi-line message (a YAML parser's error, an rclpy exception) becomes its lines
    joined by single spaces, so that an executable reports an error in one line.
    """
    return ' '.join(str(text).split())
