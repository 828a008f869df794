# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Scenario files: ROS parameter files read into validated settings (DESIGN section 7)."""

import glob
import os
import textwrap

from mobile_robot_control.core import params as P
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.scenario import default_scenario, load_scenario, \
    read_param_file, ScenarioError
import pytest

CONFIG = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'config')
SCENARIOS = sorted(glob.glob(os.path.join(CONFIG, '*.yaml')))


def _write(tmp_path, text, name='scenario.yaml'):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding='utf-8')
    return str(path)


def test_there_are_scenarios():
    names = {os.path.basename(p) for p in SCENARIOS}
    assert {'paper.yaml', 'uncertain.yaml'} <= names


@pytest.mark.parametrize('path', SCENARIOS, ids=os.path.basename)
def test_every_scenario_in_config_loads(path):
    scenario = load_scenario(path)
    assert set(scenario.values) == set(P.NODE_SPECS)
    scenario.reference()
    scenario.commander()
    scenario.plant()
    assert scenario.controller().kind in ('robust_adaptive', 'computed_torque', 'oracle',
                                          'kinematic')


def test_paper_scenario_has_the_paper_values():
    s = load_scenario(os.path.join(CONFIG, 'paper.yaml'))
    g = s.commander()
    assert (g.k1, g.k2, g.k3, g.v_max, g.w_max) == (10.0, 8.0, 20.0, 10.0, 5.0)
    assert s.controller().gains.k4 == (60.0, 60.0)
    ref = s.reference()
    assert (ref.shape, ref.v_r, ref.w_r) == ('circle', 0.5, 0.125)
    robot, nominal = s.plant().robot, s.controller().nominal
    assert (robot.mass, robot.inertia, robot.com_offset) == \
        (nominal.mass, nominal.inertia, nominal.com_offset)


def test_uncertain_scenario_differs_from_the_nominal_model():
    s = load_scenario(os.path.join(CONFIG, 'uncertain.yaml'))
    plant, nominal = s.plant(), s.controller().nominal
    assert plant.robot.mass > nominal.mass and plant.robot.inertia > nominal.inertia
    assert any(plant.friction.viscous) and any(plant.friction.coulomb)
    assert any(plant.disturbance.amplitude) and plant.disturbance.has_noise


def test_wildcard_section_applies_to_every_node(tmp_path):
    path = _write(tmp_path, """
        /**:
          ros__parameters:
            control_rate_hz: 50.0
            mass: 70.0
        plant_simulator:
          ros__parameters:
            inertia: 8.0
        """)
    s = load_scenario(path)
    for node in P.NODE_SPECS:
        assert s.values[node]['control_rate_hz'] == 50.0
    # A wildcard may carry another node's parameter: it lands where it is declared only.
    assert s.values['plant_simulator']['mass'] == 70.0
    assert 'mass' not in s.values['dynamic_controller']
    assert s.plant().robot.inertia == 8.0


def test_a_later_section_overrides_an_earlier_one_as_in_ros(tmp_path):
    # rclpy applies the matching sections in file order, a wildcard as much as a node name
    path = _write(tmp_path, """
        plant_simulator:
          ros__parameters:
            control_rate_hz: 200.0
            mass: 70.0
        /**:
          ros__parameters:
            control_rate_hz: 50.0
        dynamic_controller:
          ros__parameters:
            control_rate_hz: 25.0
        """)
    s = load_scenario(path)
    assert s.values['plant_simulator']['control_rate_hz'] == 50.0
    assert s.values['plant_simulator']['mass'] == 70.0
    assert s.values['dynamic_controller']['control_rate_hz'] == 25.0
    assert s.values['reference_cart']['control_rate_hz'] == 50.0


def test_a_repeated_section_key_adds_to_its_first_place(tmp_path):
    # rcl merges a repeated key (in one document or another) into the section first seen
    path = _write(tmp_path, """
        /**:
          ros__parameters:
            control_rate_hz: 50.0
        plant_simulator:
          ros__parameters:
            control_rate_hz: 200.0
        ---
        /**:
          ros__parameters:
            control_rate_hz: 25.0
        """)
    s = load_scenario(path)
    assert s.values['plant_simulator']['control_rate_hz'] == 200.0
    assert s.values['reference_cart']['control_rate_hz'] == 25.0


def test_nested_keys_become_dotted_names(tmp_path):
    path = _write(tmp_path, """
        plant_simulator:
          ros__parameters:
            friction:
              viscous: [1.0, 2.0]
              coulomb_speed: 0.05
            disturbance: {constant: [3.0, 4.0]}
        dynamic_controller:
          ros__parameters:
            nominal: {mass: 42.0}
        """)
    sections = read_param_file(path)
    assert sections['plant_simulator']['friction.viscous'] == [1.0, 2.0]
    assert sections['plant_simulator']['disturbance.constant'] == [3.0, 4.0]
    s = load_scenario(path)
    assert s.plant().friction.viscous == (1.0, 2.0)
    assert s.plant().friction.coulomb_speed == 0.05
    assert s.plant().disturbance.constant == (3.0, 4.0)
    assert s.controller().nominal.mass == 42.0


def test_namespaced_sections(tmp_path):
    path = _write(tmp_path, """
        /robot_1/plant_simulator:
          ros__parameters:
            mass: 80.0
        /robot_1/**:
          ros__parameters:
            control_rate_hz: 25.0
        """)
    assert load_scenario(path, namespace='robot_1').plant().robot.mass == 80.0
    assert load_scenario(path, namespace='/robot_1').control_rate_hz == 25.0
    other = load_scenario(path, namespace='robot_2')
    assert other.plant().robot.mass == 50.0 and other.control_rate_hz == 100.0


def test_default_scenario_is_the_paper_setting():
    s = default_scenario()
    assert s.commander().k1 == 10.0 and s.reference().shape == 'circle'
    assert s.values == {node: P.defaults(node) for node in P.NODE_SPECS}


def _bad(tmp_path, node, body):
    text = f'{node}:\n  ros__parameters:\n' + textwrap.indent(textwrap.dedent(body), '    ')
    return _write(tmp_path, text)


@pytest.mark.parametrize('node, body, name', [
    ('plant_simulator', 'mass: -1.0\n', 'mass'),
    ('plant_simulator', 'mass: 0.0\n', 'mass'),
    ('plant_simulator', 'mass: .nan\n', 'mass'),
    ('plant_simulator', 'wheel_radius: 0.0\n', 'wheel_radius'),
    ('plant_simulator', 'wheel_radius: heavy\n', 'wheel_radius'),
    ('plant_simulator', 'friction: {viscous: [1.0]}\n', 'friction.viscous'),
    ('plant_simulator', 'initial_pose: [0.0, 0.0]\n', 'initial_pose'),
    ('plant_simulator', 'mode: teleport\n', 'mode'),
    ('plant_simulator', 'disturbance: {seed: 1.5}\n', 'disturbance.seed'),
    ('plant_simulator', 'publish_clock: 1\n', 'publish_clock'),
    ('plant_simulator', 'masss: 50.0\n', 'masss'),
    ('kinematic_commander', 'k1: -10.0\n', 'k1'),
    ('kinematic_commander', 'k2: .inf\n', 'k2'),
    ('dynamic_controller', 'k4: [60.0, 60.0, 60.0]\n', 'k4'),
    ('dynamic_controller', 'gamma: [1.0, -1.0, 1.0, 1.0]\n', 'gamma'),
    ('dynamic_controller', 'gamma: 500.0\n', 'gamma'),
    ('dynamic_controller', 'controller: pid\n', 'controller'),
    ('dynamic_controller', 'law: misprinted\n', 'law'),
    ('dynamic_controller', 'nominal: {mass: -5.0}\n', 'nominal.mass'),
    ('dynamic_controller', 'mu_init: [2000.0, 0.0, 0.0, 0.0]\n', 'mu_init'),
    ('dynamic_controller', 'eps: 0.0\n', 'eps'),
    ('reference_cart', 'shape: triangle\n', 'shape'),
    ('reference_cart', 'shape: waypoints\nwaypoints: [0.0, 0.0, 1.0]\n', 'waypoints'),
    ('reference_cart', 'shape: waypoints\nwaypoints_file: missing.txt\n', 'waypoints_file'),
])
def test_invalid_parameter_in_a_file_names_itself(tmp_path, node, body, name):
    path = _bad(tmp_path, node, body)
    with pytest.raises(ParameterError) as err:
        load_scenario(path)
    assert err.value.name == name
    message = str(err.value)
    assert f"invalid parameter '{name}'" in message and '\n' not in message


def test_waypoints_file_is_relative_to_the_scenario(tmp_path):
    (tmp_path / 'square.txt').write_text('0 0\n1 0\n1 1\n', encoding='utf-8')
    path = _bad(tmp_path, 'reference_cart', 'shape: waypoints\nwaypoints_file: square.txt\n')
    assert load_scenario(path).reference().waypoints == (0.0, 0.0, 1.0, 0.0, 1.0, 1.0)


def test_with_values_checks_the_change():
    s = default_scenario()
    assert s.with_values('plant_simulator', mass=70.0).plant().robot.mass == 70.0
    with pytest.raises(ParameterError) as err:
        s.with_values('plant_simulator', mass=-70.0)
    assert err.value.name == 'mass'
    assert s.plant().robot.mass == 50.0  # the original is unchanged


@pytest.mark.parametrize('text, fragment', [
    ('plant_simulator:\n  ros__parameters: [1, 2\n', 'not valid YAML (line'),
    ('plant_simulator: {mass: 50.0}\n', "section 'plant_simulator' has no ros__parameters"),
    ('- 1\n- 2\n', 'expected "node_name: ros__parameters: ..." sections'),
    ('', 'expected "node_name: ros__parameters: ..." sections'),
])
def test_malformed_files_say_so_in_one_line(tmp_path, text, fragment):
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    message = str(err.value)
    assert fragment in message and path in message and '\n' not in message


def test_missing_file_names_the_file(tmp_path):
    path = str(tmp_path / 'nowhere.yaml')
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert path in str(err.value) and '\n' not in str(err.value)
