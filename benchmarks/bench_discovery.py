# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A late joiner's discovery: how long a node started after another takes to match it.

Prints a markdown section (progress on stderr). Two node processes, each with a publisher
that the other subscribes to, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (unicast
discovery): the second is started ``DELAYS`` seconds after the first, and says how long after
its node was made both of its endpoints matched. Under the package's Fast DDS profile
(``config/fastdds.xml``: participants announce themselves every 1 s) and under a profile
with Fast DDS's defaults (every 3 s) but the same writers, alternating. A lockstep loop
whose nodes are started one by one waits for this before its first step is answered.
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
PACKAGE_PROFILE = os.path.join(REPO, 'config', 'fastdds.xml')
DELAYS = (1.0, 1.2, 1.4, 1.6, 1.8, 2.0)
GOAL_S = 1.5   # the package profile: every late joiner matched within this (its period + 0.5)
WAIT_S = 6.0   # a probe gives up after this (the default's 3 s period and some)
sys.path.insert(0, HERE)

PROBE = """
import sys, time
import rclpy
from std_msgs.msg import String
rclpy.init()
me, other, wait_s = sys.argv[1], sys.argv[2], float(sys.argv[3])
node = rclpy.create_node('discovery_' + me)
pub = node.create_publisher(String, 'discovery_' + me, 10)
sub = node.create_subscription(String, 'discovery_' + other, lambda m: None, 10)
t0 = time.monotonic()
matched = None
while time.monotonic() - t0 < wait_s:
    rclpy.spin_once(node, timeout_sec=0.005)
    if matched is None and pub.get_subscription_count() and sub.get_publisher_count():
        matched = time.monotonic() - t0
        print(f'{matched:.3f}', flush=True)
if matched is None:
    print('none', flush=True)
node.destroy_node()
rclpy.shutdown()
"""


def default_profile(folder):
    """Write the package profile without its participant part: Fast DDS's discovery timing."""
    with open(PACKAGE_PROFILE, encoding='utf-8') as f:
        text = f.read()
    start, end = text.index('<participant'), text.index('</participant>')
    path = os.path.join(folder, 'fast_dds_default_discovery.xml')
    with open(path, 'w', encoding='utf-8') as f:
        f.write(text[:start] + text[end + len('</participant>'):])
    return path


def late_joiner(env, delay_s):
    """Return the seconds the second probe took to match the first (None: not in WAIT_S)."""
    first = subprocess.Popen([sys.executable, '-c', PROBE, 'a', 'b', str(WAIT_S + delay_s)],
                             env=env, stdout=subprocess.PIPE, text=True)
    time.sleep(delay_s)
    second = subprocess.run([sys.executable, '-c', PROBE, 'b', 'a', str(WAIT_S)], env=env,
                            capture_output=True, text=True, timeout=60)
    first.communicate(timeout=60)
    out = second.stdout.strip()
    return None if out in ('', 'none') else float(out)


def main(argv=None):
    """Measure both profiles, alternating; print the section; write the goal."""
    from run_all import write_goals
    from soak import claim_domain
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--goals', default=None)
    ap.add_argument('--full', action='store_true')
    args, _ = ap.parse_known_args(argv)
    base = dict(os.environ, ROS_DOMAIN_ID=str(claim_domain()),
                ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    with tempfile.TemporaryDirectory() as folder:
        profiles = {'package profile (1 s)': PACKAGE_PROFILE,
                    "Fast DDS's default (3 s)": default_profile(folder)}
        times = {name: [] for name in profiles}
        for delay in DELAYS:
            for name, path in profiles.items():
                t = late_joiner(dict(base, FASTRTPS_DEFAULT_PROFILES_FILE=path), delay)
                times[name].append(t)
                print(f'  {name}, started {delay:g} s later: {t}', file=sys.stderr)

    def cell(t):
        return f'> {WAIT_S:g}' if t is None else f'{t:.2f}'
    package = times['package profile (1 s)']
    worst = None if None in package else max(package)
    met = worst is not None and worst <= GOAL_S
    goal = f'a late joiner matched within {GOAL_S:g} s (package profile)'
    write_goals(args.goals, 'discovery', [(goal, met)])
    lines = ['## Discovery: a late joiner, LOCALHOST', '',
             'Two node processes, each subscribing to the other\'s topic, '
             '`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (unicast discovery); the second '
             'started the given time after the first; the figure is the time from the second '
             'one\'s node to both of its endpoints matched [s]. The profiles alternate; the '
             'default one is the package\'s without its participant part (its writers kept).',
             '', '| profile | ' + ' | '.join(f'{d:g} s later' for d in DELAYS) + ' | worst |',
             '|---' * (len(DELAYS) + 2) + '|']
    for name, ts in times.items():
        w = None if None in ts else max(ts)
        lines.append(f'| {name} | ' + ' | '.join(cell(t) for t in ts) + f' | {cell(w)} |')
    lines += ['', f'Goal: {goal}: **{"met" if met else "missed"}** '
              f'(worst {cell(worst)} s).']
    print('\n'.join(lines))
    return 0


if __name__ == '__main__':
    sys.exit(main())
