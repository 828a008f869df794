# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``report`` when it fails creates nothing (issue, item 5); relative topic names are reported.

Every input is read and checked before ``--out`` is made: a missing, empty, non-MCAP or
damaged file, or a bag without the loop's topics, is one line on stderr, exit code 2 and no
output folder.
"""

import pathlib
import subprocess

from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
import pytest
from std_msgs.msg import String

from entry_points import command
from mobile_robot_control.analysis.report import namespaces, series_from_bag
from mobile_robot_control.bag.writer import BagWriter
from mobile_robot_control.cli import report_main
from mobile_robot_control.nodes.conversions import ns_to_stamp


def _chatter(path):
    with BagWriter(path, chunk_size=256) as w:
        for i in range(50):
            w.write_message('/chatter', String(data=f'message {i} ' * 8), 1000 + i)
    return path


BAD = ['missing.mcap', 'chatter.mcap', 'empty.mcap', 'text.mcap', 'truncated.mcap',
       'damaged.mcap', 'wrong_type.mcap']  # chatter: a good MCAP without odom to report on


def _bad_inputs(tmp_path):
    good = pathlib.Path(_chatter(tmp_path / 'chatter.mcap')).read_bytes()
    damaged = bytearray(good)
    damaged[len(good) // 3] ^= 0xFF
    files = {'empty.mcap': b'', 'text.mcap': b'not an mcap file at all\n',
             'truncated.mcap': good[:len(good) // 2], 'damaged.mcap': bytes(damaged)}
    for name, content in files.items():
        (tmp_path / name).write_bytes(content)
    with BagWriter(str(tmp_path / 'wrong_type.mcap')) as w:  # odom that is no Odometry
        w.write_message('/odom', String(data='x'), 1000)
    assert set(BAD) == {'missing.mcap', 'chatter.mcap', 'wrong_type.mcap', *files}


@pytest.mark.parametrize('name', BAD)
def test_a_failing_report_creates_nothing(tmp_path, capsys, name):
    _bad_inputs(tmp_path)
    out = tmp_path / 'out' / 'nested'
    assert report_main([str(tmp_path / name), '--out', str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and 'Traceback' not in err, err
    assert not (tmp_path / 'out').exists(), f'{name}: the output folder was created'
    if name == 'wrong_type.mcap':
        assert '/odom is std_msgs/msg/String, not nav_msgs/msg/Odometry' in err, err


@pytest.mark.slow
def test_the_report_executable_creates_nothing_when_it_fails(tmp_path):
    _chatter(tmp_path / 'chatter.mcap')
    out = tmp_path / 'report'
    proc = subprocess.run(command('report') + [str(tmp_path / 'chatter.mcap'),
                                               '--out', str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert 'odom' in proc.stderr and not out.exists()


def test_relative_topic_names_are_reported(tmp_path):
    """A bag whose loop topics were recorded as ``odom``, ``reference``, ``cmd_vel``."""
    path = tmp_path / 'relative.mcap'
    with BagWriter(path) as w:
        for i in range(5):
            stamp = ns_to_stamp(i * 10_000_000)
            for topic in ('odom', 'reference'):
                m = Odometry()
                m.header.stamp, m.header.frame_id = stamp, 'odom'
                m.pose.pose.position.x = 0.1 * i
                m.pose.pose.orientation.w = 1.0
                w.write_message(topic, m, 1000 + i)
            c = TwistStamped()
            c.header.stamp = stamp
            c.twist.linear.x = 0.5
            w.write_message('cmd_vel', c, 1000 + i)
    assert namespaces(path) == ['']
    series = series_from_bag(path)
    assert len(series['t']) == 5 and series['pose'][4][0] == pytest.approx(0.4)
