# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Run every benchmark in one invocation and write ``benchmarks/RESULTS.md`` whole (``make bench``).

The page is one run's: the machine and the commit on top, then each benchmark's section,
each figure once with its floor or baseline beside it, measured side by side in the same run;
nothing of an earlier run is kept. Each benchmark is a script of :data:`BENCHMARKS` that
prints its markdown section on stdout (progress on stderr) and appends its goals, met or not,
to the file given by ``--goals`` (JSON lines, :func:`write_goals`); the page lists them all
after the machine. The scripts run one after the other, each in its own process (one's
imports and threads cannot disturb another's timings). ``--full`` (``make bench FULL=1``) is
passed to every script: the long runs (Dask over 100,000 plants, about 70 min here) and the
rows without a goal; without it the whole run takes at most 20 minutes on 2 cores.
``--only NAME ...`` runs just those scripts (the page says which were left out). A failing
script's section shows the end of its stderr.
"""

import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
RESULTS = os.path.join(HERE, 'RESULTS.md')

BENCHMARKS = [
    'bench_offline.py',    # the offline loop against its peers and a baseline; the batch
    'bench_ros.py',        # lockstep and real time over ROS 2, the simulated plant's loop
    'bench_effort.py',     # the effort chain of a ros2_control robot at 200 Hz - 1 kHz
    'bench_mujoco.py',     # the MuJoCo plant: node, Monte Carlo against mj_step, Dask
    'bench_dask.py',       # Monte Carlo on Dask: scaling over workers, bit for bit
    'bench_security.py',   # SROS2: secured against unsecured
    'bench_discovery.py',  # a late joiner's discovery: the package profile against the default
]


def write_goals(path, section, goals):
    """Append ``(goal, met)`` pairs of ``section`` to ``path`` (JSON lines; None: nowhere)."""
    if not path:
        return
    with open(path, 'a', encoding='utf-8') as f:
        for goal, met in goals:
            f.write(json.dumps({'section': section, 'goal': goal, 'met': bool(met)}) + '\n')


def cpu_model():
    """Return the CPU model name from /proc/cpuinfo (or the platform's guess)."""
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as f:
            for line in f:
                if line.startswith('model name'):
                    return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or 'unknown'


def _version(module):
    try:
        return __import__(module).__version__
    except (ImportError, AttributeError):
        return 'not installed'


def commit():
    """Return the commit of this tree (short hash, and whether it has local changes)."""
    def git(*args):
        return subprocess.run(['git', '-C', REPO, *args], capture_output=True,
                              text=True).stdout.strip()
    rev = git('rev-parse', '--short', 'HEAD') or 'unknown'
    dirty = git('status', '--porcelain', '--untracked-files=no', '--', 'mobile_robot_control',
                'benchmarks', 'config')
    return rev + (' with local changes' if dirty else '')


def steal_ticks():
    """Return the CPU time [s] the host took from this VM so far (``steal`` of /proc/stat)."""
    try:
        with open('/proc/stat', encoding='ascii') as f:
            fields = f.readline().split()
        return int(fields[8]) / os.sysconf('SC_CLK_TCK')
    except (OSError, IndexError, ValueError):
        return float('nan')


def _load():
    try:
        return ', '.join(f'{x:.1f}' for x in os.getloadavg())
    except OSError:
        return 'unknown'


def machine(start, end, load_before, steal):
    """Return the markdown lines describing the machine, the software and the run."""
    return [
        f'- commit: `{commit()}`; run {start:%Y-%m-%d %H:%M}-{end:%H:%M} UTC '
        f'({(end - start).total_seconds() / 60:.1f} min)',
        f'- CPU: {cpu_model()}, {os.cpu_count()} cores (logical) '
        f'({platform.machine()}, {platform.system()} {platform.release()})',
        f'- Python {platform.python_version()}; numpy {_version("numpy")}, scipy '
        f'{_version("scipy")}, numba {_version("numba")}, mujoco {_version("mujoco")}, '
        f'dask {_version("dask")}, python-control {_version("control")}',
        f'- load average (1, 5, 15 min) before the run: {load_before}, after: {_load()}; '
        f'CPU time the host took from this VM during the run (steal): {steal:.1f} s. Other '
        'work on the machine slows every implementation alike: compare within this page.',
    ]


def scripts():
    """Return the benchmark scripts to run, in order."""
    return [os.path.join(HERE, name) for name in BENCHMARKS
            if os.path.exists(os.path.join(HERE, name))]


def run_script(path, argv):
    """Run one script; return ``(exit status, stdout, last stderr lines)``; echo its stderr."""
    proc = subprocess.Popen([sys.executable, path] + argv, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=REPO)
    out = []
    reader = threading.Thread(target=lambda: out.append(proc.stdout.read()), daemon=True)
    reader.start()
    tail = []
    for line in proc.stderr:
        sys.stderr.write(line)
        sys.stderr.flush()
        tail = (tail + [line.rstrip()])[-15:]
    rc = proc.wait()
    reader.join()
    return rc, ''.join(out), tail


def goals_table(path):
    """Return the markdown table of every goal of the run, from the goals file."""
    rows = []
    if os.path.exists(path):
        with open(path, encoding='utf-8') as f:
            rows = [json.loads(line) for line in f if line.strip()]
    if not rows:
        return []
    met = sum(r['met'] for r in rows)
    out = [f'Goals of this run: {met} of {len(rows)} met (the figures are in the sections '
           'below).', '', '| section | goal | |', '|---|---|---|']
    out += [f"| {r['section']} | {r['goal']} | {'met' if r['met'] else '**missed**'} |"
            for r in rows]
    return out


def main(argv=None):
    """Run the benchmarks; write RESULTS.md; return 0 if every script succeeded."""
    argv = sys.argv[1:] if argv is None else list(argv)
    only = []
    if '--only' in argv:
        i = argv.index('--only')
        j = i + 1
        while j < len(argv) and not argv[j].startswith('-'):
            only.append(argv[j])
            j += 1
        argv = argv[:i] + argv[j:]
    todo = [p for p in scripts() if not only or os.path.basename(p) in only]
    skipped = [os.path.basename(p) for p in scripts() if p not in todo]
    start, load_before, steal0 = datetime.datetime.now(datetime.timezone.utc), _load(), \
        steal_ticks()
    t0 = time.monotonic()
    sections, failed = [], []
    with tempfile.TemporaryDirectory() as tmp:
        goals = os.path.join(tmp, 'goals.jsonl')
        for path in todo:
            name = os.path.basename(path)
            print(f'== {name} ({(time.monotonic() - t0) / 60:.1f} min)', file=sys.stderr,
                  flush=True)
            rc, stdout, tail = run_script(path, argv + ['--goals', goals])
            if rc != 0:
                failed.append(name)
                sections.append(f'## {name}\n\nFAILED (exit status {rc}); the end of its '
                                'stderr:\n\n```\n' + '\n'.join(tail) + '\n```')
            else:
                sections.append(stdout.strip())
        table = goals_table(goals)
    end = datetime.datetime.now(datetime.timezone.utc)
    full = '--full' in argv
    text = '\n'.join([
        '# Benchmark results', '',
        'Written whole by `make bench` (`benchmarks/run_all.py`'
        + (', `FULL=1`: with the long runs' if full else '') + ') in one run on this '
        'machine; every figure is measured side by side with its floor or baseline in that '
        'run.', '',
    ] + machine(start, end, load_before, steal_ticks() - steal0) + [
        '',
        'Scripts: ' + ', '.join(f'`{os.path.basename(p)}`' for p in todo) + '.'
        + (' Not run this time (`--only`): ' + ', '.join(f'`{n}`' for n in skipped) + '.'
           if skipped else ''),
        '',
    ] + table + ['', '\n\n'.join(sections), ''])
    with open(RESULTS, 'w', encoding='utf-8') as f:
        f.write(text)
    print(f'wrote {RESULTS} ({(time.monotonic() - t0) / 60:.1f} min)', file=sys.stderr)
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
