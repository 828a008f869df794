# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Run every benchmark in one invocation and write ``benchmarks/RESULTS.md`` (``make bench``).

Each benchmark is a script ``benchmarks/bench_*.py`` that prints its markdown section on
stdout (progress on stderr) and exits 0. The scripts run one after the other, each in its
own process (so that one's imports and threads cannot disturb another's timings), in the
order of :data:`BENCHMARKS`, then any other ``bench_*.py`` in alphabetical order. The page
starts with the machine (CPU model, cores, Python, numpy and the peers' versions) and the
date. ``--only NAME ...`` runs just those scripts (the page says which were left out);
other arguments are passed to every script (e.g. ``--repeats 5``). A failing script's
section shows the end of its stderr.
"""

import datetime
import glob
import os
import platform
import subprocess
import sys
import threading

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, 'RESULTS.md')

BENCHMARKS = [
    # (a) offline loop against python-control and scipy, (b) batch cost per robot-step
    'bench_offline.py',
    # ---- ROS benchmarks (c) and (d) -----------------------------------------------------
    # benchmarks/bench_ros.py is written by another developer: it is run here when the file
    # exists (same protocol: markdown on stdout, progress on stderr, exit status 0).
    'bench_ros.py',
    # --------------------------------------------------------------------------------------
]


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
    except ImportError:
        return 'not installed'


def machine():
    """Return the markdown lines describing the machine and the software."""
    return [
        f'- date: {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M UTC}',
        f'- CPU: {cpu_model()}, {os.cpu_count()} cores (logical) '
        f'({platform.machine()}, {platform.system()} {platform.release()})',
        f'- Python {platform.python_version()} ({sys.executable})',
        f"- numpy {_version('numpy')}, scipy {_version('scipy')}, "
        f"python-control {_version('control')}",
        f'- load average (1, 5, 15 min) when the run began: {_load()} (other work on the '
        'machine slows every implementation alike; compare within this page)',
    ]


def _load():
    try:
        return ', '.join(f'{x:.1f}' for x in os.getloadavg())
    except OSError:
        return 'unknown'


def scripts():
    """Return the benchmark scripts to run, in order."""
    order = [os.path.join(HERE, name) for name in BENCHMARKS]
    found = [p for p in order if os.path.exists(p)]
    others = sorted(p for p in glob.glob(os.path.join(HERE, 'bench_*.py')) if p not in order)
    return found + others


def run_script(path, argv):
    """Run one script; return ``(exit status, stdout, last stderr lines)``; echo its stderr."""
    proc = subprocess.Popen([sys.executable, path] + argv, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=os.path.dirname(HERE))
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
    header = machine()
    sections, failed = [], []
    for path in todo:
        name = os.path.basename(path)
        print(f'== {name}', file=sys.stderr, flush=True)
        rc, stdout, tail = run_script(path, argv)
        if rc != 0:
            failed.append(name)
            sections.append(f'## {name}\n\nFAILED (exit status {rc}); the end of its '
                            'stderr:\n\n```\n' + '\n'.join(tail) + '\n```')
        else:
            sections.append(stdout.strip())
    text = '\n'.join([
        '# Benchmark results',
        '',
        'Written by `make bench` (`benchmarks/run_all.py`); measured side by side in one run '
        'on this machine:',
        '',
    ] + header + [
        '',
        'Scripts: ' + ', '.join(f'`{os.path.basename(p)}`' for p in todo) + '.'
        + (' Not run this time (`--only`): ' + ', '.join(f'`{n}`' for n in skipped) + '.'
           if skipped else ''),
        '',
        '\n\n'.join(sections),
        '',
    ])
    with open(RESULTS, 'w', encoding='utf-8') as f:
        f.write(text)
    print(f'wrote {RESULTS}', file=sys.stderr)
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
