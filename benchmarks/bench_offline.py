# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Offline: the closed loop against its peers and a baseline, and the batch's cost per robot-step.

(a) ``simulate()`` of the uncertain scenario (its file as shipped: motor limit, per-channel
robust weighting, the command envelope in the loop), 30 s, physics RK4 at 1 kHz, control at
100 Hz, robust adaptive. Peers (``peers.py``): the same loop (the same controller, envelope
included) with the plant integrated by ``control.input_output_response`` or by
``scipy.integrate.solve_ivp`` per control period, RK45 at ``peers.RTOL``/``peers.ATOL``; a
peer's time counts only if its trajectory stays within ``peers.POSE_TOL``/``TWIST_TOL`` of
ours. Baseline: the same study on the tree of ``--baseline`` (``git archive``, before the
equations were written once; its own uncertain.yaml, which had no envelope). Goals: >= 10x
faster than python-control, >= 3x faster than scipy, within 10 % of the baseline.

(b) :func:`~mobile_robot_control.core.batch.simulate_batch` of the uncertain scenario with N
perturbed plants (each its own mass, inertia, friction and noise seed), N = 1, 100, 10,000,
and the baseline's at N = 10,000. A robot-step is one physics RK4 step of one robot (1 ms);
a control period is 10 robot-steps plus one controller evaluation, included. Goal: < 0.3 us
per robot-step at N = 10,000.

Ours and the baseline run in fresh processes (``--processes`` each, alternating), each the
best of three calls: on this shared machine interference only adds time, so the fastest
process is the figure (the median is given beside it). The peers, 50-150 times slower, run
once each in this process (``--full``: ``--repeats`` times, and the peers at our own
accuracy). Markdown on stdout, progress on stderr.
"""

import argparse
import cProfile
import io
import json
import os
import pstats
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)

import peers  # noqa: E402  (benchmarks/ is not a package)
from run_all import write_goals  # noqa: E402
from mobile_robot_control.core.scenario import load_scenario  # noqa: E402

CONFIG = os.path.join(REPO, 'config')
BASELINE = 'c6213c6'
GOAL_PC, GOAL_SCIPY, GOAL_BASELINE = 10.0, 3.0, 1.10
GOAL_BATCH_US = 0.3

# runs in a fresh process on one tree (PYTHONPATH); prints one JSON line
SNIPPET = r'''
import json, sys, time
import numpy as np
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.core.batch import PlantBatch, simulate_batch
sc = load_scenario(sys.argv[1])
if sys.argv[2] == 'a0':   # the paper's loop: without the command envelope
    sc = sc.without_envelope()
if sys.argv[2] in ('a', 'a0'):
    best = float('inf')
    for _ in range(3):  # the best of three in this process
        t0 = time.perf_counter()
        simulate(sc, 30.0)
        best = min(best, time.perf_counter() - t0)
    print(json.dumps({'s': best}))
else:
    n, duration = int(sys.argv[3]), float(sys.argv[4])
    rng = np.random.default_rng(1)
    plants = PlantBatch(sc.values['plant_simulator'], n, mass=rng.uniform(50.0, 100.0, n),
                        inertia=rng.uniform(6.0, 12.0, n),
                        friction__viscous=rng.uniform(0.0, 10.0, (n, 2)),
                        disturbance__seed=np.arange(n))
    threads = 1
    try:   # loading the compiled loop (numba's import, its cache) is not the batch's work
        import mobile_robot_control.core.kernels as kernels
        import numba
        if getattr(kernels.integrate_batch, 'targetoptions', {}).get('parallel'):
            threads = numba.get_num_threads()
        simulate_batch(sc, 0.02, PlantBatch(sc.values['plant_simulator'], 2))
    except ImportError:   # a tree from before the compiled loop
        pass
    best = float('inf')
    for _ in range(3):
        t0 = time.perf_counter()
        res = simulate_batch(sc, duration, plants)
        best = min(best, time.perf_counter() - t0)
    assert not res.diverged.any()
    print(json.dumps({'s': best, 'us': best / (n * round(duration * 1000.0)) * 1e6,
                      'threads': threads}))
'''


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def extract(rev, dest):
    """Extract the package and config of commit ``rev`` into ``dest``; return ``dest``."""
    archive = subprocess.run(['git', '-C', REPO, 'archive', rev, 'mobile_robot_control',
                              'config'], check=True, capture_output=True).stdout
    path = os.path.join(dest, 'tree.tar')
    with open(path, 'wb') as f:
        f.write(archive)
    with tarfile.open(path) as tar:
        tar.extractall(dest, filter='data')
    os.remove(path)
    return dest


def fresh(tree, args):
    """Run the snippet in a fresh process on ``tree`` (its own uncertain.yaml); return JSON."""
    env = dict(os.environ, PYTHONPATH=tree)
    scenario = os.path.join(tree, 'config', 'uncertain.yaml')
    out = subprocess.run([sys.executable, '-c', SNIPPET, scenario] + [str(a) for a in args],
                         check=True, capture_output=True, text=True, env=env,
                         cwd=tree).stdout
    return json.loads(out.strip().splitlines()[-1])


def side_by_side(trees, args, processes, label, key='s'):
    """Run every tree ``processes`` times, alternating; return ``{name: [values]}``."""
    out = {name: [] for name in trees}
    for i in range(processes):
        for name, tree in trees.items():
            out[name].append(fresh(tree, args)[key])
            log(f'  {label} {name} process {i + 1}/{processes}: {out[name][-1]:.3f}')
    return out


def timed(fn, repeats, label):
    """Run ``fn`` ``repeats`` times; return ``(median wall time [s], last result)``."""
    times, out = [], None
    for i in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        log(f'  {label}: run {i + 1}/{repeats}: {times[-1]:.3f} s')
    return statistics.median(times), out


def profile_top(fn, n=8):
    """Return the ``n`` most expensive functions (own time) of one ``fn()`` as markdown."""
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    stats = pstats.Stats(prof, stream=io.StringIO())
    total = sum(v[2] for v in stats.stats.values())
    rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:n]
    lines = ['| function | calls | own time [s] | share |', '|---|---|---|---|']
    for (path, line, name), (_, calls, tt, _, _) in rows:
        where = f'{os.path.basename(path)}:{line}({name})' if line else name
        lines.append(f'| `{where}` | {calls} | {tt:.3f} | {100 * tt / total:.0f} % |')
    return '\n'.join(lines)


def _met(ok):
    return '**met**' if ok else '**missed**'


def part_a(trees, args, goals):
    """Part (a): return markdown."""
    scenario = load_scenario(os.path.join(CONFIG, 'uncertain.yaml'))
    log('(a) simulate(), uncertain, 30 s: this tree and the baseline, fresh processes')
    a = side_by_side(trees, ['a'], args.processes, '(a)')
    ours, base = min(a['current']), min(a['baseline'])
    med = {k: statistics.median(v) for k, v in a.items()}
    ref = peers.ours(scenario, args.duration)
    # our own discretisation error, without the noise (whose process depends on the rate)
    quiet = scenario.with_values('plant_simulator', **{'disturbance.noise_bound': [0.0, 0.0]})
    own_err = peers.deviation(peers.ours(quiet, args.duration), peers.ours(quiet.with_values(
        'plant_simulator', physics_rate_hz=8000.0), args.duration))
    ratio = ours / base
    goals.append(('offline loop within 10 % of the baseline', ratio <= GOAL_BASELINE))
    rows = [f'| ours (`core.simulate.simulate`) | {ours:.3f} ({med["current"]:.3f}) | 1x | | '
            '- | |',
            f'| baseline `{args.baseline}` (its own uncertain.yaml, no envelope then) | '
            f'{base:.3f} ({med["baseline"]:.3f}) | {base / ours:.2f}x | ours <= '
            f'{GOAL_BASELINE:.2f}x its time | - | {_met(ratio <= GOAL_BASELINE)} '
            f'({ratio:.2f}x) |']
    repeats = args.repeats if args.full else 1
    for label, key, fn, goal in (
            ('python-control (`input_output_response` per period)', 'python-control',
             lambda: peers.run_python_control(scenario, args.duration), GOAL_PC),
            ('scipy (`solve_ivp` per period)', 'scipy',
             lambda: peers.run_scipy(scenario, args.duration), GOAL_SCIPY)):
        t, res = timed(fn, repeats, key)
        dev = peers.deviation(ref, res)
        ok = peers.agrees(dev) and t / ours >= goal
        goals.append((f'offline loop >= {goal:g}x faster than {key}', ok))
        rows.append(f'| {label} | {t:.3f} | {t / ours:.1f}x | >= {goal:g}x | '
                    f'{dev[0]:.1e} / {dev[1]:.1e} / {dev[2]:.1e}'
                    f"{'' if peers.agrees(dev) else ' (outside the tolerance)'} | "
                    f'{_met(ok)} |')
    t_q, ref_q = timed(lambda: peers.ours(quiet, args.duration), 3, 'ours, no noise')
    t_qs, res = timed(lambda: peers.run_scipy(quiet, args.duration), 1, 'scipy, no noise')
    notes = [f'- Without the noise (`disturbance.noise_bound: [0, 0]`) scipy takes {t_qs:.3f} s '
             f'against our {t_q:.3f} s ({t_qs / t_q:.1f}x; deviation '
             f'{peers.deviation(ref_q, res)[0]:.1e} m): its RK45 then takes steps longer than '
             'our 1 ms; the noise, a jump every millisecond, is what slows the peers.']
    if args.full:
        short = args.duration / 3.0
        t_s, ref_s = timed(lambda: peers.ours(scenario, short), 3, 'ours, short')
        t_t, res = timed(lambda: peers.run_scipy(scenario, short, 1e-9, 1e-12), 1,
                         'scipy at our accuracy')
        notes.append(f'- At `rtol = 1e-9, atol = 1e-12` scipy reaches our own accuracy '
                     f'(deviation {peers.deviation(ref_s, res)[0]:.1e} m, {short:g} s '
                     f'simulated) in {t_t:.2f} s, {t_t / t_s:.0f}x our time.')
    out = ['## Offline closed loop: ours against python-control, scipy and the baseline', '',
           f'Uncertain scenario as shipped (`config/uncertain.yaml`: +30 % mass and inertia, '
           f'friction, sinusoidal disturbance and 1 kHz noise, 20 N m motors, the command '
           f'envelope in the loop), {args.duration:g} s simulated, physics RK4 1 kHz (ours) / '
           f'RK45 rtol = {peers.RTOL:g}, atol = {peers.ATOL:g} (peers), control 100 Hz, '
           f'robust adaptive. Ours and the baseline: the best of 3 calls in each of '
           f'{args.processes} fresh processes, alternating, the fastest process (median in '
           f'brackets); the peers: {repeats} run(s) in one process.', '',
           '| implementation | wall time [s] | time / ours | goal | deviation from ours: '
           'position [m] / yaw [rad] / twist | |', '|---|---|---|---|---|---|'] + rows + [
           '', f'Tolerance: position and yaw within {peers.POSE_TOL:g}, twist within '
           f'{peers.TWIST_TOL:g}, at every control instant. Our own discretisation error (RK4 '
           f'at 1 kHz against 8 kHz, without the noise): {own_err[0]:.1e} m, '
           f'{own_err[1]:.1e} rad, {own_err[2]:.1e}.', ''] + notes
    if ratio > GOAL_BASELINE:
        bare = side_by_side({'current': REPO}, ['a0'], args.processes, '(a) no envelope')
        paper = min(bare['current'])
        out += ['', f'What limits (a): the same study without the command envelope (the '
                f'paper\'s loop, `Scenario.without_envelope()`, the baseline\'s) takes '
                f'{paper:.3f} s ({paper / base:.2f}x the baseline\'s): the envelope costs '
                f'{ours - paper:.3f} s of the {ours:.3f} s, the rest is the plant\'s Python RK4 '
                '(now of a six-state model, for the traction limit) and the controller. Profile '
                'of our `simulate()` (own time):', '',
                profile_top(lambda: peers.ours(scenario, args.duration))]
    return '\n'.join(out)


def _plants(scenario, n, seed=1):
    import numpy as np
    from mobile_robot_control.core.batch import PlantBatch
    rng = np.random.default_rng(seed)
    return PlantBatch(scenario.values['plant_simulator'], n, mass=rng.uniform(50.0, 100.0, n),
                      inertia=rng.uniform(6.0, 12.0, n),
                      friction__viscous=rng.uniform(0.0, 10.0, (n, 2)),
                      disturbance__seed=np.arange(n))


def part_b(trees, args, goals):
    """Part (b): return markdown."""
    from mobile_robot_control.core.batch import simulate_batch
    from mobile_robot_control.core.simulate import simulate
    scenario = load_scenario(os.path.join(CONFIG, 'uncertain.yaml'))
    rows = []
    log('(b) scalar simulate(), 10 s')
    t, _ = timed(lambda: simulate(scenario, 10.0), 3, 'scalar')
    scalar_us = t / 10000 * 1e6
    rows.append(f'| 1 (scalar `simulate()`) | 10 | {t:.3f} | {scalar_us:.3f} | |')
    plants = _plants(scenario, 100)
    simulate_batch(scenario, 0.02, plants)   # numba's import and cache: not the batch's work
    t, _ = timed(lambda: simulate_batch(scenario, 10.0, plants), 3, 'N = 100')
    rows.append(f'| 100 | 10 | {t:.3f} | {t / (100 * 10_000) * 1e6:.3f} | |')
    n, duration = 10_000, 1.0
    log(f'(b) N = {n:,}, {duration:g} s: this tree and the baseline, fresh processes')
    b = side_by_side(trees, ['b', n, duration], args.processes, '(b)', key='us')
    us, base = min(b['current']), min(b['baseline'])
    ok = us < GOAL_BATCH_US
    goals.append((f'batch < {GOAL_BATCH_US} us per robot-step at N = 10,000', ok))
    rows.append(f'| {n:,} | {duration:g} | {us * n * duration * 1e3 * 1e-6:.3f} | {us:.3f} '
                f"({statistics.median(b['current']):.3f}) | baseline `{args.baseline}`: "
                f"{base:.3f} ({statistics.median(b['baseline']):.3f}); ours "
                f'{us / base:.2f}x its cost |')
    out = ['## Batch simulator: cost per robot-step', '',
           'A robot-step is one physics RK4 step of one robot (1 ms simulated at 1 kHz; the '
           'controller of each 10 ms control period, the envelope included, is counted in). '
           'Uncertain scenario, every robot with its own mass, inertia, viscous friction and '
           'noise seed. N = 1 and 100: median of 3 runs in this process; N = 10,000: as (a), '
           f'the best of 3 in each of {args.processes} fresh processes (median in brackets), '
           'this tree\'s compiled loop on every core (numba\'s threads), the baseline\'s '
           'numpy one.', '',
           '| N | simulated [s] | wall time [s] | us per robot-step | baseline |',
           '|---|---|---|---|---|'] + rows + [
           '', f'Goal at N = 10,000: < {GOAL_BATCH_US} us per robot-step: {_met(ok)} '
           f'({us:.3f} us, {scalar_us / us:.0f}x cheaper than the scalar loop).']
    return '\n'.join(out)


def main(argv=None):
    """Run the offline benchmarks and print their markdown section."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration', type=float, default=30.0, help='simulated time of (a) [s]')
    ap.add_argument('--processes', type=int, default=3,
                    help='fresh processes per tree (ours and the baseline)')
    ap.add_argument('--repeats', type=int, default=3, help='peer runs with --full')
    ap.add_argument('--baseline', default=BASELINE, help='git revision of the baseline')
    ap.add_argument('--full', action='store_true', help='the peers --repeats times, and at '
                                                        'our accuracy')
    ap.add_argument('--goals', default=None, help='append the goals met/missed (JSON lines)')
    args, _ = ap.parse_known_args(argv)
    goals = []
    with tempfile.TemporaryDirectory() as tmp:
        trees = {'current': REPO, 'baseline': extract(args.baseline, tmp)}
        parts = [part_a(trees, args, goals), part_b(trees, args, goals)]
    print('\n\n'.join(parts))
    write_goals(args.goals, 'offline', goals)
    return 0


if __name__ == '__main__':
    sys.exit(main())
