# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Every shipped scenario on a physics engine's robot (MuJoCo) beside the same run on eq. 12.

``compare_physics --out docs/results`` runs
:func:`~mobile_robot_control.core.simulate.simulate` with the plants of
:func:`mobile_robot_control.physics.make_plant` for the robust adaptive controller, computed
torque and the oracle, on ``engine: mujoco`` (a rigid body on two driven wheels and a caster,
with floor contacts: wheels that can skid) and on ``engine: eq12`` (the paper's reduced
model, whose wheels cannot), and eq. 12 with its traction limit (``traction_limit``: a friction
circle per tyre), from every scenario's shipped start, and writes into ``--out``:

* ``physics.md``: per scenario and controller, on both engines, the steady position and
  velocity-error RMS, the peak lateral slip speed of the axle midpoint, the peak commanded and
  applied wheel torque and whether the robot was lost; the goals of the command envelope
  (robust adaptive on MuJoCo: never lost, peak lateral slip <= 0.05 m/s, steady velocity error
  <= 0.2 of computed torque's, steady position error <= 3x eq. 12's) with met or not; and the
  paper's own loop (``Scenario.without_envelope()``) on MuJoCo, which the envelope replaces;
* ``physics_paths.png``: the paths of the reference and of the robust adaptive robot on both
  engines, with the envelope and (MuJoCo) without it;
* ``physics.json``: the numbers.

The robot is *lost* when, after 5 s, its position error is not below its start value (or
0.25 m for a robot started on the path). Progress goes to stderr.
"""

import argparse
import json
import math
import os
import sys
import time

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .compare import description, log, save_png, scenario_files  # noqa: E402
from ..core.metrics import metrics_of  # noqa: E402
from ..core.scenario import load_scenario  # noqa: E402
from ..core.simulate import simulate, SimulationDiverged  # noqa: E402
from ..paths import config_dir  # noqa: E402
from ..physics import make_plant  # noqa: E402

CONTROLLERS = ('robust_adaptive', 'computed_torque', 'oracle')
ENGINES = ('mujoco', 'eq12', 'eq12 + traction')   # the last: eq12 with traction_limit
SKID_M_S = 0.05          # a peak lateral slip above this is a skid
SCENARIOS = ('paper', 'uncertain', 'severe', 'indoor', 'heavy', 'reverse',
             'reverse_lane_change', 'three_point_turn', 'figure_eight', 'spiral')
LOST_AFTER_S = 5.0
LOST_FLOOR_M = 0.25      # a robot started on its path is lost beyond this
SLIP_GOAL = 0.05         # m/s, peak lateral slip of the robust adaptive robot on MuJoCo
RATIO_GOAL = 0.2         # robust adaptive / computed torque, steady velocity-error RMS
POSITION_GOAL = 3.0      # MuJoCo / eq. 12, robust adaptive steady position-error RMS
# beyond every robot's limits: the paper's literal spiral (w_r t grows without bound)
UNFOLLOWABLE = {'spiral': 'its yaw rate `w_r t` grows past every limit (the paper\'s literal '
                          'spiral): no robot follows it, the ideal velocity plant neither'}


def lost(result):
    """Return whether ``result``'s robot is counted as lost: see the module docstring."""
    ep = np.hypot(result.ref_pose[:, 0] - result.pose[:, 0],
                  result.ref_pose[:, 1] - result.pose[:, 1])
    later = ep[result.t > LOST_AFTER_S]
    return bool(later.size and later.max() >= max(ep[0], LOST_FLOOR_M))


def row(result):
    """Return the numbers of one run (``None``: it diverged)."""
    if result is None:
        return None
    m = metrics_of(result)
    return {'pos_err_rms_steady': m['pos_err_rms_steady'],
            'vel_err_rms_steady': m['vel_err_rms_steady'],
            'slip_peak': float(np.max(np.abs(result.slip))),
            'torque_commanded_peak': float(np.max(np.abs(result.wheel_torque))),
            'torque_applied_peak': float(np.max(np.abs(result.applied_torque))),
            'rho_hat_peak': float(np.max(result.rho_hat)),
            'lost': lost(result)}


def run(scenario, engine, controller, duration):
    """Simulate one run on ``engine``; return its :class:`Result`, or None if it diverged."""
    traction = engine == 'eq12 + traction'
    scenario = scenario.with_values('plant_simulator', engine='eq12' if traction else engine,
                                    traction_limit=traction)
    try:
        return simulate(scenario, duration, controller=controller, plant_factory=make_plant)
    except SimulationDiverged:
        return None


def _g(x, digits=3):
    return '-' if x is None else f'{x:.{digits}g}'


def table(runs):
    """Return the markdown table of one scenario's runs (``{(engine, controller): row}``)."""
    lines = ['| controller | engine | position RMS (steady) [m] | velocity error RMS '
             '(steady) | peak lateral slip [m/s] | peak commanded torque [N m] | peak applied '
             'torque [N m] | lost |', '|---|---|---|---|---|---|---|---|']
    for c in CONTROLLERS:
        for e in ENGINES:
            r = runs.get((e, c))
            if (e, c) not in runs:
                continue
            if r is None:
                lines.append(f'| {c} | {e} | diverged | | | | | yes |')
                continue
            lines.append(f"| {c} | {e} | {_g(r['pos_err_rms_steady'])} | "
                         f"{_g(r['vel_err_rms_steady'])} | {r['slip_peak']:.3f} | "
                         f"{r['torque_commanded_peak']:.3g} | {r['torque_applied_peak']:.3g} | "
                         f"{'yes' if r['lost'] else 'no'} |")
    return lines


def goals(name, runs):
    """Return ``{goal: (value, met)}`` of the robust adaptive robot on MuJoCo (or {})."""
    ra, ct = runs.get(('mujoco', 'robust_adaptive')), runs.get(('mujoco', 'computed_torque'))
    flat = runs.get(('eq12', 'robust_adaptive'))
    if ra is None:
        return {'never lost': ('diverged', False)}
    out = {'never lost': ('lost' if ra['lost'] else 'kept', not ra['lost']),
           'peak lateral slip <= 0.05 m/s': (f"{ra['slip_peak']:.3f}",
                                             ra['slip_peak'] <= SLIP_GOAL)}
    if ct is not None and ct['vel_err_rms_steady'] > 0.0:
        q = ra['vel_err_rms_steady'] / ct['vel_err_rms_steady']
        out['velocity error <= 0.2 of computed torque\'s'] = (f'{q:.3f}', q <= RATIO_GOAL)
    if flat is not None and flat['pos_err_rms_steady'] > 0.0:
        q = ra['pos_err_rms_steady'] / flat['pos_err_rms_steady']
        out['position error <= 3x eq. 12\'s'] = (f'{q:.2f}', q <= POSITION_GOAL)
    return out


def paths_figure(results, path):
    """Write the paths of every scenario: reference, robust adaptive on both engines."""
    names = list(results)
    cols = 4
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.0 * rows))
    axes = np.atleast_1d(axes).ravel()
    styles = (('eq12', 'envelope', 'tab:green', '-', 'eq. 12'),
              ('mujoco', 'envelope', 'tab:blue', '-', 'MuJoCo'),
              ('mujoco', 'paper', 'tab:red', ':', 'MuJoCo, the paper\'s loop'))
    for ax, name in zip(axes, names):
        ref = None
        for engine, loop, color, ls, label in styles:
            r = results[name].get((engine, loop))
            if r is None:
                continue
            ref = r.ref_pose if ref is None else ref
            ax.plot(r.pose[:, 0], r.pose[:, 1], color=color, linestyle=ls, linewidth=1.1,
                    label=label)
        if ref is not None:
            ax.plot(ref[:, 0], ref[:, 1], color='k', linewidth=0.7, alpha=0.5,
                    label='reference')
            span = np.ptp(ref[:, :2], axis=0).max()
            mid = 0.5 * (ref[:, :2].max(axis=0) + ref[:, :2].min(axis=0))
            half = 0.6 * span + 0.5
            ax.set_xlim(mid[0] - half, mid[0] + half)
            ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_title(name, fontsize=9)
        ax.set_aspect('equal', adjustable='box')
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in axes[len(names):]:
        ax.axis('off')
    axes[0].legend(fontsize=7, loc='lower left')
    fig.suptitle('Robust adaptive robot from the shipped start: the reference (black), eq. 12 '
                 'and MuJoCo with the command envelope, MuJoCo with the paper\'s loop (no '
                 'envelope). x, y [m]', fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    save_png(fig, path)


def main(argv=None):
    """Run the physics comparison; return the exit status."""
    ap = argparse.ArgumentParser(prog='compare_physics',
                                 description='every scenario on MuJoCo beside eq. 12')
    ap.add_argument('--out', default=os.path.join('docs', 'results'), help='output folder')
    ap.add_argument('--config', default=None, help='scenario folder (default: config/)')
    ap.add_argument('--duration', type=float, default=60.0, help='simulated time [s]')
    ap.add_argument('--scenarios', nargs='+', default=None,
                    help='scenario names (default: every shipped one but excitation)')
    args = ap.parse_args(argv)
    folder = args.config or config_dir()
    files = scenario_files(folder)
    names = args.scenarios or [n for n in SCENARIOS if n in files]
    missing = [n for n in names if n not in files]
    if missing:
        ap.error(f"no scenario {', '.join(missing)} in {folder}")
    os.makedirs(args.out, exist_ok=True)
    summary, paths, md_runs = {}, {}, []
    for i, name in enumerate(names):
        log(f'[{i + 1}/{len(names)}] {name}')
        scenario = load_scenario(files[name])
        runs, paths[name] = {}, {}
        for engine in ENGINES:
            for c in CONTROLLERS:
                t0 = time.perf_counter()
                r = run(scenario, engine, c, args.duration)
                runs[(engine, c)] = row(r)
                if c == 'robust_adaptive':
                    paths[name][(engine, 'envelope')] = r
                log(f'  {engine} {c}: {time.perf_counter() - t0:.1f} s')
        paper = scenario.without_envelope()
        for engine in ('mujoco', 'eq12 + traction'):
            for c in ('robust_adaptive', 'computed_torque'):
                r = run(paper, engine, c, args.duration)
                runs[(f'{engine} paper', c)] = row(r)
                if c == 'robust_adaptive' and engine == 'mujoco':
                    paths[name][('mujoco', 'paper')] = r
        summary[name] = {f'{e} {c}': v for (e, c), v in runs.items()}
        md_runs.append((name, runs))
    limits = _unlimited_study(files, args.duration) if 'uncertain' in files else None
    md = _page(args, folder, files, md_runs, limits)
    paths_figure(paths, os.path.join(args.out, 'physics_paths.png'))
    with open(os.path.join(args.out, 'physics.md'), 'w', encoding='utf-8') as f:
        f.write('\n'.join(md))
    with open(os.path.join(args.out, 'physics.json'), 'w', encoding='utf-8') as f:
        json.dump({'scenarios': summary, 'uncertain without torque limit': limits}, f,
                  indent=1, sort_keys=True)
    log(f"wrote {os.path.join(args.out, 'physics.md')}")
    return 0


def _unlimited_study(files, duration):
    """Run the uncertain robot without its torque limit: the paper's loop and the envelope."""
    sc = load_scenario(files['uncertain'])
    sc = sc.with_values('plant_simulator', wheel_torque_limit=0.0).with_values(
        'dynamic_controller', wheel_torque_limit=0.0)
    return {loop: row(run(s, 'mujoco', 'robust_adaptive', duration))
            for loop, s in (('paper', sc.without_envelope()), ('envelope', sc))}


def _skids(r):
    return 'diverged' if r is None else ('skids' if r['slip_peak'] > SKID_M_S else 'grips')


def _skid_line(runs):
    """Return whether MuJoCo and eq. 12 with traction agree on a skid, in both loops."""
    parts = []
    for loop, suffix in (('with the envelope', ''), ("the paper's loop", ' paper')):
        for c in ('robust_adaptive', 'computed_torque'):
            mj, tr = runs.get((f'mujoco{suffix}', c)), runs.get((f'eq12 + traction{suffix}', c))
            if (f'mujoco{suffix}', c) not in runs:
                continue
            agree = _skids(mj) == _skids(tr)
            parts.append(f'{loop}, {c}: MuJoCo {_skids(mj)}, eq. 12 + traction {_skids(tr)}'
                         + ('' if agree else ' (**disagree**)'))
    return (f'Skid (peak lateral slip above {SKID_M_S:g} m/s): ' + '; '.join(parts) + '.')


def _page(args, folder, files, md_runs, limits):
    md = ['# Real physics: every scenario on MuJoCo beside eq. 12', '',
          f'Every shipped scenario from its shipped start, {args.duration:g} s simulated, '
          'control 100 Hz, physics 1 kHz, on two plants: `engine: mujoco` (a MuJoCo rigid body '
          'on two driven cylinder wheels and a frictionless caster, floor contacts with '
          '`floor_friction`: wheels that can skid and scrub; `physics/mjcf.py`) and `engine: '
          'eq12` (the paper\'s reduced model: wheels that never slip), and `eq12 + traction` '
          '(eq. 12 with `traction_limit: true`: a friction circle per tyre, the fast plant that '
          'skids). Written by '
          '`compare_physics` (`make results`). Steady window: the second half of the run. '
          'Torques per wheel; *applied* is what the motors gave (after their limit). *Lost*: '
          f'after {LOST_AFTER_S:g} s the position error is not below its start value (or '
          f'{LOST_FLOOR_M:g} m for a start on the path). The controllers run with the shipped '
          'command envelope (docs/theory.md, "The command envelope"); the last column of '
          'each scenario is the paper\'s own loop on MuJoCo (its `V_max = 10 m/s`, `W_max = 5 '
          'rad/s`, no rate limit: `Scenario.without_envelope()`).', '']
    summary = ['## Goals (robust adaptive on MuJoCo, with the envelope)', '',
               '| scenario | never lost | peak lateral slip <= 0.05 m/s | velocity error <= '
               '0.2 of computed torque\'s | position error <= 3x eq. 12\'s |',
               '|---|---|---|---|---|']
    body = []
    keys = ('never lost', 'peak lateral slip <= 0.05 m/s',
            'velocity error <= 0.2 of computed torque\'s', 'position error <= 3x eq. 12\'s')
    for name, runs in md_runs:
        body += [f'## {name}', '', f'`config/{name}.yaml`: {description(files[name])}', '']
        body += table({k: v for k, v in runs.items() if k[0] in ENGINES}) + ['']
        paper = [(c, runs[('mujoco paper', c)]) for c in ('robust_adaptive', 'computed_torque')]
        body.append(_skid_line(runs))
        body.append('')
        body.append("The paper's loop on MuJoCo: " + '; '.join(
            f'{c}: ' + ('diverged' if r is None else
                        f"position RMS {_g(r['pos_err_rms_steady'])} m, peak lateral slip "
                        f"{r['slip_peak']:.3f} m/s, peak torque {r['torque_commanded_peak']:.3g} "
                        f"N m, rho_hat peak {r['rho_hat_peak']:.3g}" +
                        (', lost' if r['lost'] else '')) for c, r in paper) + '.')
        body.append('')
        if name in UNFOLLOWABLE:
            body += [f'Not counted in the goals: {UNFOLLOWABLE[name]}.', '']
            continue
        g = goals(name, runs)
        cells = [f"{g[k][0]} ({'met' if g[k][1] else '**not met**'})" if k in g else '-'
                 for k in keys]
        summary.append(f'| {name} | ' + ' | '.join(cells) + ' |')
    summary.append('')
    if limits is not None:
        p, e = limits['paper'], limits['envelope']
        summary += ['**Without a torque limit** (the uncertain robot, robust adaptive, MuJoCo): '
                    'the paper\'s loop ' + ('diverges (the simulation blows up)' if p is None
                                            else ('loses the robot' if p['lost'] else 'holds'))
                    + '; with the envelope: ' +
                    ('diverges' if e is None else
                     f"position RMS {_g(e['pos_err_rms_steady'])} m, peak lateral slip "
                     f"{e['slip_peak']:.3f} m/s, peak torque {e['torque_commanded_peak']:.3g} N m"
                     + (', lost' if e['lost'] else ', kept')) + '.', '']
    summary += ['What the position goal measures: MuJoCo\'s soft contacts let a turning wheel '
                'creep sideways (a lateral slip of the order of a mm/s in the steady circles), '
                'and eq. 9 answers a steady lateral velocity `delta` with a steady lateral error '
                'of about `k3 delta / (k2 v_r)` (its linearised lateral mode); a wide wheel\'s '
                'scrub adds a yaw torque the robust term rejects down to its sampled-loop gain. '
                'Neither exists on eq. 12, where the robust adaptive error sits near a '
                'millimetre.', '', '![paths](physics_paths.png)', '']
    return md + summary + body


if __name__ == '__main__':
    sys.exit(main())
