# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The MuJoCo plant: as a node, and under the Monte Carlo; a markdown section.

(a) The plant node in lockstep on the uncertain scenario (friction, disturbance, noise,
20 N m motors; physics at 1 kHz), MuJoCo beside eq. 12: alone, answered by a bare wrench
node, and with the other three nodes in one process; goal >= 20x real time (100 steps/s).
(b) The Monte Carlo's cost per robot-step on MuJoCo (``simulate_batch`` with the MuJoCo
batch, :mod:`mobile_robot_control.physics.mujoco_batch`: the controller of each period
included) on one thread, against ``mujoco.mj_step`` of the same model alone (the floor: one
robot, its steps in one call), the two alternating; goal <= 1.5x. (c) ``montecarlo``'s
study on MuJoCo: ``--n`` robots (the Monte Carlo's ranges and floors) for ``--duration``
seconds with the robust adaptive controller, in batches of ``--batch-size`` on a local Dask
cluster of two single-thread workers; its wall time, and its first batch run again in this
process: the same numbers, bit for bit. Markdown on stdout, progress on stderr.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)

from run_all import write_goals  # noqa: E402

UNCERTAIN = os.path.join(REPO, 'config', 'uncertain.yaml')
GOAL_REAL_TIME = 20.0
GOAL_FLOOR = 1.5
MEASURE = {
    'plant alone eq12': "b.plant_alone('eq12', steps=2000)",
    'plant alone mujoco': "b.plant_alone('mujoco', steps=2000)",
    'loop eq12': "b.lockstep_one_process(executor='events', intra_process=True, steps=2000, "
                 'config=b.UNCERTAIN)',
    'loop mujoco': "b.lockstep_one_process(executor='events', intra_process=True, "
                   "steps=2000, engine='mujoco', config=b.UNCERTAIN)",
    'mj step': 'b.mj_step_us()',
}

# the cost per robot-step (b), in a fresh process: the batch on one thread, then the floor
COST = r'''
import json, sys, time
import mujoco
import numpy as np
from mobile_robot_control.analysis.montecarlo import draw_plants, on_engine, scaled_ranges
from mobile_robot_control.core.batch import simulate_batch
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.physics.mujoco_batch import MujocoBatchPlant
n, duration = int(sys.argv[2]), float(sys.argv[3])
sc = on_engine(load_scenario(sys.argv[1]), 'mujoco')
plants = draw_plants(sc.values['plant_simulator'], n, 1, scaled_ranges(sc))
built = {}
def one_thread(p, total_steps, sub):
    c0 = time.process_time()
    plant = MujocoBatchPlant(p, total_steps, sub, threads=1)
    built['cpu'] = time.process_time() - c0
    return plant
simulate_batch(sc, 0.05, draw_plants(sc.values['plant_simulator'], 2, 1, scaled_ranges(sc)),
               plant_factory=one_thread)   # compiled code loaded: not the batch's work
def floor_us(model, n=20000):   # robot 0's model alone, its steps in one call [CPU us]
    data = mujoco.MjData(model)
    mujoco.mj_resetData(model, data)
    mujoco.mj_step(model, data, 300)
    c0 = time.process_time()
    mujoco.mj_step(model, data, n)
    return (time.process_time() - c0) / n * 1e6
model = MujocoBatchPlant(draw_plants(sc.values['plant_simulator'], 1, 1, scaled_ranges(sc)),
                         10, 10, threads=1).models[0]
before = floor_us(model)
c0 = time.process_time()
res = simulate_batch(sc, duration, plants, plant_factory=one_thread)
cpu = time.process_time() - c0 - built['cpu']
assert not res.diverged.any()
steps = n * round(duration * 1000.0)
floor = min(before, floor_us(model))
print(json.dumps({'us': cpu / steps * 1e6, 'floor_us': floor,
                  'build_ms': built['cpu'] / n * 1e3}))
'''


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def _fresh(code, args, timeout_s=900):
    from bench_ros import _env
    proc = subprocess.run([sys.executable, '-c', code, *map(str, args)], capture_output=True,
                          text=True, timeout=timeout_s, env=_env(), cwd=REPO)
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-1:] or ['(no output)']
        raise RuntimeError(tail[0])
    return json.loads(proc.stdout.strip().splitlines()[-1])


def node_rows(repeats, goals):
    """Part (a): the plant node's lockstep rate, MuJoCo beside eq. 12."""
    import bench_ros
    runs = {k: [] for k in MEASURE}
    for r in range(repeats):
        for key in MEASURE:
            code = ('import json, sys; sys.path.insert(0, %r); import bench_ros as b; '
                    'b._claim_environment(); print(json.dumps(%s)); sys.stdout.flush(); '
                    'import os; os._exit(0)' % (HERE, MEASURE[key]))
            try:
                runs[key].append(_fresh(code, []))
            except (RuntimeError, subprocess.TimeoutExpired) as e:
                log(f'  {key}: not measured: {e}')
            log(f'  (a) run {r + 1}/{repeats}: {key} done')
    m = {k: (statistics.median(v) if not isinstance(v[0], dict) else
             {f: statistics.median(x[f] for x in v) for f in v[0]})
         for k, v in runs.items() if v}
    del bench_ros
    out = ['### (a) The plant node in lockstep, MuJoCo beside eq. 12', '',
           'Uncertain scenario (friction, disturbance, noise, 20 N m motors), physics at 1 kHz, '
           f'control at 100 Hz (real time: 100 steps/s); median of {repeats} runs, each in a '
           'fresh process.', '',
           '| loop | eq12 [steps/s] | mujoco [steps/s] | mujoco x real time | goal |',
           '|---|---|---|---|---|']
    for label, a, b in (('the plant node, answered by a bare wrench node (EventsExecutor, '
                         'over DDS)', 'plant alone eq12', 'plant alone mujoco'),
                        ('the four nodes, one process, EventsExecutor, `--intra-process`',
                         'loop eq12', 'loop mujoco')):
        if b not in m:
            out.append(f'| {label} | n/a | n/a | | not measured |')
            goals.append((f'MuJoCo plant >= {GOAL_REAL_TIME:g}x real time: {label}', False))
            continue
        x = m[b] / 100.0
        ok = x >= GOAL_REAL_TIME
        goals.append((f'MuJoCo plant >= {GOAL_REAL_TIME:g}x real time: {label}', ok))
        eq = f'{m[a]:.0f}' if a in m else 'n/a'
        verdict = '**met**' if ok else '**missed**'
        out.append(f'| {label} | {eq} | {m[b]:.0f} | {x:.1f} | >= {GOAL_REAL_TIME:g}x: '
                   f'{verdict} |')
    if 'mj step' in m:
        out += ['', f"One `mujoco.mj_step` of the robot: {m['mj step']['mj_step']:.2f} us; a "
                f"physics step of the plant (eq. 12's friction, disturbance and noise added "
                f"inside MuJoCo's step by the compiled callback): {m['mj step']['plant']:.2f} "
                'us.']
    return out


def cost_rows(n, duration, repeats, goals):
    """Part (b): the Monte Carlo's cost per robot-step against mj_step alone."""
    runs = []
    for r in range(repeats):
        runs.append(_fresh(COST, [UNCERTAIN, n, duration]))
        log(f"  (b) run {r + 1}/{repeats}: {runs[-1]['us']:.2f} us per robot-step, floor "
            f"{runs[-1]['floor_us']:.2f} us")
    ratios = [x['us'] / x['floor_us'] for x in runs]
    ratio = statistics.median(ratios)
    us = statistics.median(x['us'] for x in runs)
    floor = statistics.median(x['floor_us'] for x in runs)
    build = statistics.median(x['build_ms'] for x in runs)
    ok = ratio <= GOAL_FLOOR
    goals.append((f'Monte Carlo on MuJoCo <= {GOAL_FLOOR:g}x mj_step alone per robot-step', ok))
    return ['', '### (b) The Monte Carlo on MuJoCo: cost per robot-step against `mj_step` alone',
            '', f'{n} robots of the Monte Carlo (uncertain.yaml\'s ranges and floors, seed 1), '
            f'{duration:g} s, robust adaptive, on one thread (`simulate_batch` with the MuJoCo '
            'batch: the commander, the controller and the envelope of each 10 ms period '
            'included, the robots\' making not); the floor is `mujoco.mj_step(model, data, '
            '20000)` of robot 0\'s model alone, in the same process, just before and just '
            'after (the faster). CPU time of the process (both on one thread: what other work '
            'on the machine takes does not count). Median of '
            f'{repeats} fresh processes (ratio of each).', '',
            '| | CPU us per robot-step | / floor | goal |', '|---|---|---|---|',
            f'| the Monte Carlo, MuJoCo batch | {us:.2f} | {ratio:.2f} (runs: '
            + ', '.join(f'{x:.2f}' for x in ratios) + f') | <= {GOAL_FLOOR:g}x: '
            + ('**met**' if ok else '**missed**') + ' |',
            f'| floor: `mj_step` alone | {floor:.2f} | 1 | |', '',
            f'Making a robot (its MJCF compiled, settled on its wheels, placed): {build:.1f} ms. '
            'What the batch adds to a step: the compiled callback of the friction, '
            'disturbance and noise, a state row loaded into and saved from an `MjData` per '
            'call (a control period), the robot\'s own model after another\'s, and the '
            'controller\'s numpy arrays once per period.']


def study_rows(n, duration, batch_size, goals):
    """Part (c): the study on a 2-worker cluster, and its first batch here, bit for bit."""
    from mobile_robot_control.analysis.distributed import BatchRunner
    from mobile_robot_control.analysis.montecarlo import draw_plants, on_engine, scaled_ranges
    from mobile_robot_control.core.batch import PlantBatch
    from mobile_robot_control.core.scenario import load_scenario
    sc = on_engine(load_scenario(UNCERTAIN), 'mujoco')
    plants = draw_plants(sc.values['plant_simulator'], n, 1, scaled_ranges(sc))
    t0 = time.perf_counter()
    with BatchRunner(workers=2, batch_size=batch_size, progress=log) as runner:
        t1 = time.perf_counter()
        res = runner.simulate(sc, duration, plants, controller='robust_adaptive',
                              label='mujoco, 2 workers')
        t2 = time.perf_counter()
    first = min(batch_size, n)
    log(f'(c) the first batch ({first} robots) in this process')
    with BatchRunner(workers=0, batch_size=batch_size, progress=log) as here:
        t3 = time.perf_counter()
        sub = PlantBatch(plants.base, first,
                         overrides={k: v[:first] for k, v in plants.arrays.items()})
        ref = here.simulate(sc, duration, sub, controller='robust_adaptive', label='here')
        t4 = time.perf_counter()
    same = all(np.array_equal(np.asarray(ref.metrics[k]), np.asarray(res.metrics[k])[:first],
                              equal_nan=True)
               for k in ref.metrics if np.ndim(ref.metrics[k]) >= 1)
    goals.append(('Monte Carlo on MuJoCo: in-process = on the cluster, bit for bit', same))
    steps = n * duration * 1000.0
    v = res.metrics['vel_err_rms_steady']
    return ['', f'### (c) `montecarlo` on MuJoCo: {n:,} robots x {duration:g} s on Dask', '',
            f'{n:,} robots (the Monte Carlo\'s ranges and floors, seed 1), {duration:g} s each, '
            f'robust adaptive ({steps:.2g} robot-steps), in batches of {batch_size} on a '
            '`LocalCluster` of two single-thread worker processes (one per core).', '',
            '| run | wall time [s] | robots per second | us per robot-step and core |',
            '|---|---|---|---|',
            f'| Dask, 2 workers (the cluster\'s start-up, {t1 - t0:.1f} s, apart) | '
            f'{t2 - t1:.1f} | {n / (t2 - t1):.1f} | {2 * (t2 - t1) / steps * 1e6:.2f} |',
            f'| its first batch ({first} robots) again in this process (2 threads) | '
            f'{t4 - t3:.1f} | {first / (t4 - t3):.1f} | '
            f'{2 * (t4 - t3) / (first * duration * 1e3) * 1e6:.2f} |',
            '', f"Every metric of the first batch: {'equal bit for bit' if same else 'NOT equal'} "
            f'to the cluster\'s. Steady velocity-error RMS over the {n:,} robots: median '
            f'{np.nanmedian(v):.3g}, worst {np.nanmax(v):.3g}; diverged: '
            f'{int(res.diverged.sum())}.']


def main(argv=None):
    """Run (a), (b) and (c); print the markdown section."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--repeats', type=int, default=2, help='runs of (a) and (b) (median)')
    ap.add_argument('--n', type=int, default=1000, help='robots of (c)')
    ap.add_argument('--duration', type=float, default=30.0, help='simulated time of (c) [s]')
    ap.add_argument('--batch-size', type=int, default=125, help='robots per batch of (c)')
    ap.add_argument('--cost-n', type=int, default=300, help='robots of (b)')
    ap.add_argument('--cost-duration', type=float, default=2.0, help='simulated time of (b)')
    ap.add_argument('--full', action='store_true', help='three runs of (a) and (b)')
    ap.add_argument('--goals', default=None, help='append the goals met/missed (JSON lines)')
    args, _ = ap.parse_known_args(argv)
    repeats = max(3, args.repeats) if args.full else args.repeats
    from bench_ros import _claim_environment
    _claim_environment()
    goals = []
    lines = ['## The MuJoCo plant: the node, and the Monte Carlo on it', '']
    lines += node_rows(repeats, goals)
    lines += cost_rows(args.cost_n, args.cost_duration, repeats + 1, goals)
    lines += study_rows(args.n, args.duration, args.batch_size, goals)
    print('\n'.join(lines))
    write_goals(args.goals, 'MuJoCo', goals)
    return 0


if __name__ == '__main__':
    sys.exit(main())
