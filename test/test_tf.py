# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
/tf of the plant, the reference cart and wheel_odometry.

With tf2_msgs: ``tf_cases.py`` (a real ``tf2_msgs/TFMessage`` subscriber: the transforms
are the odometry poses, the loop is unchanged, ``enable_odom_tf: false`` leaves no publisher,
the bag has /tf and the player republishes it), and wheel_odometry's own /tf test, run in a
pytest of their own in the environment of ``../shared/ros2-tools`` (the PyPI index has no
tf2_msgs, so this process may lack it). Without tf2_msgs: the nodes run as before and say
once that /tf is off (here, in this process).
"""

import os
import subprocess
import sys

import pytest
import rclpy
from rclpy.node import Node

from conftest import REPO
from ros_helpers import WarningLogger
from mobile_robot_control.nodes import tf
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.reference_cart import ReferenceCartNode

pytestmark = pytest.mark.ros

CASES = [os.path.join('test', 'tf_cases.py'),
         os.path.join('test', 'test_wheel_odometry.py') + '::test_tf_carries_the_odometry_pose']
N_CASES = 9


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_tf_with_a_real_tf2_msgs_subscriber(ros2_cli_env):
    """tf_cases.py and wheel_odometry's /tf test, with tf2_msgs importable: all pass."""
    proc = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                           '-W', 'ignore::DeprecationWarning', *CASES], cwd=REPO,
                          env=ros2_cli_env, capture_output=True, text=True, timeout=840)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert f'{N_CASES} passed' in out and 'skipped' not in out, out


@pytest.mark.parametrize('cls', [PlantSimulatorNode, ReferenceCartNode])
def test_without_tf2_msgs_the_node_says_so_once_and_has_no_tf(cls, ros_context, monkeypatch):
    """No tf2_msgs: one warning naming it, no /tf publisher, and the node publishes."""
    monkeypatch.setattr(tf, 'tf_message_class', lambda: None)
    logger = WarningLogger(rclpy.logging.get_logger(cls.__name__))
    monkeypatch.setattr(cls, 'get_logger', lambda self: logger)
    node = cls(context=ros_context)
    assert not node.tf_publisher.active
    assert all(p.topic_name != '/tf' for p in node.publishers)
    tf_warnings = [w for w in logger.warnings if 'tf2_msgs' in w]
    assert len(tf_warnings) == 1 and '/tf is off' in tf_warnings[0]
    node.tf_publisher.publish(None)  # nothing to publish to: a no-op
    assert node.tf_publisher.published == 0
    node.destroy_node()


def test_enable_odom_tf_false_says_nothing(ros_context, monkeypatch):
    """enable_odom_tf: false asks for no /tf: no warning, even without tf2_msgs."""
    monkeypatch.setattr(tf, 'tf_message_class', lambda: None)
    node = Node('tf_off', context=ros_context)
    logger = WarningLogger(node.get_logger())
    monkeypatch.setattr(Node, 'get_logger', lambda self: logger)
    try:
        assert not tf.TfPublisher(node, False).active
        assert logger.warnings == []
    finally:
        node.destroy_node()
