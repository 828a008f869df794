# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``tune``: robust gains of the controller, chosen over a sampled set of plants.

Usage::

    tune [--scenario FILE] [--ranges FILE] [--gains k4 gamma sigma eps [k1 k2 k3]]
         [--trials 40] [--plants 128] [--duration 20] [--seed 1]
         [--holdout 500] [--holdout-seed 1001] [--quantile 95]
         [--metric vel_err_rms_steady] [--max-saturated 0.05] [--torque-limit NM]
         [--engine eq12|mujoco] [--out tuned.yaml] [--report DIR]
         [--workers N | --no-dask | --scheduler ADDR]

The objective, minimised by Optuna's TPE sampler (seeded: the same seed gives the same
trials and the same result), is

    J(gains) = Q_q(metric) * (1 + 10 * max(0, max(saturated fraction) - max_saturated))

over ``--plants`` plants drawn from the ranges with ``--seed`` (:func:`.montecarlo.draw_plants`:
the Monte Carlo's ranges scaled to the scenario's nominal model, or a ``--ranges`` file),
each simulated for ``--duration`` seconds by the batch simulator with the scenario's
reference, nominal model and motor limit. ``Q_q`` is the ``q``-th percentile over the plants
(default 95), ``metric`` the steady-window velocity-error RMS of paper eq. 17's ``e``
(``vel_err_rms_steady``; or ``pos_err_rms_steady``); a plant that diverges counts as an error
of 1e3. The saturated fraction is the share of the steady window's control instants at which
the controller asked more of a wheel than the motors' limit; its largest value over the
plants is penalised, so that no plant's tuned loop lives on the limit once the start-up
transient is over. The penalty is always on: the limit is ``--torque-limit`` when given, else
the controller's ``wheel_torque_limit`` (it shapes every command to it: the applied torque
never exceeds it), else the plant's (the motors clip what they are asked); a scenario with
neither is refused in one line.

Search space (log-uniform): ``K4 = diag(k_v, k_w)`` with ``k_j dt / Mbar_o[j]`` in
[0.005, 1.5] (the share of a velocity error that one control period removes, eq. 17),
``Gamma = g I`` with ``g`` in [1, 1e5] (eq. 20), ``sigma`` in [1e-6, 1], ``eps`` in
[1e-5, 1] m/s; with ``--gains ... k1 k2 k3`` the kinematic gains of eq. 9 in [1/10, 5] times
the scenario's. The scenario's own gains are the first trial. Each trial's values are rounded
to 4 significant digits before they are simulated, so that the file holds what was evaluated.

The result is checked on a held-out set (``--holdout`` plants drawn with ``--holdout-seed``),
the scenario's gains against the tuned ones, on the physics of ``--engine``: eq12 (the
scenario's engine by default: eq12 for every shipped one) or mujoco (each held-out plant the
MuJoCo robot of its parameters, with floor contacts: what the tuned gains do on a robot that
is not eq. 12; the trials run on eq. 12, whose batch is the fast one); median, 95th
percentile and worst case of the metric, the applied and the demanded torque peaks, the
saturated fraction. ``--out`` gets the
gains as a ROS parameter file (``/**: ros__parameters:``, to give after the scenario:
``--params-file scenario.yaml --params-file tuned.yaml``); ``--report DIR`` writes
``tuning.md``, ``tuning.png`` (the optimiser's history, the held-out distributions) and
``tuning.json``. Plants run in batches as in ``montecarlo`` (a local Dask cluster by
default). A bad file or option is one line on stderr and exit code 2.
"""

import argparse
import io
import json
import math
import os
import sys
import time

import numpy as np

from .distributed import ClusterError, ClusterLost, log
from .files import UsageError, write_text
from .montecarlo import add_cluster_options, add_engine_option, draw_plants, load_ranges, \
    on_engine, RangesError, runner_of, scaled_ranges
from ..core.errors import ParameterError
from ..core.scenario import load_scenario, ScenarioError
from ..paths import config_dir

EXIT_LOST = 1
EXIT_USAGE = 2
GAINS = ('k4', 'gamma', 'sigma', 'eps', 'k1', 'k2', 'k3')
DEFAULT_GAINS = ('k4', 'gamma', 'sigma', 'eps')
METRICS = {'vel_err_rms_steady': 'steady velocity-error RMS [-]',
           'pos_err_rms_steady': 'steady position-error RMS [m]'}
DIVERGED_ERROR = 1e3
SATURATION_WEIGHT = 10.0
K4_SHARE = (0.005, 1.5)
FIXED_BOUNDS = {'gamma': (1.0, 1e5), 'sigma': (1e-6, 1.0), 'eps': (1e-5, 1.0)}
KINEMATIC_SCALE = (0.1, 5.0)
DIGITS = 4


def _round(x, digits=DIGITS):
    """Return ``x`` rounded to ``digits`` significant digits (a float)."""
    if x == 0.0 or not math.isfinite(x):
        return float(x)
    return float(f'{x:.{digits - 1}e}')


def search_space(scenario, gains):
    """Return ``{optuna name: (low, high)}`` of the gains asked for (module docstring)."""
    dt = 1.0 / scenario.control_rate_hz
    mbar = scenario.controller().nominal.mbar_diag
    space = {}
    for g in gains:
        if g == 'k4':
            for name, m in zip(('k4_v', 'k4_w'), mbar):
                space[name] = (K4_SHARE[0] * m / dt, K4_SHARE[1] * m / dt)
        elif g in FIXED_BOUNDS:
            space[g] = FIXED_BOUNDS[g]
        else:
            base = scenario.values['kinematic_commander'][g]
            if base <= 0.0:
                raise UsageError(f'cannot tune {g}: the scenario has {g} = {base}')
            space[g] = (base * KINEMATIC_SCALE[0], base * KINEMATIC_SCALE[1])
    return space


def shipped_params(scenario, space):
    """Return the scenario's own gains in the search space's names (clipped to it)."""
    c, k = scenario.values['dynamic_controller'], scenario.values['kinematic_commander']
    raw = {'k4_v': c['k4'][0], 'k4_w': c['k4'][1], 'gamma': max(c['gamma']),
           'sigma': c['sigma'], 'eps': c['eps'], 'k1': k['k1'], 'k2': k['k2'], 'k3': k['k3']}
    return {name: min(max(raw[name], lo), hi) for name, (lo, hi) in space.items()}


def gain_values(params):
    """Return ``{node: {parameter: value}}`` of a trial's parameters (rounded)."""
    p = {k: _round(v) for k, v in params.items()}
    ctrl, kin = {}, {}
    if 'k4_v' in p:
        ctrl['k4'] = [p['k4_v'], p['k4_w']]
    if 'gamma' in p:
        ctrl['gamma'] = [p['gamma']] * 4
    for name in ('sigma', 'eps'):
        if name in p:
            ctrl[name] = p[name]
    for name in ('k1', 'k2', 'k3'):
        if name in p:
            kin[name] = p[name]
    return {'dynamic_controller': ctrl, 'kinematic_commander': kin}


def with_gains(scenario, values):
    """Return ``scenario`` with the gains of :func:`gain_values` (checked by the specs)."""
    for node, changes in values.items():
        if changes:
            scenario = scenario.with_values(node, **changes)
    return scenario


def motor_limit(scenario, given=None):
    """
    Return ``{'value', 'source'}`` of the motors' torque limit per wheel (module docstring).

    Raises :class:`UsageError` when neither ``given``, the controller nor the plant has one.
    """
    if given is not None:
        return {'value': float(given), 'source': '--torque-limit'}
    for node in ('dynamic_controller', 'plant_simulator'):
        value = scenario.values[node]['wheel_torque_limit']
        if value > 0.0:
            return {'value': float(value), 'source': node}
    raise UsageError('no motor torque limit: neither the dynamic_controller nor the '
                     'plant_simulator sets wheel_torque_limit; give --torque-limit NM (the '
                     'saturation penalty needs the motors\' limit)')


def evaluate(runner, scenario, plants, duration, metric, quantile, label, limit=None):
    """
    Return the per-plant arrays and the percentiles of one gain set on ``plants``.

    ``limit``: :func:`motor_limit`'s, which a controller without a limit is measured against.
    """
    res = runner.simulate(scenario, duration, plants, label=label,
                          motor_limit=None if limit is None else limit['value'])
    m = res.metrics
    err = np.where(np.isfinite(m[metric]), m[metric], DIVERGED_ERROR)
    sat = np.where(np.isfinite(m['saturated_fraction_steady']),
                   m['saturated_fraction_steady'], 1.0)
    whole = np.where(np.isfinite(m['saturated_fraction']), m['saturated_fraction'], 1.0)
    return {'error': err, 'saturated': sat, 'saturated_run': whole,
            'torque_peak': np.nan_to_num(m['torque_peak'], nan=np.inf),
            'demand_peak': np.nan_to_num(m['torque_demand_peak'], nan=np.inf),
            'diverged': int(res.diverged.sum()),
            'q_error': float(np.percentile(err, quantile)),
            'max_saturated': float(np.max(sat))}


def objective_value(ev, max_saturated):
    """Return ``J`` of the module docstring from :func:`evaluate`'s result."""
    excess = max(0.0, ev['max_saturated'] - max_saturated)
    return ev['q_error'] * (1.0 + SATURATION_WEIGHT * excess)


def summary(ev, quantile):
    """Return the held-out statistics of one gain set."""
    e = ev['error']
    return {'median': float(np.median(e)), f'p{quantile:g}': float(np.percentile(e, quantile)),
            'p95': float(np.percentile(e, 95)), 'worst': float(np.max(e)),
            'torque_peak': float(np.max(ev['torque_peak'])),
            'demand_peak': float(np.max(ev['demand_peak'])),
            'saturated_p95': float(np.percentile(ev['saturated'], 95)),
            'saturated_max': float(np.max(ev['saturated'])),
            'saturated_run_p95': float(np.percentile(ev['saturated_run'], 95)),
            'diverged': ev['diverged']}


def optimise(runner, scenario, plants, args, space):
    """Run the Optuna study; return ``(best params, history list)``."""
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=args.seed,
                                         n_startup_trials=max(1, min(10, args.trials // 3)),
                                         multivariate=True)
    study = optuna.create_study(direction='minimize', sampler=sampler)
    study.enqueue_trial(shipped_params(scenario, space))
    history = []

    def objective(trial):
        params = {name: trial.suggest_float(name, lo, hi, log=True)
                  for name, (lo, hi) in space.items()}
        values = gain_values(params)
        t0 = time.perf_counter()
        ev = evaluate(runner, with_gains(scenario, values), plants, args.duration,
                      args.metric, args.quantile, f'trial {trial.number}', args.limit)
        j = objective_value(ev, args.max_saturated)
        history.append({'trial': trial.number, 'objective': j, 'q_error': ev['q_error'],
                        'max_saturated': ev['max_saturated'], 'diverged': ev['diverged'],
                        'values': values})
        best = min(h['objective'] for h in history)
        log(f'trial {trial.number + 1}/{args.trials}: J = {j:.5g} (Q{args.quantile:g} error '
            f"{ev['q_error']:.4g}, most saturated {ev['max_saturated']:.3f}), best {best:.5g}, "
            f'{time.perf_counter() - t0:.1f} s')
        return j

    # optuna's own warnings (experimental multivariate TPE) go nowhere: the run is logged
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', optuna.exceptions.ExperimentalWarning)
        study.optimize(objective, n_trials=args.trials)
    best = min(history, key=lambda h: (h['objective'], h['trial']))
    return best, history


def parameter_file(values, header):
    """
    Return the tuned gains as a ROS parameter file (``/**: ros__parameters:``).

    Through the package's one writer (:func:`~..core.param_file.sections_text`); which node
    each gain is for is in the header.
    """
    from ..core.param_file import sections_text
    gains = {name: value for node in ('dynamic_controller', 'kinematic_commander')
             for name, value in values[node].items()}
    owners = [f'{node}: {", ".join(values[node])}'
              for node in ('dynamic_controller', 'kinematic_commander') if values[node]]
    return sections_text({'/**': gains}, list(header) + owners)


def figure(history, held, args, path):
    """Write the optimiser's history and the held-out distributions as a PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    from .compare import save_png
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 4.6))
    ax = axes[0]
    n = [h['trial'] + 1 for h in history]
    j = np.array([h['objective'] for h in history])
    ax.semilogy(n, j, 'o', color='tab:blue', ms=4, alpha=0.7, label='trial')
    ax.semilogy(n, np.minimum.accumulate(j), '-', color='tab:red', drawstyle='steps-post',
                label='best so far')
    ax.axhline(j[0], color='grey', linestyle='--', label='scenario gains (trial 1)')
    ax.set_xlabel('trial')
    ax.set_ylabel(f'objective J (Q{args.quantile:g} of the {args.metric})')
    ax.set_title(f'TPE (seed {args.seed}), {args.plants} training plants, '
                 f'{args.duration:g} s each', fontsize=10)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8)
    ax = axes[1]
    for name, color in (('scenario', 'grey'), ('tuned', 'tab:red')):
        e = np.sort(held[name]['error'])
        ax.semilogx(e, np.arange(1, e.size + 1) / e.size, color=color,
                    label=f'{name} gains: p95 {np.percentile(e, 95):.3g}, worst {e[-1]:.3g}')
    ax.axhline(0.95, color='k', linewidth=0.6, linestyle=':')
    ax.set_xlabel(METRICS[args.metric])
    ax.set_ylabel('fraction of held-out plants')
    ax.set_title(f'held-out set: {args.holdout} plants (seed {args.holdout_seed})',
                 fontsize=10)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend(fontsize=8, loc='lower right')
    fig.tight_layout()
    save_png(fig, path)


def report(args, path, history, best, held, runner, limit):
    """Return the markdown report."""
    q = args.quantile
    s0, s1 = held['scenario']['summary'], held['tuned']['summary']
    lines = [
        '# Robust tuning over sampled plants', '',
        f'Written by `tune --scenario {os.path.relpath(path)} --trials {args.trials} '
        f'--plants {args.plants} --duration {args.duration:g} --seed {args.seed} '
        f'--holdout {args.holdout} --holdout-seed {args.holdout_seed} --quantile {q:g} '
        f"--gains {' '.join(args.gains)} --max-saturated {args.max_saturated:g}"
        + (f' --ranges {args.ranges}' if args.ranges else '')
        + (f' --engine {args.engine}' if args.engine != 'eq12' else '') + '`'
        f' (on {runner.describe()}; `make results`).', '',
        f'Objective: `J = Q{q:g}({args.metric}) * (1 + {SATURATION_WEIGHT:g} * '
        f'max(0, max(saturated fraction) - {args.max_saturated:g}))` over {args.plants} '
        f'plants drawn with seed {args.seed}, {args.duration:g} s each (steady window: the '
        'second half), minimised by Optuna\'s TPE sampler with that seed; the scenario\'s '
        'gains are trial 1. The motor limit '
        f"({limit['value']:g} N m per wheel: the {limit['source']}'s) "
        + ('holds by construction: the controller shapes every command to it'
           if limit['source'] == 'dynamic_controller' else
           'is the motors\': the plant clips what it is asked beyond it') +
        '; the saturated fraction is the share of control instants at which the controller '
        'asked more (in the steady window for J, its largest value over the plants; the '
        'start-up transient, from an initial pose off the reference, saturates with any '
        'gains). The trials run on eq. 12; the result, checked on a held-out set of '
        f'{args.holdout} plants drawn with seed {args.holdout_seed}, on '
        + ('eq. 12:' if args.engine == 'eq12' else
           'MuJoCo (each plant the MuJoCo robot of its parameters, with floor contacts):'), '',
        f'| gains | median | p{q:g} | worst | applied torque peak [N m] | demanded peak / '
        'limit | saturated, steady: p95 / worst | saturated, whole run: p95 | diverged |',
        '|---|---|---|---|---|---|---|---|---|']
    for name, s in (('scenario', s0), ('tuned', s1)):
        lines.append(f"| {name} | {s['median']:.4g} | {s[f'p{q:g}']:.4g} | {s['worst']:.4g} | "
                     f"{s['torque_peak']:.4g} | {s['demand_peak']:.3g} | "
                     f"{s['saturated_p95']:.3f} / {s['saturated_max']:.3f} | "
                     f"{s['saturated_run_p95']:.3f} | {s['diverged']} |")
    lines += ['', f'Metric: {METRICS[args.metric]}. Ratio tuned / scenario on the held-out '
              f"set: median {s1['median'] / s0['median']:.3f}, p{q:g} "
              f"{s1[f'p{q:g}'] / s0[f'p{q:g}']:.3f}, worst {s1['worst'] / s0['worst']:.3f}.",
              '', f"The best trial ({best['trial'] + 1} of {args.trials}, J = "
              f"{best['objective']:.5g} against {history[0]['objective']:.5g} for the "
              'scenario\'s gains on the training plants):', '', '| parameter | scenario | tuned |',
              '|---|---|---|']
    for node, vals in best['values'].items():
        for name, v in vals.items():
            lines.append(f"| `{name}` | {held['scenario']['gains'][node][name]} | {v} |")
    lines += ['', f'The parameter file: `{args.out}` (give it after the scenario: '
              f'`--params-file {os.path.relpath(path)} --params-file {args.out}`).', '',
              '![Optimiser history and held-out distributions](tuning.png)', '']
    return '\n'.join(lines)


def _parser():
    ap = argparse.ArgumentParser(prog='tune', description='robust gains over sampled plants')
    ap.add_argument('--scenario', default=None,
                    help='base scenario file (default: config/uncertain.yaml)')
    ap.add_argument('--ranges', default=None,
                    help='ranges file of the uncertain plant parameters (config/studies/; '
                         "default: the Monte Carlo's ranges scaled to the nominal model)")
    ap.add_argument('--gains', nargs='+', default=list(DEFAULT_GAINS), choices=GAINS,
                    help='the gains to tune (k1 k2 k3: the kinematic gains of eq. 9)')
    ap.add_argument('--trials', type=int, default=40, help='optimiser trials')
    ap.add_argument('--plants', type=int, default=128, help='training plants')
    ap.add_argument('--duration', type=float, default=20.0, help='simulated time [s]')
    ap.add_argument('--seed', type=int, default=1, help='seed of the training plants and TPE')
    ap.add_argument('--holdout', type=int, default=500, help='held-out plants')
    ap.add_argument('--holdout-seed', type=int, default=None,
                    help='seed of the held-out plants (default: seed + 1000)')
    ap.add_argument('--quantile', type=float, default=95.0,
                    help='percentile over the plants that J minimises')
    ap.add_argument('--metric', default='vel_err_rms_steady', choices=list(METRICS))
    ap.add_argument('--max-saturated', type=float, default=0.05,
                    help='share of saturated steady-window control instants (on the most '
                         'saturated plant) above which J is penalised')
    ap.add_argument('--torque-limit', type=float, default=None, metavar='NM',
                    help="the motors' torque limit per wheel [N m] for the saturation "
                         "penalty (default: the controller's wheel_torque_limit, else the "
                         "plant's)")
    add_engine_option(ap, 'the held-out check')
    ap.add_argument('--out', default='tuned.yaml', help='parameter file of the tuned gains')
    ap.add_argument('--report', default=None,
                    help='folder for tuning.md, tuning.png and tuning.json')
    add_cluster_options(ap)
    return ap


def _check(args):
    for name in ('trials', 'plants', 'holdout'):
        if getattr(args, name) < 1:
            raise UsageError(f'--{name} must be >= 1, got {getattr(args, name)}')
    if not (math.isfinite(args.duration) and args.duration > 0.0):
        raise UsageError(f'--duration must be > 0, got {args.duration}')
    if not 0.0 <= args.quantile <= 100.0:
        raise UsageError(f'--quantile must be in [0, 100], got {args.quantile}')
    if not 0.0 <= args.max_saturated <= 1.0:
        raise UsageError(f'--max-saturated must be in [0, 1], got {args.max_saturated}')
    if args.torque_limit is not None and not (math.isfinite(args.torque_limit)
                                              and args.torque_limit > 0.0):
        raise UsageError(f'--torque-limit must be > 0, got {args.torque_limit}')
    if args.holdout_seed is None:
        args.holdout_seed = args.seed + 1000
    if args.holdout_seed == args.seed:
        raise UsageError('--holdout-seed must differ from --seed (a held-out set of its own)')
    args.gains = list(dict.fromkeys(args.gains))


def run(args):
    """Tune; write the outputs; return the result dict (also what ``tuning.json`` holds)."""
    _check(args)
    path = args.scenario or os.path.join(config_dir(), 'uncertain.yaml')
    scenario = on_engine(load_scenario(path), 'eq12')   # the trials: eq. 12's fast batch
    args.engine = args.engine or load_scenario(path).values['plant_simulator']['engine']
    checked = on_engine(scenario, args.engine)   # the held-out check: the engine asked for
    args.limit = limit = motor_limit(scenario, args.torque_limit)
    ranges = load_ranges(args.ranges) if args.ranges else scaled_ranges(scenario)
    space = search_space(scenario, args.gains)
    base = scenario.values['plant_simulator']
    train = draw_plants(base, args.plants, args.seed, ranges)
    holdout = draw_plants(checked.values['plant_simulator'], args.holdout, args.holdout_seed,
                          ranges)
    runner = runner_of(args)
    t0 = time.perf_counter()
    with runner:
        log(f'tune: {args.trials} trials of {args.plants} plants, {args.duration:g} s, '
            f'on {runner.describe()}; motor limit {limit["value"]:g} N m per wheel: the '
            f'{limit["source"]}\'s')
        best, history = optimise(runner, scenario, train, args, space)
        held = {}
        for name, values in (('scenario', None), ('tuned', best['values'])):
            sc = checked if values is None else with_gains(checked, values)
            ev = evaluate(runner, sc, holdout, args.duration, args.metric, args.quantile,
                          f'held-out {name}', limit)
            gains = {'dynamic_controller': {k: sc.values['dynamic_controller'][k]
                                            for k in best['values']['dynamic_controller']},
                     'kinematic_commander': {k: sc.values['kinematic_commander'][k]
                                             for k in best['values']['kinematic_commander']}}
            held[name] = {'summary': summary(ev, args.quantile), 'error': ev['error'],
                          'gains': gains}
    wall = time.perf_counter() - t0
    s0, s1 = held['scenario']['summary'], held['tuned']['summary']
    q = f'p{args.quantile:g}'
    header = [f'Gains tuned by `tune` for {os.path.basename(path)} (seed {args.seed}, '
              f'{args.trials} trials, {args.plants} plants, {args.duration:g} s):',
              f'minimises Q{args.quantile:g} of {args.metric} over the plants of the ranges.',
              f'Held-out ({args.holdout} plants, seed {args.holdout_seed}): {q} '
              f"{s0[q]:.4g} -> {s1[q]:.4g}, worst {s0['worst']:.4g} -> {s1['worst']:.4g}.",
              'Give it after the scenario: --params-file scenario.yaml --params-file '
              'this.yaml']
    write_text(args.out, parameter_file(best['values'], header))
    result = {'scenario': os.path.basename(path), 'seed': args.seed,
              'holdout_seed': args.holdout_seed, 'trials': args.trials, 'plants': args.plants,
              'holdout': args.holdout, 'duration_s': args.duration, 'metric': args.metric,
              'quantile': args.quantile, 'max_saturated': args.max_saturated,
              'holdout_engine': args.engine,
              'gains': args.gains, 'space': space, 'ranges': ranges, 'motor_limit': limit,
              'best': best, 'history': history, 'wall_s': wall,
              'held_out': {k: {'summary': v['summary'], 'gains': v['gains']}
                           for k, v in held.items()}}
    if args.report:
        os.makedirs(args.report, exist_ok=True)
        figure(history, held, args, os.path.join(args.report, 'tuning.png'))
        write_text(os.path.join(args.report, 'tuning.md'),
                   report(args, path, history, best, held, runner, limit))
        buf = io.StringIO()
        json.dump({k: v for k, v in result.items() if k != 'wall_s'}, buf, indent=1,
                  sort_keys=True)
        write_text(os.path.join(args.report, 'tuning.json'), buf.getvalue() + '\n')
    log(f"held-out {q}: {s0[q]:.4g} -> {s1[q]:.4g}, worst {s0['worst']:.4g} -> "
        f"{s1['worst']:.4g}; torque peak {s1['torque_peak']:.4g} N m, demanded "
        f"{s1['demand_peak']:.3g} x the limit (limit {limit['value']:g} N m per wheel: the "
        f"{limit['source']}'s)")
    return result


def main(argv=None):
    """Entry point of ``tune``; return the exit code."""
    args = _parser().parse_args(argv)
    try:
        run(args)
    except (UsageError, ClusterError, RangesError, ParameterError, ScenarioError) as e:
        print(f'error: {e}', file=sys.stderr)
        return EXIT_USAGE
    except ClusterLost as e:
        print(f'error: {e}', file=sys.stderr)
        return EXIT_LOST
    return 0


if __name__ == '__main__':
    sys.exit(main())
