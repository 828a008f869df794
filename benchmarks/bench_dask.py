# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Monte Carlo on Dask distributed: plants per second on one process, one and two workers.

The Monte Carlo's plants (``montecarlo.draw_plants``: uncertain.yaml's ranges, seed 1) are
run with the robust adaptive controller, ``--duration`` seconds each, in batches of
``--batch-size`` (:class:`~mobile_robot_control.analysis.distributed.BatchRunner`): in this
process, then on a ``LocalCluster`` of one and of two single-thread worker processes. Each
cluster is started before its clock starts (its start-up time is given apart). The table
gives the wall time, plants per second, the scaling ratio two workers / one worker, and
whether every metric of every plant equals the single-process run's (the largest absolute
difference). Markdown on stdout, progress on stderr; each configuration runs once.

The default (``make bench``), 1,000 plants of 30 s in batches of 250 (3e7 robot-steps per
configuration), takes about a minute on the 2-core machine; ``--full`` (``make bench
FULL=1``) is the full size, 100,000 plants in batches of 10,000 with ``--side-by-side``
(70 min here: 45 for the single process beside one worker, 25 for two workers). The section
says which size ran. Goals: the same numbers everywhere, bit for bit.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import multiprocessing
import os
import sys
import time
from types import SimpleNamespace

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
sys.path.insert(0, HERE)

from run_all import write_goals  # noqa: E402
from mobile_robot_control.analysis.distributed import BatchRunner  # noqa: E402
from mobile_robot_control.analysis.montecarlo import draw_plants, scaled_ranges  # noqa: E402
from mobile_robot_control.core.scenario import load_scenario  # noqa: E402


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def _load():
    try:
        return ', '.join(f'{x:.2f}' for x in os.getloadavg())
    except OSError:
        return 'unknown'


def run(workers, scenario, plants, duration, batch_size):
    """Return ``(metrics, wall of the study [s], cluster start-up [s])``."""
    t0 = time.perf_counter()
    with BatchRunner(workers=workers, batch_size=batch_size, progress=log) as runner:
        t1 = time.perf_counter()
        res = runner.simulate(scenario, duration, plants, controller='robust_adaptive',
                              label=f'{workers} worker(s)' if workers else 'in-process')
        t2 = time.perf_counter()
    return res, t2 - t1, t1 - t0


def _reference(n, seed, duration, batch_size):
    """Run the single-process study in a child process; return ``(metrics, wall [s])``."""
    scenario, plants = _study(n, seed)
    res, wall, _ = run(0, scenario, plants, duration, batch_size)
    return res.metrics, wall


def _study(n, seed):
    scenario = load_scenario(os.path.join(os.path.dirname(HERE), 'config', 'uncertain.yaml'))
    return scenario, draw_plants(scenario.values['plant_simulator'], n, seed,
                                 scaled_ranges(scenario))


def largest_difference(a, b):
    """Return the largest absolute difference over every metric array (0.0: bit for bit)."""
    worst = 0.0
    for key, x in a.metrics.items():
        x, y = np.asarray(x, dtype=float), np.asarray(b.metrics[key], dtype=float)
        if not np.array_equal(x, y, equal_nan=True):
            worst = max(worst, float(np.nanmax(np.abs(x - y))))
    return worst


def main(argv=None):
    """Run the three configurations; print the markdown section."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--n', type=int, default=1_000, help='plants')
    ap.add_argument('--duration', type=float, default=30.0, help='simulated time [s]')
    ap.add_argument('--batch-size', type=int, default=250, help='plants per batch')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--side-by-side', action='store_true',
                    help='run the single-process study in a child process at the same time '
                         'as the one-worker cluster (each on one of two cores), then two '
                         'workers alone')
    ap.add_argument('--full', action='store_true',
                    help='100,000 plants in batches of 10,000, side by side')
    ap.add_argument('--goals', default=None, help='append the goals met/missed (JSON lines)')
    args, _ = ap.parse_known_args(argv)
    if args.full:
        args.n, args.batch_size, args.side_by_side = 100_000, 10_000, True
    scenario, plants = _study(args.n, args.seed)
    load_before = _load()
    rows = {}
    if args.side_by_side:
        log(f'== {args.n} plants, {args.duration:g} s: single process and 1 worker at once')
        ctx = multiprocessing.get_context('spawn')
        with ProcessPoolExecutor(1, mp_context=ctx) as pool:
            ref = pool.submit(_reference, args.n, args.seed, args.duration, args.batch_size)
            rows[1] = run(1, scenario, plants, args.duration, args.batch_size)
            metrics, wall = ref.result()
        rows[0] = (SimpleNamespace(metrics=metrics), wall, 0.0)
        log(f'   single {rows[0][1]:.1f} s, 1 worker {rows[1][1]:.1f} s')
        order = (2,)
    else:
        order = (0, 1, 2)
    for workers in order:
        log(f'== {args.n} plants, {args.duration:g} s, workers {workers}')
        rows[workers] = run(workers, scenario, plants, args.duration, args.batch_size)
        log(f'   {rows[workers][1]:.1f} s')
    base = rows[0][0]
    steps = args.n * args.duration * scenario.values['plant_simulator']['physics_rate_hz']
    lines = [
        '## Monte Carlo on Dask distributed (eq. 12)', '',
        f'{args.n:,} plants of the Monte Carlo (uncertain.yaml\'s ranges, seed {args.seed}), '
        f'{args.duration:g} s each with the robust adaptive controller '
        f'({steps:.3g} robot-steps), in batches of {args.batch_size} '
        '(`benchmarks/bench_dask.py`). A cluster is `distributed.LocalCluster` of single-thread '
        'worker processes on this machine, started before the clock starts. '
        + ('The single-process run and the one-worker cluster ran at the same time (a child '
           'process and the worker, one core each), then the two-worker cluster alone. '
           if args.side_by_side else '')
        + f'Load average (1, 5, 15 min) before: {load_before}; after: {_load()}.', '',
        '| run | wall time [s] | plants per second | speed-up over 1 worker | cluster start-up '
        '[s] | largest difference from the single-process run |',
        '|---|---|---|---|---|---|']
    same = True
    for workers, label in ((0, 'single process (no Dask; the compiled loop on every core)'),
                           (1, 'Dask, 1 worker'), (2, 'Dask, 2 workers')):
        res, wall, start = rows[workers]
        diff = largest_difference(base, res)
        same &= diff == 0.0
        speed = '-' if workers == 0 else f'{rows[1][1] / wall:.2f}x'
        start_text = '-' if workers == 0 else f'{start:.1f}'
        diff_text = '0 (bit for bit)' if diff == 0.0 else f'{diff:.1e}'
        lines.append(f'| {label} | {wall:.1f} | {args.n / wall:,.0f} | {speed} | '
                     f'{start_text} | {diff_text} |')
    ratio = rows[1][1] / rows[2][1]
    lines += ['', f'Scaling ratio two workers / one worker: **{ratio:.2f}** (ideal 2 on the 2 '
              'cores; what the other work on the machine takes comes off it).', '']
    print('\n'.join(lines))
    write_goals(args.goals, 'Dask', [('Monte Carlo on 1 and 2 Dask workers = in one process, '
                                      'bit for bit', same)])
    return 0


if __name__ == '__main__':
    sys.exit(main())
