# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Console entry points that are not nodes (declared in ``setup.py``, one executable each).

Each works as ``ros2 run mobile_robot_control NAME`` from a colcon install and as
``.venv/bin/NAME`` from the venv:

* ``simulate SCENARIO [options]``: run a scenario offline (the closed loop of paper
  eqs. 8-9 and 17-20 around the eq. 12 plant, :func:`~.core.simulate.simulate`, or
  ``--engine mujoco`` a MuJoCo robot, :mod:`.physics`) and print its metrics
  (``--controller all``: every controller side by side);
* ``report RUN.mcap --out DIR``: the paper's figures and the metrics from a recorded run;
* ``demo``: the paper scenario as the four-node lockstep loop over ROS 2, recorded, reported
  and compared with the offline simulator (``make demo``);
* ``compare_controllers``: every controller on every scenario, offline, written to
  ``docs/results/compare.md``;
* ``montecarlo``: every controller on N randomly perturbed plants (the batch simulator).

A bad file or parameter is one line on stderr (``error: invalid parameter 'mass': ...``) and
exit code 2; a diverged run exit code 1.
"""

import argparse
import json
import math
import os
import sys

from .analysis.files import UsageError
from .core import params as P
from .core.dynamic import CONTROLLERS
from .core.errors import ParameterError
from .core.metrics import format_table, metrics_of
from .core.scenario import check_type, load_scenario, parse_value, ScenarioError
from .core.simulate import simulate, SimulationDiverged
from .core.spec import ENGINES
from .paths import config_dirs
from .physics import make_plant

DEFAULT_DURATION_S = 60.0
EXIT_DIVERGED = 1
EXIT_USAGE = 2


def resolve_scenario(name):
    """
    Return the path of a scenario given as a path or as a bare name (``paper``).

    >>> os.path.basename(resolve_scenario('paper'))
    'paper.yaml'
    """
    if os.path.isfile(name) or os.sep in name or '/' in name:
        return name  # a path: reading it reports what is wrong with it
    stem = name if name.endswith(('.yaml', '.yml')) else name + '.yaml'
    for d in config_dirs():
        path = os.path.join(d, stem)
        if os.path.isfile(path):
            return path
    raise UsageError(f'cannot find scenario {name!r} (not a file, nor a name in '
                     f"{', '.join(config_dirs()) or 'any config folder'})")


def parse_assignments(items):
    """
    Turn ``node.param=value`` strings into ``{node: {param: value}}``.

    Values are typed as ROS types ``ros2 run ... -p name:=value`` (rcl's rules:
    :func:`~.core.scenario.parse_value`), and a value of another type than the parameter's
    is refused with the node's message (``mass=60`` for a double: write ``60.0``).
    ``param=value`` without a node applies to every node that declares ``param`` (like a
    ``/**`` section).

    >>> parse_assignments(['plant_simulator.mass=60.0', 'dynamic_controller.sigma=1e-4'])
    {'plant_simulator': {'mass': 60.0}, 'dynamic_controller': {'sigma': 0.0001}}
    """
    out = {}
    for item in items:
        key, sep, text = item.partition('=')
        key = key.strip()
        if not sep or not key:
            raise UsageError(f'--set expects node.param=value, got {item!r}')
        try:
            value = parse_value(text, key) if text.strip() else ''
        except ScenarioError as e:
            raise UsageError(f'--set {key}: {e}') from None
        node, dot, name = key.partition('.')
        if dot and node in P.NODE_SPECS:
            targets = [(node, name)]
        else:
            targets = [(n, key) for n, specs in P.NODE_SPECS.items()
                       if any(s.name == key for s in specs)]
            if not targets:
                raise ParameterError(key, 'unknown parameter of every node (use node.param, '
                                          f"node one of {', '.join(P.NODE_SPECS)})")
        for n, name in targets:
            known = {s.name: s for s in P.NODE_SPECS[n]}
            if name in known:
                check_type(name, value, known[name].default)
            out.setdefault(n, {})[name] = value
    return out


def _finite_or_none(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, list):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    return value


def _sim_parser(prog):
    p = argparse.ArgumentParser(
        prog=prog, description='Run a scenario offline (no ROS) and print its metrics.')
    p.add_argument('scenario', help='ROS parameter file, or a bare name from the package '
                                    "config folder ('paper', 'uncertain')")
    p.add_argument('--controller', choices=CONTROLLERS + ('all',),
                   help="override the scenario's dynamic_controller.controller; all: every "
                        'controller, one column (one JSON key) each')
    p.add_argument('--duration', type=float, metavar='S',
                   help='simulated time [s] (default: plant_simulator.duration_s if set, '
                        f'else {DEFAULT_DURATION_S:g})')
    p.add_argument('--engine', choices=ENGINES,
                   help="the plant's physics (default: the scenario's plant_simulator.engine): "
                        'eq12, or mujoco (a MuJoCo robot with wheel contacts)')
    p.add_argument('--namespace', default='', help='namespace for /ns/node sections')
    p.add_argument('--json', action='store_true',
                   help='print one JSON object of the metrics instead of the table')
    out = p.add_mutually_exclusive_group()
    out.add_argument('--csv', metavar='PATH', help='write the time series as CSV')
    out.add_argument('--npz', metavar='PATH', help='write the time series as .npz')
    p.add_argument('--set', dest='assignments', action='extend', nargs='+', default=[],
                   metavar='NODE.PARAM=VALUE', help='override a parameter (YAML value)')
    return p


def _load(scenario_arg, assignments, namespace=''):
    scenario = load_scenario(resolve_scenario(scenario_arg), namespace=namespace)
    for node, changes in parse_assignments(assignments).items():
        scenario = scenario.with_values(node, **changes)
    return scenario


def _duration(arg, scenario):
    if arg is None:
        configured = scenario.values['plant_simulator']['duration_s']
        return configured if configured > 0.0 else DEFAULT_DURATION_S
    if not math.isfinite(arg) or arg <= 0.0:
        raise UsageError(f'--duration must be > 0, got {arg}')
    return arg


def _write_series(result, csv_path, npz_path):
    path = csv_path or npz_path
    if not path:
        return
    parent = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(parent, exist_ok=True)
        if csv_path:
            result.to_csv(csv_path)
        else:
            result.to_npz(npz_path)
    except OSError as e:
        raise UsageError(f'cannot write {path}: {e.strerror or e}') from None
    print(f'wrote {path}', file=sys.stderr)


def _run_cli(body):
    """Run ``body()``, turning the expected failures into one line on stderr and a code."""
    try:
        return body()
    except (ParameterError, ScenarioError, UsageError) as e:
        print(f'error: {e}', file=sys.stderr)
        return EXIT_USAGE
    except SimulationDiverged as e:
        print(f'error: {e}', file=sys.stderr)
        return EXIT_DIVERGED


def simulate_main(argv=None, prog='simulate'):
    """Entry point of ``simulate``; return the exit code."""
    args = _sim_parser(prog).parse_args(argv)

    def body():
        scenario = _load(args.scenario, args.assignments, args.namespace)
        if args.engine is not None:
            scenario = scenario.with_values('plant_simulator', engine=args.engine)
        duration = _duration(args.duration, scenario)
        mujoco = scenario.values['plant_simulator']['engine'] == 'mujoco'
        if args.controller == 'all':
            if args.csv or args.npz:
                raise UsageError('--csv and --npz write one run: choose one --controller')
            # a MuJoCo robot is driven by torques: no ideal velocity plant
            controllers = tuple(c for c in CONTROLLERS if not (mujoco and c == 'kinematic'))
        else:
            controllers = (args.controller,)
        results = [simulate(scenario, duration, controller=c, plant_factory=make_plant)
                   for c in controllers]
        metrics = {r.controller: metrics_of(r) for r in results}
        _write_series(results[0], args.csv, args.npz)
        if args.json:
            if args.controller != 'all':
                metrics = metrics[results[0].controller]
            print(json.dumps(_finite_or_none(metrics), allow_nan=False))
        else:
            print(format_table(metrics))
        return 0

    return _run_cli(body)


def demo_main(argv=None):
    """Entry point of ``demo``: the four-node lockstep loop over ROS 2, recorded, reported."""
    from .analysis.demo import main as demo
    return _run_cli(lambda: demo(argv))


def report_main(argv=None, prog='report'):
    """
    Entry point of ``report RUN.mcap --out DIR``; return the exit code.

    Writes the paper's Figs. 2-7, ``overview.png``, ``metrics.json`` and ``report.md``. A file
    that is not a readable MCAP gives one line on stderr and exit code 2.
    """
    p = argparse.ArgumentParser(prog=prog, description=report_main.__doc__.splitlines()[0])
    p.add_argument('bag', help='MCAP file of a run')
    p.add_argument('--out', required=True, help='output folder')
    p.add_argument('--scenario', default=None,
                   help="scenario file (for the wheel radius and axle; default: the package's "
                        'robot)')
    p.add_argument('--overview-only', action='store_true',
                   help='write overview.png alone per robot, not Figs. 2-7 (a bag of many '
                        'robots: a seventh of the drawing time)')
    args = p.parse_args(argv)

    def body():
        from .analysis.report import write_report
        from .bag.reader import BagError
        robot = load_scenario(resolve_scenario(args.scenario)).plant().robot \
            if args.scenario else None
        try:
            metrics = write_report(args.bag, args.out, robot=robot,
                                   paper_figures=not args.overview_only)
        except BagError as e:
            raise UsageError(str(e)) from None
        except ValueError as e:
            raise UsageError(str(e)) from None
        for ns, m in metrics.items():
            print(format_table({ns: m}))
        print(f'wrote {os.path.join(args.out, "report.md")}', file=sys.stderr)
        return 0

    return _run_cli(body)


def compare_main(argv=None):
    """Entry point of ``compare_controllers``: every controller on every scenario."""
    from .analysis.compare import main as compare
    return _run_cli(lambda: compare(argv))


def montecarlo_main(argv=None):
    """Entry point of ``montecarlo``: every controller on N randomly perturbed plants."""
    from .analysis.montecarlo import main as montecarlo
    return _run_cli(lambda: montecarlo(argv))


if __name__ == '__main__':
    # the sub-command dispatcher that was here is gone: say where its commands went
    print('error: the commands are executables now: simulate, report, demo, '
          'compare_controllers, montecarlo (ros2 run mobile_robot_control NAME, or '
          '.venv/bin/NAME; see docs/usage.md)', file=sys.stderr)
    sys.exit(EXIT_USAGE)
