# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Dask faults are lines, not hangs: workers killed under a running ``montecarlo``.

A real scheduler and two workers on 127.0.0.1, started here with Dask's own ``dask
scheduler`` and ``dask worker`` (no nanny: a killed worker stays dead, as a machine that is
gone). The test watches the scheduler with a client of its own and kills a worker (SIGKILL)
once it holds a batch of the run: one warning line, the batch recomputed on the other
worker, the run complete. Then the last worker, under a second run: one line, exit 1, after
``--worker-timeout``.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

from entry_points import command, source_env
import pytest

pytestmark = [pytest.mark.slow, pytest.mark.timeout(240)]

DASK = os.path.join(os.path.dirname(sys.executable), 'dask')
RUN = ['--n', '2', '--batch-size', '1', '--duration', '20', '--controllers', 'robust_adaptive',
       '--extra-scenarios', '--rates', '--no-check']


class Lines:
    """The stderr lines of a running process, collected by a thread."""

    def __init__(self, proc):
        self.proc = proc
        self.lines = []
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        for line in self.proc.stderr:
            self.lines.append(line.rstrip('\n'))

    def finish(self):
        """Wait for the process's end; return ``(exit code, lines)``."""
        code = self.proc.wait()
        self.thread.join()
        return code, self.lines


def _until(condition, what, poll_s=0.05):
    """Wait for ``condition()`` to hold (the test's timeout bounds it); return its value."""
    while True:
        value = condition()
        if value:
            return value
        time.sleep(poll_s)


@pytest.fixture
def cluster(tmp_path):
    """Start a scheduler and two workers; yield ``(address, client, {worker: Popen})``."""
    from dask.distributed import Client
    env = dict(source_env(), NUMBA_NUM_THREADS='1')
    procs = []
    file = tmp_path / 'scheduler.json'

    def start(*args):
        proc = subprocess.Popen([DASK, *args], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        procs.append(proc)
        return proc

    start('scheduler', '--host', '127.0.0.1', '--port', '0', '--no-dashboard',
          '--scheduler-file', str(file))
    _until(lambda: file.exists() and file.stat().st_size > 0, 'the scheduler file')
    address = json.loads(file.read_text())['address']
    workers = [start('worker', '--scheduler-file', str(file), '--nthreads', '1', '--no-nanny',
                     '--no-dashboard', '--name', f'w{i}') for i in range(2)]
    client = Client(address, timeout=30)
    try:
        client.wait_for_workers(2, timeout=120)
        by_pid = {p.pid: p for p in workers}
        # each worker's process, by its address
        yield address, client, {w: by_pid[pid] for w, pid in client.run(os.getpid).items()}
    finally:
        client.close()
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
            proc.wait()


def _kill_a_worker_holding_a_batch(client, workers):
    """Wait until a worker computes a batch of the run; kill its process (SIGKILL)."""
    def holder():
        busy = [w for w, keys in client.processing().items()
                if any(str(k).startswith('run_one') for k in keys)]
        return busy[0] if busy else None
    address = _until(holder, 'a worker holding a batch')
    workers[address].send_signal(signal.SIGKILL)
    workers[address].wait()
    return address


def _montecarlo(address, out, *extra):
    return Lines(subprocess.Popen(command('montecarlo') + RUN + [
        '--scheduler', address, '--out', str(out), *extra], env=source_env(),
        stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True))


def test_a_lost_worker_is_a_warning_and_every_worker_lost_is_one_line(cluster, tmp_path):
    address, client, workers = cluster
    run = _montecarlo(address, tmp_path / 'one')
    killed = _kill_a_worker_holding_a_batch(client, workers)
    code, lines = run.finish()
    assert code == 0, lines
    warnings = [line for line in lines if line.startswith('warning: ')]
    assert len(warnings) == 1 and f'Dask worker {killed} lost with batch' in warnings[0], lines
    assert 'recomputed on the others (1 worker left)' in warnings[0]
    done = {line.split(': batch ')[1].split(' ')[0] for line in lines if ': batch ' in line}
    assert done == {'1/2', '2/2'}, lines
    # the last worker, under a second run: no worker left for 2 s is the end of the run
    run = _montecarlo(address, tmp_path / 'two', '--worker-timeout', '2')
    killed = _kill_a_worker_holding_a_batch(client, workers)
    code, lines = run.finish()
    assert code == 1, lines
    assert lines[-1].startswith('error: robust_adaptive: every Dask worker is lost'), lines
    assert 'no worker for 2 s' in lines[-1]
    assert any(f'Dask worker {killed} lost' in line for line in lines), lines
