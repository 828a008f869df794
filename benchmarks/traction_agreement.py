# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Which shipped manoeuvres skid: MuJoCo against eq. 12 with its traction limit.

Every ``config/*.yaml`` scenario, with its envelope and with the paper's loop
(``Scenario.without_envelope()``, which drives harder), ``--duration`` seconds (60) on the
MuJoCo plant and on eq. 12 with ``traction_limit: true``, through
``mobile_robot_control.physics.make_plant``. Prints a markdown table: the peak lateral slip
of the axle midpoint of each (and when), the peak ``|v w|`` and wheel slip ratio, and
whether both call it a skid (peak above ``--threshold``, 0.05 m/s). indoor.yaml's robot gets
the ``ROBOT_FIXES`` of test_traction_mujoco.py (MuJoCo needs them to build and to keep it on
its wheels). The test runs the same comparison over the start-up only.
"""

import argparse
import glob
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
ROBOT_FIXES = {'indoor': {'wheel_mass': 0.026, 'com_height': 0.06}}


def peaks(scenario, duration):
    """Return ``{engine: (slip peak, its time, |v w| peak, wheel slip peak)}`` of a run."""
    from mobile_robot_control.core.simulate import simulate, SimulationDiverged
    from mobile_robot_control.physics import make_plant
    out = {}
    for engine, extra in (('mujoco', {}), ('eq12', {'traction_limit': True})):
        try:
            run = simulate(scenario.with_values('plant_simulator', engine=engine, **extra),
                           duration, plant_factory=make_plant)
        except SimulationDiverged as e:
            out[engine] = (float('inf'), float('nan'), float('inf'), float('inf'), str(e))
            continue
        k = int(np.argmax(np.abs(run.slip)))
        vw = np.abs(run.twist[:, 0] * run.twist[:, 1])
        out[engine] = (float(abs(run.slip[k])), float(run.t[k]), float(vw.max()),
                       float(np.abs(run.wheel_slip).max()), '')
    return out


def main(argv=None):
    """Print the agreement table."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration', type=float, default=60.0, help='simulated seconds per run')
    ap.add_argument('--threshold', type=float, default=0.05, help='skid: peak slip above [m/s]')
    ap.add_argument('--only', nargs='*', default=None, help='scenario names')
    args = ap.parse_args(argv)
    sys.path.insert(0, REPO)
    from mobile_robot_control.core.scenario import load_scenario
    rows, agree, total = [], 0, 0
    for path in sorted(glob.glob(os.path.join(REPO, 'config', '*.yaml'))):
        name = os.path.basename(path)[:-5]
        if args.only and name not in args.only:
            continue
        base = load_scenario(path)
        if name in ROBOT_FIXES:
            base = base.with_values('plant_simulator', **ROBOT_FIXES[name])
        for loop in ('shipped envelope', 'paper loop'):
            scenario = base.without_envelope() if loop == 'paper loop' else base
            t0 = time.perf_counter()
            got = peaks(scenario, args.duration)
            print(f'{name}, {loop}: {time.perf_counter() - t0:.1f} s', file=sys.stderr,
                  flush=True)
            mj, tr = got['mujoco'], got['eq12']
            skids = [x[0] > args.threshold for x in (mj, tr)]
            total += 1
            agree += skids[0] == skids[1]
            cell = (lambda x, s: f'{x[0]:.4f} ({x[1]:.1f} s){" **skids**" if s else ""}')
            rows.append(f'| {name} | {loop} | {cell(mj, skids[0])} | {cell(tr, skids[1])} | '
                        f'{mj[2]:.2f} / {tr[2]:.2f} | {mj[3]:.2f} / {tr[3]:.2f} | '
                        f'{"yes" if skids[0] == skids[1] else "**no**"} |')
    print(f'Peak lateral slip of the axle midpoint [m/s] (when), {args.duration:g} s from the '
          f'shipped start; a skid is a peak above {args.threshold:g} m/s. Wheel slip: MuJoCo '
          "its kinematic ratio, eq. 12's the share of the asked force not given.\n")
    print('| scenario | loop | MuJoCo | eq. 12 + traction | peak abs(v w) [m/s^2] MuJoCo / '
          'eq. 12 | peak wheel slip MuJoCo / eq. 12 | agree |')
    print('|---|---|---|---|---|---|---|')
    print('\n'.join(rows))
    print(f'\nAgreement on {agree} of {total}.')
    return 0


if __name__ == '__main__':
    sys.exit(main())
