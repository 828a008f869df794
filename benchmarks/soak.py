# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Soak test: an hour of simulated time in lockstep, memory and step time.

Runs the in-process four-node loop (:class:`mobile_robot_control.nodes.bringup.Loop`) on one
executor with a private context, for ``--duration`` simulated seconds (default 3600 s at
the scenario's 100 Hz: 360,000 lockstep steps). Every ``--block`` steps it samples the
resident set size (``VmRSS`` of ``/proc/self/status``), the Python allocator's block count
(``sys.getallocatedblocks()`` after ``gc.collect()``) and the mean wall and CPU time per
step over the block, appending a row to ``soak.csv`` (flushed, so a long run can be
watched). At the end it writes ``soak.md`` (machine, date, duration, RSS at start and end,
the least-squares slope of RSS over time in kB per hour, per-step time of the first and the
last block, the verdict) and ``soak.png`` (RSS, Python blocks and per-step time against
simulated time).

Usage::

    python benchmarks/soak.py [--scenario uncertain] [--duration 3600] [--block 1000]
                              [--out docs/results] [--tracemalloc]
    python benchmarks/soak.py --from-csv docs/results/soak.csv   # only re-write md, png

``--tracemalloc`` traces Python allocations and writes the largest differences between the
first block and the end to ``soak_tracemalloc.txt``: about 20 times slower, for finding
where Python objects accumulate once the block count shows that they do.
"""

import argparse
import csv
import datetime
import gc
import os
import platform
import sys
import time

import run_all  # noqa: I100 (a sibling script: benchmarks/ is sys.path[0])

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
# the tests' domain claimer, so that a benchmark and a test run never share a ROS domain
sys.path.insert(0, os.path.join(REPO, 'test'))
from ros_helpers import claim_domain  # noqa: E402,I100

FIELDS = ['steps', 'sim_time_s', 'wall_time_s', 'rss_kb', 'py_blocks', 'step_wall_ms',
          'step_cpu_ms']
WARMUP_FRACTION = 0.05  # the first 5 % of the run (allocator and DDS warm-up) is not fitted


def py_blocks():
    """
    Return the number of memory blocks the Python allocator holds, after a collection.

    ``sys.getallocatedblocks()``: it grows with every Python object that is kept, and does
    not see native memory (DDS, the C allocator), which RSS does.
    """
    gc.collect()
    return sys.getallocatedblocks()


def rss_kb():
    """Return this process's resident set size [kB] (``VmRSS`` of ``/proc/self/status``)."""
    with open('/proc/self/status', encoding='ascii') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    raise RuntimeError('no VmRSS in /proc/self/status')


def git_commit():
    """Return the repository's commit (``+ changes`` when the nodes or core are edited)."""
    import subprocess
    try:
        head = subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], cwd=REPO, text=True,
                              capture_output=True, timeout=10).stdout.strip()
        dirty = subprocess.run(['git', 'status', '--porcelain', '--', 'mobile_robot_control'],
                               cwd=REPO, text=True, capture_output=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        return 'unknown'
    return (head or 'unknown') + (' + uncommitted changes' if dirty.strip() else '')


def run(scenario_path, duration_s, block, csv_path, trace=False):
    """
    Run the loop for ``duration_s`` simulated seconds; write one CSV row per ``block`` steps.

    Returns the run's metadata (wall time, load averages, rate, step count).
    """
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor

    from mobile_robot_control.nodes.bringup import Loop

    if trace:
        import tracemalloc
        tracemalloc.start(4)
    domain = claim_domain()
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', scenario_path, '--log-level', 'warn'],
               context=ctx, domain_id=domain)
    executor = SingleThreadedExecutor(context=ctx)
    meta = {'domain': domain, 'load_start': os.getloadavg()}
    snapshot0 = None
    try:
        loop = Loop(executor, duration_s=duration_s, context=ctx)
        plant = loop.plant
        deadline = time.monotonic() + 60.0
        while not plant.started and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if not plant.started:
            raise RuntimeError('the loop did not start within 60 s')
        with open(csv_path, 'w', newline='', encoding='ascii') as f:
            out = csv.writer(f)
            out.writerow(FIELDS)
            t_start = time.perf_counter()
            wall0, cpu0, k0 = t_start, time.process_time(), plant.k
            out.writerow([k0, f'{plant.t_ns * 1e-9:.3f}', '0.000', rss_kb(), py_blocks(), '',
                          ''])
            next_k = k0 + block
            while not plant.done.done():
                executor.spin_once(timeout_sec=1.0)
                if plant.k < next_k and not plant.done.done():
                    continue
                wall, cpu, k = time.perf_counter(), time.process_time(), plant.k
                n = max(1, k - k0)
                out.writerow([k, f'{plant.t_ns * 1e-9:.3f}', f'{wall - t_start:.3f}', rss_kb(),
                              py_blocks(), f'{(wall - wall0) / n * 1e3:.4f}',
                              f'{(cpu - cpu0) / n * 1e3:.4f}'])
                f.flush()
                if trace and snapshot0 is None:
                    snapshot0 = (tracemalloc.take_snapshot(), plant.k, plant.t_ns)
                # the sample (a collection included) is not part of the next block's time
                wall0, cpu0, k0 = time.perf_counter(), time.process_time(), k
                next_k = k + block
            meta['wall_s'] = time.perf_counter() - t_start
        meta['steps'] = plant.k
        meta['timed_out_steps'] = plant.timeouts
        meta['dropped'] = {n.get_name(): n.drops.total for n in loop.nodes}
        if trace:
            _write_trace(os.path.join(os.path.dirname(csv_path), 'soak_tracemalloc.txt'),
                         snapshot0, (tracemalloc.take_snapshot(), plant.k, plant.t_ns))
        loop.destroy()
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)
    meta['load_end'] = os.getloadavg()
    return meta


def _write_trace(path, first, last):
    """Write the growth of traced Python memory between two ``(snapshot, k, t_ns)``."""
    (snap0, k0, t0), (snap1, k1, t1) = first, last
    size0 = sum(st.size for st in snap0.statistics('filename'))
    size1 = sum(st.size for st in snap1.statistics('filename'))
    n = max(1, k1 - k0)
    top = snap1.compare_to(snap0, 'traceback')[:15]
    with open(path, 'w', encoding='utf-8') as f:
        f.write(f'# tracemalloc: Python allocations traced from step {k0} to step {k1} '
                f'({n} steps, {(t1 - t0) * 1e-9:.0f} s simulated)\n')
        f.write(f'# traced memory: {size0} -> {size1} B ({size1 - size0:+d} B, '
                f'{(size1 - size0) / n:+.3f} B/step)\n')
        f.write('# top 15 differences by traceback (4 frames):\n')
        for stat in top:
            f.write(f'{stat}\n')
            f.write('\n'.join('    ' + line for line in stat.traceback.format()) + '\n')


def read_csv(path):
    """Return the CSV's columns as a dict of float numpy arrays (empty cells as nan)."""
    import numpy as np
    with open(path, newline='', encoding='ascii') as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) if r.get(k) else np.nan for r in rows]) for k in FIELDS}


def fit_slope(t_s, y):
    """
    Return ``(slope, standard error, residual std)`` of a least-squares line ``y(t)``.

    ``slope`` is per second of ``t_s``; the standard error assumes independent residuals
    (RSS moves in page-sized steps, so it is a rough measure of the noise).
    """
    import numpy as np
    a = np.vstack([t_s, np.ones_like(t_s)]).T
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    resid = y - a @ coef
    dof = max(1, len(y) - 2)
    s2 = float(resid @ resid) / dof
    sxx = float(((t_s - t_s.mean()) ** 2).sum())
    return float(coef[0]), (s2 / sxx) ** 0.5 if sxx > 0 else float('inf'), s2 ** 0.5


def analyse(data):
    """Return the summary numbers of a run's samples (RSS slope, step times)."""
    import numpy as np
    t, rss = data['sim_time_s'], data['rss_kb']
    fitted = t >= t[0] + WARMUP_FRACTION * (t[-1] - t[0])
    slope, se, resid = fit_slope(t[fitted], rss[fitted])
    slope_all, se_all, _ = fit_slope(t, rss)
    blocks = ~np.isnan(data['step_wall_ms'])
    wall, cpu = data['step_wall_ms'][blocks], data['step_cpu_ms'][blocks]
    # per hour of simulated time (lockstep: wall time is whatever the steps take)
    steps_per_s = (data['steps'][-1] - data['steps'][0]) / (t[-1] - t[0])
    py = data['py_blocks']
    have_py = not np.isnan(py).any()
    py_slope, py_se, py_resid = fit_slope(t[fitted], py[fitted]) if have_py else (0.0, 0.0, 0.0)
    rises = np.nonzero(np.diff(rss) > 0)[0]
    last_rise_s = float(t[rises[-1] + 1]) if len(rises) else float(t[0])
    return {
        'sim_s': float(t[-1] - t[0]), 'steps': int(data['steps'][-1] - data['steps'][0]),
        'wall_s': float(data['wall_time_s'][-1]),
        'rss_start_kb': int(rss[0]), 'rss_end_kb': int(rss[-1]),
        'rss_min_kb': int(rss.min()), 'rss_max_kb': int(rss.max()),
        'rss_warm_kb': int(rss[fitted][0]), 'warmup_s': float(t[fitted][0] - t[0]),
        'slope_kb_h': slope * 3600.0, 'slope_se_kb_h': se * 3600.0, 'resid_kb': resid,
        'slope_all_kb_h': slope_all * 3600.0, 'slope_all_se_kb_h': se_all * 3600.0,
        'bytes_per_step': slope * 1024.0 / steps_per_s,
        'significant': abs(slope) > 3.0 * se,
        'last_rise_s': last_rise_s, 'flat_s': float(t[-1] - last_rise_s),
        'have_py': have_py, 'py_start': int(py[0]) if have_py else 0,
        'py_warm': int(py[fitted][0]) if have_py else 0, 'py_end': int(py[-1]) if have_py else 0,
        'py_slope_h': py_slope * 3600.0, 'py_se_h': py_se * 3600.0, 'py_resid': py_resid,
        'py_significant': have_py and abs(py_slope) > 3.0 * py_se,
        'wall_first_ms': float(wall[0]), 'wall_last_ms': float(wall[-1]),
        'cpu_first_ms': float(cpu[0]), 'cpu_last_ms': float(cpu[-1]),
        'wall_median_ms': float(np.median(wall)), 'wall_p99_ms': float(np.percentile(wall, 99)),
        'wall_first10_ms': float(np.mean(wall[:10])), 'wall_last10_ms': float(np.mean(wall[-10:])),
        'cpu_first10_ms': float(np.mean(cpu[:10])), 'cpu_last10_ms': float(np.mean(cpu[-10:])),
        'block': int(np.median(np.diff(data['steps']))) if len(t) > 1 else 0,
    }


def write_figure(data, path, title):
    """Write RSS, Python blocks and per-step wall and CPU time against simulated time."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np
    t_min = data['sim_time_s'] / 60.0
    have_py = not np.isnan(data['py_blocks']).any()
    fig, axes = plt.subplots(3 if have_py else 2, 1, figsize=(9, 9 if have_py else 6.5),
                             sharex=True)
    ax = axes[0]
    ax.plot(t_min, data['rss_kb'] / 1024.0, color='tab:blue')
    ax.set_ylabel('RSS [MiB]')
    ax.set_title('Resident set size (VmRSS) of the process')
    ax.grid(True, alpha=0.3)
    if have_py:
        ax = axes[1]
        ax.plot(t_min, data['py_blocks'] / 1000.0, color='tab:purple')
        ax.set_ylabel('blocks [thousands]')
        ax.set_title('Python allocator blocks (sys.getallocatedblocks, after gc.collect)')
        ax.grid(True, alpha=0.3)
    ax = axes[-1]
    ax.plot(t_min, data['step_wall_ms'], color='tab:orange', lw=0.8, label='wall')
    ax.plot(t_min, data['step_cpu_ms'], color='tab:green', lw=0.8, label='CPU (process)')
    ax.set_ylabel('time per step [ms]')
    ax.set_xlabel('simulated time [min]')
    ax.set_title('Mean time per lockstep step, per block of steps')
    ax.set_ylim(bottom=0.0)
    ax.grid(True, alpha=0.3)
    ax.legend(loc='lower right')
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(path, s, meta, scenario, png_name):
    """Write the markdown page of a soak run."""
    load = meta.get('load_start')
    load_end = meta.get('load_end')
    fmt = (lambda v: ', '.join(f'{x:.1f}' for x in v) if v else 'unknown')
    minutes = (lambda sec: f'{sec / 60.0:.1f} min')
    if not s['significant']:
        verdict = (f'**no growth**: after the warm-up, the slope of RSS, {s["slope_kb_h"]:+.1f} '
                   f'kB/h, is within noise (less than 3 standard errors, '
                   f'{3 * s["slope_se_kb_h"]:.1f} kB/h).')
    else:
        verdict = (f'**RSS rose slowly after the warm-up**: {s["slope_kb_h"]:+.1f} ± '
                   f'{s["slope_se_kb_h"]:.1f} kB per simulated hour, '
                   f'{s["bytes_per_step"]:+.2f} bytes per step (beyond 3 standard errors); it '
                   f'last rose at {minutes(s["last_rise_s"])} and was flat for the last '
                   f'{minutes(s["flat_s"])} of the run.')
    if s['have_py']:
        if s['py_significant']:
            verdict += (f' The Python allocator\'s blocks grow too ({s["py_slope_h"]:+.1f} per '
                        'hour, beyond 3 standard errors): Python objects are kept; '
                        '`--tracemalloc` lists where they are allocated.')
        else:
            native = (', so the RSS change is native memory (the C allocator\'s pools, the DDS '
                      'library\'s caches), not objects our code keeps.')
            verdict += (f' The Python allocator\'s blocks do not grow ({s["py_slope_h"]:+.1f} '
                        f'± {s["py_se_h"]:.1f} per hour, within noise): no Python objects '
                        'accumulate' + (native if s['significant'] else '.'))
    lines = [
        '# Soak: one hour of simulated time in lockstep',
        '',
        f'The in-process four-node loop (`bringup.Loop`, one `SingleThreadedExecutor`, private '
        f'context) on `{scenario}`, lockstep at 100 Hz. Written by `python benchmarks/soak.py '
        f'--scenario {scenario.rsplit(".", 1)[0]} --duration {s["sim_s"]:.0f}`; the samples '
        f'are in `soak.csv` (one row per {s["block"]} steps), the figure is `{png_name}`.',
        '',
        '## Machine and run',
        '',
        f'- date: {meta.get("date", "unknown")}; code: commit '
        f'{meta.get("commit", "unknown")} of this repository',
        f'- CPU: {run_all.cpu_model()}, {os.cpu_count()} cores (logical) '
        f'({platform.machine()}, {platform.system()} {platform.release()})',
        f'- Python {platform.python_version()}, rclpy (ROS 2 Jazzy wheels), Fast DDS',
        f'- load average (1, 5, 15 min) at the start: {fmt(load)}; at the end: {fmt(load_end)} '
        '(other work shared the 2 cores: wall time per step includes waiting for them)',
        f'- simulated time: **{s["sim_s"]:.0f} s** ({s["steps"]:,} lockstep steps) in '
        f'{s["wall_s"] / 60.0:.1f} min of wall time ({s["steps"] / s["wall_s"]:.0f} steps/s)',
        f'- timed-out lockstep steps: {meta.get("timed_out_steps", "unknown")}; dropped input '
        f'messages per node: {meta.get("dropped", "unknown")}',
        '',
        '## Memory',
        '',
        '| quantity | value |',
        '|---|---|',
        f'| RSS at the start (t = 0) | {s["rss_start_kb"]:,} kB |',
        f'| RSS after the warm-up (t = {s["warmup_s"]:.0f} s, the first {WARMUP_FRACTION:.0%}) '
        f'| {s["rss_warm_kb"]:,} kB |',
        f'| RSS at the end | {s["rss_end_kb"]:,} kB |',
        f'| RSS min / max over the run | {s["rss_min_kb"]:,} / {s["rss_max_kb"]:,} kB |',
        f'| slope of RSS, least squares, after the first {WARMUP_FRACTION:.0%} | '
        f'{s["slope_kb_h"]:+.1f} kB/h (standard error {s["slope_se_kb_h"]:.1f} kB/h; '
        f'residual std {s["resid_kb"]:.0f} kB) |',
        f'| slope of RSS, least squares, whole run | {s["slope_all_kb_h"]:+.1f} kB/h '
        f'(standard error {s["slope_all_se_kb_h"]:.1f} kB/h) |',
    ] + ([
        f'| Python allocator blocks (`sys.getallocatedblocks()` after `gc.collect()`) at the '
        f'start, after the warm-up, at the end | {s["py_start"]:,}, {s["py_warm"]:,}, '
        f'{s["py_end"]:,} |',
        f'| slope of Python blocks after the first {WARMUP_FRACTION:.0%} | '
        f'{s["py_slope_h"]:+.1f} blocks/h (standard error {s["py_se_h"]:.1f}; residual std '
        f'{s["py_resid"]:.1f}) |',
    ] if s['have_py'] else []) + [
        '',
        'Hours are simulated hours (lockstep: wall time is what it takes). RSS counts every '
        'page of the process (Python, the C allocator, the DDS library); the Python blocks '
        'count only objects of the Python allocator, so a leak of Python objects shows there '
        'first, as a steady rise.',
        '',
        '## Time per step',
        '',
        '| block | wall [ms/step] | CPU [ms/step] |',
        '|---|---|---|',
        f'| first block | {s["wall_first_ms"]:.3f} | {s["cpu_first_ms"]:.3f} |',
        f'| last block | {s["wall_last_ms"]:.3f} | {s["cpu_last_ms"]:.3f} |',
        f'| first 10 blocks (mean) | {s["wall_first10_ms"]:.3f} | {s["cpu_first10_ms"]:.3f} |',
        f'| last 10 blocks (mean) | {s["wall_last10_ms"]:.3f} | {s["cpu_last10_ms"]:.3f} |',
        f'| median, p99 over all blocks | {s["wall_median_ms"]:.3f}, {s["wall_p99_ms"]:.3f} '
        '| |',
        '',
        'CPU time is the whole process (every thread: executor and DDS), per step; it is less '
        'sensitive than wall time to other work on the machine.',
        '',
        '## Verdict',
        '',
        verdict,
        '',
    ]
    with open(path, 'w', encoding='utf-8') as f:
        f.write('\n'.join(lines))


def main(argv=None):
    """Run the soak (or re-analyse its CSV) and write the report and the figure."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument('--scenario', default='uncertain', help='config/<name>.yaml or a path')
    p.add_argument('--duration', type=float, default=3600.0, help='simulated seconds')
    p.add_argument('--block', type=int, default=1000, help='steps per sample')
    p.add_argument('--out', default=os.path.join(REPO, 'docs', 'results'))
    p.add_argument('--tracemalloc', action='store_true', help='trace Python allocations')
    p.add_argument('--from-csv', default=None, help='only analyse this CSV of a past run')
    opts = p.parse_args(argv)
    scenario = opts.scenario
    path = scenario if os.path.exists(scenario) else \
        os.path.join(REPO, 'config', f'{scenario}.yaml')
    name = os.path.splitext(os.path.basename(path))[0]
    os.makedirs(opts.out, exist_ok=True)
    csv_path = opts.from_csv or os.path.join(opts.out, 'soak.csv')
    meta_path = os.path.splitext(csv_path)[0] + '.meta'
    if opts.from_csv is None:
        date = f'{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}'
        commit = git_commit()
        meta = run(path, opts.duration, opts.block, csv_path, trace=opts.tracemalloc)
        meta['date'], meta['commit'] = date, commit
        with open(meta_path, 'w', encoding='utf-8') as f:
            f.write(repr(meta) + '\n')
    else:
        import ast
        meta = {}
        if os.path.exists(meta_path):
            with open(meta_path, encoding='utf-8') as f:
                meta = ast.literal_eval(f.read())
    data = read_csv(csv_path)
    summary = analyse(data)
    out_dir = os.path.dirname(csv_path)
    write_figure(data, os.path.join(out_dir, 'soak.png'),
                 f'Soak: {summary["sim_s"]:.0f} s simulated, lockstep, {name}.yaml')
    write_report(os.path.join(out_dir, 'soak.md'), summary, meta, name + '.yaml', 'soak.png')
    print(f'{summary["steps"]} steps, RSS {summary["rss_start_kb"]} -> '
          f'{summary["rss_end_kb"]} kB, slope {summary["slope_kb_h"]:+.1f} kB/h, '
          f'{"growth beyond noise" if summary["significant"] else "no growth"}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
