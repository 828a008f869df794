# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
path_visualizer: what RViz and Foxglove draw of a run: the paths so far, the robot, the cart.

Subscribes ``odom`` and ``reference`` (nav_msgs/Odometry: the robot's and the reference
cart's poses); publishes, at ``publish_rate_hz`` on the node's clock and only what changed:

* ``path`` and ``reference_path`` (nav_msgs/Path): the poses received so far, each one as it
  arrived (frame and stamp of its message), thinned to ``path_min_distance`` and bounded to
  the newest ``max_path_poses`` (:class:`~mobile_robot_control.core.view.Trail`);
* ``markers`` (visualization_msgs/MarkerArray): namespace ``robot`` (a body box, two wheels
  and a heading arrow, sized by ``wheel_radius`` and ``half_axle_length``) at the newest
  ``odom`` pose, namespace ``reference`` (an arrow on a small box) at the newest ``reference``
  pose, each in the frame and with the stamp of its odometry.

The loop does not wait for it: it only listens. Per message it stores one pose (a few
microseconds); a path is published as the list of the stored messages, never rebuilt.
"""

import math
import sys

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from visualization_msgs.msg import Marker, MarkerArray

from .conversions import odom_to_tuple, stamp_ns
from .executor import run
from .inputs import MAX_POSITION_M
from .parameters import ParamBinding, StartupParameters
from .qos import LOOP_QOS
from ..core.spec import PATH_VISUALIZER
from ..core.view import cart_shapes, robot_shapes, Trail

MARKER_TYPES = {'cube': Marker.CUBE, 'cylinder': Marker.CYLINDER, 'arrow': Marker.ARROW}
STREAMS = ('odom', 'reference')
PATH_TOPICS = {'odom': 'path', 'reference': 'reference_path'}


def usable_pose(msg):
    """Return why the pose of an Odometry cannot be drawn, or ``None`` when it can."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    values = (p.x, p.y, p.z, q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        return 'non-finite value'
    if max(abs(p.x), abs(p.y), abs(p.z)) > MAX_POSITION_M:
        return f'absurd magnitude (> {MAX_POSITION_M:g})'
    return None


def pose_stamped(msg):
    """Return the pose of a nav_msgs/Odometry as a PoseStamped (its header, its pose)."""
    return PoseStamped(header=msg.header, pose=msg.pose.pose)


def shape_markers(shapes, ns, header):
    """Return ``visualization_msgs/Marker`` objects of core shapes, ids 0.. in ``ns``."""
    markers = []
    for i, s in enumerate(shapes):
        m = Marker(header=header, ns=ns, id=i, type=MARKER_TYPES[s.kind], action=Marker.ADD)
        m.pose.position.x, m.pose.position.y, m.pose.position.z = s.position
        o = m.pose.orientation
        o.x, o.y, o.z, o.w = s.orientation
        m.scale.x, m.scale.y, m.scale.z = s.size
        m.color.r, m.color.g, m.color.b, m.color.a = s.color
        markers.append(m)
    return markers


class DrawingNode(StartupParameters, Node):
    """
    The part path_visualizer and viewer share: a Trail per stream, a timer calling ``draw``.

    Subclasses implement :meth:`draw`; ``node_key`` and ``specs`` name their parameter table
    (it contains :func:`~mobile_robot_control.core.spec._view_specs`).
    """

    def __init__(self, name, node_key, specs, **kwargs):
        super().__init__(name, **kwargs)
        self.params = ParamBinding(self, node_key, specs, builder=self._check,
                                   apply=self._apply)
        v = self.params.values
        self.trails = {s: Trail(v['path_min_distance'], v['max_path_poses']) for s in STREAMS}
        self.headers = {s: None for s in STREAMS}  # the newest accepted header per stream
        self.twists = {s: (0.0, 0.0) for s in STREAMS}
        self.child_frames = {s: '' for s in STREAMS}
        self.dropped = {}
        # without rclpy's default QoS-event handlers: each would join the wait set of every
        # wake-up of a bringup's executor (see loop_node.LoopNode)
        sub_events = SubscriptionEventCallbacks(use_default_callbacks=False)
        for stream in STREAMS:
            self.create_subscription(Odometry, stream,
                                     lambda msg, s=stream: self._on_odometry(s, msg),
                                     LOOP_QOS, event_callbacks=sub_events)
        self.timer = self.create_timer(1.0 / v['publish_rate_hz'], self.draw)

    def _check(self, values):
        """Check what the table cannot (a subclass's builder)."""

    def _apply(self, values):
        for trail in self.trails.values():
            trail.set_limits(values['path_min_distance'], values['max_path_poses'])
        period = 1.0 / values['publish_rate_hz']
        if abs(self.timer.timer_period_ns - period * 1e9) > 1.0:
            self.destroy_timer(self.timer)
            self.timer = self.create_timer(period, self.draw)
        self.redraw()

    def redraw(self):
        """Make the next :meth:`draw` send everything again (a subclass's hook)."""

    def _on_odometry(self, stream, msg):
        why = usable_pose(msg)
        if why is not None:
            key = f'{stream}: {why}'
            self.dropped[key] = self.dropped.get(key, 0) + 1
            self.get_logger().warning(f'not drawing a pose of {stream}: {why} '
                                      f'({self.dropped[key]} so far)',
                                      throttle_duration_sec=5.0)
            return
        pose, twist = odom_to_tuple(msg)
        self.trails[stream].offer(stamp_ns(msg.header.stamp), pose, pose_stamped(msg))
        self.headers[stream] = msg.header
        self.twists[stream] = twist
        self.child_frames[stream] = msg.child_frame_id

    def newest(self):
        """Return ``{stream: (stamp_ns, (x, y, yaw))}`` of the newest pose, or ``None``."""
        return {s: (stamp_ns(self.headers[s].stamp), self.trails[s].last)
                if self.headers[s] is not None else None for s in STREAMS}

    def draw(self):
        """Send what changed since the last call (subclasses)."""
        raise NotImplementedError


class PathVisualizerNode(DrawingNode):
    """Publishes ``path``, ``reference_path`` and ``markers`` for RViz and Foxglove."""

    def __init__(self, name='path_visualizer', **kwargs):
        super().__init__(name, 'path_visualizer', PATH_VISUALIZER, **kwargs)
        v = self.params.values
        self._sent = {'path': {s: -1 for s in STREAMS}, 'markers': None}
        self.published = {'path': 0, 'reference_path': 0, 'markers': 0}
        pub_events = PublisherEventCallbacks(use_default_callbacks=False)
        self.pub_path = {s: self.create_publisher(Path, PATH_TOPICS[s], LOOP_QOS,
                                                  event_callbacks=pub_events)
                         for s in STREAMS}
        self.pub_markers = self.create_publisher(MarkerArray, 'markers', LOOP_QOS,
                                                 event_callbacks=pub_events)
        self.get_logger().info(
            f"drawing odom and reference at {v['publish_rate_hz']:g} Hz: path, "
            f"reference_path (every {v['path_min_distance']:g} m, at most "
            f"{v['max_path_poses']} poses), markers")

    def redraw(self):
        """Send the markers again at the next draw (the robot may have another size)."""
        self._sent['markers'] = None

    def paths(self):
        """Return ``{stream: nav_msgs/Path}`` of the poses kept so far (streams with any)."""
        return {s: Path(header=self.headers[s], poses=list(self.trails[s].items))
                for s in STREAMS if self.headers[s] is not None}

    def markers(self):
        """Return the MarkerArray of the robot and the cart at their newest poses."""
        v = self.params.values
        markers = []
        if self.headers['odom'] is not None:
            markers += shape_markers(
                robot_shapes(self.trails['odom'].last, v['wheel_radius'],
                             v['half_axle_length']), 'robot', self.headers['odom'])
        if self.headers['reference'] is not None:
            markers += shape_markers(
                cart_shapes(self.trails['reference'].last, v['half_axle_length']),
                'reference', self.headers['reference'])
        return MarkerArray(markers=markers)

    def draw(self):
        """Publish the paths and markers that changed since the last call."""
        sent = self._sent
        for s in STREAMS:
            version = self.trails[s].version
            if self.headers[s] is not None and version != sent['path'][s]:
                sent['path'][s] = version
                self.pub_path[s].publish(
                    Path(header=self.headers[s], poses=list(self.trails[s].items)))
                self.published[PATH_TOPICS[s]] += 1
        newest = self.newest()
        if newest != sent['markers'] and any(newest.values()):
            sent['markers'] = newest
            self.pub_markers.publish(self.markers())
            self.published['markers'] += 1


def main(args=None):
    """Run the path_visualizer node."""
    return run(PathVisualizerNode, args)


if __name__ == '__main__':
    sys.exit(main())
