# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
diff_drive_controller's names for the quantities it shares with the nodes.

Every node that has one of diff_drive_controller's quantities takes it by that controller's
name (``wheel_separation``, ``left_wheel_names``, ``odom_frame_id``, ``enable_odom_tf``,
``cmd_vel_timeout``, ...), while the core keeps the paper's symbols (``half_axle_length`` is
``R``, half of ``wheel_separation``, exactly). A name the package used before is refused
with its new one, in a parameter file (offline and at a node's start) and in a ``-p``: one
line and exit status 2, no alias kept.
"""

import subprocess

import pytest

from entry_points import command, run_in_process, source_env
from mobile_robot_control.core import spec as S
from mobile_robot_control.core.dynamic import NominalParams
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.model import PlantConfig, RobotParams
from mobile_robot_control.core.scenario import load_scenario

ODOMETRY = ['wheel_radius', 'wheel_separation', 'left_wheel_names', 'right_wheel_names',
            'odom_frame_id', 'base_frame_id', 'enable_odom_tf', 'pose_covariance_diagonal',
            'twist_covariance_diagonal']
LIMITS = [f'{axis}.{limit}' for axis in ('linear.x', 'angular.z')
          for limit in ('max_velocity', 'min_velocity', 'max_acceleration',
                        'max_deceleration', 'max_jerk')]
DIFF_DRIVE = {   # diff_drive_controller's names, in each of our nodes that has the quantity
    'plant_simulator': ODOMETRY,
    'wheel_odometry': ODOMETRY,
    'dynamic_controller': ['nominal.wheel_radius', 'nominal.wheel_separation',
                           'left_wheel_names', 'right_wheel_names', 'odom_frame_id',
                           'base_frame_id', 'cmd_vel_timeout'] + LIMITS,
    'kinematic_commander': ['odom_frame_id', 'base_frame_id', 'linear.x.max_velocity',
                            'linear.x.min_velocity', 'angular.z.max_velocity',
                            'angular.z.min_velocity'],
    'reference_cart': ['odom_frame_id', 'base_frame_id', 'enable_odom_tf'],
    'path_visualizer': ['wheel_radius', 'wheel_separation'],
    'viewer': ['wheel_radius', 'wheel_separation'],
}


@pytest.mark.parametrize('node', sorted(DIFF_DRIVE))
def test_each_node_takes_diff_drive_controllers_names_and_no_old_one(node):
    declared = {s.name for s in S.ALL_SPECS[node]}
    assert set(DIFF_DRIVE[node]) <= declared, sorted(set(DIFF_DRIVE[node]) - declared)
    assert not declared & set(S.RENAMED), sorted(declared & set(S.RENAMED))


def test_the_core_keeps_the_papers_half_axle_exactly():
    """``R`` is half of ``wheel_separation`` both ways, exactly; its bounds are the parameter's."""
    for separation in (0.56, 0.7, 0.16, 0.123456789):
        values = dict(S.defaults('plant_simulator'), wheel_separation=separation)
        robot = RobotParams.from_values(values)
        assert robot.half_axle_length * 2.0 == separation
        nominal = NominalParams.from_values({**S.defaults('dynamic_controller'),
                                             'nominal.wheel_separation': separation})
        assert nominal.half_axle_length * 2.0 == separation
    assert RobotParams().half_axle_length == S.WHEEL_SEPARATION / 2
    with pytest.raises(ParameterError, match="'wheel_separation': must be >= 0.0002"):
        RobotParams(half_axle_length=-0.1)


def test_the_wheel_names_give_the_cores_right_left_pair_and_must_differ():
    config = PlantConfig(left_wheel_names=('wl',), right_wheel_names=('wr',))
    assert config.wheel_joints == ('wr', 'wl')
    with pytest.raises(ParameterError, match="'right_wheel_names': the left wheel is joint"):
        PlantConfig(left_wheel_names=('w',), right_wheel_names=('w',))
    with pytest.raises(ParameterError, match="'left_wheel_names': expected 1 joint names"):
        S.check_values('wheel_odometry', {'left_wheel_names': ['a', 'b']})


def _file(tmp_path, section, name, value):
    path = tmp_path / 'old.yaml'
    path.write_text(f'{section}:\n  ros__parameters:\n    {name}: {value}\n')
    return path


@pytest.mark.parametrize('old', sorted(S.RENAMED))
def test_a_file_with_an_old_name_is_refused_with_the_new_one(tmp_path, old):
    new = S.RENAMED[old]
    new = new.split()[0] if isinstance(new, str) else next(iter(new.values()))
    for section in ('/**', 'plant_simulator'):
        with pytest.raises(ParameterError, match=f"'{old}': renamed {new}"):
            load_scenario(str(_file(tmp_path, section, old, '1.0')))
    with pytest.raises(ParameterError, match=f"'{old}': renamed {new}"):
        S.check_values('plant_simulator', {old: 1.0})


def test_simulate_with_an_old_scenario_file_is_one_line_and_exit_2(tmp_path):
    path = _file(tmp_path, '/**', 'half_axle_length', '0.28')
    proc = run_in_process('simulate', [str(path)])
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "'half_axle_length': renamed wheel_separation" in lines[0], \
        proc.stderr


@pytest.mark.ros
def test_a_node_given_an_old_name_says_the_new_one_and_exits_2(tmp_path):
    """As processes, side by side: a ``-p`` and a parameter file, on the nodes that had them."""
    old_file = _file(tmp_path, '/**', 'publish_tf', 'false')
    cases = [('plant_simulator', ['-p', 'half_axle_length:=0.28'], 'wheel_separation'),
             ('dynamic_controller', ['-p', 'nominal.half_axle_length:=0.28'],
              'nominal.wheel_separation'),
             ('dynamic_controller', ['-p', 'input_timeout_s:=0.2'], 'cmd_vel_timeout'),
             ('kinematic_commander', ['-p', 'input_timeout_s:=0.2'], 'reference_timeout'),
             ('wheel_odometry', ['-p', 'wheel_joints:=[r, l]'], 'left_wheel_names'),
             ('reference_cart', ['-p', 'world_frame_id:=map'], 'odom_frame_id'),
             ('wheel_odometry', ['--params-file', str(old_file)], 'enable_odom_tf')]
    procs = [subprocess.Popen(command(node) + ['--ros-args', *args], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, env=source_env())
             for node, args, _ in cases]
    for (node, args, new), proc in zip(cases, procs):
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 2, (node, args, err)
        assert out == '' and err.count('\n') == 1 and err.startswith('error: '), err
        assert f'renamed {new}' in err, (node, err)
