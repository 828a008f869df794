# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The half-built Fast DDS segments ``shm`` finds, and the ones it leaves alone."""

import json
import os
import shutil
import struct
import subprocess
import sys

import pytest
from mobile_robot_control.shm import half_built_segments, remove_half_built_segments


def _segment(folder, name, word=None, age_s=60.0):
    path = folder / name
    path.write_bytes(b'' if word is None else struct.pack('=I', word) + bytes(60))
    t = os.stat(path).st_mtime - age_s
    os.utime(path, (t, t))
    return str(path)


def test_only_old_fast_dds_segments_not_marked_built_are_half_built(tmp_path):
    empty = _segment(tmp_path, 'fastrtps_port7000')              # died before it was sized
    building = _segment(tmp_path, 'fastrtps_port7911', word=1)  # died while it was built
    _segment(tmp_path, 'fastrtps_port7913', word=2)             # built
    _segment(tmp_path, 'fastrtps_0c496f0c43a7f152', word=2)     # built
    _segment(tmp_path, 'fastrtps_port7001', age_s=0.0)          # being created right now
    _segment(tmp_path, 'fastrtps_port7000_el')                  # a lock file, always empty
    _segment(tmp_path, 'other_segment')                         # not Fast DDS's
    assert half_built_segments(str(tmp_path)) == [empty, building]
    assert remove_half_built_segments(str(tmp_path)) == [empty, building]
    assert sorted(os.listdir(tmp_path)) == [
        'fastrtps_0c496f0c43a7f152', 'fastrtps_port7000_el', 'fastrtps_port7001',
        'fastrtps_port7913', 'other_segment']


def test_no_folder_no_segments(tmp_path):
    assert half_built_segments(str(tmp_path / 'absent')) == []


IN_PRIVATE_SHM = r"""
import json, os, subprocess, sys, time
from mobile_robot_control.shm import remove_half_built_segments
NODE = 'import rclpy; rclpy.init(); rclpy.create_node("probe"); print("created", flush=True)'

def start_a_node(bound_s):
    proc = subprocess.Popen([sys.executable, '-c', NODE], stdout=subprocess.PIPE, text=True)
    try:
        out, _ = proc.communicate(timeout=bound_s)
        return out.strip()
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        return 'not created within %g s' % bound_s

remnant = '/dev/shm/fastrtps_port7000'
open(remnant, 'w').close()           # created, never sized: its creator died there
t = time.time() - 60.0
os.utime(remnant, (t, t))
plant = subprocess.Popen([sys.argv[1], '--ros-args', '-r', '__ns:=/remnant'],
                         stderr=subprocess.PIPE, text=True)
said = plant.stderr.readline().strip()  # the node's first line, before rclpy.init
plant.kill()
plant.wait()
result = {'the node says': said,
          'with the remnant': start_a_node(5.0),
          'removed': remove_half_built_segments(),
          'after': start_a_node(60.0)}
print(json.dumps(result))
"""


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.skipif(shutil.which('unshare') is None, reason='needs unshare (util-linux)')
def test_a_half_built_port_hangs_every_new_node_until_it_is_removed():
    """
    In a mount namespace of its own (a private ``/dev/shm``: the machine's is not touched).

    With an empty ``fastrtps_port7000`` left behind, a node executable says so in its first
    line (before ``rclpy.init``, where it will wait), a new node does not come up (it waits
    in ``rcl_node_init`` without end; here it is given 5 s, some 15 times its usual start);
    once ``remove_half_built_segments`` has removed it, a node comes up.
    """
    probe = subprocess.run(['unshare', '-m', 'sh', '-c', 'mount -t tmpfs tmpfs /dev/shm'],
                           capture_output=True, text=True, timeout=60)
    if probe.returncode != 0:
        pytest.skip(f'no private mount namespace here: {probe.stderr.strip()[:200]}')
    exe = os.path.join(sys.prefix, 'bin', 'plant_simulator')
    if not os.path.exists(exe):
        pytest.skip(f'{exe} is not installed (make venv links it)')
    proc = subprocess.run(['unshare', '-m', 'sh', '-c',
                           'mount -t tmpfs tmpfs /dev/shm && exec "$0" -c "$1" "$2"',
                           sys.executable, IN_PRIVATE_SHM, exe],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    said = result.pop('the node says')
    assert said.startswith('warning: /dev/shm/fastrtps_port7000 left half-built') and \
        'remove it' in said, said
    assert result == {'with the remnant': 'not created within 5 s',
                      'removed': ['/dev/shm/fastrtps_port7000'],
                      'after': 'created'}, proc.stderr
