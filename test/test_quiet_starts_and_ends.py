# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
One line for every bad start, quiet normal ends.

Bad starts, with the executables as a user runs them: a ``--params-file`` that does not
exist or does not parse, on every node and on ``bringup`` (rcl's parser raised a traceback,
after an ``[ERROR] [rcl]`` line of its own); ``demo --scenario nope`` (a traceback, and a
``runs/demo-...`` folder left behind); ``bringup --record EXISTING.mcap`` (the refusal, then
the path_visualizer child's ``KeyboardInterrupt`` traceback). Each is one line on stderr and
exit status 2, nothing left behind.

Normal ends print no WARN: the loop run to its ``duration_s`` in lockstep (``bringup
--record``, and four node processes) and in real time (four processes, the others stopped
as ``ros2 launch`` stops them when the plant has finished). Before, the plant warned that
its last messages were not acknowledged (Fast DDS's heartbeat came after the 1 s wait:
``mobile_robot_control/dds.py``), and in real time the controller and the commander warned
that the odometry had stopped. And every node says that it started, with what.
"""

import os
import signal
import subprocess
import time

import pytest

from conftest import CONFIG
from entry_points import command, source_env
from ros_helpers import FIXTURE_BAG, wait_until

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PARAMS = os.path.join(CONFIG, 'paper.yaml')
LOOP = ('reference_cart', 'kinematic_commander', 'dynamic_controller', 'plant_simulator')
NODES = LOOP + ('wheel_odometry', 'recorder', 'player', 'path_visualizer', 'viewer')
BAD = "Couldn't parse params file: '--params-file /nope.yaml'. Error: Error opening YAML file"


def _env():
    # unbuffered: a process's lines are in its output when it is stopped
    return dict(source_env(), RCUTILS_LOGGING_BUFFERED_STREAM='0', PYTHONUNBUFFERED='1')


def _run_all(commands, cwd=None, timeout_s=120):
    """Run the commands side by side; return ``[(status, stdout, stderr)]`` in their order."""
    procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              env=_env(), cwd=cwd) for c in commands]
    outputs = [p.communicate(timeout=timeout_s) for p in procs]
    return [(p.returncode, *o) for p, o in zip(procs, outputs)]


def _one_line(status, out, err):
    """Whether a process exited 2 with one ``error:`` line on stderr and nothing else."""
    return status == 2 and out == '' and err.count('\n') == 1 and err.startswith('error: ')


def test_a_params_file_rcl_cannot_read_is_one_line_on_every_node_and_bringup(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('a: [1, 2\n')
    names = NODES + ('bringup',)
    results = _run_all([command(n) + ['--ros-args', '--params-file', '/nope.yaml']
                        for n in names]
                       + [command('dynamic_controller') + ['--ros-args', '--params-file',
                                                           str(bad)]])
    for name, (status, out, err) in zip(names, results):
        assert (status, out, err) == (2, '', f'error: bad ROS argument: {BAD}\n'), name
    status, out, err = results[-1]
    assert _one_line(status, out, err) and 'Sequences can only be values' in err, err


def test_demo_with_an_unknown_scenario_is_one_line_and_leaves_no_run_folder(tmp_path):
    (status, out, err), = _run_all([command('demo') + ['--scenario', 'nope']], cwd=tmp_path)
    assert _one_line(status, out, err) and "cannot find scenario 'nope'" in err, (out, err)
    assert os.listdir(tmp_path) == []


def test_bringup_refuses_an_existing_bag_in_one_line_before_it_starts_anything(tmp_path):
    bag = tmp_path / 'exists.mcap'
    bag.write_bytes(b'kept')
    (status, out, err), = _run_all([command('bringup') + [
        '--duration', '1', '--record', str(bag), '--ros-args', '--params-file', PARAMS]])
    assert (status, out) == (2, '') and err == (
        f'error: --record {bag} exists; refusing to overwrite it (--overwrite replaces '
        'it)\n'), err
    assert bag.read_bytes() == b'kept'


def _warnings(text):
    return [line for line in text.splitlines()
            if '[WARN]' in line or '[ERROR]' in line or 'Traceback' in line]


def test_a_lockstep_bringup_run_with_its_bag_ends_without_a_warning(tmp_path):
    bag = tmp_path / 'run.mcap'
    (status, out, err), = _run_all([command('bringup') + [
        '--duration', '2', '--quiet', '--record', str(bag), '--ros-args', '--params-file',
        PARAMS, '-p', 'enable_odom_tf:=false']])
    assert status == 0, err
    assert not _warnings(out + err), err
    assert bag.stat().st_size > 0


class _Loop:
    """The four loop nodes as processes, each one's output in a file."""

    def __init__(self, log_dir, realtime):
        self.log_dir, self.procs, self.paths = log_dir, {}, {}
        mode = ['-p', 'time_mode:=realtime'] if realtime else []
        self.args = ['--ros-args', '--params-file', PARAMS, *mode, '-p', 'enable_odom_tf:=false',
                     '-r', f'__ns:=/quiet_{os.getpid()}_{int(realtime)}']

    def start(self, node, *extra):
        path = self.paths[node] = os.path.join(self.log_dir, f'{node}.log')
        with open(path, 'w') as out:
            self.procs[node] = subprocess.Popen(command(node) + self.args + list(extra),
                                                stdout=out, stderr=subprocess.STDOUT,
                                                env=_env())

    def log(self, node):
        with open(self.paths[node], encoding='utf-8') as f:
            return f.read()

    def stop_all(self):
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)


@pytest.mark.parametrize('realtime', [False, pytest.param(True, marks=pytest.mark.serial)],
                         ids=['lockstep', 'realtime'])  # real time: alone
def test_a_loop_of_processes_run_to_its_duration_ends_without_a_warning(tmp_path, realtime):
    """
    The plant finishes, the others get SIGINT at once (as ``ros2 launch`` sends): no WARN.

    In real time the cart starts last, the plant first (it runs on its own wall timer). The
    others get SIGINT when the plant says it has finished, not when its process has ended:
    its end (acknowledgements, clean-up) took over 0.5 s on a loaded machine (CI), and a
    real-time controller whose odometry stops that long warns, rightly (its watchdog).
    """
    loop = _Loop(str(tmp_path), realtime)
    plant = 'plant_simulator'
    try:
        order = (plant, 'kinematic_commander', 'dynamic_controller', 'reference_cart') \
            if realtime else LOOP
        for node in order:
            loop.start(node, *(['-p', 'duration_s:=3.0'] if node == plant else []))
        assert wait_until(lambda: 'finished after' in loop.log(plant)
                          or loop.procs[plant].poll() is not None, 180.0), loop.log(plant)
        for node in LOOP[:-1]:
            loop.procs[node].send_signal(signal.SIGINT)
        status = loop.procs[plant].wait(timeout=180)
        statuses = {n: loop.procs[n].wait(timeout=60) for n in LOOP[:-1]}
    finally:
        loop.stop_all()
    logs = {n: loop.log(n) for n in LOOP}
    assert status == 0 and 'finished after 3 s simulated' in logs[plant], logs[plant]
    assert statuses == dict.fromkeys(LOOP[:-1], 0), logs
    for node, text in logs.items():
        assert not _warnings(text), (node, text)


def test_every_node_says_that_it_started_and_with_what(tmp_path):
    """Each node logs one start-up line, with its essentials; then SIGINT ends it, 0."""
    env = _env()
    expect = {
        'reference_cart': 'circle: v_r = 0.5 m/s', 'kinematic_commander': 'eq. 9',
        'dynamic_controller': 'controller robust_adaptive',
        'plant_simulator': 'dynamic plant on cmd_wrench',
        'wheel_odometry': 'odom (odom -> base_link) from the wheel speeds of right_wheel_joint '
                          '(right) and left_wheel_joint (left) on joint_states; r = 0.165 m',
        'recorder': f'recording to {tmp_path / "r.mcap"}: every topic',
        'player': 'playing', 'path_visualizer': 'drawing odom and reference',
        'viewer': 'Foxglove WebSocket server'}
    extra = {'recorder': ['-p', f'output:={tmp_path / "r.mcap"}'],
             'player': ['-p', f'bag:={FIXTURE_BAG}', '-p', 'rate:=0.01'],
             'viewer': ['-p', 'port:=0'],
             'plant_simulator': ['-p', 'start_min_subscribers:=100']}
    procs, paths = {}, {}
    try:
        for node in NODES:
            paths[node] = tmp_path / f'{node}.log'
            with open(paths[node], 'w') as out:
                procs[node] = subprocess.Popen(
                    command(node) + ['--ros-args', '--params-file', PARAMS,
                                     '-r', f'__ns:=/started_{os.getpid()}',
                                     *extra.get(node, [])],
                    stdout=out, stderr=subprocess.STDOUT, env=env)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not all(
                expect[n] in paths[n].read_text() for n in NODES):
            time.sleep(0.2)
        for p in procs.values():
            p.send_signal(signal.SIGINT)
        statuses = {n: p.wait(timeout=60) for n, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    for node in NODES:
        text = paths[node].read_text()
        assert expect[node] in text, (node, text)
    assert statuses == dict.fromkeys(NODES, 0), statuses
