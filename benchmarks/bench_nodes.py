# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The nodes' own cost per step, before and after (issue 14); prints a markdown section.

Before is an earlier commit of this repository (``--baseline``, by default the last commit
before issue 14's changes), extracted with ``git archive`` into a temporary folder; after is
this tree. Every figure is measured in a fresh process with ``PYTHONPATH`` on one tree or
the other (the measuring functions are this tree's ``bench_ros.py``), the runs of one row
alternating between the trees and the floor, so that all see the same machine; each figure
is the median of ``--repeats`` runs.

Rows: lockstep steps per second in one process (SingleThreadedExecutor, EventsExecutor)
and as four processes, with the bare rclpy ring of the same hops (the floor), and in one
process on the EventsExecutor a ring of seven hops (one per message of a step of the loop:
``/clock``, ``reference``, ``reference/accel``, ``cmd_vel``, ``cmd_accel``, ``cmd_wrench``,
``odom``), what the middleware alone takes for a step's messages; the CPU each
node process uses per step; real time in one process at 1 kHz, and as four processes at 200
and 500 Hz, with the latency floor; the CPU of a lockstep plant waiting for its loop.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
DEFAULT_BASELINE = 'e9602ed'

# name -> python expression over bench_ros (module ``b``), evaluated in a fresh process
MEASURE = {
    'lockstep 1 single': "b.lockstep_one_process(executor='single')",
    'lockstep 1 events': "b.lockstep_one_process(executor='events')",
    'lockstep 1 events intra': "b.lockstep_one_process(executor='events', intra_process=True)",
    'lockstep 1 single intra': "b.lockstep_one_process(executor='single', intra_process=True)",
    'ring 1 single': 'b.ring(False)',
    'ring 1 events': "b.ring(False, executor='events')",
    'ring 1 events 7': "b.ring(False, hops=7, executor='events')",
    'lockstep 4': "(lambda c: {'rate': b.lockstep_four_processes(cpu=c), 'cpu': c})({})",
    'lockstep 4 single': "(lambda c: {'rate': b.lockstep_four_processes("
                         "cpu=c, extra_args=['-p', 'executor:=single']), 'cpu': c})({})",
    'ring 4': 'b.ring(True)',
    'rt 1 1000 events': 'b.realtime_one_process(1000)',
    'rt 1 1000 single': "b.realtime_one_process(1000, executor='single')",
    'rt 4 200': 'b.realtime(200)',
    'rt 4 500': 'b.realtime(500)',
    'rt floor 200': 'b.realtime_floor(200)',
    'rt floor 500': 'b.realtime_floor(500)',
    'rt floor 1000': 'b.realtime_floor(1000)',
    'rt 4 200 fifo': "b.realtime(200, extra_args=['-p', 'realtime_priority:=20'])",
    'rt 4 500 fifo': "b.realtime(500, extra_args=['-p', 'realtime_priority:=20'])",
    'rt floor 200 fifo': 'b.realtime_floor(200, priority=20)',
    'rt floor 500 fifo': 'b.realtime_floor(500, priority=20)',
    'waiting plant': 'b.waiting_plant_cpu_pct()',
    'plant alone eq12': "b.plant_alone('eq12')",
    'plant alone mujoco': "b.plant_alone('mujoco')",
    'lockstep 1 events intra uncertain': "b.lockstep_one_process(executor='events', "
                                         'intra_process=True, config=b.UNCERTAIN)',
    'lockstep 1 events intra mujoco': "b.lockstep_one_process(executor='events', "
                                      "intra_process=True, engine='mujoco', "
                                      'config=b.UNCERTAIN)',
    'mj step': 'b.mj_step_us()',
}
GOALS = {'events floor': 0.5, 'single floor': 0.9, '4 floor': 0.5, 'rt1 missed': 0.5,
         'rt4 p99': 1.3, 'rt4 missed': 0.1, 'mujoco real time': 20.0}
REAL_TIME_STEPS = 100.0  # lockstep steps per second of real time (control at 100 Hz)


def _measure(name, tree):
    """Run one measurement in a fresh process on ``tree``; return its value."""
    code = ('import json, sys; sys.path.insert(0, %r); import bench_ros as b; '
            'print(json.dumps(%s))' % (HERE, MEASURE[name]))
    env = dict(os.environ, PYTHONPATH=tree)
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=600, env=env, cwd=tree)
    if proc.returncode != 0:
        tail = proc.stderr.strip().splitlines()[-1:] or ['(no output)']
        raise RuntimeError(f'{name} on {tree}: {tail[0]}')
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _extract(commit, into):
    """Extract ``commit`` of this repository into ``into`` (git archive); return the path."""
    archive = os.path.join(into, 'baseline.tar')
    subprocess.run(['git', '-C', REPO, 'archive', '--format=tar', '-o', archive, commit],
                   check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(os.path.join(into, 'tree'), filter='data')
    return os.path.join(into, 'tree')


def _median(values):
    if isinstance(values[0], dict):
        out = {}
        for k in values[0]:
            if isinstance(values[0][k], dict):
                out[k] = _median([v[k] for v in values])
            else:
                out[k] = statistics.median(v[k] for v in values)
        return out
    return statistics.median(values)


def _goal(ok, text):
    return 'met' if ok else f'missed ({text})'


def main():
    """Measure before and after side by side; print the markdown section."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--baseline', default=DEFAULT_BASELINE)
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--only', nargs='+', default=None, metavar='ROW',
                    help='measure these rows only (their keys, e.g. "after rt 4 200"); the '
                         'others are n/a')
    opts, _ = ap.parse_known_args()
    sys.path.insert(0, HERE)
    import bench_ros
    bench_ros._claim_environment()
    with tempfile.TemporaryDirectory() as tmp:
        before = _extract(opts.baseline, tmp)
        plan = [  # (row key, measurement, tree)
            ('before lockstep 1 single', 'lockstep 1 single', before),
            ('after lockstep 1 single', 'lockstep 1 single', REPO),
            ('after lockstep 1 events', 'lockstep 1 events', REPO),
            ('after lockstep 1 events intra', 'lockstep 1 events intra', REPO),
            ('after lockstep 1 single intra', 'lockstep 1 single intra', REPO),
            ('ring 1 single', 'ring 1 single', REPO),
            ('ring 1 events', 'ring 1 events', REPO),
            ('ring 1 events 7', 'ring 1 events 7', REPO),
            ('before lockstep 4', 'lockstep 4', before),
            ('after lockstep 4', 'lockstep 4', REPO),
            ('after lockstep 4 single', 'lockstep 4 single', REPO),
            ('ring 4', 'ring 4', REPO),
            ('after rt 1 1000 events', 'rt 1 1000 events', REPO),
            ('after rt 1 1000 single', 'rt 1 1000 single', REPO),
            ('before rt 1 1000', 'rt 1 1000 single', before),
            ('rt floor 1000', 'rt floor 1000', REPO),
            ('before rt 4 200', 'rt 4 200', before),
            ('after rt 4 200', 'rt 4 200', REPO),
            ('rt floor 200', 'rt floor 200', REPO),
            ('before rt 4 500', 'rt 4 500', before),
            ('after rt 4 500', 'rt 4 500', REPO),
            ('rt floor 500', 'rt floor 500', REPO),
            ('after rt 4 200 fifo', 'rt 4 200 fifo', REPO),
            ('rt floor 200 fifo', 'rt floor 200 fifo', REPO),
            ('after rt 4 500 fifo', 'rt 4 500 fifo', REPO),
            ('rt floor 500 fifo', 'rt floor 500 fifo', REPO),
            ('before waiting plant', 'waiting plant', before),
            ('after waiting plant', 'waiting plant', REPO),
            # issue 20: the MuJoCo plant beside the eq. 12 one (uncertain scenario)
            ('after plant alone eq12', 'plant alone eq12', REPO),
            ('after plant alone mujoco', 'plant alone mujoco', REPO),
            ('after lockstep 1 events intra uncertain', 'lockstep 1 events intra uncertain',
             REPO),
            ('after lockstep 1 events intra mujoco', 'lockstep 1 events intra mujoco', REPO),
            ('after mj step', 'mj step', REPO),
        ]
        if opts.only:
            unknown = set(opts.only) - {key for key, _, _ in plan}
            if unknown:
                ap.error(f'no such row: {", ".join(sorted(unknown))}')
            plan = [row for row in plan if row[0] in opts.only]
        runs = {key: [] for key, _, _ in plan}
        for r in range(opts.repeats):
            for key, name, tree in plan:
                try:
                    runs[key].append(_measure(name, tree))
                except (RuntimeError, subprocess.TimeoutExpired) as e:
                    print(f'  {key}: {e}', file=sys.stderr)
                print(f'  run {r + 1}: {key} done', file=sys.stderr)
    m = {k: _median(v) for k, v in runs.items() if v}
    print('\n'.join(_section(m, opts)))
    return 0


def _fmt(m, key, field=None, spec='.0f'):
    if key not in m:
        return 'n/a'
    v = m[key] if field is None else m[key][field]
    return format(v, spec)


def _section(m, opts):
    out = [f'## (e) The nodes\' own cost per step: before ({opts.baseline}) and after (issue 14)',
           '', f'Median of {opts.repeats} runs each, before, after and the floor alternating in '
           'one run (`benchmarks/bench_nodes.py`); paper scenario.', '',
           '### Lockstep: control steps per second', '',
           '| loop | before | after | floor (bare ring) | after / floor | goal |',
           '|---|---|---|---|---|---|']
    rows = [('1 process, SingleThreadedExecutor', 'before lockstep 1 single',
             'after lockstep 1 single', 'ring 1 single', 'single floor'),
            ('1 process, EventsExecutor', None, 'after lockstep 1 events', 'ring 1 events',
             'events floor'),
            ('1 process, EventsExecutor, against a ring of 7 hops (a step\'s messages)', None,
             'after lockstep 1 events', 'ring 1 events 7', None),
            ('1 process, EventsExecutor, `bringup --intra-process`', None,
             'after lockstep 1 events intra', 'ring 1 events', 'events floor'),
            ('1 process, SingleThreadedExecutor, `bringup --intra-process`', None,
             'after lockstep 1 single intra', 'ring 1 single', 'single floor'),
            ('4 processes (default executor)', 'before lockstep 4', 'after lockstep 4',
             'ring 4', '4 floor'),
            ('4 processes, SingleThreadedExecutor', None, 'after lockstep 4 single', 'ring 4',
             None)]
    for label, b, a, f, goal in rows:
        if a not in m or f not in m:
            continue  # not measured (--only)

        def rate(k):
            if k is None or k not in m:
                return None
            return m[k]['rate'] if isinstance(m[k], dict) else m[k]
        rb, ra, rf = rate(b), rate(a), rate(f)
        ratio = ra / rf if ra and rf else None
        g = ''
        if goal and ratio is not None:
            g = (f'>= {GOALS[goal]}: ' + _goal(ratio >= GOALS[goal], f'{ratio:.2f}'))
        cells = ['' if rb is None else f'{rb:.0f}', 'n/a' if ra is None else f'{ra:.0f}',
                 'n/a' if rf is None else f'{rf:.0f}', '' if ratio is None else f'{ratio:.2f}']
        out.append(f'| {label} | ' + ' | '.join(cells) + f' | {g} |')
    cpu_keys = ('before lockstep 4', 'after lockstep 4', 'after lockstep 4 single')
    if any(k in m for k in cpu_keys):
        out += _cpu_table(m, cpu_keys)
    realtime = _realtime_rows(m)
    if realtime:
        out += ['', '### Real time: latency (odometry stamp to wrench publish) and missed '
                'periods', '', '| loop | rate [Hz] | p50 [ms] | p99 [ms] | missed [%] | '
                'floor p99 [ms] | floor missed [%] | goal |', '|---|---|---|---|---|---|---|---|']
        out += realtime
    if any(f'{w} waiting plant' in m for w in ('before', 'after')):
        waiting = [_fmt(m, f'{w} waiting plant', None, '.2f') for w in ('before', 'after')]
        out += ['', f'A lockstep plant waiting for its loop: {waiting[0]} % CPU before, '
                f'{waiting[1]} % after.']
    out += _mujoco_rows(m)
    return out + ['']


def _mujoco_rows(m):
    """Return the rows of the MuJoCo plant beside the eq. 12 one (issue 20)."""
    rows = [('plant node alone, answered by a bare wrench node (EventsExecutor, over DDS)',
             'after plant alone eq12', 'after plant alone mujoco'),
            ('the four nodes, one process, EventsExecutor, `--intra-process`',
             'after lockstep 1 events intra uncertain', 'after lockstep 1 events intra mujoco')]
    if not any(k in m for _, a, b in rows for k in (a, b)):
        return []
    goal = GOALS['mujoco real time']
    out = ['', '### The MuJoCo plant beside the eq. 12 plant (issue 20)', '',
           'Lockstep control steps per second (and times real time, at 100 Hz control) on '
           'the uncertain scenario (friction, disturbance, noise, 20 N m motors), physics at '
           '1 kHz.', '', '| loop | eq12 [steps/s] | mujoco [steps/s] | mujoco x real time '
           f'| goal >= {goal:g}x |', '|---|---|---|---|---|']
    for label, a, b in rows:
        x = m[b] / REAL_TIME_STEPS if b in m else None
        out.append(f'| {label} | {_fmt(m, a)} | {_fmt(m, b)} | '
                   f"{'n/a' if x is None else f'{x:.1f}'} | "
                   f"{'' if x is None else _goal(x >= goal, f'{x:.1f}x')} |")
    if 'after mj step' in m:
        step = m['after mj step']
        out += ['', f"One `mujoco.mj_step` of the robot: {step['mj_step']:.1f} us; a physics "
                f"step of the plant (eq. 12's friction, disturbance and noise as a wrench on "
                f"the base, in Python): {step['plant']:.1f} us."]
    return out


def _cpu_table(m, keys):
    out = ['', 'CPU per step of each process, four processes in lockstep [ms] (from /proc '
           'between step 300 and 200 steps before the end):', '',
           '| process | before | after | after, SingleThreadedExecutor |', '|---|---|---|---|']
    for node in ('reference_cart', 'kinematic_commander', 'dynamic_controller',
                 'plant_simulator', 'observer (this process)'):
        cells = [f"{m[k]['cpu'][node]:.2f}" if k in m and node in m[k]['cpu'] else 'n/a'
                 for k in keys]
        out.append(f'| {node} | ' + ' | '.join(cells) + ' |')
    return out


def _realtime_rows(m):
    out = []
    for label, key, floor, goal in [
            ('1 process, before', 'before rt 1 1000', 'rt floor 1000', None),
            ('1 process, after, SingleThreadedExecutor', 'after rt 1 1000 single',
             'rt floor 1000', None),
            ('1 process, after, EventsExecutor', 'after rt 1 1000 events', 'rt floor 1000',
             'rt1'),
            ('4 processes, before', 'before rt 4 200', 'rt floor 200', None),
            ('4 processes, after', 'after rt 4 200', 'rt floor 200', 'rt4'),
            ('4 processes, before', 'before rt 4 500', 'rt floor 500', None),
            ('4 processes, after', 'after rt 4 500', 'rt floor 500', None),
            ('4 processes, after, realtime_priority 20 (floor: SCHED_FIFO 20 too)',
             'after rt 4 200 fifo', 'rt floor 200 fifo', 'rt4'),
            ('4 processes, after, realtime_priority 20 (floor: SCHED_FIFO 20 too)',
             'after rt 4 500 fifo', 'rt floor 500 fifo', None)]:
        if key not in m and floor not in m:
            continue  # not measured (--only)
        rate = '1000' if 'rt 1' in key else key.split()[3]   # '<tree> rt 4 <rate>[ fifo]'
        g = ''
        if key in m and goal == 'rt1':
            g = f"< {GOALS['rt1 missed']} % missed: " + _goal(
                m[key]['missed_pct'] < GOALS['rt1 missed'], f"{m[key]['missed_pct']:.2f} %")
        if key in m and floor in m and goal == 'rt4':
            ratio = m[key]['p99_ms'] / m[floor]['p99_ms']
            ok = ratio <= GOALS['rt4 p99'] and m[key]['missed_pct'] < GOALS['rt4 missed']
            g = (f"p99 <= {GOALS['rt4 p99']}x floor, < {GOALS['rt4 missed']} % missed: "
                 + _goal(ok, f"{ratio:.2f}x, {m[key]['missed_pct']:.2f} %"))
        out.append(f'| {label} | {rate} | {_fmt(m, key, "p50_ms", ".3f")} | '
                   f'{_fmt(m, key, "p99_ms", ".3f")} | {_fmt(m, key, "missed_pct", ".2f")} | '
                   f'{_fmt(m, floor, "p99_ms", ".3f")} | {_fmt(m, floor, "missed_pct", ".2f")} '
                   f'| {g} |')
    return out


if __name__ == '__main__':
    sys.exit(main())
