# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The schema text, QoS YAML and type hash rosbag2 (Jazzy) stores, built from .msg files."""

import os
import re

from mcap.reader import make_reader
import pytest
from rclpy.duration import Duration, Infinite
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, \
    ReliabilityPolicy
from ros_helpers import FIXTURE_BAG, hand_schema, SEPARATOR

from mobile_robot_control.bag import schema
from mobile_robot_control.bag.reader import parse_qos_profiles


def test_twist_stamped_schema_is_msg_text_then_sorted_depth_first_dependencies():
    # TwistStamped uses geometry_msgs/Twist and std_msgs/Header (sorted); Twist uses
    # Vector3 (written 'Vector3': same package); Header uses builtin_interfaces/Time.
    expected = hand_schema('geometry_msgs/TwistStamped', [
        'geometry_msgs/Twist', 'geometry_msgs/Vector3', 'std_msgs/Header',
        'builtin_interfaces/Time'])
    assert schema.schema_text('geometry_msgs/msg/TwistStamped') == expected
    assert schema.message_definition('geometry_msgs/msg/TwistStamped').encoding == 'ros2msg'
    assert expected.startswith('# A twist with reference coordinate frame and timestamp\n')
    assert '\n\n' + '=' * 80 + '\nMSG: geometry_msgs/Twist\n' in expected


def test_odometry_schema_by_hand():
    expected = hand_schema('nav_msgs/Odometry', [
        'geometry_msgs/PoseWithCovariance', 'geometry_msgs/Pose', 'geometry_msgs/Point',
        'geometry_msgs/Quaternion', 'geometry_msgs/TwistWithCovariance',
        'geometry_msgs/Twist', 'geometry_msgs/Vector3', 'std_msgs/Header',
        'builtin_interfaces/Time'])
    assert schema.schema_text('nav_msgs/msg/Odometry') == expected
    # each dependency once, although Pose and Twist both reach geometry_msgs types
    assert expected.count('MSG: ') == 9


@pytest.mark.parametrize('type_name, deps', [
    ('rosgraph_msgs/msg/Clock', ['builtin_interfaces/Time']),
    ('sensor_msgs/msg/JointState', ['std_msgs/Header', 'builtin_interfaces/Time']),
    ('geometry_msgs/msg/WrenchStamped', ['geometry_msgs/Wrench', 'geometry_msgs/Vector3',
                                         'std_msgs/Header', 'builtin_interfaces/Time']),
    ('geometry_msgs/msg/AccelStamped', ['geometry_msgs/Accel', 'geometry_msgs/Vector3',
                                        'std_msgs/Header', 'builtin_interfaces/Time']),
    # constants and a relative name of the same package (NavSatStatus)
    ('sensor_msgs/msg/NavSatFix', ['sensor_msgs/NavSatStatus', 'std_msgs/Header',
                                   'builtin_interfaces/Time']),
    # bounded arrays of messages (FloatingPointRange[<=1])
    ('rcl_interfaces/msg/ParameterDescriptor', ['rcl_interfaces/FloatingPointRange',
                                                'rcl_interfaces/IntegerRange']),
    # bounded strings (string<=256) are primitives
    ('rmw_dds_common/msg/NodeEntitiesInfo', ['rmw_dds_common/Gid']),
    ('builtin_interfaces/msg/Time', []),
])
def test_schema_of_other_types(type_name, deps):
    package, _, name = type_name.split('/')
    assert schema.schema_text(type_name) == hand_schema(f'{package}/{name}', deps)


def test_schema_accepts_the_short_type_name():
    assert schema.schema_text('std_msgs/Header') == schema.schema_text('std_msgs/msg/Header')


def test_dependency_parser_ignores_comments_constants_and_primitives():
    text = ('# geometry_msgs/Fake commented out\n'
            'uint8 MODE_A=1\n'
            'string NAME="x y"\n'
            'string<=10 bounded\n'
            '  Point[] points  # indented, relative\n'
            'geometry_msgs/Vector3[<=3] vs\n'
            'float64[9] covariance\n'
            '\n'
            'builtin_interfaces/Time stamp\n'
            'int32 value 5\n'
            'wstring<=4 w\n')
    assert schema.msg_dependencies(text, 'my_msgs') == [
        'builtin_interfaces/Time', 'geometry_msgs/Vector3', 'my_msgs/Point']


def test_schema_matches_a_real_rosbag2_file():
    if not os.path.isfile(FIXTURE_BAG):
        pytest.skip(f'external fixture folder absent: {os.path.dirname(FIXTURE_BAG)}')
    with open(FIXTURE_BAG, 'rb') as f:
        recorded = next(iter(make_reader(f).get_summary().schemas.values()))
    ours = schema.schema_text('geometry_msgs/msg/TwistStamped')
    assert recorded.name == 'geometry_msgs/msg/TwistStamped'
    assert recorded.encoding == 'ros2msg'
    names = re.compile(r'^MSG: (\S+)$', re.M)
    # Humble's comments differ; the layout (sections, their order and fields) is the same.
    assert names.findall(recorded.data.decode()) == names.findall(ours)

    def fields(text):
        return [[ln.split('#')[0].split() for ln in section.splitlines()
                 if ln.split('#')[0].strip() and not ln.startswith('MSG: ')]
                for section in text.split(SEPARATOR)]
    assert fields(recorded.data.decode()) == fields(ours)


def test_missing_types_raise_schema_error():
    with pytest.raises(schema.SchemaError, match='nope_msgs/msg/Nothing'):
        schema.message_definition('nope_msgs/msg/Nothing')
    with pytest.raises(schema.SchemaError, match='not understood'):
        schema.message_definition('not a type')


def test_idl_fallback_when_no_msg_file(tmp_path, monkeypatch):
    share = tmp_path / 'share' / 'idl_only_msgs' / 'msg'
    share.mkdir(parents=True)
    idl = ('#include "builtin_interfaces/msg/Time.idl"\n\n'
           'module idl_only_msgs { module msg { struct Stamp {\n'
           '  builtin_interfaces::msg::Time t;\n}; }; };\n')
    (share / 'Stamp.idl').write_text(idl)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    d = schema.message_definition('idl_only_msgs/msg/Stamp')
    assert d.encoding == 'ros2idl'
    assert d.text.startswith('=' * 80 + '\nIDL: idl_only_msgs/msg/Stamp\n' + idl)
    assert '\n' + '=' * 80 + '\nIDL: builtin_interfaces/msg/Time\n' in d.text


def test_type_hash_and_classes():
    h = schema.type_hash('geometry_msgs/msg/TwistStamped')
    assert re.fullmatch(r'RIHS01_[0-9a-f]{64}', h)
    assert schema.type_hash('nope_msgs/msg/Nothing') == ''
    from nav_msgs.msg import Odometry
    assert schema.message_class('nav_msgs/msg/Odometry') is Odometry
    assert schema.message_class('nav_msgs/Odometry') is Odometry
    assert schema.message_class('nope_msgs/msg/Nothing') is None
    assert schema.message_class('nav_msgs/msg/Nothing') is None
    assert schema.type_name_of(Odometry()) == 'nav_msgs/msg/Odometry'


QOS_YAML = """- history: keep_last
  depth: 7
  reliability: reliable
  durability: transient_local
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 1
    nsec: 500000000
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false
- history: unknown
  depth: 0
  reliability: best_effort
  durability: volatile
  deadline:
    sec: 0
    nsec: 0
  lifespan:
    sec: 0
    nsec: 0
  liveliness: system_default
  liveliness_lease_duration:
    sec: 0
    nsec: 0
  avoid_ros_namespace_conventions: true"""


def _profiles():
    latched = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=7,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL, deadline=Infinite,
                         lifespan=Duration(seconds=1, nanoseconds=500_000_000),
                         liveliness=LivelinessPolicy.AUTOMATIC,
                         liveliness_lease_duration=Infinite)
    # what discovery reports for a publisher: history unknown, depth 0
    discovered = QoSProfile(history=HistoryPolicy.UNKNOWN, depth=0,
                            reliability=ReliabilityPolicy.BEST_EFFORT,
                            durability=DurabilityPolicy.VOLATILE,
                            avoid_ros_namespace_conventions=True)
    return [latched, discovered]


def test_qos_yaml_is_jazzys_string_enum_form():
    assert schema.qos_profiles_to_yaml(_profiles()) == QOS_YAML
    assert schema.qos_profiles_to_yaml([]) == '[]'


def test_qos_yaml_parses_back():
    for parsed, original in zip(parse_qos_profiles(QOS_YAML), _profiles(), strict=True):
        for key in ('history', 'depth', 'reliability', 'durability', 'deadline', 'lifespan',
                    'liveliness', 'liveliness_lease_duration',
                    'avoid_ros_namespace_conventions'):
            assert getattr(parsed, key) == getattr(original, key), key
    assert parse_qos_profiles('[]') == []
    assert parse_qos_profiles('') == []


def test_qos_integer_form_of_older_bags():
    text = QOS_YAML.replace('keep_last', '1').replace('unknown', '3') \
        .replace('best_effort', '2').replace('transient_local', '1') \
        .replace('volatile', '2').replace('system_default', '0') \
        .replace('automatic', '1').replace('reliable', '1')
    assert 'reliable' not in text and 'volatile' not in text
    parsed = parse_qos_profiles(text)
    assert [p.reliability for p in parsed] == [ReliabilityPolicy.RELIABLE,
                                               ReliabilityPolicy.BEST_EFFORT]
    assert [p.durability for p in parsed] == [DurabilityPolicy.TRANSIENT_LOCAL,
                                              DurabilityPolicy.VOLATILE]
    assert parsed[0].history == HistoryPolicy.KEEP_LAST and parsed[0].depth == 7
    assert parsed[0].deadline == Infinite


def test_qos_foxy_infinities_are_infinite():
    text = ('- history: 1\n  depth: 1\n  reliability: 1\n  durability: 2\n'
            '  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n'
            '  lifespan:\n    sec: 2147483647\n    nsec: 2147483647\n'
            '  liveliness: 1\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n'
            '  avoid_ros_namespace_conventions: false')
    (p,) = parse_qos_profiles(text)
    assert p.deadline == Infinite and p.lifespan == Infinite
    assert p.liveliness_lease_duration == Duration()
    with pytest.raises(ValueError):
        parse_qos_profiles('just a string')
