# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Offline benchmarks (issue 5, item 5): our simulate() against peers, and the batch's cost.

(a) The uncertain scenario, 30 s, physics RK4 at 1 kHz, control at 100 Hz, the robust
adaptive controller. Peers (``peers.py``): the same loop with the plant integrated by
``control.input_output_response`` (a ``control.nlsys`` plant, a discrete ``control.nlsys``
controller stepped once per period) or by ``scipy.integrate.solve_ivp``, both RK45 at
``rtol = 1e-6, atol = 1e-9``. A peer's result counts only if its trajectory stays within
1e-4 m / 1e-4 rad / 1e-3 (m/s, rad/s) of ours at every control instant. Goals: >= 10x
faster than python-control, >= 3x faster than scipy.

(b) :func:`~mobile_robot_control.core.batch.simulate_batch` on the uncertain scenario with
N randomly perturbed plants (each with its own noise seed), N = 1, 100, 10,000.
A *robot-step* is one physics RK4 step of one robot (1 ms of simulated time at 1 kHz); a
control period (10 ms) is 10 robot-steps plus one controller evaluation, and its cost is
included. Goal: < 0.5 us per robot-step at N = 10,000.

Wall times are the median of ``--repeats`` runs, measured side by side in one process.
Writes a markdown section to stdout (``run_all.py`` collects it); progress goes to stderr.
"""

import argparse
import cProfile
import io
import os
import pstats
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import peers  # noqa: E402  (benchmarks/ is not a package)
from mobile_robot_control.core.batch import PlantBatch, simulate_batch  # noqa: E402
from mobile_robot_control.core.scenario import load_scenario  # noqa: E402

CONFIG = os.path.join(os.path.dirname(HERE), 'config')
GOAL_PC = 10.0
GOAL_SCIPY = 3.0
GOAL_BATCH_US = 0.5


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def timed(fn, repeats, label):
    """Run ``fn`` ``repeats`` times; return ``(median wall time [s], last result)``."""
    times, out = [], None
    for i in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        log(f'  {label}: run {i + 1}/{repeats}: {times[-1]:.3f} s')
    return statistics.median(times), out


def profile_top(fn, n=10):
    """Return the ``n`` most expensive functions (own time) of one ``fn()`` as markdown."""
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    buf = io.StringIO()
    stats = pstats.Stats(prof, stream=buf)
    total = sum(v[2] for v in stats.stats.values())
    rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:n]
    lines = ['| function | calls | own time [s] | share |', '|---|---|---|---|']
    for (path, line, name), (_, calls, tt, _, _) in rows:
        where = f'{os.path.basename(path)}:{line}({name})' if line else name
        lines.append(f'| `{where}` | {calls} | {tt:.3f} | {100 * tt / total:.0f} % |')
    return '\n'.join(lines)


def bench_peers(duration, repeats):
    """Part (a): return markdown."""
    scenario = load_scenario(os.path.join(CONFIG, 'uncertain.yaml'))
    log(f'(a) uncertain scenario, {duration:g} s, robust_adaptive')
    t_ours, ref = timed(lambda: peers.ours(scenario, duration), repeats, 'ours (simulate)')
    # Our own discretisation error, without the noise (whose process depends on the rate).
    quiet = scenario.with_values('plant_simulator', **{'disturbance.noise_bound': [0.0, 0.0]})
    own_err = peers.deviation(peers.ours(quiet, duration), peers.ours(
        quiet.with_values('plant_simulator', physics_rate_hz=8000.0), duration))
    rows, notes, missed = [], [], []
    runs = [('python-control (`input_output_response` per period)', 'pc',
             lambda: peers.run_python_control(scenario, duration), GOAL_PC),
            ('scipy (`solve_ivp` per period)', 'scipy',
             lambda: peers.run_scipy(scenario, duration), GOAL_SCIPY)]
    for label, key, fn, goal in runs:
        t_peer, res = timed(fn, repeats, key)
        dev = peers.deviation(ref, res)
        ok = peers.agrees(dev)
        speedup = t_peer / t_ours
        met = ok and speedup >= goal
        rows.append(f'| {label} | {t_peer:.3f} | {speedup:.1f}x | >= {goal:g}x | '
                    f'{dev[0]:.1e} / {dev[1]:.1e} / {dev[2]:.1e} | '
                    f"{'yes' if ok else 'NO'} | {'met' if met else 'MISSED'} |")
        if not met:
            missed.append((label, speedup, goal, ok))
    short = duration / 3.0
    log(f'  scipy at rtol 1e-9, atol 1e-12 (our own accuracy), {short:g} s')
    t_short, ref_short = timed(lambda: peers.ours(scenario, short), repeats, 'ours, short')
    t_tight, res = timed(lambda: peers.run_scipy(scenario, short, 1e-9, 1e-12), 1,
                         'scipy tight')
    dev = peers.deviation(ref_short, res)
    notes.append(f'- At `rtol = 1e-9, atol = 1e-12` scipy reaches our own accuracy (its '
                 f'deviation from us: {dev[0]:.1e} m; {short:g} s simulated) in '
                 f'{t_tight:.2f} s, {t_tight / t_short:.0f}x our time for the same run.')
    log('  without the noise: ours and scipy')
    t_q, ref_q = timed(lambda: peers.ours(quiet, duration), repeats, 'ours, no noise')
    t_qs, res = timed(lambda: peers.run_scipy(quiet, duration), repeats, 'scipy, no noise')
    dev = peers.deviation(ref_q, res)
    notes.append(f'- Without the noise (`disturbance.noise_bound: [0, 0]`, same tolerances) '
                 f'scipy takes {t_qs:.3f} s against our {t_q:.3f} s ({t_qs / t_q:.1f}x; '
                 f'deviation {dev[0]:.1e} m): its RK45 then takes steps longer than our '
                 f'1 ms. The 1 kHz noise (a jump every step) is what makes it slow.')
    if t_qs / t_q < GOAL_SCIPY:
        notes.append(f'  On this noise-free variant (not the benchmark\'s scenario) the '
                     f'{GOAL_SCIPY:g}x margin over scipy would be missed by '
                     f'{GOAL_SCIPY * t_q / t_qs:.2f}x. What limits us there is the '
                     f'interpreted RK4 (fixed 1 ms steps, 4 stages of scalar Python '
                     f'arithmetic) against scipy\'s longer adaptive steps; profile of our run '
                     f'(own time):\n\n' + profile_top(lambda: peers.ours(quiet, duration), 8))
    out = [
        '## (a) Offline closed loop: ours against python-control and scipy',
        '',
        f'Uncertain scenario (`config/uncertain.yaml`: +30 % mass and inertia, friction, '
        f'sinusoidal disturbance and 1 kHz noise), {duration:g} s simulated, physics RK4 '
        f'1 kHz (ours) / RK45 rtol = {peers.RTOL:g}, atol = {peers.ATOL:g} (peers), '
        f'control 100 Hz, robust adaptive controller. Median of {repeats} runs.',
        '',
        '| implementation | wall time [s] | our speed-up | goal | max deviation from ours: '
        'position [m] / yaw [rad] / twist | within tolerance | goal |',
        '|---|---|---|---|---|---|---|',
        f'| ours (`core.simulate.simulate`) | {t_ours:.3f} | 1x | | - | - | |',
    ] + rows + [
        '',
        f'Tolerance: position and yaw within {peers.POSE_TOL:g} (m, rad), twist within '
        f'{peers.TWIST_TOL:g} (m/s, rad/s) at every control instant. Our own discretisation '
        f'error (RK4 at 1 kHz against RK4 at 8 kHz, without the noise): {own_err[0]:.1e} m, '
        f'{own_err[1]:.1e} rad, {own_err[2]:.1e}. The peers use the same noise sequence, '
        f'held per 1 ms, so their adaptive steps must resolve a jump every millisecond '
        f'(see the notes below for a run without the noise).',
        '',
    ] + notes
    if missed:
        out += ['', '**Goals missed.**', '']
        for label, speedup, goal, ok in missed:
            why = '' if ok else ' (and the peer did not reach the tolerance)'
            out.append(f'- {label}: {speedup:.1f}x instead of >= {goal:g}x, '
                       f'{goal / speedup:.1f}x short{why}.')
        out += ['', 'Profile of our `simulate()` over the same run (own time):', '',
                profile_top(lambda: peers.ours(scenario, duration))]
    return '\n'.join(out), not missed


def _plants(scenario, n, seed=1):
    rng = np.random.default_rng(seed)
    base = scenario.values['plant_simulator']
    return PlantBatch(base, n, mass=rng.uniform(50.0, 100.0, n),
                      inertia=rng.uniform(6.0, 12.0, n),
                      friction__viscous=rng.uniform(0.0, 10.0, (n, 2)),
                      disturbance__seed=np.arange(n))


def bench_batch(sizes, repeats):
    """Part (b): return markdown."""
    scenario = load_scenario(os.path.join(CONFIG, 'uncertain.yaml'))
    target = 1e7   # robot-steps per run, at most
    rows, results = [], {}
    from mobile_robot_control.core.simulate import simulate
    log('(b) scalar simulate(), 10 s')
    t, _ = timed(lambda: simulate(scenario, 10.0), repeats, 'scalar')
    scalar_us = t / 10000 * 1e6
    rows.append(f'| 1 (scalar `simulate()`) | 10 | 10,000 | {t:.3f} | {1e4 / t:,.0f} | '
                f'{scalar_us:.3f} | {10 * scalar_us:.2f} |')
    for n in sizes:
        duration = min(10.0, max(0.2, round(target / (n * 1000.0), 1)))
        plants = _plants(scenario, n)
        log(f'(b) batch N = {n}, {duration:g} s')
        t, res = timed(lambda: simulate_batch(scenario, duration, plants), repeats,
                       f'N = {n}')
        steps = n * round(duration * 1000.0)
        us = t / steps * 1e6
        results[n] = us
        assert not res.diverged.any()
        rows.append(f'| {n:,} | {duration:g} | {steps:,} | {t:.3f} | {steps / t:,.0f} | '
                    f'{us:.3f} | {10 * us:.2f} |')
    big = max(sizes)
    met = results[big] < GOAL_BATCH_US
    out = [
        '## (b) Batch simulator: cost per robot-step',
        '',
        'A robot-step is one physics RK4 step of one robot (1 ms simulated at 1 kHz; the '
        'controller evaluation of each 10 ms control period is included). Uncertain '
        'scenario, every robot with its own mass, inertia, viscous friction and noise seed. '
        f'Median of {repeats} runs.',
        '',
        '| N | simulated [s] | robot-steps | wall time [s] | robot-steps per second | '
        'us per robot-step | us per robot and control period |',
        '|---|---|---|---|---|---|---|',
    ] + rows + [
        '',
        f'Goal at N = {big:,}: < {GOAL_BATCH_US} us per robot-step: '
        f"**{'met' if met else 'MISSED'}** ({results[big]:.3f} us, "
        f'{scalar_us / results[big]:.0f}x cheaper than the scalar loop). At small N the '
        f'batch pays numpy\'s per-call overhead (about 150 array operations per RK4 step).',
    ]
    if not met:
        plants = _plants(scenario, big)
        out += ['', f'Missed by {results[big] / GOAL_BATCH_US:.2f}x. Profile at N = {big:,} '
                '(own time):', '',
                profile_top(lambda: simulate_batch(scenario, 0.5, plants))]
    return '\n'.join(out), met


def main(argv=None):
    """Run the offline benchmarks and print their markdown section."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration', type=float, default=30.0, help='simulated time of (a) [s]')
    ap.add_argument('--repeats', type=int, default=3, help='runs per measurement (median)')
    ap.add_argument('--sizes', type=int, nargs='+', default=[1, 100, 10000],
                    help='batch sizes of (b)')
    ap.add_argument('--skip-peers', action='store_true', help='only part (b)')
    args = ap.parse_args(argv)
    parts, ok = [], True
    if not args.skip_peers:
        text, met = bench_peers(args.duration, args.repeats)
        parts.append(text)
        ok &= met
    text, met = bench_batch(args.sizes, args.repeats)
    parts.append(text)
    ok &= met
    print('\n\n'.join(parts))
    return 0


if __name__ == '__main__':
    sys.exit(main())
