# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``demo`` (``make demo``): the paper scenario as the four-node lockstep loop, recorded, reported.

Runs ``bringup`` (the four nodes on one executor, plus the recorder) as a subprocess over
real DDS, writes ``run.mcap``, then the report (figures, ``metrics.json``, ``report.md``)
from that file, and compares its metrics with the offline simulator's.
"""

import argparse
import json
import os
import subprocess
import sys
import time

from ..cli import resolve_scenario
from ..core.metrics import format_table, metrics_of
from ..core.scenario import load_scenario
from ..core.simulate import simulate
from ..paths import config_dir


def main(argv=None):
    """Run the demo; return the exit status."""
    parser = argparse.ArgumentParser(prog='demo', description=__doc__.splitlines()[0])
    parser.add_argument('--scenario', default=os.path.join(config_dir(), 'paper.yaml'),
                        help='a parameter file, or a scenario name (paper, uncertain, ...)')
    parser.add_argument('--duration', type=float, default=60.0, help='simulated seconds')
    parser.add_argument('--out', default=None, help='output folder (default runs/demo-<time>)')
    opts = parser.parse_args(argv)
    # the scenario first: a bad one is one line (UsageError, ScenarioError: cli._run_cli),
    # and leaves no run folder behind
    opts.scenario = resolve_scenario(opts.scenario)
    scenario = load_scenario(opts.scenario)
    out = opts.out or os.path.join('runs', time.strftime('demo-%Y%m%d-%H%M%S'))
    os.makedirs(out, exist_ok=True)
    bag = os.path.join(out, 'run.mcap')
    env = dict(os.environ)
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('ROS_DOMAIN_ID', str(50 + os.getpid() % 50))
    print(f'[1/3] four-node lockstep loop of {os.path.basename(opts.scenario)} for '
          f'{opts.duration:g} s of simulated time, recorded to {bag}', flush=True)
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.nodes.bringup',
                           '--duration', str(opts.duration), '--record', bag, '--overwrite',
                           '--ros-args', '--params-file', opts.scenario,
                           '-p', 'start_min_subscribers:=3',
                           '--log-level', 'warn'], env=env)
    if proc.returncode != 0:
        print(f'error: the loop exited with status {proc.returncode}', file=sys.stderr)
        return proc.returncode
    print(f'      done in {time.monotonic() - t0:.1f} s of wall time', flush=True)
    print('[2/3] report from the MCAP (figures, metrics.json, report.md)', flush=True)
    from .report import write_report
    robot = scenario.plant().robot
    metrics = write_report(bag, out, robot=robot, title='paper scenario (over ROS 2)')
    ros_metrics = next(iter(metrics.values()))
    print('[3/3] the same scenario offline (core.simulate), for comparison', flush=True)
    offline = metrics_of(simulate(scenario, opts.duration))
    print()
    print(format_table({'over ROS 2 (MCAP)': ros_metrics, 'offline': offline}))
    with open(os.path.join(out, 'offline_metrics.json'), 'w', encoding='utf-8') as f:
        json.dump(offline, f, indent=2)
    print()
    print(f'MCAP:     {bag}')
    print(f'figures:  {out}/fig2_reference_path.png ... fig7_angular_velocity.png, '
          f'{out}/overview.png')
    print(f'metrics:  {out}/metrics.json (offline: {out}/offline_metrics.json)')
    print(f'report:   {out}/report.md')
    return 0


if __name__ == '__main__':
    sys.exit(main())
