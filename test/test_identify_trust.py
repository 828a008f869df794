# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``identify`` as a new user meets it: a robot the package has never seen, files as first files are.

The robot: a 300 kg platform on 0.25 m wheels, 0.4 m half axle, with 150 N m motors that
only the plant knows (the controller's own section sets no torque limit and keeps the
package's wheel geometry, 0.165 m and 0.28 m), along a 30 s excitation. Its start-up asks
for far more torque than the motors give, so the commanded wrench is not what acted. The
bags are the lockstep loop run offline in the nodes' message types (``ident_runs``), with
the plant's description latched as the plant node publishes it, or without it.
"""

import subprocess

from entry_points import command, source_env
from ident_runs import record_run, scenario_for, truth
from mobile_robot_control.analysis import identify
from mobile_robot_control.core.scenario import load_scenario
import pytest

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

PLATFORM = '''
/**:
  ros__parameters:
    time_mode: lockstep
    control_rate_hz: 100.0
    shape: excitation
    v_r: 0.0
    speed_amplitude: 0.6
    yaw_rate_amplitude: 0.8
    period_s: 30.0
    initial_pose_r: [0.0, 0.0, 0.0]
    reference_accel_required: true
dynamic_controller:
  ros__parameters:
    nominal:
      mass: 250.0
      inertia: 35.0
      com_offset: 0.1
    k4: [1000.0, 150.0]
plant_simulator:
  ros__parameters:
    mass: 300.0
    inertia: 40.0
    com_offset: 0.1
    wheel_radius: 0.25
    wheel_separation: 0.8
    wheel_torque_limit: 150.0
    friction:
      viscous: [30.0, 6.0]
      coulomb: [60.0, 12.0]
    initial_pose: [-0.3, -0.3, 0.0]
'''
STANDING = PLATFORM.replace('shape: excitation', 'shape: circle\n    w_r: 0.0') \
    .replace('initial_pose: [-0.3, -0.3, 0.0]', 'initial_pose: [0.0, 0.0, 0.0]')
WHEELS_ONLY = '''
wheel_odometry:
  ros__parameters:
    wheel_radius: 0.25
    wheel_separation: 0.8
'''
CONTROLLER_ONLY = '''
dynamic_controller:
  ros__parameters:
    nominal:
      mass: 250.0
'''
DURATION_S = 30.0


@pytest.fixture(scope='module')
def files(tmp_path_factory):
    """Write the scenario files and record the bags: ``{name: path}``."""
    d = tmp_path_factory.mktemp('platform')
    out = {}
    for name, text in (('platform', PLATFORM), ('standing', STANDING),
                       ('wheels_only', WHEELS_ONLY), ('controller_only', CONTROLLER_ONLY)):
        out[name] = str(d / f'{name}.yaml')
        with open(out[name], 'w', encoding='utf-8') as f:
            f.write(text)
    platform = scenario_for(out['platform'])
    for name, kwargs in (('run', {}), ('run_undescribed', {'description': False}),
                         ('joints_undescribed', {'description': False,
                                                 'topics': ('/joint_states',)})):
        out[name] = str(d / f'{name}.mcap')
        record_run(platform, DURATION_S, out[name], **kwargs)
    out['still'] = str(d / 'still.mcap')
    record_run(scenario_for(out['standing']), 10.0, out['still'])
    return out


@pytest.fixture(scope='module')
def true_model(files):
    return truth(load_scenario(files['platform']))


def _identify(capsys, *args):
    """Run ``identify`` in this process: ``(exit code, stdout, stderr lines)``."""
    code = identify.main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err.strip().splitlines()


def _close(ident_file, true_model):
    nominal = load_scenario(str(ident_file)).controller().nominal
    assert nominal.mass == pytest.approx(true_model['m'], rel=0.03)
    assert nominal.inertia == pytest.approx(true_model['I'], rel=0.05)
    assert nominal.com_offset == pytest.approx(true_model['d'], rel=0.05)


def test_by_default_what_the_wheels_received_and_saturation_is_named(
        files, true_model, capsys, tmp_path):
    """The default source is the wheels' efforts; the saturated start is left out, named."""
    out = tmp_path / 'identified.yaml'
    code, text, err = _identify(capsys, files['run'], '--out', out)
    assert code == 0, err
    assert '/joint_states' in text.splitlines()[0]
    assert 'wheel radius 0.25 m, half axle 0.4 m' in text.splitlines()[0]
    assert 'left out:' in text and 'saturated' in text, text
    assert 'disturbance found' not in text, 'no disturbance is invented'
    _close(out, true_model)


def test_the_commanded_wrench_is_clipped_to_the_known_motors(
        files, true_model, capsys, tmp_path):
    """``--source odom``: what was commanded, with the samples beyond the motors left out."""
    out = tmp_path / 'identified.yaml'
    code, text, err = _identify(capsys, files['run'], '--source', 'odom', '--out', out)
    assert code == 0, err
    assert 'left out:' in text and 'saturated' in text, text
    assert 'disturbance found' not in text, 'no disturbance is invented'
    _close(out, true_model)


def test_the_scenario_gives_the_robots_own_geometry_not_the_controllers(
        files, true_model, capsys, tmp_path):
    out = tmp_path / 'identified.yaml'
    code, text, err = _identify(capsys, files['run_undescribed'], '--source', 'joint_states',
                                '--scenario', files['platform'], '--out', out)
    assert code == 0, err
    assert 'wheel radius 0.25 m, half axle 0.4 m' in text.splitlines()[0], text
    _close(out, true_model)
    # a file with the robot's wheel odometry only is read for those values
    code, text, err = _identify(capsys, files['joints_undescribed'], '--scenario',
                                files['wheels_only'], '--out', out)
    assert code == 0, err
    _close(out, true_model)
    # and the explicit options
    code, text, err = _identify(capsys, files['joints_undescribed'], '--wheel-radius', '0.25',
                                '--wheel-separation', '0.8', '--out', out)
    assert code == 0, err
    _close(out, true_model)


def _run(*args):
    return subprocess.run(command('identify') + [str(a) for a in args], capture_output=True,
                          text=True, env=source_env(), timeout=120)


@pytest.mark.parametrize('extra', [(), ('--scenario', 'controller_only')])
def test_without_the_geometry_one_line_and_nothing_written(files, tmp_path, extra):
    out = tmp_path / 'identified.yaml'
    extra = tuple(files.get(a, a) for a in extra)
    proc = _run(files['joints_undescribed'], '--out', out, *extra)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and 'wheel radius' in lines[0], \
        lines
    assert not out.exists()


def test_a_robot_standing_still_is_one_line(files, tmp_path):
    out = tmp_path / 'identified.yaml'
    proc = _run(files['still'], '--out', out)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('error: ') and 'standing still' in lines[0], \
        lines
    assert not out.exists()
