# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Scenario files: ROS parameter files read into validated settings (DESIGN section 7)."""

import glob
import math
import os
import textwrap

from mobile_robot_control.core import params as P
from mobile_robot_control.core import spec as S
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.scenario import default_scenario, load_scenario, node_tables, \
    parse_value, read_param_file, ros_type, ScenarioError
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


def _restated(path):
    """Return the names ``path`` sets to the default of every node that declares them."""
    tables = node_tables()
    found = []
    for key, values in read_param_file(path).items():
        owners = list(tables) if '*' in key else [key.rsplit('/', 1)[-1]]
        for name, value in values.items():
            defaults = [s.default for n in owners for s in tables.get(n, []) if s.name == name]
            if defaults and all(_same(d, value) for d in defaults):
                found.append(name)
    return found


def _same(a, b):
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return list(a) == list(b)
    return type(a) is type(b) and a == b


@pytest.mark.parametrize('path', SCENARIOS, ids=os.path.basename)
def test_a_scenario_sets_only_what_differs_from_the_defaults(path):
    """
    A shipped scenario states what makes it itself; a default restated would hide that.

    (``config/ros2_control/robot.yaml`` is not a scenario but the template of a real robot:
    it lists the numbers a user replaces by their robot's.)
    """
    assert _restated(path) == [], 'these restate a default: remove them'


def test_the_restated_check_finds_a_restated_default(tmp_path):
    path = _write(tmp_path, """\
        /**:
          ros__parameters:
            k1: 10.0
            nominal:
              mass: 50.0
            mass: 60.0
            shape: circle
        """)
    assert _restated(path) == ['k1', 'nominal.mass', 'shape']


def test_paper_scenario_has_the_paper_values():
    s = load_scenario(os.path.join(CONFIG, 'paper.yaml'))
    g = s.commander()
    assert (g.k1, g.k2, g.k3) == (10.0, 8.0, 20.0)
    # not the paper's V_max = 10 m/s, W_max = 5 rad/s: more than the robot's tyres follow
    assert (g.v_max, g.w_max) == (1.0, 1.5)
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


# --- read as rcl reads it (test_yaml_rules.py checks these rules against rclpy itself) -------

@pytest.mark.parametrize('text, value', [
    ('1e-4', 1e-4), ('1.0e-4', 1e-4), ('.5', 0.5), ('5.', 5.0), ('1E3', 1000.0),
    ('-0.5', -0.5), ('08', 8.0), ('0x1p3', 8.0), ('1e308', 1e308),
    ('.inf', math.inf), ('-.Inf', -math.inf), ('inf', math.inf), ('Infinity', math.inf),
    ('65', 65), ('-3', -3), ('+3', 3), ('0x10', 16), ('010', 8), ('9223372036854775807',
                                                                  2 ** 63 - 1),
    ('9223372036854775808', 9.223372036854775808e18),
    ('true', True), ('True', True), ('yes', True), ('Y', True), ('on', True), ('ON', True),
    ('false', False), ('no', False), ('n', False), ('Off', False),
    ('"true"', 'true'), ("'65'", '65'), ('"1e-4"', '1e-4'), ('!!str 5', '5'), ('! 5', 5),
    ('!!float 65', 65), ('tRue', 'tRue'), ('heavy', 'heavy'), ('~', '~'), ('null', 'null'),
    ('1_000', '1_000'), ('0o10', '0o10'), ('1e400', '1e400'), ('1e-310', '1e-310'),
    ('.iNf', '.iNf'), ('-.nan', '-.nan'), ('2024-01-01', '2024-01-01'), ('1:30', '1:30'),
    ('[1, 2]', [1, 2]), ('[1.0, 2.0]', [1.0, 2.0]), ('[1e-4, .5]', [1e-4, 0.5]),
    ('[y, off]', [True, False]), ('[a, "b"]', ['a', 'b']), ('[]', None),
])
def test_scalars_and_lists_are_typed_as_rcl_types_them(text, value):
    got = parse_value(text)
    assert got == value and ros_type(got) == ros_type(value)


@pytest.mark.parametrize('text', ['.nan', '.NaN', 'nan', '-nan', 'NaN', 'nan(1)'])
def test_nan_spellings(text):
    assert math.isnan(parse_value(text))


@pytest.mark.parametrize('text, fragment', [
    ('', "parameter 'value' has no value"),
    ('[1, 2.0]', 'mixes integer and double elements: ROS takes only lists of one type '
                 '(write 1.0, not 1, in a list of doubles)'),
    ('[a, 1]', 'mixes string and integer'),
    ('[1, true]', 'mixes integer and bool'),
    ('[1, [2]]', 'a list of lists or of mappings is not a parameter value'),
    ('{a: 1}', 'a mapping is not a parameter value'),
])
def test_values_rcl_refuses_are_refused(text, fragment):
    with pytest.raises(ScenarioError) as err:
        parse_value(text)
    assert fragment in str(err.value)


def test_a_float_written_1e_4_is_a_double(tmp_path):
    path = _bad(tmp_path, 'dynamic_controller', 'sigma: 1e-4\neps: .5e-3\n')
    values = load_scenario(path).values['dynamic_controller']
    assert values['sigma'] == 1e-4 and values['eps'] == 5e-4


def test_an_integer_for_a_double_is_refused_with_the_nodes_message(tmp_path):
    path = _bad(tmp_path, 'plant_simulator', 'mass: 65\n')
    with pytest.raises(ParameterError) as err:
        load_scenario(path)
    assert err.value.name == 'mass'
    # what the node prints (after 'error: ') on start-up, and how to write it
    assert str(err.value) == (
        "invalid parameter 'mass': Trying to set parameter 'mass' to '65' of type 'INTEGER', "
        "expecting type 'DOUBLE': mass; write 65.0: ROS does not turn an integer into a double")


@pytest.mark.parametrize('node, body, name, fragment', [
    ('plant_simulator', 'friction: {viscous: [1, 2]}\n', 'friction.viscous',
     "to '[1, 2]' of type 'INTEGER_ARRAY', expecting type 'DOUBLE_ARRAY': friction.viscous; "
     'write [1.0, 2.0]'),
    ('plant_simulator', 'disturbance: {seed: 1.0}\n', 'disturbance.seed',
     "to '1.0' of type 'DOUBLE', expecting type 'INTEGER': disturbance.seed; write 1"),
    ('plant_simulator', 'publish_clock: 1\n', 'publish_clock',
     "of type 'INTEGER', expecting type 'BOOL': publish_clock; write true or false"),
    ('plant_simulator', 'mode: 5\n', 'mode',
     "expecting type 'STRING': mode; quote it to make it a string"),
    ('plant_simulator', 'wheel_radius: heavy\n', 'wheel_radius',
     "to 'heavy' of type 'STRING', expecting type 'DOUBLE'"),
    ('plant_simulator', 'initial_pose: 0.0\n', 'initial_pose',
     "expecting type 'DOUBLE_ARRAY': initial_pose; write a list: [0.0, ...]"),
    ('plant_simulator', 'use_sim_time: 1\n', 'use_sim_time', "expecting type 'BOOL'"),
    ('dynamic_controller', "sigma: '1e-4'\n", 'sigma',
     "to '1e-4' of type 'STRING', expecting type 'DOUBLE'"),
    ('dynamic_controller', 'k4: [60, 60]\n', 'k4', 'write [60.0, 60.0]'),
    ('reference_cart', 'shape: on\n', 'shape',
     "to 'True' of type 'BOOL', expecting type 'STRING': shape; quote it"),
    ('kinematic_commander', 'k1: 10\n', 'k1', 'write 10.0'),
])
def test_a_value_of_another_type_is_refused(tmp_path, node, body, name, fragment):
    with pytest.raises(ParameterError) as err:
        load_scenario(_bad(tmp_path, node, body))
    assert err.value.name == name
    assert fragment in str(err.value) and '\n' not in str(err.value)


def test_a_list_not_set_keeps_the_default(tmp_path):
    path = _write(tmp_path, """
        /**:
          ros__parameters:
            mass: 70.0
        plant_simulator:
          ros__parameters:
            friction: {viscous: []}
        """)
    values = load_scenario(path).values['plant_simulator']
    assert values['friction.viscous'] == [0.0, 0.0] and values['mass'] == 70.0


@pytest.mark.parametrize('key', ['dynamic_controler', '/robot_1/dynamic_controler'])
def test_an_unknown_node_section_names_itself_and_the_nodes(tmp_path, key):
    path = _bad(tmp_path, key, 'sigma: 0.001\n')
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    message = str(err.value)
    assert f"section '{key}': no node is called 'dynamic_controler' (did you mean " \
           'dynamic_controller?)' in message
    assert all(node in message for node in P.NODE_SPECS)
    assert path in message and '\n' not in message


def test_an_unknown_parameter_names_itself_and_lists_the_nodes_parameters(tmp_path):
    with pytest.raises(ParameterError) as err:
        load_scenario(_bad(tmp_path, 'plant_simulator', 'masss: 50.0\n'))
    message = str(err.value)
    assert message.startswith("invalid parameter 'masss': unknown parameter of plant_simulator "
                              '(did you mean mass?); its parameters are ')
    assert all(s.name in message for s in P.PLANT) and '\n' not in message


def test_an_unknown_parameter_in_another_namespace_is_refused_too(tmp_path):
    path = _bad(tmp_path, '/robot_1/plant_simulator', 'inertai: 6.0\n')
    with pytest.raises(ParameterError) as err:
        load_scenario(path, namespace='robot_2')
    assert err.value.name == 'inertai'


def test_a_wildcard_may_carry_any_nodes_parameter_but_not_an_unknown_one(tmp_path):
    load_scenario(_bad(tmp_path, '/**', 'sigma: 0.01\nmass: 60.0\nk1: 5.0\n'))
    with pytest.raises(ParameterError) as err:
        load_scenario(_bad(tmp_path, '/**', 'contrl_rate_hz: 50.0\n'))
    assert err.value.name == 'contrl_rate_hz'
    assert "not a parameter of any node (section '/**') (did you mean control_rate_hz?)" \
        in str(err.value)


@pytest.mark.parametrize('text, fragment', [
    ('plant_simulator:\n  ros__parameters:\n    mass:\n', "line 3: parameter 'mass' has no value"),
    ('plant_simulator:\n  ros__parameters:\n    friction: {viscous: [1, 2.0]}\n',
     "line 3: list 'friction.viscous' mixes integer and double elements"),
    ('plant_simulator:\n  ros__parameters:\n    initial_pose: [[0.0, 0.0], [0.0]]\n',
     'a list of lists or of mappings is not a parameter value'),
    ('plant_simulator:\n  ros__parameters:\n    mass: &m 50.0\n    inertia: *m\n',
     'line 4: aliases (*name) are not supported by ROS'),
    ('plant_simulator:\n  ros__parameters:\n    mass: 50\n    mass: 50.0\n',
     "parameter 'mass' is given twice in one section, as integer and as double"),
    ('plant_*:\n  ros__parameters:\n    mass: 50.0\n',
     "section 'plant_*': node name must not contain characters other than alphanumerics"),
    ('/robot-1/plant_simulator:\n  ros__parameters:\n    mass: 50.0\n',
     "section '/robot-1/plant_simulator': namespace must not contain characters other"),
    ('/1/plant_simulator:\n  ros__parameters:\n    mass: 50.0\n',
     'namespace must not have a token that starts with a number'),
    ('//plant_simulator:\n  ros__parameters:\n    mass: 50.0\n', 'repeated forward slash'),
    ('ros__parameters:\n  mass: 50.0\n', 'ros__parameters before any node name'),
    ('plant_simulator:\n  ros__parameters:\n    mass: 50.0\n  ros__parameters:\n    k: 1\n',
     "section 'plant_simulator' has ros__parameters twice"),
    ('plant_simulator:\n  ros__parameters:\n    ? [a]\n    : 1\n', 'a key must be a name'),
    ('plant_simulator:\n  ros__parameters:\n    disturbance: {}\n    mass: 50.0\n',
     "line 3: parameter 'disturbance' is an empty mapping {}: rcl misreads it"),
])
def test_what_rcl_refuses_is_refused_in_one_line(tmp_path, text, fragment):
    path = _write(tmp_path, text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    message = str(err.value)
    assert fragment in message and path in message and '\n' not in message


def test_quoted_values_and_bool_words(tmp_path):
    path = _write(tmp_path, """
        reference_cart:
          ros__parameters:
            shape: 'waypoints'
            waypoints: [0.0, 0.0, 1.0, 0.0]
            teleop_stamped: yes
        plant_simulator:
          ros__parameters:
            publish_clock: Off
            odom_frame_id: "on"
        """)
    s = load_scenario(path)
    assert s.values['reference_cart']['teleop_stamped'] is True
    assert s.values['plant_simulator']['publish_clock'] is False
    assert s.values['plant_simulator']['odom_frame_id'] == 'on'


@pytest.mark.parametrize('key, namespace, applies', [
    ('/*', '', True), ('/*', 'robot_1', False), ('*', '', True),
    ('/robot_1/*', 'robot_1', True), ('/*/plant_simulator', 'robot_1', True),
    ('/*/plant_simulator', '', False), ('/**/plant_simulator', '', True),
    ('**/plant_simulator', '/robot_1', True), ('/robot_1/**', 'robot_1', True),
    ('/robot_1/**', '', False), ('/robot_1/**/plant_simulator', 'robot_1', True),
    ('/**/robot_1/*', 'a/robot_1', True), ('/robot_2/*', 'robot_1', False),
])
def test_wildcards_match_as_in_rcl(tmp_path, key, namespace, applies):
    path = _bad(tmp_path, f"'{key}'", 'mass: 80.0\n')  # * starts an alias unquoted
    mass = load_scenario(path, namespace=namespace).values['plant_simulator']['mass']
    assert mass == (80.0 if applies else 50.0)


def test_nested_section_keys_are_namespaces(tmp_path):
    path = _write(tmp_path, """
        robot_1:
          plant_simulator:
            ros__parameters:
              mass: 80.0
          '**':
            ros__parameters:
              control_rate_hz: 25.0
        """)
    assert set(read_param_file(path)) == {'robot_1/plant_simulator', 'robot_1/**'}
    s = load_scenario(path, namespace='/robot_1')
    assert s.plant().robot.mass == 80.0 and s.control_rate_hz == 25.0
    assert load_scenario(path).plant().robot.mass == 50.0


def test_every_document_of_the_file_counts(tmp_path):
    path = _write(tmp_path, """
        plant_simulator:
          ros__parameters:
            mass: 80.0
        ---
        dynamic_controller:
          ros__parameters:
            nominal: {mass: 80.0}
        """)
    s = load_scenario(path)
    assert s.plant().robot.mass == 80.0 and s.controller().nominal.mass == 80.0


def test_the_known_nodes_include_the_other_executables_tables(tmp_path, monkeypatch):
    # the recorder's and player's tables (ALL_SPECS) make their sections known
    recorder = [P.ParamSpec('output', '', 'path'), P.ParamSpec('overwrite', False, 'replace')]
    monkeypatch.setattr(S, 'ALL_SPECS', {**S.NODE_SPECS, 'recorder': recorder}, raising=False)
    assert 'recorder' in node_tables()
    load_scenario(_bad(tmp_path, 'recorder', 'output: run.mcap\n'))
    with pytest.raises(ParameterError) as err:
        load_scenario(_bad(tmp_path, 'recorder', 'outptu: run.mcap\n'))
    assert 'unknown parameter of recorder (did you mean output?)' in str(err.value)
    with pytest.raises(ParameterError) as err:
        load_scenario(_bad(tmp_path, 'recorder', 'overwrite: 1\n'))
    assert "expecting type 'BOOL'" in str(err.value)
