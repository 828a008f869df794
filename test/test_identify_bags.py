# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``identify`` on bags of the plant simulator with known truth (issue: identification, item 1).

The bags are the lockstep loop run offline and written with the package's MCAP writer in the
nodes' message types (``ident_runs.record_run``); ``identify`` reads them through the bag
reader, as the report does. The plants are those of ``uncertain.yaml`` and ``severe.yaml``
driven along the excitation reference, and ``excitation.yaml`` itself with sensor noise on
the odometry (seen by the controller too). A bag recorded over DDS: ``test_identify_dds.py``.
"""

import os
import subprocess

from conftest import CONFIG
from entry_points import command, source_env
from ident_runs import EXCITATION, record_run, scenario_for, truth
from mobile_robot_control.analysis.identify import identify_bag, window
from mobile_robot_control.bag.writer import BagWriter
from mobile_robot_control.core import identify as ID
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.param_file import load_scenarios
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
import numpy as np
import pytest
from std_msgs.msg import String

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

NOISE = (0.01, 0.02)   # odometry twist noise std [m/s, rad/s]
# what the issue asks: m within 3 %, I + m d^2 within 5 %, friction within 15 %
TOLERANCE = {'m': 0.03, 'I + m d^2': 0.05, 'f_v1': 0.15, 'f_c1': 0.15, 'f_v2': 0.15,
             'f_c2': 0.15}
RUNS = {
    # name: (scenario file, reference changes, odometry noise, seconds)
    'uncertain': ('uncertain.yaml', EXCITATION, (0.0, 0.0), 120.0),
    'severe': ('severe.yaml', EXCITATION, (0.0, 0.0), 120.0),
    'excitation': ('excitation.yaml', None, NOISE, 120.0),
    'no_yaw': ('excitation.yaml', dict(yaw_rate_amplitude=0.0), NOISE, 60.0),
}
_BAGS = {}
_IDENTIFIED = {}


def _bag(tmp_path_factory, name):
    """Record the run ``name`` once per session; return ``(path, scenario)``."""
    if name not in _BAGS:
        path_name, reference, noise, duration = RUNS[name]
        scenario = scenario_for(os.path.join(CONFIG, path_name), reference)
        path = str(tmp_path_factory.mktemp('ident') / f'{name}.mcap')
        record_run(scenario, duration, path, odom_noise=noise, seed=1)
        _BAGS[name] = (path, scenario)
    return _BAGS[name]


def _identified(tmp_path_factory, name):
    """Return ``(identification, scenario)`` of the run ``name`` (read and fitted once)."""
    if name not in _IDENTIFIED:
        path, scenario = _bag(tmp_path_factory, name)
        _IDENTIFIED[name] = (identify_bag(path)[0], scenario)
    return _IDENTIFIED[name]


@pytest.mark.parametrize('name', ['uncertain', 'severe', 'excitation'])
def test_identify_recovers_the_plant_within_tolerance_inside_its_intervals(
        tmp_path_factory, name):
    ident, scenario = _identified(tmp_path_factory, name)
    true = truth(scenario)
    for param, tol in TOLERANCE.items():
        est = ident[param]
        assert est.value == pytest.approx(true[param], rel=tol), param
        assert est.identified, (param, est.flags)
    for param, value in true.items():
        assert ident[param].covers(value), (param, ident[param], value)
    assert ident.condition_number < 10.0
    assert not ident.warnings


def test_the_disturbances_the_model_lacks_are_found(tmp_path_factory):
    ident, _ = _identified(tmp_path_factory, 'severe')
    (step,) = ident.components
    assert (step.kind, round(step.at, 2)) == ('step', 20.0)
    assert (step.force.value, step.torque.value) == pytest.approx((40.0, 6.0), rel=1e-3)
    ident, _ = _identified(tmp_path_factory, 'excitation')
    (sine,) = ident.components
    assert sine.kind == 'sinusoid' and sine.at == pytest.approx(0.2, rel=1e-4)
    assert (sine.force.value, sine.torque.value) == pytest.approx((20.0, 3.0), rel=0.02)
    # the twist's noise is estimated from what the input does not explain
    assert ident.twist_noise == pytest.approx(NOISE, rel=0.05)


def test_a_run_without_yaw_excitation_is_flagged_not_answered(tmp_path_factory):
    ident, scenario = _identified(tmp_path_factory, 'no_yaw')
    assert not ident['I + m d^2'].identified
    assert 'not excited' in ident['I + m d^2'].flags
    assert any(w.startswith('warning: I + m d^2 is not identified') for w in ident.warnings)
    # what the run did excite is still answered
    true = truth(scenario)
    for param in ('m', 'f_v1', 'f_c1'):
        assert ident[param].identified
        assert ident.value(param) == pytest.approx(true[param], rel=TOLERANCE[param])
    assert ident.nominal() == {'nominal.mass': ident.value('m')}


def test_odometry_and_commands_give_the_same_model(tmp_path_factory):
    """
    The default, joint_states, and odom with cmd_wrench give the same model.

    joint_states: the twist from the wheel speeds, (F, N) from the efforts (Bbar tau).
    """
    path, _ = _bag(tmp_path_factory, 'uncertain')
    by_joints, _ = _identified(tmp_path_factory, 'uncertain')
    by_odom, run = identify_bag(path, source='odom')
    assert run['hold'] == 'forward'
    for param in TOLERANCE:
        assert by_joints.value(param) == pytest.approx(by_odom.value(param), rel=1e-3), param


@pytest.mark.parametrize('name', ['uncertain', 'severe'])
def test_the_identified_nominal_model_tracks_at_least_as_well_as_the_shipped_one(
        tmp_path_factory, tmp_path, name):
    """The scenario's loop on its true plant, once with the shipped and once the identified."""
    ident, _ = _identified(tmp_path_factory, 'excitation' if name == 'uncertain' else 'severe')
    identified = tmp_path / 'identified.yaml'
    identified.write_text(ID.parameter_file(ident))
    shipped_path = os.path.join(CONFIG, f'{name}.yaml')
    shipped = load_scenario(shipped_path)
    merged = load_scenarios([shipped_path, str(identified)])
    assert merged.plant() == shipped.plant()
    assert merged.controller().nominal.mass == pytest.approx(shipped.plant().robot.mass,
                                                             rel=0.01)
    controllers = ['robust_adaptive'] + (['computed_torque'] if name == 'uncertain' else [])
    for controller in controllers:
        before = metrics_of(simulate(shipped, 60.0, controller=controller))
        after = metrics_of(simulate(merged, 60.0, controller=controller))
        for key in ('pos_err_rms_steady', 'vel_err_rms_steady'):
            assert after[key] <= before[key], (controller, key, before[key], after[key])


# --- the executable --------------------------------------------------------------------------

def _run(*args):
    return subprocess.run(command('identify') + [str(a) for a in args], capture_output=True,
                          text=True, env=source_env(), timeout=120)


def test_identify_prints_the_table_and_writes_the_files(tmp_path_factory, tmp_path):
    path, _ = _bag(tmp_path_factory, 'excitation')
    out, merged = tmp_path / 'identified.yaml', tmp_path / 'merged.yaml'
    scenario = os.path.join(CONFIG, 'uncertain.yaml')
    proc = _run(path, '--out', out, '--scenario', scenario, '--merged', merged)
    assert proc.returncode == 0, proc.stderr
    for text in ('I + m d^2', '95 % interval', 'condition number', 'kg m^2', 'sinusoid'):
        assert text in proc.stdout
    assert f'wrote {out}' in proc.stderr
    alone = load_scenario(str(out)).controller().nominal
    assert alone.mass == pytest.approx(65.0, rel=0.03)
    assert alone.inertia == pytest.approx(7.8, rel=0.05)
    one_file = load_scenario(str(merged))
    two_files = load_scenarios([scenario, str(out)])
    assert one_file.values == two_files.values


def test_identify_warns_about_what_the_run_does_not_identify(tmp_path_factory, tmp_path):
    path, _ = _bag(tmp_path_factory, 'no_yaw')
    out = tmp_path / 'identified.yaml'
    proc = _run(path, '--out', out)
    assert proc.returncode == 0, proc.stderr
    assert 'warning: I + m d^2 is not identified' in proc.stderr
    text = out.read_text()
    assert 'not identified, left to the scenario: nominal.inertia, nominal.com_offset' in text
    assert load_scenario(str(out)).controller().nominal.inertia == 6.0   # the default


def test_bad_input_is_one_line_and_exit_code_2(tmp_path):
    chatter = tmp_path / 'chatter.mcap'
    with BagWriter(str(chatter)) as w:
        w.write_message('/chatter', String(data='x'), 1000)
    wrong = tmp_path / 'wrong_types.mcap'  # odom and joint_states of other types
    with BagWriter(str(wrong)) as w:
        for topic in ('/odom', '/cmd_wrench', '/joint_states'):
            w.write_message(topic, String(data='x'), 1000)
    text = tmp_path / 'not.mcap'
    text.write_text('hello')
    for args, message in (([chatter], 'no /joint_states, nor /odom with /cmd_wrench'),
                          ([wrong, '--source', 'odom'],
                           '/odom is std_msgs/msg/String, not nav_msgs/msg/Odometry'),
                          ([wrong],
                           '/joint_states is std_msgs/msg/String, not sensor_msgs/msg/JointState'),
                          ([chatter, '--source', 'odom'], 'no /odom or /cmd_wrench messages'),
                          ([text], 'not an MCAP file'),
                          ([tmp_path / 'missing.mcap'], 'no such file'),
                          ([chatter, '--cutoff', '0'], '--cutoff must be > 0'),
                          ([chatter, '--max-slip', '0'], '--max-slip must be > 0')):
        proc = _run(*args)
        assert proc.returncode == 2, (args, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith('error: '), proc.stderr
        assert message in lines[0], proc.stderr


def test_a_window_of_the_run():
    t = np.arange(0.0, 10.0, 0.5)
    run = {'t': t, 'twist': np.zeros((len(t), 2)), 't_u': t, 'wrench': np.ones((len(t), 2)),
           'hold': 'forward', 'source': ''}
    part = window(run, start_s=2.0, end_s=4.0)
    assert part['t'].tolist() == [2.0, 2.5, 3.0, 3.5, 4.0]
    assert part['t_u'][0] <= 2.0 and part['t_u'][-1] == 4.0   # the command acting at 2 s
    assert window(run) is run
