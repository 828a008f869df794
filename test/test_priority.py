# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``realtime_priority``: a node process's threads under ``SCHED_FIFO``, or one warning.

A node process started with ``-p realtime_priority:=N`` runs every thread (the executor's,
the middleware's, the EventsExecutor's timers') under ``SCHED_FIFO`` at ``N``, as the kernel
reports in ``/proc``; with the default 0 they stay on the default scheduler. Where the kernel
refuses (no ``CAP_SYS_NICE``: the process is started without it, and with an ``rtprio`` limit
of 0), the node says so once and runs on, on the default scheduler.
"""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest

from conftest import CONFIG

pytestmark = [pytest.mark.ros, pytest.mark.slow]

PARAMS = os.path.join(CONFIG, 'paper.yaml')
NODE = 'kinematic_commander'


def _fifo_allowed():
    """Whether a child process may take SCHED_FIFO here (root, or CAP_SYS_NICE)."""
    code = 'import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))'
    return subprocess.run([sys.executable, '-c', code], capture_output=True).returncode == 0


def _start(tmp_path, *args, prefix=()):
    log = tmp_path / 'node.log'
    env = dict(os.environ, RCUTILS_LOGGING_BUFFERED_STREAM='0', PYTHONUNBUFFERED='1')
    with open(log, 'w') as out:
        proc = subprocess.Popen([*prefix, sys.executable, '-m',
                                 f'mobile_robot_control.nodes.{NODE}', '--ros-args',
                                 '--params-file', PARAMS, *args],
                                stdout=out, stderr=subprocess.STDOUT, env=env)
    return proc, log


def _wait_for(proc, log, text, timeout_s=60.0):
    """Wait until the node's output has a line with ``text`` (bounded); return the output."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None:
        out = log.read_text()
        if text in out:
            return out
        time.sleep(0.05)
    raise AssertionError(f'{text!r} not said (exit {proc.poll()}): {log.read_text()}')


def _policies(pid):
    """Return ``{tid: (policy, priority)}`` of every thread of process ``pid``."""
    out = {}
    for tid in os.listdir(f'/proc/{pid}/task'):
        try:
            out[int(tid)] = (os.sched_getscheduler(int(tid)),
                             os.sched_getparam(int(tid)).sched_priority)
        except ProcessLookupError:
            pass
    return out


def _stop(proc):
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        raise


def test_every_thread_runs_under_sched_fifo_at_the_priority(tmp_path):
    """realtime_priority 3: all threads SCHED_FIFO 3 (/proc), and SIGINT ends it with 0."""
    if not _fifo_allowed():
        pytest.skip('SCHED_FIFO is not permitted here (no CAP_SYS_NICE, rtprio limit 0)')
    proc, log = _start(tmp_path, '-p', 'realtime_priority:=3')
    try:
        out = _wait_for(proc, log, 'SCHED_FIFO priority 3 on the')
        threads = _policies(proc.pid)
        assert len(threads) > 3, threads   # the middleware's threads too
        assert set(threads.values()) == {(os.SCHED_FIFO, 3)}, threads
        assert 'refused' not in out
    finally:
        rc = _stop(proc)
    assert rc == 0, log.read_text()


def test_by_default_the_threads_stay_on_the_default_scheduler(tmp_path):
    """realtime_priority 0 (the default): no thread is real time, nothing is said of it."""
    proc, log = _start(tmp_path)
    try:
        out = _wait_for(proc, log, 'waits for reference/accel')  # its start-up line
        assert set(p for p, _ in _policies(proc.pid).values()) == {os.SCHED_OTHER}
        assert 'SCHED_FIFO' not in out
    finally:
        rc = _stop(proc)
    assert rc == 0, log.read_text()


def test_a_refused_priority_is_one_warning_and_the_node_runs_on(tmp_path):
    """Without CAP_SYS_NICE and an rtprio limit of 0: one warning, default scheduler, alive."""
    setpriv, prlimit = shutil.which('setpriv'), shutil.which('prlimit')
    if not (setpriv and prlimit):
        pytest.skip('setpriv and prlimit (util-linux) are needed to start a process without '
                    'CAP_SYS_NICE')
    prefix = (prlimit, '--rtprio=0', setpriv, '--inh-caps=-sys_nice',
              '--bounding-set=-sys_nice', '--')
    probe = subprocess.run([*prefix, sys.executable, '-c', 'import os; os.sched_setscheduler('
                            '0, os.SCHED_FIFO, os.sched_param(1))'], capture_output=True)
    if probe.returncode == 0:
        pytest.skip('SCHED_FIFO is permitted even without CAP_SYS_NICE here')
    proc, log = _start(tmp_path, '-p', 'realtime_priority:=3', prefix=prefix)
    try:
        out = _wait_for(proc, log, 'realtime_priority 3: SCHED_FIFO refused')
        _wait_for(proc, log, 'waits for reference/accel')
        assert out.count('SCHED_FIFO refused') == 1
        assert set(p for p, _ in _policies(proc.pid).values()) == {os.SCHED_OTHER}
        assert proc.poll() is None, 'the node runs on'
    finally:
        rc = _stop(proc)
    assert rc == 0, log.read_text()


CLEAN_UP_CHILD = """
import os, sys, threading
from mobile_robot_control.nodes.executor import default_scheduler
stop = threading.Event()
threads = [threading.Thread(target=stop.wait) for _ in range(3)]
for t in threads:
    t.start()
for tid in os.listdir('/proc/self/task'):
    os.sched_setscheduler(int(tid), os.SCHED_FIFO, os.sched_param(3))
before = {os.sched_getscheduler(int(t)) for t in os.listdir('/proc/self/task')}
default_scheduler()
tasks = os.listdir('/proc/self/task')   # counted while the threads still wait
after = {os.sched_getscheduler(int(t)) for t in tasks}
stop.set()
print(len(tasks), sorted(before), sorted(after))
"""


def test_the_clean_up_runs_on_the_default_scheduler():
    """
    clean_up's first step puts every SCHED_FIFO thread of the process back on SCHED_OTHER.

    In a child process of four threads or more (numpy's too), all under SCHED_FIFO 3: a
    teardown under FIFO hung in destroy_node (a middleware thread that waits busily never
    gives way without time slices).
    """
    if not _fifo_allowed():
        pytest.skip('SCHED_FIFO is not permitted here (no CAP_SYS_NICE, rtprio limit 0)')
    out = subprocess.run([sys.executable, '-c', CLEAN_UP_CHILD], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    count, policies = out.stdout.split(maxsplit=1)
    assert int(count) >= 4 and policies == f'[{os.SCHED_FIFO}] [{os.SCHED_OTHER}]\n', out.stdout
