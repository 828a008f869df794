# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A recorder killed mid-run leaves a file whose complete chunks play.

A real SIGKILL of the recorder is in test_recorder.py (the complete chunks read back); here
the state such a kill leaves (chunks on disk, no summary) is the input of the player, which
with ``recover:=true`` plays every message of the complete chunks, and without it refuses the
file in one line with exit code 2.
"""

import shutil
import subprocess
import sys

from geometry_msgs.msg import TwistStamped
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from ros_helpers import spin_until
from mobile_robot_control.bag.reader import read_messages
from mobile_robot_control.bag.writer import BagWriter
from mobile_robot_control.nodes.conversions import ns_to_stamp, stamp_ns
from mobile_robot_control.nodes.qos import LOOP_QOS

pytestmark = pytest.mark.ros


def _killed_bag(tmp_path, n_flushed=30, n_open=7):
    path = tmp_path / 'live.mcap'
    writer = BagWriter(str(path))
    for i in range(n_flushed + n_open):
        msg = TwistStamped()
        msg.header.stamp = ns_to_stamp(1_000_000_000 + i * 10_000_000)
        msg.twist.linear.x = 0.1 * i
        writer.write_message('/cmd_vel', msg, 1_000_000_000 + i * 10_000_000)
        if i == n_flushed - 1:
            writer.flush()  # these chunks are on disk; the rest sits in the open chunk
    killed = tmp_path / 'killed.mcap'
    shutil.copyfile(path, killed)  # what a SIGKILL leaves behind: no summary, no footer
    writer.close()
    return killed, n_flushed


@pytest.mark.slow
def test_player_recovers_the_complete_chunks_of_a_killed_recording(
        own_domain, ros_context, tmp_path):
    """
    Every message of the complete chunks arrives, with its recorded values.

    In a domain of its own: the bag plays on /cmd_vel, and a subscriber another test left
    there would let the player start before this one listens (seen under pytest-xdist).
    """
    killed, n = _killed_bag(tmp_path)
    want = [m[2] for m in read_messages(str(killed), recover=True)]
    assert len(want) == n
    node = Node('killed_bag_probe', context=ros_context)
    got = []
    node.create_subscription(TwistStamped, '/cmd_vel', got.append, LOOP_QOS)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    proc = subprocess.Popen([sys.executable, '-m', 'mobile_robot_control.nodes.player',
                             '--ros-args', '-p', f'bag:={killed}', '-p', 'recover:=true',
                             '-p', 'wait_for_subscribers_s:=20.0'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert spin_until(ex, lambda: len(got) >= n or proc.poll() is not None, 60.0)
        spin_until(ex, lambda: len(got) >= n, 5.0)
        assert proc.wait(timeout=30) == 0, proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
        node.destroy_node()
        ex.shutdown()
    assert [stamp_ns(m.header.stamp) for m in got] == [stamp_ns(m.header.stamp) for m in want]
    assert [m.twist.linear.x for m in got] == [m.twist.linear.x for m in want]


def test_player_without_recover_refuses_it_in_one_line(tmp_path):
    """Without recover the damaged file is one line on stderr and exit code 2."""
    killed, _ = _killed_bag(tmp_path)
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.nodes.player',
                           '--ros-args', '-p', f'bag:={killed}'],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and 'Traceback' not in proc.stderr
