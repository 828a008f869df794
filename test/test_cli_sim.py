# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The ``simulate`` executable, run as a user runs it (``.venv/bin/simulate``)."""

import csv
import json
import os
import subprocess
import sys

from entry_points import command, run_in_process, source_env
from mobile_robot_control import cli
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import SERIES, simulate
import numpy as np
import pytest

pytestmark = pytest.mark.slow  # each test runs the simulator as a process

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(REPO, 'config')


def _run(args, cwd):
    return subprocess.run(command('simulate') + args, capture_output=True, text=True, cwd=cwd,
                          env=source_env(), timeout=300)


def _one_error_line(proc):
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == ''
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith('error: ') and 'Traceback' not in proc.stderr
    return lines[0]


def test_json_equals_the_in_process_metrics(tmp_path):
    path = os.path.join(CONFIG, 'uncertain.yaml')
    proc = _run([path, '--controller', 'computed_torque', '--duration', '3',
                 '--set', 'plant_simulator.mass=60.0', 'dynamic_controller.k4=[50.0, 40.0]',
                 '--json'], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert len(proc.stdout.strip().splitlines()) == 1
    got = json.loads(proc.stdout)
    scenario = load_scenario(path).with_values('plant_simulator', mass=60.0) \
        .with_values('dynamic_controller', k4=[50.0, 40.0])
    assert got == metrics_of(simulate(scenario, 3.0, controller='computed_torque'))
    assert got['duration_s'] == 3.0


def test_a_bare_name_is_resolved_in_the_package_config(tmp_path):
    proc = _run(['paper', '--duration', '2', '--json'], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    expected = metrics_of(simulate(load_scenario(os.path.join(CONFIG, 'paper.yaml')), 2.0))
    assert json.loads(proc.stdout) == expected


def test_table_output(tmp_path):
    proc = _run(['paper', '--duration', '1', '--controller', 'oracle'], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0] == '| metric | unit | oracle |'
    assert any(line.startswith('| position error RMS (steady) | m | ') for line in lines)


def test_wildcard_set_applies_to_every_node(capsys):
    assert cli.parse_assignments(['control_rate_hz=50.0', 'plant_simulator.mass=60.0']) == {
        'reference_cart': {'control_rate_hz': 50.0},
        'kinematic_commander': {'control_rate_hz': 50.0},
        'dynamic_controller': {'control_rate_hz': 50.0},
        'plant_simulator': {'control_rate_hz': 50.0, 'mass': 60.0}}
    # values typed as ROS types -p name:=value
    assert cli.parse_assignments(['dynamic_controller.sigma=1e-4']) == {
        'dynamic_controller': {'sigma': 0.0001}}
    assert cli.simulate_main(['paper', '--duration', '0.5', '--json', '--set',
                              'control_rate_hz=50.0']) == 0
    assert json.loads(capsys.readouterr().out)['duration_s'] == 0.5


@pytest.mark.parametrize('content, args, fragment', [
    (None, [], 'cannot read scenario'),
    ('plant_simulator:\n  ros__parameters: [1\n', [], 'not valid YAML'),
    ('plant_simulator:\n  ros__parameters:\n    mass: -1.0\n', [],
     "invalid parameter 'mass': must be >= 0.001, got -1.0"),
    ('plant_simulator:\n  ros__parameters:\n    masss: 50.0\n', [],
     "invalid parameter 'masss': unknown parameter of plant_simulator"),
    ('{}\n', ['--set', 'plant_simulator.wheel_radius=0'], "invalid parameter 'wheel_radius'"),
    ('{}\n', ['--set', 'dynamic_controller.gamma=[1, 2]'], "invalid parameter 'gamma'"),
    ('{}\n', ['--set', 'mass'], '--set expects node.param=value'),
    ('{}\n', ['--set', 'nothing=1'], "invalid parameter 'nothing'"),
    ('{}\n', ['--set', 'plant_simulator.mass=60'], 'write 60.0'),
    ('{}\n', ['--duration', '-1'], '--duration must be > 0'),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, content, args, fragment):
    """Through the entry function (test_unknown_scenario_name_is_one_line: the process)."""
    path = tmp_path / 'scenario.yaml'
    if content is not None:
        path.write_text(content, encoding='utf-8')
    line = _one_error_line(run_in_process('simulate', [str(path)] + args))
    assert fragment in line
    if content is None or 'YAML' in fragment:
        assert str(path) in line


def test_unknown_scenario_name_is_one_line(tmp_path):
    line = _one_error_line(_run(['no_such_scenario'], cwd=tmp_path))
    assert "'no_such_scenario'" in line


def test_csv_has_one_column_per_component_and_one_row_per_period(tmp_path):
    out = tmp_path / 'runs' / 'paper.csv'
    proc = _run(['paper', '--duration', '0.5', '--csv', str(out)], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    with open(out, newline='', encoding='utf-8') as f:
        rows = list(csv.reader(f))
    expected = [k if n == 1 else f'{k}_{j}' for k, n in SERIES.items() for j in range(n)]
    assert rows[0] == expected
    assert len(rows) - 1 == 51  # t = 0, 0.01, ..., 0.5 at 100 Hz
    t = [float(r[0]) for r in rows[1:]]
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.5)


def test_npz_has_every_series(tmp_path):
    out = tmp_path / 'paper.npz'
    proc = _run(['paper', '--duration', '0.5', '--npz', str(out)], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    with np.load(out) as data:
        assert set(data.files) == set(SERIES)
        for key, n in SERIES.items():
            assert data[key].shape == ((51,) if n == 1 else (51, n)), key
    expected = simulate(load_scenario(os.path.join(CONFIG, 'paper.yaml')), 0.5)
    with np.load(out) as data:
        assert np.array_equal(data['pose'], expected.pose)


def test_csv_and_npz_are_exclusive(tmp_path):
    proc = _run(['paper', '--csv', 'a.csv', '--npz', 'a.npz'], cwd=tmp_path)
    assert proc.returncode == 2 and 'not allowed with' in proc.stderr


def test_all_controllers_side_by_side(tmp_path):
    proc = _run(['paper', '--controller', 'all', '--duration', '1'], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    header = [line for line in proc.stdout.splitlines() if line.startswith('| metric')]
    assert header == ['| metric | unit | robust_adaptive | computed_torque | oracle | '
                      'kinematic |']


def test_all_controllers_as_json_equal_the_single_runs(capsys):
    assert cli.simulate_main(['paper', '--controller', 'all', '--duration', '0.5',
                              '--json']) == 0
    got = json.loads(capsys.readouterr().out)
    scenario = load_scenario(os.path.join(CONFIG, 'paper.yaml'))
    assert list(got) == ['robust_adaptive', 'computed_torque', 'oracle', 'kinematic']
    assert got['oracle'] == metrics_of(simulate(scenario, 0.5, controller='oracle'))


def test_all_controllers_write_no_series(tmp_path):
    line = _one_error_line(_run(['paper', '--controller', 'all', '--csv', 'a.csv'],
                                cwd=tmp_path))
    assert '--csv and --npz write one run' in line


def test_usage(tmp_path):
    proc = _run([], cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.startswith('usage: simulate ')


def test_the_old_dispatcher_names_the_executables(tmp_path):
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.cli', 'demo'],
                          capture_output=True, text=True, cwd=tmp_path, env=source_env(),
                          timeout=60)
    assert proc.returncode == 2 and 'simulate, report, demo' in _one_error_line(proc)
