# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Monte Carlo and tuning on Dask: the same numbers in-process and on a 2-worker cluster."""

import http.server
import json
import os
import subprocess
import sys
import threading

import numpy as np
import pytest

from entry_points import command, REPO, source_env
from mobile_robot_control.analysis import distributed, montecarlo, tune
from mobile_robot_control.core.batch import simulate_batch
from mobile_robot_control.core.scenario import load_scenario

UNCERTAIN = os.path.join(REPO, 'config', 'uncertain.yaml')
MC = ['--n', '7', '--seed', '3', '--duration', '1', '--controllers', 'robust_adaptive',
      'computed_torque', '--extra-scenarios', '--rates', '--no-check', '--batch-size', '3']


def test_batches_are_consecutive_and_cover_every_plant():
    """The split depends on n and the batch size only; joined, the plants are in order."""
    assert distributed.split(7, 3) == [slice(0, 3), slice(3, 6), slice(6, 7)]
    assert distributed.split(3, 10) == [slice(0, 3)]
    with pytest.raises(ValueError):
        distributed.split(3, 0)


@pytest.mark.slow
def test_batches_in_process_equal_one_whole_batch():
    """Cut into batches and joined, the metrics equal the whole batch's, bit for bit."""
    sc = load_scenario(UNCERTAIN)
    plants = montecarlo.draw_plants(sc.values['plant_simulator'], 5, 11)
    whole = simulate_batch(sc, 1.0, plants)
    with distributed.BatchRunner(workers=0, batch_size=2, progress=None) as runner:
        parts = runner.simulate(sc, 1.0, plants)
    assert parts.n == 5
    for key, val in whole.metrics.items():
        assert np.array_equal(np.asarray(val), np.asarray(parts.metrics[key])), key


def _summary(path):
    return json.loads((path / 'montecarlo.json').read_text())


def _numba_threads():
    import numba
    return numba.get_num_threads()


@pytest.mark.slow
def test_each_worker_of_a_local_cluster_runs_the_compiled_loop_on_one_thread(monkeypatch):
    """Single-thread workers: the batch's compiled loop (one thread per core) gets one each."""
    monkeypatch.setenv('NUMBA_NUM_THREADS', '2')  # what this process would give the workers
    with distributed.BatchRunner(workers=2, progress=None) as runner:
        threads = runner.client.run(_numba_threads)
    assert list(threads.values()) == [1, 1]


@pytest.mark.slow
def test_montecarlo_on_a_two_worker_cluster_equals_the_in_process_run(tmp_path):
    """``montecarlo --workers 2`` and ``--no-dask``: the same summary, number for number."""
    runs = {}
    for name, opts in (('here', ['--no-dask']), ('cluster', ['--workers', '2'])):
        out = tmp_path / name
        proc = subprocess.run(command('montecarlo') + MC + opts + ['--out', str(out)],
                              capture_output=True, text=True, env=source_env(), timeout=300)
        assert proc.returncode == 0, proc.stderr
        # a progress line per finished batch: 3 batches of each controller
        for c in ('robust_adaptive', 'computed_torque'):
            done = {line.split(': batch ')[1].split(' ')[0] for line in
                    proc.stderr.splitlines() if f'{c}: batch ' in line and '/3 done (' in line}
            assert done == {'1/3', '2/3', '3/3'}, proc.stderr
        runs[name] = _summary(out)
    assert 'local Dask cluster of 2' in proc.stderr
    assert runs['here'] == runs['cluster']
    assert runs['here']['controllers']['robust_adaptive']['vel_err_rms_steady']['max'] > 0


@pytest.mark.slow
def test_montecarlo_on_mujoco_on_a_two_worker_cluster_equals_the_in_process_run(tmp_path):
    """``--engine mujoco``: the MuJoCo robots' summary is the same here and on 2 workers."""
    runs = {}
    for name, opts in (('here', ['--no-dask']), ('cluster', ['--workers', '2'])):
        out = tmp_path / name
        proc = subprocess.run(command('montecarlo') + MC + opts + [
            '--engine', 'mujoco', '--out', str(out)], capture_output=True, text=True,
            env=source_env(), timeout=300)
        assert proc.returncode == 0, proc.stderr
        runs[name] = _summary(out)
    assert runs['here'] == runs['cluster']
    assert runs['here']['engine'] == 'mujoco'
    assert 'floor_friction' in runs['here']['ranges']


@pytest.mark.slow
def test_tuning_on_a_two_worker_cluster_equals_the_in_process_run(tmp_path):
    """The same seed, in-process or on 2 workers: the same trials, the same gains."""
    tiny = ['--trials', '3', '--plants', '4', '--duration', '1', '--holdout', '4',
            '--batch-size', '2']
    results = []
    for opts in (['--no-dask'], ['--workers', '2']):
        args = tune._parser().parse_args(tiny + opts + ['--out', str(tmp_path / 't.yaml')])
        results.append(tune.run(args))
    a, b = results
    assert [h['objective'] for h in a['history']] == [h['objective'] for h in b['history']]
    assert a['best'] == b['best']
    assert a['held_out'] == b['held_out']


@pytest.fixture(scope='module')
def http_server():
    """Return the address of a plain HTTP server on 127.0.0.1 (not Dask), served meanwhile."""
    server = http.server.ThreadingHTTPServer(('127.0.0.1', 0), http.server.BaseHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f'tcp://127.0.0.1:{server.server_address[1]}'
    server.shutdown()
    server.server_close()


@pytest.mark.slow
@pytest.mark.parametrize('name, address, reason', [
    (name, 'localhost', 'is not an address like tcp://host:8786')
    for name in ('montecarlo', 'tune')] + [
    # the connection is the same in tune (distributed.BatchRunner): each failing one once
    ('montecarlo', 'tcp://127.0.0.1:9', 'cannot connect to tcp://127.0.0.1:9'),
    ('montecarlo', 'http', 'no Dask scheduler answered within 5 s')])
def test_a_bad_scheduler_address_is_one_line_and_exit_2(tmp_path, name, address, reason,
                                                        request):
    """
    Nothing answers there, another service does, or it is no address: one line, exit 2.

    The HTTP server accepts the connection and never speaks Dask: a client would wait on it
    forever; the scheduler is asked who it is with a deadline first (distributed.probe).
    """
    if address == 'http':
        address = request.getfixturevalue('http_server')
    args = ['--scheduler', address, '--out', str(tmp_path / 'out')]
    args += (['--n', '2', '--duration', '1'] if name == 'montecarlo'
             else ['--trials', '1', '--plants', '1', '--holdout', '1', '--duration', '1'])
    proc = subprocess.run(command(name) + args, capture_output=True, text=True,
                          env=source_env(), timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and reason in lines[0], lines
    assert not (tmp_path / 'out').exists() or not os.listdir(tmp_path / 'out')


@pytest.mark.slow
def test_the_core_does_not_import_dask_or_optuna():
    """Importing the core and the batch simulator leaves dask and optuna unimported."""
    code = ('import sys, mobile_robot_control.core.batch, mobile_robot_control.core.simulate, '
            'mobile_robot_control.analysis.distributed, mobile_robot_control.analysis.tune; '
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('dask', 'distributed', 'optuna')))")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         env=source_env(), timeout=120, check=True).stdout
    assert out.strip() == '[]'
