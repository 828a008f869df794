# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Every controller on every scenario, offline: metric tables and comparison figures.

``compare_controllers --out docs/results`` runs
:func:`~mobile_robot_control.core.simulate.simulate` for each controller (``robust_adaptive``
eqs. 17-20, ``computed_torque``, ``oracle``, ``kinematic``) on each scenario file of
``config/`` and writes, into ``--out``:

* ``compare.md``: per scenario, a table of :func:`~mobile_robot_control.core.metrics.
  compute_metrics` (steady-window position and velocity error, IAE, ISE, control effort,
  peak wheel torque) and the ratio of the robust adaptive controller's steady velocity-error
  RMS to computed torque's beside the peak commanded wheel torques (no ratio when both sit
  at the numerical floor); a tuning study on the severe scenario (Gamma, sigma, eps,
  control rate); the control rates 20 Hz to 1 kHz on the uncertain scenario; the reverse
  scenarios driven backwards against the same paths forwards;
* ``compare_<scenario>.png``: position error, velocity error and both wheel torques over
  time, one line per controller;
* ``compare.json``: the metrics.

Progress goes to stderr.
"""

import argparse
import glob
import io
import json
import os
import sys
import textwrap
import time

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.dynamic import CONTROLLERS  # noqa: E402
from ..core.metrics import format_table, metrics_of  # noqa: E402
from ..core.scenario import load_scenario  # noqa: E402
from ..core.simulate import simulate, SimulationDiverged  # noqa: E402
from ..paths import config_dir  # noqa: E402

ORDER = ('paper', 'uncertain', 'severe', 'indoor', 'heavy', 'reverse', 'reverse_lane_change',
         'three_point_turn', 'spiral', 'figure_eight')
RATIO_GOAL = 0.2           # robust adaptive / computed torque, steady velocity-error RMS
RATIO_SCENARIOS = ('uncertain', 'severe', 'indoor', 'heavy', 'reverse')
# Below this steady velocity-error RMS a controller sits at the numerical floor (RK4 at
# 1 kHz, quaternion round trips): a ratio with such a value says nothing.
NUMERICAL_FLOOR = 1e-7
RATES = (20.0, 50.0, 100.0, 500.0, 1000.0)
RATE_SCENARIO = 'uncertain'
RATE_GOAL_HZ = 50.0
REVERSE_SCENARIOS = ('reverse', 'reverse_lane_change', 'three_point_turn')
REVERSE_GOAL = 2.0         # reverse / forward position-error RMS
COLORS = {'robust_adaptive': 'tab:blue', 'computed_torque': 'tab:orange',
          'oracle': 'tab:green', 'kinematic': 'tab:gray'}
STYLES = {'robust_adaptive': '-', 'computed_torque': '-', 'oracle': '--', 'kinematic': ':'}
LABELS = {'robust_adaptive': 'robust adaptive (eqs. 17-20)',
          'computed_torque': 'computed torque (nominal model)',
          'oracle': 'oracle (true m, I, d)',
          'kinematic': 'kinematic (ideal velocity plant)'}
DPI = 80
NOTES = {
    'severe': 'The motors give 20 N m per wheel, and the controllers know it: every command '
              'is shaped to the limit (`saturation: scale`), so the peak commanded torque is '
              'the limit; while saturated the adaptation only leaks (`anti_windup`).',
    'three_point_turn': 'The path ends after about 22 s; the steady window (the second half '
                        'of the run) is mostly the cart at rest. The section "Driving '
                        'backwards" below measures the whole path.',
    'paper': 'The controller knows the plant exactly, so computed torque and the oracle are '
             'the same; the robust term only adds start-up torque (peak, effort).',
}

# Tuning study on the severe scenario: (label, dynamic_controller changes, control rate)
TUNINGS = [
    ("paper's Gamma = 5 I, sigma = 0.1", {'gamma': [5.0] * 4, 'sigma': 0.1}, None),
    ('Gamma = 50 I', {'gamma': [50.0] * 4}, None),
    ('defaults: Gamma = 500 I, sigma = 1e-4, eps = 1e-3', {}, None),
    ('Gamma = 5000 I', {'gamma': [5000.0] * 4}, None),
    ('sigma = 0.1', {'sigma': 0.1}, None),
    ('eps = 0.05', {'eps': 0.05}, None),
    ('control at 1 kHz', {}, 1000.0),
    ('control at 1 kHz, Gamma = 5000 I', {'gamma': [5000.0] * 4}, 1000.0),
]


def spiral_note(scenario, duration):
    """Return what the spiral's steady window measures: the commander's yaw-rate limit."""
    w_max = scenario.values['kinematic_commander']['angular.z.max_velocity']
    t = w_max / scenario.values['reference_cart']['w_r']
    return (f"From t = {t:g} s the spiral's yaw rate `w_r t` exceeds the commander's "
            f'`angular.z.max_velocity` ({w_max:g} rad/s): the commanded `w_c` saturates and '
            'every controller, the ideal velocity plant included, falls behind the cart; the '
            f'steady window (t >= {duration / 2:g} s) measures that saturation, not the '
            f'dynamic controllers. Before {t:g} s the ranking is the one of the circle (see '
            'the figure).')


def scenario_files(folder):
    """Return ``{name: path}`` of the scenario files in ``folder``, the paper's first."""
    paths = {os.path.splitext(os.path.basename(p))[0]: p
             for p in glob.glob(os.path.join(folder, '*.yaml'))}
    names = [n for n in ORDER if n in paths] + sorted(n for n in paths if n not in ORDER)
    return {n: paths[n] for n in names}


def description(path):
    """
    Return the first paragraph of a scenario file's leading comment (what it is), one line.

    The paragraph ends at an empty comment line (``#``); what follows (how the file is laid
    out) is the same in every shipped file.
    """
    lines = []
    with open(path, encoding='utf-8') as f:
        for line in f:
            text = line.lstrip('#').strip()
            if not line.startswith('#') or not text:
                break
            lines.append(text)
    return ' '.join(lines)


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def run_scenario(scenario, controllers, duration, label=''):
    """Simulate each controller; return ``{controller: Result or None (diverged)}``."""
    out = {}
    for c in controllers:
        t0 = time.perf_counter()
        try:
            out[c] = simulate(scenario, duration, controller=c)
            log(f'  {label}{c}: {time.perf_counter() - t0:.1f} s')
        except SimulationDiverged as e:
            out[c] = None
            log(f'  {label}{c}: {e}')
    return out


def ratio(metrics):
    """
    Return robust adaptive / computed torque steady velocity-error RMS (or None).

    None too when one of them is at the :data:`NUMERICAL_FLOOR` (see :func:`ratio_text`): a
    ratio with a number at the floor measures the floor, not the controllers.
    """
    ra, ct = metrics.get('robust_adaptive'), metrics.get('computed_torque')
    if not ra or not ct or not ct['vel_err_rms_steady']:
        return None
    if min(ra['vel_err_rms_steady'], ct['vel_err_rms_steady']) < NUMERICAL_FLOOR:
        return None
    return ra['vel_err_rms_steady'] / ct['vel_err_rms_steady']


def ratio_text(metrics, limit):
    """Return the ratio line of a scenario, with the peak commanded wheel torques."""
    ra, ct = metrics.get('robust_adaptive'), metrics.get('computed_torque')
    if not ra or not ct:
        return None
    peaks = (f"peak commanded wheel torque {ra['torque_peak']:.3g} N m (robust adaptive), "
             f"{ct['torque_peak']:.3g} N m (computed torque)"
             + (f'; motor limit {limit:g} N m' if limit else ''))
    q = ratio(metrics)
    if q is None:
        low = [n for n, m in (('robust adaptive', ra), ('computed torque', ct))
               if m['vel_err_rms_steady'] < NUMERICAL_FLOOR]
        return (f"Steady velocity-error RMS: robust adaptive {ra['vel_err_rms_steady']:.2g}, "
                f"computed torque {ct['vel_err_rms_steady']:.2g}: {' and '.join(low)} at the "
                f'numerical floor (below {NUMERICAL_FLOOR:g}: RK4 and rounding), so no ratio is '
                f'given; {peaks}.')
    return (f'Steady velocity-error RMS, robust adaptive / computed torque: **{q:.3f}** '
            f'({peaks}).')


def figure(name, desc, results, path, torque_limit=0.0, steady_from=None):
    """Write the comparison figure of one scenario (errors and wheel torques over time)."""
    fig, axes = plt.subplots(4, 1, figsize=(8.5, 10.5), sharex=True)
    ax_p, ax_v, ax_r, ax_l = axes
    for c, r in results.items():
        if r is None:
            continue
        style = dict(color=COLORS.get(c), linestyle=STYLES.get(c, '-'), linewidth=1.2,
                     label=LABELS.get(c, c))
        ep = np.hypot(r.ref_pose[:, 0] - r.pose[:, 0], r.ref_pose[:, 1] - r.pose[:, 1])
        ev = np.hypot(r.v_c[:, 0] - r.twist[:, 0], r.v_c[:, 1] - r.twist[:, 1])
        ax_p.semilogy(r.t, np.maximum(ep, 1e-7), **style)
        ax_v.semilogy(r.t, np.maximum(ev, 1e-9), **style)
        if c != 'kinematic':
            ax_r.plot(r.t, r.wheel_torque[:, 0], **style)
            ax_l.plot(r.t, r.wheel_torque[:, 1], **style)
    ax_p.set_ylabel('position error [m]\n(log scale)')
    ax_p.set_title('position error  ||(x_r, y_r) - (x, y)||  of base_link')
    ax_v.set_ylabel('velocity error\n||v_c - v|| (log scale)')
    ax_v.set_title('velocity error  ||v_c - v||  (m/s and rad/s, as the paper\'s e)')
    for ax, wheel in ((ax_r, 'right'), (ax_l, 'left')):
        ax.set_ylabel(f'{wheel} wheel torque\n[N m]')
        ax.set_title(f'{wheel} wheel torque commanded by the controller '
                     '(kinematic: none)')
        if torque_limit:
            for s in (-1, 1):
                ax.axhline(s * torque_limit, color='tab:red', linestyle='-.', linewidth=1.0,
                           label=f'plant saturation +-{torque_limit:g} N m' if s > 0 else None)
        # the start-up transient can be 10x the steady torques: zoom on t >= 2 s
        lo, hi = _torque_range(results, 0 if wheel == 'right' else 1, torque_limit)
        ax.set_ylim(lo, hi)
    ax_l.set_xlabel('time t [s]')
    for ax in axes:
        ax.grid(True, which='both', alpha=0.3)
        if steady_from is not None:
            ax.axvline(steady_from, color='k', linewidth=0.8, alpha=0.4)
    ax_p.legend(loc='upper right', fontsize=8, ncol=2)
    ax_r.legend(loc='upper right', fontsize=8, ncol=2)
    title = textwrap.fill(f'{name}.yaml: {desc}', 120)
    fig.suptitle(f'{title}\n(vertical line: start of the steady window; '
                 'torque axes zoomed past the start-up transient)', fontsize=9.5)
    fig.tight_layout(rect=(0, 0, 1, 0.97 - 0.012 * title.count('\n')))
    save_png(fig, path)


def save_png(fig, path):
    """Save ``fig`` as a palette PNG (line plots need few colours: ~3x smaller files)."""
    buf = io.BytesIO()
    fig.savefig(buf, dpi=DPI, format='png')
    plt.close(fig)
    buf.seek(0)
    try:
        from PIL import Image
    except ImportError:  # pillow comes with matplotlib; keep the plain PNG otherwise
        with open(path, 'wb') as f:
            f.write(buf.getvalue())
        return
    with Image.open(buf) as img:
        img.convert('RGB').quantize(colors=96).save(path, optimize=True)


def _torque_range(results, j, limit):
    vals = [np.abs(r.wheel_torque[r.t >= 2.0, j]) for c, r in results.items()
            if r is not None and c != 'kinematic' and np.any(r.t >= 2.0)]
    top = max([float(np.max(v)) for v in vals if v.size] + [1e-3])
    top = max(top, 1.15 * limit) * 1.15
    return -top, top


def _fmt(x):
    return '-' if x is None else f'{x:.3g}'


def tuning_study(path, duration):
    """Run the robust adaptive controller on ``path`` with each of :data:`TUNINGS`."""
    base = load_scenario(path)
    ct = metrics_of(simulate(base, duration, controller='computed_torque'))
    rows = []
    for label, changes, rate in TUNINGS:
        sc = base.with_values('dynamic_controller', **changes) if changes else base
        if rate is not None:
            for node in sc.values:
                sc = sc.with_values(node, control_rate_hz=rate)
        t0 = time.perf_counter()
        try:
            r = simulate(sc, duration, controller='robust_adaptive')
        except SimulationDiverged as e:
            rows.append((label, None, None, None, None, None, f' ({e})'))
            continue
        m = metrics_of(r)
        log(f'  tuning: {label}: {time.perf_counter() - t0:.1f} s')
        win = r.t >= m['steady_from_s']
        rows.append((label, m['vel_err_rms_steady'], m['vel_err_rms_steady']
                     / ct['vel_err_rms_steady'], m['pos_err_rms_steady'], m['rho_hat_final'],
                     float(np.mean(r.eps_eff[win])), ''))
    return ct, rows


def _at_rate(scenario, rate):
    for node in scenario.values:
        scenario = scenario.with_values(node, control_rate_hz=rate)
    return scenario


def rate_study(path, duration):
    """
    Run computed torque and robust adaptive at each of :data:`RATES` on one scenario.

    Return rows ``(rate, ra_err, ct_err, ratio, ra_peak, ct_peak)``.
    """
    base = load_scenario(path)
    rows = []
    for rate in RATES:
        sc = _at_rate(base, rate)
        t0 = time.perf_counter()
        m = {c: metrics_of(simulate(sc, duration, controller=c))
             for c in ('robust_adaptive', 'computed_torque')}
        log(f'  {rate:g} Hz: {time.perf_counter() - t0:.1f} s')
        ra, ct = m['robust_adaptive'], m['computed_torque']
        rows.append((rate, ra['vel_err_rms_steady'], ct['vel_err_rms_steady'], ratio(m),
                     ra['torque_peak'], ct['torque_peak']))
    return rows


def rate_section(rows):
    """Return the markdown lines of the control-rate study."""
    md = [f'## Control rate ({RATE_SCENARIO} scenario)', '',
          f'`{RATE_SCENARIO}.yaml` with `control_rate_hz` of every node changed (physics RK4 '
          'stays at 1 kHz; at 1 kHz one physics step per period). The sampled-loop boundary '
          'layer `eps_eff >= dt rho_hat / min(Mbar_o)` caps the robust gain at '
          '`min(Mbar_o) / dt`: lower rates leave the robust term less room, and the '
          'per-channel weighting `W` gives the heavy (force) channel its share of it.', '',
          '| control rate [Hz] | robust adaptive | computed torque | ratio | '
          'peak wheel torque, robust adaptive [N m] | peak, computed torque [N m] |',
          '|---|---|---|---|---|---|']
    for rate, ra, ct, q, p_ra, p_ct in rows:
        md.append(f'| {rate:g} | {ra:.3g} | {ct:.3g} | {_fmt(q)} | {p_ra:.3g} | {p_ct:.3g} |')
    return md + ['', 'Velocity-error RMS over the steady window; ratio: robust adaptive / '
                 'computed torque (goal <= 0.2 at 50 Hz).', '']


def reverse_study(files, controller='robust_adaptive'):
    """
    Drive each reverse scenario backwards and the same path forwards, with both laws.

    Return rows ``(name, backwards, forwards, printed_backwards)`` of position-error RMS
    [m]: over the steady window, or over the whole run for a waypoint path (it ends).
    """
    rows = []
    for name, path in files.items():
        sc = load_scenario(path)
        ref = sc.values['reference_cart']
        if ref['shape'] == 'waypoints':
            forward = sc.with_values('reference_cart', segment_directions=[1.0])
            duration, steady = 30.0, 0.0
        else:
            forward = sc.with_values('reference_cart', v_r=abs(ref['v_r']))
            duration, steady = 60.0, None
        printed = sc.with_values('kinematic_commander', kinematic_law='printed')
        vals = []
        for s in (sc, forward, printed):
            try:
                r = simulate(s, duration, controller=controller)
                vals.append(metrics_of(r, steady)['pos_err_rms_steady'])
            except SimulationDiverged:
                vals.append(float('inf'))
        log(f'  {name}: {vals}')
        rows.append((name, *vals))
    return rows


def reverse_section(rows):
    """Return the markdown lines of the reverse-driving study."""
    md = ['## Driving backwards', '',
          'Robust adaptive controller; position-error RMS [m] of the path driven backwards, '
          'of the same path driven forwards (`v_r > 0`; the three-point turn with every '
          'segment forwards, turning round in place instead), and backwards with the printed '
          'eq. 9 (`kinematic_law: printed`, `k3 v_r sin e3`, whose lateral damping changes '
          'sign with `v_r`). Goal: backwards within 2x forwards.', '',
          '| scenario | backwards (reversible law) | forwards | backwards / forwards | '
          'backwards, printed eq. 9 |', '|---|---|---|---|---|']
    for name, back, ahead, printed in rows:
        q = back / ahead if ahead else float('inf')
        verdict = 'met' if q <= REVERSE_GOAL else 'MISSED'
        md.append(f'| `{name}` | {back:.3g} | {ahead:.3g} | {q:.2f} ({verdict}) | '
                  f'{printed:.3g} |')
    return md + ['']


def main(argv=None):
    """Run the comparison; return the exit status."""
    ap = argparse.ArgumentParser(prog='compare_controllers',
                                 description='every controller on every scenario, offline')
    ap.add_argument('--out', default=os.path.join('docs', 'results'), help='output folder')
    ap.add_argument('--config', default=None, help='scenario folder (default: config/)')
    ap.add_argument('--duration', type=float, default=60.0, help='simulated time [s]')
    ap.add_argument('--scenarios', nargs='+', default=None,
                    help='scenario names (file names without .yaml; default: all)')
    ap.add_argument('--controllers', nargs='+', default=list(CONTROLLERS),
                    choices=CONTROLLERS)
    ap.add_argument('--no-tuning', action='store_true', help='skip the tuning study')
    ap.add_argument('--no-rates', action='store_true', help='skip the control-rate study')
    ap.add_argument('--no-reverse', action='store_true', help='skip the reverse-driving study')
    args = ap.parse_args(argv)
    files = scenario_files(args.config or config_dir())
    if args.scenarios:
        missing = [s for s in args.scenarios if s not in files]
        if missing:
            ap.error(f"no scenario {', '.join(missing)} in {args.config or config_dir()}")
        files = {s: files[s] for s in args.scenarios}
    os.makedirs(args.out, exist_ok=True)
    md = ['# Controller comparison', '',
          f'Every controller on every scenario of `config/`, offline '
          f'(`core.simulate.simulate`), {args.duration:g} s simulated, control 100 Hz, '
          f'physics RK4 1 kHz. Steady window: the second half of the run '
          f'(t >= {args.duration / 2:g} s). Written by `compare_controllers'
          + (f' --duration {args.duration:g}' if args.duration != 60.0 else '')
          + '` (`make results`).', '',
          '- position error: `||(x_r, y_r) - (x, y)||` of `base_link` [m];',
          '- velocity error: `||v_c - v||`, the paper\'s `e` (m/s and rad/s mixed);',
          '- IAE, ISE: integrals of the position error and its square over the whole run;',
          '- control effort: integral of `tau_right^2 + tau_left^2`; torques are the '
          'wheel torques *commanded* by the controller (before a plant\'s saturation);',
          '- `kinematic` drives an ideal velocity plant (the "perfect velocity tracking" '
          'assumption): it has no torque, and its errors are the kinematic law\'s alone.', '']
    summary = {}
    ratio_lines = []
    for i, (name, path) in enumerate(files.items()):
        log(f'[{i + 1}/{len(files)}] {name}')
        scenario = load_scenario(path)
        results = run_scenario(scenario, args.controllers, args.duration, f'{name}: ')
        metrics = {c: metrics_of(r) for c, r in results.items() if r is not None}
        for m in metrics.values():
            m['rho_hat_final'] = m.get('rho_hat_final', 0.0) + 0.0   # no "-0"
        summary[name] = metrics
        desc = description(path)
        png = f'compare_{name}.png'
        limit = scenario.values['plant_simulator']['wheel_torque_limit']
        figure(name, desc, results, os.path.join(args.out, png), limit, args.duration / 2)
        md += [f'## {name}', '', f'`config/{name}.yaml`: {desc}', '',
               format_table(metrics), '']
        diverged = [c for c, r in results.items() if r is None]
        if diverged:
            md += [f"Diverged: {', '.join(diverged)}.", '']
        q = ratio(metrics)
        line = ratio_text(metrics, limit)
        if line is not None:
            if q is not None and name in RATIO_SCENARIOS:
                line += ' Goal <= 0.2: **met**.' if q <= RATIO_GOAL else \
                    ' Goal <= 0.2: **not met**.'
                ratio_lines.append((name, q, metrics['robust_adaptive']['torque_peak']))
            md += [line, '']
        if name in NOTES:
            md += [NOTES[name], '']
        if name == 'spiral':
            md += [spiral_note(scenario, args.duration), '']
        md += [f'![{name}: errors and torques over time]({png})', '']
    if not args.no_tuning and 'severe' in files:
        log('tuning study on severe')
        ct, rows = tuning_study(files['severe'], args.duration)
        sev = load_scenario(files['severe'])
        nominal = sev.controller().nominal
        dt = 1.0 / sev.control_rate_hz
        cap_v, cap_w = (x / dt for x in nominal.mbar_diag)
        md += ['## Tuning of the robust adaptive controller (severe scenario)', '',
               'Steady velocity-error RMS against computed torque with the nominal model '
               f"({ct['vel_err_rms_steady']:.3g}) on `severe.yaml`, one change at a time "
               'from the defaults:', '',
               '| setting | velocity error RMS (steady) | ratio to computed torque | '
               'position error RMS (steady) [m] | rho_hat (end) | eps_eff (steady mean) |',
               '|---|---|---|---|---|---|']
        for label, ve, q, pe, rho, eps, note in rows:
            md.append(f'| {label} | {_fmt(ve)} | {_fmt(q)} | {_fmt(pe)} | {_fmt(rho)} | '
                      f'{_fmt(eps)}{note} |')
        md += ['',
               'What the numbers say. (1) `rho_hat` must exceed the unmodelled force '
               '(the step, the friction, the extra mass\'s share): outside the boundary '
               'layer the robust term is bounded by `rho_hat`. With `sigma = 0.1` (the '
               'paper\'s value) the leakage `sigma mu_hat` holds `rho_hat` down and the '
               'controller is little more than computed torque. (2) Once `rho_hat` is large '
               'enough, `e` sits inside the boundary layer, where the term is the linear gain '
               '`rho_hat W / eps_eff`. The sampled-loop safeguard sets `eps_eff = dt rho_hat '
               '/ min(Mbar_o)` (column; far above `eps`), so that gain is capped at '
               f'`Mbar_o,ii / dt` per channel ({cap_v:.0f} N s/m and {cap_w:.0f} N m s here) '
               'whatever `Gamma` or `eps`: the residual error is about (unmodelled force) / '
               '(K4 + cap), which is why `Gamma` and `eps` change little. (3) The control rate '
               'lifts the cap (10x at 1 kHz). Removing the safeguard instead destabilises the '
               'sampled loop (docs/theory.md, `test_core_dynamic`).',
               '']
    if RATE_SCENARIO in files and not args.no_rates:
        log(f'control rates on {RATE_SCENARIO}')
        rows = rate_study(files[RATE_SCENARIO], args.duration)
        md += rate_section(rows)
        ratio_lines += [(f'{RATE_SCENARIO} at {rate:g} Hz', q, peak)
                        for rate, _, _, q, peak, _ in rows if rate == RATE_GOAL_HZ]
    reverse = [n for n in REVERSE_SCENARIOS if n in files]
    if reverse and not args.no_reverse:
        log('driving backwards')
        md += reverse_section(reverse_study({n: files[n] for n in reverse}))
    if ratio_lines:
        md += ['## Headline', '']
        for name, q, peak in ratio_lines:
            md.append(f'- `{name}`: robust adaptive / computed torque steady velocity-error '
                      f"RMS = {q:.3f} ({'meets' if q <= RATIO_GOAL else 'misses'} the "
                      f'<= 1/5 goal), peak commanded wheel torque {peak:.3g} N m.')
        md.append('')
    with open(os.path.join(args.out, 'compare.md'), 'w', encoding='utf-8') as f:
        f.write('\n'.join(md))
    with open(os.path.join(args.out, 'compare.json'), 'w', encoding='utf-8') as f:
        json.dump(summary, f, indent=1, sort_keys=True)
    log(f"wrote {os.path.join(args.out, 'compare.md')}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
