# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The nodes' logic that needs no middleware, tested as plain functions (no ``rclpy.init``).

Stamp sync, input acceptance and drop reasons, QoS-compatibility rules, descriptors built
from the spec tables, the ``/diagnostics`` status and the message conversions. The same
code runs in the nodes; the DDS tests (marked ``ros``) check it end to end.
"""

import array
from dataclasses import replace
import math
from types import SimpleNamespace

from diagnostic_msgs.msg import DiagnosticStatus
from hypothesis import given, settings, strategies as st
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header, String

from mobile_robot_control.core import spec as S
from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.frames import through_quaternion
from mobile_robot_control.nodes.conversions import fill_odom, finite, ns_to_stamp, \
    odom_to_tuple, stamp_ns
from mobile_robot_control.nodes.diagnostics import node_status, status_values
from mobile_robot_control.nodes.inputs import DropCounter, MAX_FUTURE_S, MAX_SPEED, \
    odom_groups, StampSync
from mobile_robot_control.nodes.parameters import declared_value, descriptor, ros_value, \
    STARTUP_ONLY
from mobile_robot_control.nodes.qos import adapt_request_to_offers, CLOCK_QOS, \
    endpoint_mismatch, endpoint_node, incompatibility, input_qos, LOOP_QOS, playback_qos, \
    REALTIME_INPUT_QOS, type_name
from mobile_robot_control.text import one_line

S_NS = 1_000_000_000


# --- conversions ---------------------------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(st.integers(min_value=0, max_value=2 ** 31 * S_NS - 1))
def test_stamp_round_trip(ns):
    stamp = ns_to_stamp(ns)
    assert 0 <= stamp.nanosec < S_NS
    assert stamp_ns(stamp) == ns


@pytest.mark.slow
@settings(max_examples=200, deadline=None)
@given(st.floats(-1e5, 1e5), st.floats(-1e5, 1e5), st.floats(-10.0, 10.0),
       st.floats(-50.0, 50.0), st.floats(-10.0, 10.0))
def test_odometry_round_trip(x, y, yaw, v, w):
    """fill_odom then odom_to_tuple gives the pose back, the yaw wrapped through a quaternion."""
    msg = fill_odom(Odometry(), ns_to_stamp(123), (x, y, yaw), (v, w), 'odom', 'base_link')
    (x2, y2, yaw2), (v2, w2) = odom_to_tuple(msg)
    assert (x2, y2, v2, w2) == (x, y, v, w)
    assert yaw2 == through_quaternion(yaw)
    assert -math.pi <= yaw2 <= math.pi
    assert math.isclose(math.cos(yaw2), math.cos(yaw), abs_tol=1e-12)
    assert math.isclose(math.sin(yaw2), math.sin(yaw), abs_tol=1e-12)
    assert stamp_ns(msg.header.stamp) == 123
    assert (msg.header.frame_id, msg.child_frame_id) == ('odom', 'base_link')
    assert msg.pose.pose.position.z == 0.0


def test_finite():
    assert finite(0.0, -1e300, 5)
    assert finite()
    assert not finite(0.0, math.nan)
    assert not finite(math.inf)


def test_the_report_uses_the_same_conversions():
    """The report reads the CDR bytes of an Odometry as the nodes read the message."""
    from rclpy.serialization import serialize_message
    from mobile_robot_control.analysis import report
    msg = fill_odom(Odometry(), ns_to_stamp(5), (1.0, 2.0, 3.0), (0.5, -0.25), 'odom', 'b')
    pose, twist = odom_to_tuple(msg)
    assert report._pose_twist(serialize_message(msg)) == (5, (*pose, *twist))


def test_one_line():
    assert one_line(ValueError('first line\n  second\tline ')) == 'first line second line'
    assert one_line('') == ''


# --- stamp sync ----------------------------------------------------------------------------

def test_stamp_sync_fires_on_the_first_stamp_every_required_input_has():
    sync = StampSync(['reference', 'odom'], optional=['accel'])
    sync.add('reference', 10, 'r10')
    assert sync.ready() is None
    sync.add('odom', 20, 'o20')
    assert sync.ready() is None, 'different stamps never pair'
    sync.add('accel', 10, 'a10')
    sync.add('odom', 10, 'o10')
    assert sync.ready() == (10, {'reference': 'r10', 'odom': 'o10', 'accel': 'a10'})
    assert sync.ready() is None, 'a stamp fires once'
    sync.add('reference', 20, 'r20')
    assert sync.ready() == (20, {'reference': 'r20', 'odom': 'o20'}), 'optional absent'


def test_stamp_sync_takes_the_newest_common_stamp_and_forgets_older_ones():
    sync = StampSync(['a', 'b'])
    for s in (1, 2, 3):
        sync.add('a', s, f'a{s}')
    sync.add('b', 1, 'b1')
    sync.add('b', 2, 'b2')
    assert sync.ready() == (2, {'a': 'a2', 'b': 'b2'})
    assert sync.buffers == {'a': {3: 'a3'}, 'b': {}}
    sync.add('b', 1, 'late')  # older than a step already taken: never fires
    assert sync.ready() is None


def test_stamp_sync_repeats_of_a_stamp_keep_the_last_value():
    sync = StampSync(['a', 'b'])
    sync.add('a', 5, 'first')
    sync.add('a', 5, 'again')
    sync.add('b', 5, 'b')
    assert sync.ready() == (5, {'a': 'again', 'b': 'b'})


def test_stamp_sync_is_bounded():
    sync = StampSync(['a', 'b'])
    for s in range(StampSync.DEPTH + 50):
        sync.add('a', s, s)
    assert len(sync.buffers['a']) == StampSync.DEPTH
    assert min(sync.buffers['a']) == 50


# --- input acceptance ----------------------------------------------------------------------

def _header(stamp_ns_=10 * S_NS, frame_id='base_link'):
    return Header(stamp=ns_to_stamp(stamp_ns_), frame_id=frame_id)


def _counter(now_ns=10 * S_NS):
    warnings = []
    return DropCounter(now_ns=lambda: now_ns, warn=warnings.append), warnings


BODY = ('base_link', '')


@pytest.mark.parametrize('values, header, realtime, reason', [
    ((math.nan, 0.0), _header(), False, 'non-finite value'),
    ((0.0, -math.inf), _header(), False, 'non-finite value'),
    ((2 * MAX_SPEED, 0.0), _header(), False, f'absurd magnitude (> {MAX_SPEED:g})'),
    ((0.0, 0.0), _header(frame_id='map'), False, "frame_id 'map' is not 'base_link' or ''"),
    ((0.0, 0.0), _header(0), True, 'zero stamp'),
    ((0.0, 0.0), _header(10 * S_NS + int(MAX_FUTURE_S * S_NS) + 1), True,
     'stamp from the future'),
])
def test_each_input_rule_drops_with_its_reason(values, header, realtime, reason):
    drops, warnings = _counter()
    assert not drops.accept('cmd_vel', header, [(values, MAX_SPEED)], BODY, realtime)
    assert drops.counts == {f'cmd_vel: {reason}': 1}
    assert drops.total == 1 and drops.accepted == {} and drops.last_stamp == {}
    assert warnings == [f'dropped a message on cmd_vel: {reason} (1 so far)']


def test_good_inputs_are_counted_as_accepted_by_topic():
    drops, warnings = _counter()
    groups = [((0.5, 0.1), MAX_SPEED)]
    assert drops.accept('cmd_vel', _header(), groups, BODY, realtime=True)
    assert drops.accept('cmd_vel', _header(frame_id=''), groups, BODY, realtime=True)
    assert drops.accept('odom', _header(frame_id='anything'), groups, None, realtime=True)
    assert drops.accepted == {'cmd_vel': 2, 'odom': 1}
    assert drops.accepted_total == 3 and drops.total == 0 and warnings == []


def test_lockstep_takes_zero_and_future_stamps():
    drops, _ = _counter(now_ns=0)
    groups = [((0.0,), 1.0)]
    assert drops.accept('odom', _header(0), groups)
    assert drops.accept('odom', _header(100 * S_NS), groups)


def test_a_stamp_going_backwards_is_dropped_and_an_equal_one_passes():
    drops, _ = _counter()
    groups = [((0.0,), 1.0)]
    assert drops.accept('odom', _header(5 * S_NS), groups)
    assert drops.accept('odom', _header(5 * S_NS), groups), 'a re-sent lockstep stamp'
    assert drops.accept('other', _header(1 * S_NS), groups), 'stamps are per topic'
    assert not drops.accept('odom', _header(4 * S_NS), groups)
    assert drops.counts == {'odom: stamp went backwards': 1}
    assert drops.last_stamp == {'odom': 5 * S_NS, 'other': 1 * S_NS}
    assert drops.accepted == {'odom': 2, 'other': 1}


def test_a_drop_does_not_move_the_newest_stamp():
    drops, _ = _counter()
    assert drops.accept('odom', _header(5 * S_NS), [((0.0,), 1.0)])
    assert not drops.accept('odom', _header(9 * S_NS), [((math.nan,), 1.0)])
    assert drops.accept('odom', _header(6 * S_NS), [((0.0,), 1.0)])


def test_drop_reason_counts_nothing():
    drops, _ = _counter()
    assert drops.drop_reason('odom', _header(), [((math.nan,), 1.0)]) == 'non-finite value'
    assert drops.drop_reason('odom', _header(), [((0.0,), 1.0)]) is None
    assert drops.counts == {} and drops.accepted == {}


def test_odometry_groups_bound_what_the_nodes_use():
    msg = fill_odom(Odometry(), ns_to_stamp(1), (1.0, 2.0, 0.3), (0.5, 0.1), 'odom', 'b')
    drops, _ = _counter()
    assert drops.accept('odom', msg.header, odom_groups(msg), ('odom',))
    msg.pose.pose.orientation.w = 2.0  # not a unit quaternion
    assert drops.drop_reason('odom', msg.header, odom_groups(msg), ('odom',)).startswith(
        'absurd magnitude')


def test_a_counter_without_clock_or_logger():
    drops = DropCounter()
    assert drops.accept('x', _header(10 ** 18), [((0.0,), 1.0)], realtime=True)
    drops.drop('x', 'withheld')
    assert drops.total == 1


# --- diagnostics ---------------------------------------------------------------------------

def test_status_reports_accepted_and_dropped_counts():
    drops, _ = _counter()
    drops.accept('odom', _header(), [((0.0,), 1.0)])
    drops.accept('odom', _header(), [((0.0,), 1.0)])
    drops.accept('cmd_vel', _header(), [((math.nan,), 1.0)])
    st = node_status('/plant', drops, {'steps': 3})
    values = status_values(st)
    assert values == {'dropped_total': '1', 'dropped cmd_vel: non-finite value': '1',
                      'accepted_total': '2', 'accepted odom': '2', 'steps': '3'}
    assert st.level == DiagnosticStatus.WARN and st.message == '1 input messages dropped'
    assert (st.name, st.hardware_id) == ('/plant', 'mobile_robot_control')
    again = node_status('/plant', drops, previous_drops=1)
    assert again.level == DiagnosticStatus.OK, 'no new drops since the last report'


def test_status_level_message_and_endpoints():
    drops, _ = _counter()
    st = node_status('/n', drops)
    assert st.level == DiagnosticStatus.OK and st.message == 'ok'
    st = node_status('/n', drops, incompatible=['/odom: publisher /x: QoS RELIABILITY'])
    values = status_values(st)
    assert st.level == DiagnosticStatus.WARN and st.message == '1 incompatible endpoints'
    assert values['incompatible_endpoints'] == '1'
    assert values['incompatible 0'].startswith('/odom')
    extra = {'_level': 2, '_message': 'timed out', 'k': 1}
    st = node_status('/n', drops, extra)
    assert st.level == DiagnosticStatus.ERROR and st.message == 'timed out'
    assert '_level' not in status_values(st) and extra['_level'] == 2, 'extra left as given'


# --- QoS rules -----------------------------------------------------------------------------

REL, BE = ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT
VOL, TL = DurabilityPolicy.VOLATILE, DurabilityPolicy.TRANSIENT_LOCAL


def _qos(reliability=REL, durability=VOL, depth=10):
    return QoSProfile(depth=depth, reliability=reliability, durability=durability)


@pytest.mark.parametrize('offered, requested, why', [
    (_qos(REL, VOL), _qos(REL, VOL), None),
    (_qos(REL, VOL), _qos(BE, VOL), None),
    (_qos(BE, VOL), _qos(BE, VOL), None),
    (_qos(BE, VOL), _qos(REL, VOL), 'RELIABILITY'),
    (_qos(REL, TL), _qos(REL, VOL), None),
    (_qos(REL, TL), _qos(REL, TL), None),
    (_qos(REL, VOL), _qos(REL, TL), 'DURABILITY'),
    (_qos(BE, VOL), _qos(REL, TL), 'RELIABILITY'),
    (_qos(REL, VOL, depth=1), _qos(REL, VOL, depth=100), None),
])
def test_qos_compatibility_rules(offered, requested, why):
    assert incompatibility(offered, requested) == why


def _info(node='talker', ns='/', topic_type='nav_msgs/msg/Odometry', qos=None):
    return SimpleNamespace(node_name=node, node_namespace=ns, topic_type=topic_type,
                           qos_profile=qos or _qos())


def test_endpoint_descriptions():
    assert type_name(Odometry) == 'nav_msgs/msg/Odometry'
    assert type_name(String) == 'std_msgs/msg/String'
    assert endpoint_node(_info('a', '/')) == '/a'
    assert endpoint_node(_info('a', '/robot_0')) == '/robot_0/a'
    assert endpoint_node(_info('_NODE_NAME_UNKNOWN_')) == '(a node not yet discovered)'
    ours = 'nav_msgs/msg/Odometry'
    assert endpoint_mismatch(_info(), ours, _qos(), _qos()) is None
    assert endpoint_mismatch(_info(topic_type='std_msgs/msg/String'), ours, _qos(), _qos()) \
        == 'type std_msgs/msg/String is not nav_msgs/msg/Odometry'
    assert endpoint_mismatch(_info(), ours, _qos(BE), _qos(REL)) == \
        'QoS RELIABILITY incompatible'


def test_the_loop_qos():
    assert input_qos(True) is LOOP_QOS and input_qos(False) is REALTIME_INPUT_QOS
    assert REALTIME_INPUT_QOS.depth == 1 and LOOP_QOS.depth == 100
    for profile in (LOOP_QOS, REALTIME_INPUT_QOS, CLOCK_QOS):
        assert incompatibility(LOOP_QOS, profile) is None
        assert profile.reliability == REL and profile.durability == VOL


def test_the_recorder_asks_what_every_publisher_offers():
    def offers(*profiles):
        return [SimpleNamespace(qos_profile=p) for p in profiles]
    got = adapt_request_to_offers(offers(_qos(REL, TL), _qos(REL, TL)))
    assert (got.reliability, got.durability, got.history) == (REL, TL, HistoryPolicy.KEEP_ALL)
    got = adapt_request_to_offers(offers(_qos(REL, TL), _qos(BE, VOL)), depth=7)
    assert (got.reliability, got.durability, got.history, got.depth) == (
        BE, VOL, HistoryPolicy.KEEP_LAST, 7)
    for offered in (_qos(REL, TL), _qos(BE, VOL)):
        assert incompatibility(offered, got) is None
    got = adapt_request_to_offers([])
    assert (got.reliability, got.durability) == (BE, VOL)


def test_the_player_replays_the_recorded_qos():
    got = playback_qos([_qos(BE, VOL), _qos(BE, VOL)])
    assert (got.reliability, got.durability, got.depth) == (BE, VOL, 100)
    got = playback_qos([_qos(REL, TL)])
    assert (got.reliability, got.durability, got.depth) == (REL, TL, 10)
    got = playback_qos([_qos(REL, TL), _qos(BE, VOL)])
    assert (got.reliability, got.durability, got.depth) == (REL, VOL, 100)
    got = playback_qos([])
    assert (got.reliability, got.durability) == (REL, VOL)


# --- parameters: descriptors from the spec tables -------------------------------------------

ALL = [(node, s) for node, specs in S.ALL_SPECS.items() for s in specs]


@pytest.mark.parametrize('node, spec', ALL, ids=[f'{n}.{s.name}' for n, s in ALL])
def test_descriptor_says_what_the_spec_says(node, spec):
    d = descriptor(spec)
    assert d.description == spec.full_description and d.description
    if spec.unit:
        assert d.description.endswith(f' [{spec.unit}]')
    assert d.read_only == spec.read_only
    bounded = spec.lo is not None and spec.hi is not None
    default = spec.default
    is_float = isinstance(default, float)
    is_int = isinstance(default, int) and not isinstance(default, bool)
    assert bool(d.floating_point_range) == (is_float and bounded)
    assert bool(d.integer_range) == (is_int and bounded)
    if d.floating_point_range:
        r = d.floating_point_range[0]
        assert (r.from_value, r.to_value, r.step) == (spec.lo, spec.hi, 0.0)
    if d.integer_range:
        r = d.integer_range[0]
        assert (r.from_value, r.to_value, r.step) == (spec.lo, spec.hi, 0)
    if spec.choices:
        assert d.additional_constraints.startswith('one of: ' + ', '.join(spec.choices))
    # a start-up parameter says so where `ros2 param describe` shows the constraints
    assert d.additional_constraints.endswith(STARTUP_ONLY + ' to change it') == spec.read_only
    if isinstance(default, list) and spec.length:
        assert f'{spec.length} elements' in d.additional_constraints
    # the default passes its own check, and the node declares it with a ROS type
    checked = spec.check(default)
    assert checked == default or (spec.limit and math.isnan(checked) and math.isnan(default))
    declared = declared_value(spec)
    if isinstance(spec, S.NameListSpec):
        assert declared == Parameter.Type.STRING_ARRAY
    else:
        assert Parameter.Type.from_parameter_value(declared) != Parameter.Type.BYTE_ARRAY


def test_every_node_has_a_table_and_the_loop_nodes_stay_four():
    assert set(S.NODE_SPECS) == {'reference_cart', 'kinematic_commander',
                                 'dynamic_controller', 'plant_simulator'}
    assert set(S.ALL_SPECS) == set(S.NODE_SPECS) | {'recorder', 'player', 'wheel_odometry',
                                                    'path_visualizer', 'viewer'}


def test_recorder_and_player_tables():
    assert S.defaults('recorder') == {'executor': S.EXECUTOR.default, 'realtime_priority': 0,
                                      'output': '', 'topics': [], 'overwrite': False,
                                      'discovery_period_s': 0.1, 'wait_for_topics': []}
    assert S.default('player', 'rate') == 1.0
    assert S.spec('recorder', 'discovery_period_s').unit == 's'
    changeable = {n: [s.name for s in S.ALL_SPECS[n] if not s.read_only]
                  for n in ('recorder', 'player')}
    assert changeable == {'recorder': ['topics', 'discovery_period_s'], 'player': ['rate']}
    values = S.check_values('recorder', {'topics': ['odom', '/clock'], 'output': 'x.mcap'})
    assert values['topics'] == ['odom', '/clock'] and values['overwrite'] is False
    for bad in ({'topics': ['']}, {'topics': 'odom'}, {'topics': [1.0]},
                {'discovery_period_s': 0.0}, {'discovery_period_s': math.nan},
                {'nonsense': 1}):
        with pytest.raises(ParameterError):
            S.check_values('recorder', bad)
    for bad in ({'rate': 0.0}, {'rate': math.inf}, {'start_offset_s': -1.0},
                {'clock_rate_hz': -1.0}, {'loop': 1}):
        with pytest.raises(ParameterError, match=next(iter(bad))):
            S.check_values('player', bad)


def test_name_lists_are_lists_of_names():
    spec = S.spec('player', 'topics')
    assert spec.check(('a', '/b')) == ['a', '/b']
    assert spec.check([]) == []
    with pytest.raises(ParameterError, match='non-empty'):
        spec.check(['a', ''])
    assert replace(spec, read_only=False).check(['c']) == ['c']


def test_ros_values_become_what_the_specs_check():
    assert ros_value(array.array('d', [1.0, 2.0])) == [1.0, 2.0]
    assert ros_value(np.array([1.0, 2.0])) == [1.0, 2.0]
    assert ros_value((1, 2)) == [1, 2]
    assert ros_value('text') == 'text' and ros_value(3.0) == 3.0
