# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Monte Carlo study: N randomly perturbed plants per controller, with the batch simulator.

``montecarlo --n 1000 --seed 1 --out docs/results [--engine mujoco]``
draws N plants (mass, inertia, viscous and Coulomb friction, constant, sinusoidal and noise
disturbance: the ranges of :data:`RANGES` scaled to the scenario's nominal model, or those
of a ``--ranges`` file, :func:`load_ranges`; then the floor's friction coefficient,
:data:`FLOOR_RANGES`; uniform) from ``numpy.random.default_rng(seed)``,
runs every controller on the same N plants with
:func:`~mobile_robot_control.core.batch.simulate_batch` (reference, gains and nominal model
of the base scenario, ``uncertain.yaml`` by default) on the physics of ``--engine`` (the
scenario's, eq12 for every shipped one; ``mujoco``: the MuJoCo robot of each plant's
parameters, :mod:`~mobile_robot_control.physics.mujoco_batch`, where the floor's friction
acts; the ``kinematic`` baseline, an ideal velocity plant, is eq. 12's only), and writes into
``--out``:

* ``montecarlo.md``: the seed and ranges, the distribution of the steady-window errors per
  controller (median, 90th and 99th percentiles, worst case), the paired ratio robust
  adaptive / computed torque per plant, the worst plants' parameters (checked against a
  scalar ``simulate()`` re-run);
* ``montecarlo.png``: box plots of the steady position and velocity errors per controller
  and the histogram of the paired ratio;
* ``montecarlo.json``: the summary.

The plants are drawn up front and run in batches of ``--batch-size`` on a local Dask cluster
(``--workers N``, default one per core), on a running scheduler (``--scheduler
tcp://host:8786``) or in this process (``--workers 0`` or ``--no-dask``): the same numbers
each way (:mod:`.distributed`). Progress (a line per finished batch) goes to stderr. A bad
file or option is one line on stderr and exit code 2.
"""

import argparse
import io
import json
import math
import os
import sys
import time

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .compare import config_dir, LABELS, save_png  # noqa: E402
from .distributed import BatchRunner, ClusterError, ClusterLost, DEFAULT_BATCH_SIZE, \
    WORKER_TIMEOUT_S  # noqa: E402
from ..core.batch import PER_ROBOT, PlantBatch  # noqa: E402
from ..core import params as P  # noqa: E402
from ..core.dynamic import CONTROLLERS  # noqa: E402
from ..core.errors import ParameterError  # noqa: E402
from ..core.metrics import metrics_of  # noqa: E402
from ..core.scenario import load_scenario, ScenarioError  # noqa: E402
from ..core.simulate import simulate  # noqa: E402
from ..physics import make_plant  # noqa: E402

# plant_simulator parameter -> (low, high) per component, drawn uniformly, for the reference
# robot of uncertain.yaml (nominal m_o = 50 kg, I_o = 6 kg m^2, Mbar_o = diag(50, 6.5): mass
# and inertia span -20 % .. +100 %); scaled_ranges() scales them to another nominal model
RANGES = {
    'mass': ((40.0, 100.0),),
    'inertia': ((4.8, 12.0),),
    'friction.viscous': ((0.0, 10.0), (0.0, 2.0)),
    'friction.coulomb': ((0.0, 20.0), (0.0, 4.0)),
    'disturbance.constant': ((-20.0, 20.0), (-3.0, 3.0)),
    'disturbance.amplitude': ((0.0, 30.0), (0.0, 5.0)),
    'disturbance.frequency_hz': ((0.05, 0.5),),
    'disturbance.noise_bound': ((0.0, 5.0), (0.0, 1.0)),
}
# the floor under each plant (drawn after the seed, so that the plants' other draws are those
# of a study without it): from a smooth indoor floor to dry concrete; it acts on the MuJoCo
# robot's wheel contacts (engine mujoco) and on eq. 12's traction limit, when on
FLOOR_RANGES = {'floor_friction': ((0.5, 1.0),)}
UNITS = {
    'floor_friction': '-',
    'mass': 'kg', 'inertia': 'kg m^2', 'friction.viscous': 'N s/m, N m s',
    'friction.coulomb': 'N, N m', 'disturbance.constant': 'N, N m',
    'disturbance.amplitude': 'N, N m', 'disturbance.frequency_hz': 'Hz',
    'disturbance.noise_bound': 'N, N m',
}
REFERENCE_MBAR = (50.0, 6.5)     # Mbar_o of the robot the RANGES are written for
EXTRA_SCENARIOS = ('severe', 'indoor', 'heavy', 'reverse')
RATES = (20.0, 50.0, 500.0, 1000.0)
KEYS = (('pos_err_rms_steady', 'position error RMS (steady) [m]'),
        ('vel_err_rms_steady', 'velocity error RMS (steady) [-]'))


def scaled_ranges(scenario):
    """
    Return :data:`RANGES` scaled to the scenario's nominal model.

    Mass and the force channel (component 0) scale with ``m_o / 50``, inertia with
    ``I_o / 6``, the yaw channel (component 1) with ``(I_o + m_o d_o^2) / 6.5``; frequencies
    stay. For ``uncertain.yaml``'s robot this is :data:`RANGES` itself.
    """
    nominal = scenario.controller().nominal
    s_f, s_n = (a / b for a, b in zip(nominal.mbar_diag, REFERENCE_MBAR))
    s_i = nominal.inertia / 6.0
    out = {}
    for name, comps in RANGES.items():
        if name == 'mass':
            scale = (s_f,)
        elif name == 'inertia':
            scale = (s_i,)
        elif name.endswith('frequency_hz'):
            scale = (1.0,)
        else:
            scale = (s_f, s_n)
        out[name] = tuple((lo * k, hi * k) for (lo, hi), k in zip(comps, scale))
    return out


class RangesError(ValueError):
    """A ranges file that cannot be used (one line, exit code 2)."""


def load_ranges(path):
    """
    Return ``{parameter: ((low, high), ...)}`` of a ranges file (``config/studies/*.yaml``).

    The file has one mapping ``ranges:`` of ``plant_simulator`` parameter names (dotted, as
    in :data:`RANGES`) to ``[low, high]``, or to one ``[low, high]`` per component of a
    two-component parameter. Each bound must be finite, ``low <= high``, and inside the
    parameter's declared range; ``disturbance.seed`` is drawn per plant, not given. Raise
    :class:`RangesError` naming the file and the entry.
    """
    import yaml
    try:
        with open(path, encoding='utf-8') as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise RangesError(f'cannot read ranges file {path}: {e.strerror or e}') from None
    except yaml.YAMLError as e:
        raise RangesError(f'{path}: not YAML ({str(e).splitlines()[0]})') from None
    if not isinstance(doc, dict) or not isinstance(doc.get('ranges'), dict) \
            or not doc['ranges']:
        raise RangesError(f'{path}: expected a mapping "ranges:" of parameter: [low, high]')
    specs = {s.name: s for s in P.PLANT}
    out = {}
    for name, value in doc['ranges'].items():
        where = f'{path}: ranges.{name}'
        if name not in PER_ROBOT or name == 'disturbance.seed':
            raise RangesError(f'{where}: not a per-plant parameter (one of '
                              f"{', '.join(k for k in PER_ROBOT if k != 'disturbance.seed')})")
        width = PER_ROBOT[name]
        comps = [value] if width == 1 else value
        ok = isinstance(comps, list) and len(comps) == width and all(
            isinstance(c, list) and len(c) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in c)
            for c in comps)
        if not ok:
            shape = '[low, high]' if width == 1 else '[[low, high], [low, high]]'
            raise RangesError(f'{where}: expected {shape}, got {value!r}')
        spec = specs[name]
        for lo, hi in comps:
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
                raise RangesError(f'{where}: [{lo}, {hi}] is not a range (finite, low <= high)')
            if (spec.lo is not None and lo < spec.lo) or (spec.hi is not None and hi > spec.hi):
                raise RangesError(f'{where}: [{lo}, {hi}] leaves the parameter\'s range '
                                  f'[{spec.lo}, {spec.hi}]')
        out[name] = tuple((float(lo), float(hi)) for lo, hi in comps)
    return out


def draw_plants(base, n, seed, ranges=None):
    """
    Return a :class:`PlantBatch` of ``n`` plants drawn from ``ranges`` with ``seed``.

    In the order of ``ranges`` (default :data:`RANGES`), then each plant's noise seed, then
    what :data:`FLOOR_RANGES` has that ``ranges`` has not.
    """
    rng = np.random.default_rng(seed)
    over = {}

    def draw(ranges):
        for name, comps in ranges.items():
            cols = [rng.uniform(lo, hi, n) for lo, hi in comps]
            over[name] = cols[0] if len(cols) == 1 else np.column_stack(cols)
    ranges = ranges or RANGES
    draw(ranges)
    over['disturbance.seed'] = rng.integers(0, 2 ** 31 - 1, n)
    draw({k: v for k, v in FLOOR_RANGES.items() if k not in ranges})
    return PlantBatch(base, n, overrides=over)


def drawn(ranges):
    """Return every range :func:`draw_plants` draws from (``ranges``, then the floor's)."""
    return {**ranges, **{k: v for k, v in FLOOR_RANGES.items() if k not in ranges}}


def log(msg):
    """Print a progress line on stderr."""
    print(msg, file=sys.stderr, flush=True)


def _stats(x):
    x = x[np.isfinite(x)]
    if not x.size:
        return {'median': None, 'p90': None, 'p99': None, 'max': None}
    return {'median': float(np.median(x)), 'p90': float(np.percentile(x, 90)),
            'p99': float(np.percentile(x, 99)), 'max': float(np.max(x))}


def _fmt(x):
    return '-' if x is None else f'{x:.3g}'


def _double(x):
    """Format a double as ROS reads one: 6 digits, and always a float (``65.0``, not ``65``)."""
    text = f'{x:.6g}'
    return text if any(c in text for c in '.en') else text + '.0'


def _yaml_of(values):
    """Return the perturbed parameters as a ROS parameter file section (nested keys)."""
    lines = ['plant_simulator:', '  ros__parameters:']
    group = None
    for name in list(RANGES) + ['disturbance.seed'] + list(FLOOR_RANGES):
        v = values[name]
        text = f'[{_double(v[0])}, {_double(v[1])}]' if isinstance(v, list) else \
            (str(v) if isinstance(v, int) else _double(v))
        head, _, leaf = name.rpartition('.')
        if head and head != group:
            lines.append(f'    {head}:')
        group = head or None
        lines.append(f"{'      ' if head else '    '}{leaf}: {text}")
    return '\n'.join(lines)


def _at_rate(scenario, rate):
    for node in scenario.values:
        scenario = scenario.with_values(node, control_rate_hz=rate)
    return scenario


def _missing_section(ratio, results, plants, scenario, duration, runner):
    """Describe the plants whose paired ratio misses 1/5; re-run them at 1 kHz control."""
    bad = ratio > 0.2
    ra = results['robust_adaptive'].metrics['vel_err_rms_steady']
    ct = results['computed_torque'].metrics['vel_err_rms_steady']
    rows = [('robust adaptive velocity error RMS', ra), ('computed torque velocity error RMS',
                                                         ct)]
    for name, comps in RANGES.items():
        a = plants.arrays[name]
        for j in range(len(comps)):
            col = a if a.ndim == 1 else a[:, j]
            rows.append((f'`{name}`' + (f' [{j}]' if a.ndim > 1 else ''), col))
    out = ['', f'### The {int(bad.sum())} plants above 1/5', '',
           '| quantity | those plants (median) | all plants (median) |', '|---|---|---|']
    for label, col in rows:
        out.append(f'| {label} | {np.nanmedian(col[bad]):.3g} | {np.nanmedian(col):.3g} |')
    easy = np.nanmedian(ct[bad]) < np.nanmedian(ct)
    usual = np.nanmedian(ra[bad]) <= 1.25 * np.nanmedian(ra)
    out.append('')
    if easy and usual:
        out.append('On these plants computed torque itself does better than usual while the '
                   "robust adaptive controller's error stays at its usual level: the ratio "
                   'misses, the absolute error does not. What is left of the robust '
                   "controller's error is its sampled-loop floor (the boundary-layer gain "
                   'is capped at `min(Mbar_o) / dt`, see `compare.md`, tuning study).')
    else:
        out.append("On these plants the robust adaptive controller's error is larger than "
                   'usual (see the medians): its sampled-loop floor (the boundary-layer gain '
                   'is capped at `min(Mbar_o) / dt`, see `compare.md`, tuning study) limits '
                   'it.')
    idx = np.flatnonzero(bad)
    sub = PlantBatch.from_values([plants.values(int(i)) for i in idx])
    fast = _at_rate(scenario, 1000.0)
    log(f're-running the {idx.size} plants above 1/5 with control at 1 kHz')
    v = {c: runner.simulate(fast, duration, sub, controller=c,
                            label=c).metrics['vel_err_rms_steady']
         for c in ('robust_adaptive', 'computed_torque')}
    q = v['robust_adaptive'] / v['computed_torque']
    out += ['', f'The tuning that fixes it: the same {idx.size} plants with the control rate '
            f'at 1 kHz (all else equal) give a robust adaptive velocity-error RMS of median '
            f"{np.nanmedian(v['robust_adaptive']):.3g} and a paired ratio of median "
            f'{np.nanmedian(q):.3f}, worst {np.nanmax(q):.3f}; {100 * np.mean(q <= 0.2):.0f} % '
            'of them then meet 1/5.']
    return out


def figure(results, ratio, n, seed, duration, path):
    """Write box plots of the steady errors per controller and the ratio histogram."""
    names = list(results)
    fig, axes = plt.subplots(1, 3, figsize=(12.5, 4.8),
                             gridspec_kw={'width_ratios': [1.2, 1.2, 1.0]})
    for ax, (key, label) in zip(axes[:2], KEYS):
        data = [results[c].metrics[key][np.isfinite(results[c].metrics[key])] for c in names]
        data = [np.maximum(d, 1e-12) for d in data]
        ax.boxplot(data, whis=(0, 100), widths=0.6)
        ax.set_xticks(range(1, len(names) + 1),
                      [LABELS.get(c, c).split(' (')[0].replace(' ', '\n') for c in names])
        ax.set_yscale('log')
        ax.set_ylabel(label)
        ax.set_title(label.split(' [')[0] + '\n(box: quartiles, whiskers: min to max)',
                     fontsize=10)
        ax.grid(True, which='both', axis='y', alpha=0.3)
    ax = axes[2]
    if ratio is not None:
        r = ratio[np.isfinite(ratio)]
        ax.hist(r, bins=40, color='tab:blue', alpha=0.8)
        ax.axvline(0.2, color='tab:red', linestyle='--', label='goal 1/5')
        ax.set_xlabel('velocity error RMS ratio\nrobust adaptive / computed torque')
        ax.set_ylabel('plants')
        ax.set_title('paired ratio per plant', fontsize=10)
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    else:
        ax.set_axis_off()
    fig.suptitle(f'Monte Carlo: {n} perturbed plants (seed {seed}), {duration:g} s each, '
                 f'steady window t >= {duration / 2:g} s', fontsize=11)
    fig.tight_layout(rect=(0, 0, 1, 0.94))
    save_png(fig, path)


def paired(scenario, plants, duration, label, runner):
    """Run robust adaptive and computed torque on ``plants``; return a summary dict."""
    t0 = time.perf_counter()
    res = {c: runner.simulate(scenario, duration, plants, controller=c, label=f'{label} {c}')
           for c in ('robust_adaptive', 'computed_torque')}
    log(f'  {label}: {time.perf_counter() - t0:.1f} s wall')
    ra, ct = (res[c].metrics for c in ('robust_adaptive', 'computed_torque'))
    q = ra['vel_err_rms_steady'] / ct['vel_err_rms_steady']
    r = q[np.isfinite(q)]
    return {**_stats(q), 'fraction_at_most_0.2': float(np.mean(r <= 0.2)) if r.size else 0.0,
            'torque_peak_max': float(np.nanmax(ra['torque_peak'])),
            'mu_hat_max': float(np.nanmax(ra['mu_hat_final'])),
            'diverged': int(res['robust_adaptive'].diverged.sum()
                            + res['computed_torque'].diverged.sum())}


def extra_section(scenario, path, args, summary, runner):
    """Paired ratios on more scenarios and at other control rates (same seed, same n)."""
    rows = []
    for name in args.extra_scenarios:
        sc = on_engine(load_scenario(os.path.join(os.path.dirname(path), f'{name}.yaml')),
                       args.engine)
        plants = draw_plants(sc.values['plant_simulator'], args.n, args.seed,
                             scaled_ranges(sc))
        rows.append((f'`{name}`, 100 Hz' if sc.control_rate_hz == 100.0 else
                     f'`{name}`, {sc.control_rate_hz:g} Hz', sc,
                     paired(sc, plants, args.duration, name, runner)))
    base_plants = draw_plants(scenario.values['plant_simulator'], args.n, args.seed,
                              args.ranges_values or scaled_ranges(scenario))
    for rate in args.rates:
        sc = _at_rate(scenario, rate)
        rows.append((f'`{os.path.basename(path)[:-5]}`, {rate:g} Hz', sc,
                     paired(sc, base_plants, args.duration, f'{rate:g} Hz', runner)))
    md = ['', '## Other scenarios and control rates', '',
          f'The same study with robust adaptive and computed torque only, {args.n} plants per '
          f'row, seed {args.seed}: each scenario with the ranges above scaled to its nominal '
          'model (mass and force channel by `m_o / 50`, inertia by `I_o / 6`, yaw channel by '
          '`(I_o + m_o d_o^2) / 6.5`); the base scenario at other control rates (every node '
          'changed). Peak: the largest wheel torque commanded on any plant; every shipped '
          'robot has a motor limit, to which the commands are shaped.', '',
          '| scenario, control rate | paired ratio median | 90 % | worst | plants <= 1/5 | '
          'peak wheel torque [N m] (limit) | largest mu_hat (mu_max) | diverged |',
          '|---|---|---|---|---|---|---|---|']
    summary['extra'] = {}
    for label, sc, st in rows:
        c = sc.values['dynamic_controller']
        md.append(f"| {label} | {_fmt(st['median'])} | {_fmt(st['p90'])} | "
                  f"{_fmt(st['max'])} | {100 * st['fraction_at_most_0.2']:.1f} % | "
                  f"{st['torque_peak_max']:.3g} ({c['wheel_torque_limit']:g}) | "
                  f"{st['mu_hat_max']:.3g} ({max(c['mu_max']):g}) | {st['diverged']} |")
        summary['extra'][label.replace('`', '')] = st
    return md + ['']


def add_engine_option(ap, what):
    """Add ``--engine`` (``what`` runs on it; default: the scenario's plant engine)."""
    ap.add_argument('--engine', choices=('eq12', 'mujoco'), default=None,
                    help=f'{what}: eq12 (the reduced model) or mujoco (the MuJoCo robot of '
                         'each plant\'s parameters, with floor contacts); default: the '
                         'scenario\'s engine (eq12 for every shipped one)')


def on_engine(scenario, engine):
    """
    Return ``scenario`` with its plants on ``engine`` (None: as it is).

    :raises ParameterError: mujoco with a ``model_file`` (the robot is then the file's, whose
        mass and geometry cannot be drawn per plant), or in mode kinematic.
    """
    if engine is None:
        return scenario
    scenario = scenario.with_values('plant_simulator', engine=engine)
    plant = scenario.values['plant_simulator']
    if engine == 'mujoco':
        if plant['model_file']:
            raise ParameterError('model_file', f"{plant['model_file']}: a study draws the "
                                               'robot\'s parameters per plant; a model file\'s '
                                               'robot is the file\'s (the generated robot only)')
        if plant['mode'] != 'dynamic':
            raise ParameterError('mode', 'the mujoco engine needs mode dynamic')
    return scenario


def add_cluster_options(ap):
    """Add the options of where the plants run (``--workers``, ``--scheduler``, ...)."""
    g = ap.add_argument_group('where the plants run (Dask distributed)')
    g.add_argument('--workers', type=int, default=None,
                   help='worker processes of a local Dask cluster (default: one per core); '
                        '0: in this process')
    g.add_argument('--no-dask', action='store_true', help='run in this process (--workers 0)')
    g.add_argument('--scheduler', default=None,
                   help='address of a running Dask scheduler (tcp://host:8786) instead of a '
                        'local cluster')
    g.add_argument('--batch-size', type=int, default=DEFAULT_BATCH_SIZE,
                   help='plants per batch of the batch simulator (one task each)')
    g.add_argument('--worker-timeout', type=float, default=WORKER_TIMEOUT_S, metavar='S',
                   help='a run with no Dask worker for this long is lost: one line, exit 1 '
                        f'(default {WORKER_TIMEOUT_S:g} s)')


def runner_of(args):
    """Return the :class:`~.distributed.BatchRunner` the cluster options ask for."""
    if args.no_dask and args.scheduler:
        raise ClusterError('--no-dask and --scheduler exclude each other')
    return BatchRunner(workers=0 if args.no_dask else args.workers, scheduler=args.scheduler,
                       batch_size=args.batch_size, progress=log,
                       worker_timeout_s=args.worker_timeout)


def main(argv=None):
    """Run the Monte Carlo study; return the exit status."""
    ap = argparse.ArgumentParser(prog='montecarlo',
                                 description='Monte Carlo over perturbed plants (batch)')
    ap.add_argument('--n', type=int, default=1000, help='plants per controller')
    ap.add_argument('--seed', type=int, default=1, help='seed of the plant draws')
    ap.add_argument('--duration', type=float, default=30.0, help='simulated time [s]')
    ap.add_argument('--scenario', default=None,
                    help='base scenario file (default: config/uncertain.yaml)')
    ap.add_argument('--controllers', nargs='+', default=None, choices=CONTROLLERS,
                    help='default: every one (on mujoco every one but kinematic, whose ideal '
                         'velocity plant is eq. 12\'s)')
    add_engine_option(ap, 'the plants\' physics')
    ap.add_argument('--out', default=os.path.join('docs', 'results'), help='output folder')
    ap.add_argument('--no-check', action='store_true',
                    help='skip the scalar re-run of the worst case')
    ap.add_argument('--extra-scenarios', nargs='*', default=list(EXTRA_SCENARIOS),
                    help='more scenarios (names in config/) for the paired-ratio table')
    ap.add_argument('--rates', nargs='*', type=float, default=list(RATES),
                    help='control rates [Hz] of the base scenario for the same table')
    ap.add_argument('--ranges', default=None,
                    help='ranges file of the uncertain parameters (config/studies/*.yaml; '
                         'default: RANGES scaled to the scenario\'s nominal model)')
    add_cluster_options(ap)
    args = ap.parse_args(argv)
    if args.n < 1:
        ap.error('--n must be >= 1')
    try:
        runner = runner_of(args)
        args.ranges_values = load_ranges(args.ranges) if args.ranges else None
        path = args.scenario or os.path.join(config_dir(), 'uncertain.yaml')
        scenario = load_scenario(path)
        args.engine = args.engine or scenario.values['plant_simulator']['engine']
        scenario = on_engine(scenario, args.engine)
        if args.controllers is None:
            args.controllers = [c for c in CONTROLLERS
                                if args.engine == 'eq12' or c != 'kinematic']
        elif args.engine != 'eq12' and 'kinematic' in args.controllers:
            raise ParameterError('controllers', 'kinematic drives an ideal velocity plant, '
                                                f'eq. 12\'s: not the {args.engine} robot')
        with runner:
            return _study(args, path, scenario, runner)
    except (ClusterError, RangesError, ScenarioError, ParameterError) as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    except ClusterLost as e:
        print(f'error: {e}', file=sys.stderr)
        return 1


def _study(args, path, scenario, runner):
    ranges = args.ranges_values or scaled_ranges(scenario)
    plants = draw_plants(scenario.values['plant_simulator'], args.n, args.seed, ranges)
    ranges = drawn(ranges)
    os.makedirs(args.out, exist_ok=True)
    log(f'{args.n} plants on {args.engine}, in batches of {args.batch_size} on '
        f'{runner.describe()}')
    results, wall = {}, {}
    for c in args.controllers:
        log(f'{c}: {args.n} plants, {args.duration:g} s')
        t0 = time.perf_counter()
        results[c] = runner.simulate(scenario, args.duration, plants, controller=c, label=c)
        wall[c] = time.perf_counter() - t0
        log(f'  {c}: {wall[c]:.1f} s wall')
    ratio = None
    if 'robust_adaptive' in results and 'computed_torque' in results:
        ratio = results['robust_adaptive'].metrics['vel_err_rms_steady'] \
            / results['computed_torque'].metrics['vel_err_rms_steady']
    figure(results, ratio, args.n, args.seed, args.duration,
           os.path.join(args.out, 'montecarlo.png'))
    summary = {'n': args.n, 'seed': args.seed, 'duration_s': args.duration,
               'scenario': os.path.basename(path), 'ranges': ranges, 'engine': args.engine,
               'controllers': {}}
    rel = os.path.relpath(path) if not os.path.isabs(args.scenario or '') else path
    md = ['# Monte Carlo over perturbed plants', '',
          f'{args.n} plants drawn with `numpy.random.default_rng({args.seed})` (seed '
          f'**{args.seed}**), each controller on the same {args.n} plants, {args.duration:g} s '
          f'simulated (steady window t >= {args.duration / 2:g} s), with the batch simulator '
          f'(`core.batch.simulate_batch`) on '
          + ('eq. 12 (`engine: eq12`)' if args.engine == 'eq12' else
             'MuJoCo (`engine: mujoco`: each plant the MuJoCo robot of its parameters, with '
             'floor contacts; `physics.mujoco_batch`)')
          + f'. Base scenario `{os.path.basename(path)}` '
          '(reference, gains, nominal model `m_o = 50 kg, I_o = 6 kg m^2, d_o = 0.1 m`); every '
          'plant has its own noise seed. Written by '
          f'`montecarlo --n {args.n} --seed {args.seed} '
          f'--duration {args.duration:g}'
          + (f' --engine {args.engine}' if args.engine != 'eq12' else '') + '`'
          + (f' with `--scenario {rel}`' if args.scenario else '') + '.', '',
          '## Ranges (uniform, per plant)', '', '| parameter | unit | range |', '|---|---|---|']
    for name, comps in ranges.items():
        rng_text = ', '.join(f'[{lo:.3g}, {hi:.3g}]' for lo, hi in comps)
        md.append(f'| `{name}` | {UNITS[name]} | {rng_text} |')
    md += ['', 'Centre of mass offset, wheel radius and axle: as the base scenario; the '
           'floor\'s friction coefficient acts on the MuJoCo robot\'s wheels (and on eq. 12\'s '
           'traction limit, when on).'
           + (' The `kinematic` controller drives an ideal velocity plant: it does not see the '
              'perturbations (its spread is zero; it is the floor of the kinematic law).'
              if 'kinematic' in args.controllers else ''), '',
           '## Steady-window errors', '',
           '| controller | metric | median | 90 % | 99 % | worst | diverged |',
           '|---|---|---|---|---|---|---|']
    for c, res in results.items():   # the wall times: the log (and benchmarks/RESULTS.md)
        entry = {'diverged': int(res.diverged.sum())}
        for key, label in KEYS:
            st = _stats(res.metrics[key])
            entry[key] = st
            md.append(f'| {c} | {label} | {_fmt(st["median"])} | {_fmt(st["p90"])} | '
                      f'{_fmt(st["p99"])} | {_fmt(st["max"])} | {entry["diverged"]} |')
        summary['controllers'][c] = entry
    if ratio is not None:
        r = ratio[np.isfinite(ratio)]
        frac = float(np.mean(r <= 0.2)) if r.size else 0.0
        worst_r = int(np.nanargmax(ratio))
        summary['ratio'] = {**_stats(ratio), 'fraction_at_most_0.2': frac}
        md += ['', '## Paired ratio: robust adaptive / computed torque', '',
               'Per plant, the steady velocity-error RMS of the robust adaptive controller '
               'divided by that of computed torque on the same plant: median '
               f"**{summary['ratio']['median']:.3f}**, 90 % {summary['ratio']['p90']:.3f}, "
               f"worst {summary['ratio']['max']:.3f} (plant {worst_r}); "
               f'{100 * frac:.1f} % of the plants meet the 1/5 goal.']
        if np.any(r > 0.2):
            md += _missing_section(ratio, results, plants, scenario, args.duration, runner)
    md += ['', '## Worst cases', '']
    checks = {}
    for c, res in results.items():
        if c == 'kinematic':
            continue
        v = res.metrics['vel_err_rms_steady']
        i = int(np.nanargmax(v)) if np.any(np.isfinite(v)) else 0
        vals = plants.values(i)
        md += [f'`{c}`: plant {i}, steady velocity-error RMS {v[i]:.4g}, position error RMS '
               f"{res.metrics['pos_err_rms_steady'][i]:.4g} m"]
        if not args.no_check:
            sc = scenario.with_values('plant_simulator', **vals)
            m = metrics_of(simulate(sc, args.duration, controller=c, plant_factory=make_plant))
            checks[c] = m['vel_err_rms_steady']
            md[-1] += (f" (scalar `simulate()` re-run: {m['vel_err_rms_steady']:.4g}, "
                       f"relative difference {abs(m['vel_err_rms_steady'] - v[i]) / v[i]:.1e})")
        md += ['', 'Its parameters (6 digits; exact values in `montecarlo.json`):', '',
               '```yaml', _yaml_of(vals), '```', '']
        summary['controllers'][c]['worst_plant'] = {'index': i, 'values': {
            k: vals[k] for k in list(RANGES) + ['disturbance.seed'] + list(FLOOR_RANGES)}}
    if args.extra_scenarios or args.rates:
        md += extra_section(scenario, path, args, summary, runner)
    md += ['![Monte Carlo: steady errors per controller and the paired ratio](montecarlo.png)',
           '']
    with open(os.path.join(args.out, 'montecarlo.md'), 'w', encoding='utf-8') as f:
        f.write('\n'.join(md))
    buf = io.StringIO()
    json.dump(summary, buf, indent=1, sort_keys=True)
    with open(os.path.join(args.out, 'montecarlo.json'), 'w', encoding='utf-8') as f:
        f.write(buf.getvalue())
    log(f"wrote {os.path.join(args.out, 'montecarlo.md')}")
    return 0


if __name__ == '__main__':
    sys.exit(main())
