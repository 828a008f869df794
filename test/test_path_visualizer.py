# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
path_visualizer over DDS: the paths and markers RViz and Foxglove draw.

A lockstep loop runs in-process with two visualizers: one keeping every pose, one with the
default thinning. Their paths grow with the odometry and equal its poses (every one, or the
thinned ones); the markers stand at the newest robot and cart poses. ``bringup --record``
records them, and an independent reader (mcap_ros2) decodes Path and MarkerArray.
"""

import math
import os
import signal
import subprocess
import time

from builtin_interfaces.msg import Time
from mcap_ros2.reader import read_ros2_messages
from nav_msgs.msg import Odometry, Path
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from visualization_msgs.msg import Marker, MarkerArray

from conftest import CONFIG
from entry_points import command, source_env
from mobile_robot_control.nodes.bringup import Loop
from mobile_robot_control.nodes.conversions import fill_odom, stamp_ns
from mobile_robot_control.nodes.path_visualizer import PathVisualizerNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from ros_helpers import spin_until, unique

pytestmark = pytest.mark.ros

DURATION_S = 3.0
MIN_DISTANCE_M = 0.02  # the default thinning


def _pose_key(stamp, pose):
    p, q = pose.position, pose.orientation
    return (stamp, p.x, p.y, p.z, q.x, q.y, q.z, q.w)


def _odom_key(m):
    return _pose_key(stamp_ns(m.header.stamp), m.pose.pose)


def _first_of_each_stamp(keys):
    """Drop the re-sends of a lockstep plant (a late command: the same state, the same stamp)."""
    seen = set()
    return [k for k in keys if not (k[0] in seen or seen.add(k[0]))]


def _path_keys(path):
    return [_pose_key(stamp_ns(p.header.stamp), p.pose) for p in path.poses]


class Watcher(Node):
    """Keeps every message of the loop's poses and of the visualizers' drawings, in order."""

    TOPICS = {'odom': Odometry, 'reference': Odometry, 'path': Path, 'reference_path': Path,
              'markers': MarkerArray, 'thin/path': Path}

    def __init__(self, **kwargs):
        super().__init__('watcher', **kwargs)
        self.got = {t: [] for t in self.TOPICS}
        self.subs = [self.create_subscription(cls, t, self.got[t].append, LOOP_QOS)
                     for t, cls in self.TOPICS.items()]

    def matched(self):
        return all(s.get_publisher_count() > 0 for s in self.subs)


def _by_ns(markers, ns):
    return [m for m in markers.markers if m.ns == ns]


@pytest.mark.slow
@pytest.mark.timeout(400)
def test_paths_grow_with_the_odometry_and_markers_stand_at_the_newest_poses():
    ns = '/' + unique('viz')
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', os.path.join(CONFIG, 'paper.yaml')],
               context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    nodes = []
    try:
        every = PathVisualizerNode(context=ctx, namespace=ns, parameter_overrides=[
            Parameter('path_min_distance', value=0.0)])
        thin = PathVisualizerNode('path_visualizer_thin', context=ctx, namespace=ns,
                                  cli_args=['--ros-args', '-r', 'path:=thin/path', '-r',
                                            'reference_path:=thin/reference_path', '-r',
                                            'markers:=thin/markers'])
        watcher = Watcher(context=ctx, namespace=ns)
        nodes = [every, thin, watcher]
        for n in nodes:
            executor.add_node(n)
        loop = Loop(executor, duration_s=DURATION_S, context=ctx, namespace=ns)
        loop.plant.hold = True  # every observer listens from t = 0, as the publishers see it
        publishers = {p.topic_name: p for n in loop.nodes for p in n.publishers}
        listeners = {f'{ns}/odom': 5, f'{ns}/reference': 4}  # loop nodes, watcher, visualizers
        assert spin_until(executor, lambda: watcher.matched() and all(
            publishers[t].get_subscription_count() >= k for t, k in listeners.items()), 30.0)
        loop.plant.hold = False
        assert spin_until(executor, loop.plant.done.done, 300.0), 'the loop did not finish'
        got = watcher.got
        end_ns = loop.plant.t_ns

        def stamps(topic):
            return _first_of_each_stamp([_odom_key(m) for m in got[topic]])

        def drawn_at(markers, ns, topic):
            return markers and got[topic] and \
                _by_ns(markers[-1], ns)[0].header == got[topic][-1].header

        # the timer sends what the last steps added: wait until the drawings show the end
        def complete():
            return (got['odom'] and stamp_ns(got['odom'][-1].header.stamp) == end_ns
                    and got['path'] and len(got['path'][-1].poses) == len(stamps('odom'))
                    and got['reference_path']
                    and len(got['reference_path'][-1].poses) == len(stamps('reference'))
                    and drawn_at(got['markers'], 'robot', 'odom')
                    and drawn_at(got['markers'], 'reference', 'reference')
                    and got['thin/path'] and got['thin/path'][-1].poses[-1].header.stamp
                    == thin_last_kept_stamp(thin))
        assert spin_until(executor, complete, 30.0), (
            len(got['path'][-1].poses) if got['path'] else None, len(stamps('odom')))
        odom, reference = stamps('odom'), stamps('reference')
        assert len(odom) == DURATION_S * 100 + 1
        loop.destroy()

        # every pose, in order, and each path a prefix of the next (it only grows)
        assert _path_keys(got['path'][-1]) == odom
        assert _path_keys(got['reference_path'][-1]) == reference
        assert len(got['path']) > 3, 'the path is drawn while the loop runs, not only at its end'
        for stream in ('path', 'reference_path'):
            sizes = [len(p.poses) for p in got[stream]]
            assert sizes == sorted(sizes)
            final = _path_keys(got[stream][-1])
            for p in got[stream]:
                assert _path_keys(p) == final[:len(p.poses)]
        assert got['path'][-1].header.frame_id == 'odom'

        # thinned: odometry poses, in order, the first one kept, each >= 2 cm from the last
        kept = _path_keys(got['thin/path'][-1])
        positions = {k: i for i, k in enumerate(odom)}
        indices = [positions[k] for k in kept]
        assert indices[0] == 0 and indices == sorted(indices)
        for a, b in zip(kept, kept[1:]):
            assert math.hypot(b[1] - a[1], b[2] - a[2]) >= MIN_DISTANCE_M
        assert len(kept) < len(odom) / 2

        # markers at the newest poses, in their frame, with their stamp
        last = got['markers'][-1]
        robot, cart = _by_ns(last, 'robot'), _by_ns(last, 'reference')
        assert [m.type for m in robot] == [Marker.CUBE, Marker.CYLINDER, Marker.CYLINDER,
                                           Marker.ARROW]
        assert [m.type for m in cart] == [Marker.ARROW, Marker.CUBE]
        for markers, newest in ((robot, got['odom'][-1]), (cart, got['reference'][-1])):
            body = markers[0] if markers is robot else markers[1]
            p = newest.pose.pose
            assert (body.pose.position.x, body.pose.position.y) == (p.position.x, p.position.y)
            o = body.pose.orientation  # from the yaw: the same rotation, to rounding
            assert (o.x, o.y, o.z, o.w) == pytest.approx(
                (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w), abs=1e-12)
            assert body.header == newest.header and body.header.frame_id == 'odom'
        # the robot's size comes from the wheel parameters (paper.yaml: r, R)
        r = every.params.values['wheel_radius']
        assert robot[1].scale.x == pytest.approx(2 * r)
    finally:
        for n in nodes:
            n.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)


def thin_last_kept_stamp(node):
    """Return the stamp of the last pose the thinned visualizer kept."""
    items = node.trails['odom'].items
    return items[-1].header.stamp if items else None


def test_poses_that_cannot_be_drawn_are_dropped_and_counted(ros_context):
    ns = '/' + unique('viz_bad')
    viz = PathVisualizerNode(context=ros_context, namespace=ns, parameter_overrides=[
        Parameter('path_min_distance', value=0.0), Parameter('publish_rate_hz', value=50.0)])
    probe = Node('probe', context=ros_context, namespace=ns)
    paths = []
    probe.create_subscription(Path, 'path', paths.append, LOOP_QOS)
    pub = probe.create_publisher(Odometry, 'odom', LOOP_QOS)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(viz)
    executor.add_node(probe)
    try:
        assert spin_until(executor, lambda: pub.get_subscription_count() > 0
                          and viz.pub_path['odom'].get_subscription_count() > 0, 20.0)
        for i, pose in enumerate([(1.0, 2.0, 0.1), (math.nan, 0.0, 0.0), (2e6, 0.0, 0.0),
                                  (1.5, 2.5, 0.2)]):
            pub.publish(fill_odom(Odometry(), Time(sec=i + 1), pose, (0.0, 0.0), 'odom',
                                  'base_link'))
        assert spin_until(executor, lambda: sum(viz.dropped.values()) == 2
                          and paths and len(paths[-1].poses) == 2, 20.0), viz.dropped
        assert [(p.pose.position.x, p.pose.position.y) for p in paths[-1].poses] == \
            [(1.0, 2.0), (1.5, 2.5)]
        assert set(viz.dropped) == {'odom: non-finite value', 'odom: absurd magnitude (> 1e+06)'}
    finally:
        viz.destroy_node()
        probe.destroy_node()
        executor.shutdown()


def test_rate_and_limits_change_at_run_time(ros_context):
    viz = PathVisualizerNode(context=ros_context, namespace='/' + unique('viz_set'))
    try:
        for i in range(5):
            viz.trails['odom'].offer(i, (float(i), 0.0, 0.0), lambda i=i: i)
        results = viz.set_parameters([Parameter('publish_rate_hz', value=20.0),
                                      Parameter('max_path_poses', value=2),
                                      Parameter('path_min_distance', value=0.5)])
        assert all(r.successful for r in results)
        assert viz.timer.timer_period_ns == 50_000_000
        assert list(viz.trails['odom'].items) == [3, 4]  # the newest kept
        assert viz.trails['odom'].min_distance == 0.5
        bad = viz.set_parameters([Parameter('publish_rate_hz', value=0.0)])[0]
        assert not bad.successful and 'publish_rate_hz' in bad.reason
        assert viz.timer.timer_period_ns == 50_000_000
    finally:
        viz.destroy_node()


@pytest.mark.slow
@pytest.mark.timeout(400)
def test_bringup_records_the_drawings_and_an_independent_reader_decodes_them(tmp_path):
    ns = '/' + unique('viz_bag')
    bag = tmp_path / 'run.mcap'
    proc = subprocess.run(command('bringup') + [
        '--duration', '2', '--record', str(bag), '--quiet', '--ros-args', '--params-file',
        os.path.join(CONFIG, 'paper.yaml'), '-r', f'__ns:={ns}'],
        capture_output=True, text=True, env=source_env(), timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    got = {}
    for m in read_ros2_messages(str(bag)):
        got.setdefault(m.channel.topic, []).append(m)
    for topic in ('path', 'reference_path', 'markers'):
        assert f'{ns}/{topic}' in got, sorted(got)
    assert got[f'{ns}/path'][0].schema.name == 'nav_msgs/msg/Path'
    assert got[f'{ns}/markers'][0].schema.name == 'visualization_msgs/msg/MarkerArray'
    odom = {(o.ros_msg.header.stamp.sec, o.ros_msg.header.stamp.nanosec): o.ros_msg.pose.pose
            for o in got[f'{ns}/odom']}
    last_path = got[f'{ns}/path'][-1].ros_msg
    assert len(last_path.poses) > 10 and last_path.header.frame_id == 'odom'
    for p in last_path.poses:  # each pose of the recorded path is a recorded odometry pose
        pose = odom[(p.header.stamp.sec, p.header.stamp.nanosec)]
        assert (p.pose.position.x, p.pose.position.y, p.pose.orientation.z) == \
            (pose.position.x, pose.position.y, pose.orientation.z)
    for rec in got[f'{ns}/markers']:
        robot = [m for m in rec.ros_msg.markers if m.ns == 'robot']
        pose = odom[(robot[0].header.stamp.sec, robot[0].header.stamp.nanosec)]
        assert (robot[0].pose.position.x, robot[0].pose.position.y) == \
            (pose.position.x, pose.position.y)
        assert robot[0].type == Marker.CUBE and robot[0].color.a > 0.0
    # the last drawing is of the last step: the visualizer, stopped, sends what it still had

    def stamp(msg):
        return msg.header.stamp.sec, msg.header.stamp.nanosec
    last = max(odom)
    robot = [m for m in got[f'{ns}/markers'][-1].ros_msg.markers if m.ns == 'robot']
    assert stamp(robot[0]) == last and stamp(last_path) == last, (stamp(robot[0]), last)


def _children(pid):
    try:
        with open(f'/proc/{pid}/task/{pid}/children') as f:
            return [int(c) for c in f.read().split()]
    except OSError:
        return []


def _gone(pid):
    """Whether process ``pid`` has exited (a zombie has: it only waits to be reaped)."""
    try:
        with open(f'/proc/{pid}/status') as f:
            return any(line.startswith('State:') and 'Z' in line.split()[1] for line in f)
    except OSError:
        return True


@pytest.mark.slow
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGKILL])
def test_bringups_visualizer_stops_with_it(own_domain, sig):
    """
    The child process ends with bringup: on SIGINT it is stopped, on SIGKILL it follows.

    In a domain of the test's own, which the processes inherit (``conftest.own_domain``).
    """
    ns = '/' + unique('viz_stop')
    proc = subprocess.Popen(command('bringup') + [
        '--duration', '600', '--quiet', '--ros-args', '--params-file',
        os.path.join(CONFIG, 'paper.yaml'), '-r', f'__ns:={ns}'],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=source_env())
    child = None
    try:
        for line in proc.stdout:  # the loop starts once the visualizer listens
            if 'lockstep: starting at t = 0' in line:
                break
        children = _children(proc.pid)
        assert len(children) == 1, children
        child = children[0]
        proc.send_signal(sig)
        proc.wait(timeout=60)
        deadline = time.monotonic() + 30.0
        while not _gone(child) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert _gone(child), f'the path_visualizer (pid {child}) outlived bringup'
    finally:
        for pid in [proc.pid] + ([child] if child else []):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        proc.wait()
