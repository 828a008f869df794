# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""``tune``: tuned gains beat the shipped ones on held-out plants; reproducible; loadable."""

import os
import subprocess

import pytest

from entry_points import command, REPO, source_env
from mobile_robot_control.analysis import montecarlo, tune
from mobile_robot_control.core.param_file import load_scenarios
from mobile_robot_control.core.scenario import read_param_file

CONFIG = os.path.join(REPO, 'config')
UNCERTAIN = os.path.join(CONFIG, 'uncertain.yaml')
RANGES = os.path.join(CONFIG, 'studies', 'uncertain_ranges.yaml')
SMALL = ['--trials', '8', '--plants', '8', '--duration', '8', '--holdout', '16', '--no-dask']


def _run(tmp_path, extra=(), name='tuned.yaml'):
    args = tune._parser().parse_args(SMALL + ['--out', str(tmp_path / name), *extra])
    return tune.run(args)


@pytest.fixture(scope='module')
def small(tmp_path_factory):
    """One small-budget run with its report: (result dict, its folder)."""
    out = tmp_path_factory.mktemp('tune')
    return _run(out, ['--report', str(out)]), out


@pytest.mark.slow
def test_tuned_gains_beat_the_shipped_ones_on_the_held_out_set(small):
    """p95 and worst case of the held-out set improve; no wheel torque above the limit."""
    result, out = small
    before, after = (result['held_out'][k]['summary'] for k in ('scenario', 'tuned'))
    assert after['p95'] < before['p95'], (before, after)
    assert after['worst'] < before['worst'], (before, after)
    limit = load_scenarios([UNCERTAIN]).values['dynamic_controller']['wheel_torque_limit']
    assert after['torque_peak'] <= limit * (1 + 1e-9)
    assert after['diverged'] == 0
    # J penalises living on the limit: on the held-out set the tuned loop is saturated in
    # the steady window no more often than the shipped one
    assert after['saturated_max'] <= before['saturated_max'], (before, after)
    # the training set is not the held-out set
    assert result['holdout_seed'] != result['seed']
    md = (out / 'tuning.md').read_text()
    assert '| scenario |' in md and '| tuned |' in md and 'held-out' in md
    png = (out / 'tuning.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 10_000


@pytest.mark.slow
def test_the_same_seed_gives_the_same_result(tmp_path):
    """Two runs with the same seed: the same trials, the same file; another seed differs."""
    tiny = ['--trials', '4', '--plants', '3', '--duration', '1.5', '--holdout', '3']
    a = _run(tmp_path, tiny, 'a.yaml')
    b = _run(tmp_path, tiny, 'b.yaml')
    assert [h['values'] for h in a['history']] == [h['values'] for h in b['history']]
    assert [h['objective'] for h in a['history']] == [h['objective'] for h in b['history']]
    strip = (lambda p: [line for line in p.read_text().splitlines()])
    assert strip(tmp_path / 'a.yaml') == strip(tmp_path / 'b.yaml')
    c = _run(tmp_path, tiny + ['--seed', '2'], 'c.yaml')
    assert [h['values'] for h in c['history'][1:]] != [h['values'] for h in a['history'][1:]]


@pytest.mark.slow
def test_the_parameter_file_round_trips_into_the_controller_config(small):
    """Given after the scenario, the file sets the controller's gains to the tuned ones."""
    result, out = small
    path = str(out / 'tuned.yaml')
    sections = read_param_file(path)
    assert list(sections) == ['/**']
    sc = load_scenarios([UNCERTAIN, path])
    best = result['best']['values']['dynamic_controller']
    gains = sc.controller().gains
    assert list(gains.k4) == best['k4'] and list(gains.gamma) == best['gamma']
    assert gains.sigma == best['sigma'] and gains.eps == best['eps']
    # everything else is the scenario's
    base = load_scenarios([UNCERTAIN])
    assert sc.values['plant_simulator'] == base.values['plant_simulator']
    assert sc.controller().nominal == base.controller().nominal


@pytest.mark.ros
@pytest.mark.slow
def test_the_real_controller_node_starts_with_the_tuned_file(small):
    """``--params-file uncertain.yaml --params-file tuned.yaml``: the node runs the tuned gains."""
    import rclpy
    from rclpy.context import Context
    from mobile_robot_control.nodes.dynamic_controller import DynamicControllerNode
    result, out = small
    best = result['best']['values']['dynamic_controller']
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', UNCERTAIN, '--params-file',
                     str(out / 'tuned.yaml')], context=ctx)
    node = None
    try:
        node = DynamicControllerNode(context=ctx)
        assert list(node.get_parameter('k4').value) == best['k4']
        assert node.get_parameter('eps').value == best['eps']
        gains = node.controller.config.gains
        assert list(gains.gamma) == best['gamma'] and gains.sigma == best['sigma']
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def test_the_shipped_ranges_file_is_the_monte_carlo_ranges():
    """config/studies/uncertain_ranges.yaml holds montecarlo.RANGES, value for value."""
    assert montecarlo.load_ranges(RANGES) == montecarlo.RANGES


def _bad_ranges(tmp_path, text):
    p = tmp_path / 'ranges.yaml'
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize('text, reason', [
    ('ranges:\n  mass: [100.0, 40.0]\n', 'is not a range'),
    ('ranges:\n  mass: [-1.0, 40.0]\n', "leaves the parameter's range"),
    ('ranges:\n  weight: [1.0, 2.0]\n', 'not a per-plant parameter'),
    ('ranges:\n  friction.viscous: [0.0, 1.0]\n', 'expected [[low, high], [low, high]]'),
    ('mass: [1.0, 2.0]\n', 'expected a mapping "ranges:"'),
    ('ranges: [\n', 'not YAML'),
])
def test_a_bad_ranges_file_is_refused_with_the_reason(tmp_path, text, reason, capsys):
    """Each mistake: exit 2, one line on stderr that names the file and says what is wrong."""
    path = _bad_ranges(tmp_path, text)
    rc = tune.main(['--ranges', path, '--trials', '1', '--plants', '1', '--holdout', '1',
                    '--no-dask', '--out', str(tmp_path / 't.yaml')])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith('error: ') and reason in err[0], err
    assert path in err[0]
    assert not (tmp_path / 't.yaml').exists()


@pytest.mark.slow
@pytest.mark.parametrize('args, reason', [
    (['--ranges', '/nonexistent/ranges.yaml'], 'cannot read ranges file'),
    (['--scenario', '/nonexistent/scenario.yaml'], '/nonexistent/scenario.yaml'),
    (['--trials', '0'], '--trials must be >= 1'),
    (['--seed', '3', '--holdout-seed', '3'], '--holdout-seed must differ'),
    (['--quantile', '120'], '--quantile must be in [0, 100]'),
    (['--batch-size', '0'], '--batch-size must be >= 1'),
])
def test_bad_options_are_one_line_and_exit_2(tmp_path, args, reason):
    """The installed executable: exit 2, one line on stderr, no parameter file written."""
    out = tmp_path / 't.yaml'
    proc = subprocess.run(command('tune') + args + ['--no-dask', '--out', str(out)],
                          capture_output=True, text=True, env=source_env(), timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and reason in lines[0], lines
    assert not out.exists()


def test_the_file_is_a_ros_parameter_file_of_known_gains(tmp_path):
    """The writer: /** section, doubles as doubles, the kinematic gains when tuned."""
    values = tune.gain_values({'k4_v': 123.456789, 'k4_w': 7.0, 'gamma': 1000.0,
                               'sigma': 1e-5, 'eps': 0.01, 'k1': 12.0})
    text = tune.parameter_file(values, ['a header'])
    path = tmp_path / 'g.yaml'
    path.write_text(text)
    # read as rcl reads it (PyYAML would take 1e-05 for a string)
    p = read_param_file(str(path))['/**']
    assert p == {'k4': [123.5, 7.0], 'gamma': [1000.0] * 4, 'sigma': 1e-5, 'eps': 0.01,
                 'k1': 12.0}
    sc = load_scenarios([UNCERTAIN, str(path)])
    assert sc.values['kinematic_commander']['k1'] == 12.0
    assert sc.commander().k1 == 12.0


# the robot: 150 N m motors that only the plant knows (no controller limit)
PLATFORM = '''
/**:
  ros__parameters:
    time_mode: lockstep
    control_rate_hz: 100.0
    shape: circle
    v_r: 0.5
    w_r: 0.125
    initial_pose_r: [0.0, 0.0, 0.0]
    reference_accel_required: true
dynamic_controller:
  ros__parameters:
    nominal:
      mass: 250.0
      inertia: 35.0
      com_offset: 0.1
      wheel_radius: 0.25
      wheel_separation: 0.8
    k4: [1000.0, 150.0]
plant_simulator:
  ros__parameters:
    mass: 300.0
    inertia: 40.0
    com_offset: 0.1
    wheel_radius: 0.25
    wheel_separation: 0.8
    wheel_torque_limit: 150.0
    initial_pose: [-0.5, -0.5, 0.0]
'''


@pytest.mark.slow
def test_tune_respects_the_plants_motors_when_the_controller_has_no_limit(tmp_path, capsys):
    """The saturation penalty counts the instants beyond the plant's 150 N m: it is on."""
    path = tmp_path / 'platform.yaml'
    path.write_text(PLATFORM)
    tiny = ['--scenario', str(path), '--trials', '4', '--plants', '4', '--duration', '4',
            '--holdout', '4']
    result = _run(tmp_path, tiny)
    assert result['motor_limit'] == {'value': 150.0, 'source': 'plant_simulator'}
    assert 'limit 150 N m per wheel: the plant_simulator' in capsys.readouterr().err
    held = result['held_out']['scenario']['summary']
    assert held['demand_peak'] > 1.0, 'the start-up asks more than the motors give'
    assert max(h['max_saturated'] for h in result['history']) > 0.0
    for h in result['history']:
        excess = max(0.0, h['max_saturated'] - 0.05)
        assert h['objective'] == pytest.approx(h['q_error'] * (1.0 + 10.0 * excess))


def test_tune_without_any_motor_limit_is_one_line(tmp_path, capsys):
    """No limit in the scenario, the plant or --torque-limit: the penalty cannot be on."""
    path = tmp_path / 'free.yaml'
    path.write_text(PLATFORM.replace('    wheel_torque_limit: 150.0\n', ''))
    rc = tune.main(['--scenario', str(path), '--trials', '1', '--plants', '1', '--holdout',
                    '1', '--no-dask', '--out', str(tmp_path / 't.yaml')])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith('error: ') and \
        '--torque-limit' in err[0], err
    assert not (tmp_path / 't.yaml').exists()
