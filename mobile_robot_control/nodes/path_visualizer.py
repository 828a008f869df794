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
  and a heading arrow, sized by ``wheel_radius`` and ``wheel_separation``) at the newest
  ``odom`` pose, namespace ``reference`` (an arrow on a small box) at the newest ``reference``
  pose, each in the frame and with the stamp of its odometry.

Stopped (SIGINT, SIGTERM), it draws once more what it received since its last drawing, so
that a recording ends with the robot where the odometry ended.

The loop does not wait for it: it only listens. It reads the odometry from the raw CDR
bytes (:mod:`.cdr`: about 15 us, where rclpy's deserialisation of an Odometry takes about
15 times as long) and makes a message only for a pose it keeps; a path is published as
the list of the kept messages, never rebuilt.
"""

import math
import sys
import time

from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Odometry, Path
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from std_msgs.msg import Header
from visualization_msgs.msg import Marker, MarkerArray

from ..bag.cdr import odometry_from_cdr
from .conversions import ns_to_stamp
from .executor import DELIVER_S, run
from .handshake import listened
from .inputs import MAX_POSITION_M
from .parameters import ParamBinding, StartupParameters
from .qos import LOOP_QOS
from ..core.spec import PATH_VISUALIZER
from ..core.view import cart_shapes, robot_shapes, Trail

MARKER_TYPES = {'cube': Marker.CUBE, 'cylinder': Marker.CYLINDER, 'arrow': Marker.ARROW}
STREAMS = ('odom', 'reference')
PATH_TOPICS = {'odom': 'path', 'reference': 'reference_path'}


def usable_pose(view):
    """Return why the pose of an :class:`~.cdr.OdometryView` cannot be drawn, or ``None``."""
    values = view.position + view.orientation + view.twist
    if not all(math.isfinite(v) for v in values):
        return 'non-finite value'
    if max(abs(v) for v in view.position) > MAX_POSITION_M:
        return f'absurd magnitude (> {MAX_POSITION_M:g})'
    return None


def header(view):
    """Return the ``std_msgs/Header`` of an :class:`~.cdr.OdometryView`."""
    return Header(stamp=ns_to_stamp(view.stamp_ns),
                  frame_id=view.frame_id)


def pose_stamped(view):
    """Return the pose of an :class:`~.cdr.OdometryView` as a ``geometry_msgs/PoseStamped``."""
    (x, y, z), (qx, qy, qz, qw) = view.position, view.orientation
    return PoseStamped(header=header(view),
                       pose=Pose(position=Point(x=x, y=y, z=z),
                                 orientation=Quaternion(x=qx, y=qy, z=qz, w=qw)))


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
        self.views = {s: None for s in STREAMS}  # the newest accepted OdometryView per stream
        self.dropped = {}
        self.received = 0   # the poses accepted so far (send_last waits for the last)
        # without rclpy's default QoS-event handlers: each joins the wait set of every
        # wake-up of the executor (see loop_node.LoopNode)
        sub_events = SubscriptionEventCallbacks(use_default_callbacks=False)
        for stream in STREAMS:
            self.create_subscription(Odometry, stream,
                                     lambda data, s=stream: self._on_odometry(s, data),
                                     LOOP_QOS, event_callbacks=sub_events, raw=True)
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

    def _drop(self, stream, why):
        key = f'{stream}: {why}'
        self.dropped[key] = self.dropped.get(key, 0) + 1
        self.get_logger().warning(f'not drawing a pose of {stream}: {why} '
                                  f'({self.dropped[key]} so far)', throttle_duration_sec=5.0)

    def _on_odometry(self, stream, data):
        try:
            view = odometry_from_cdr(data)
        except (ValueError, UnicodeDecodeError) as e:
            self._drop(stream, f'malformed message ({e})')
            return
        why = usable_pose(view)
        if why is not None:
            self._drop(stream, why)
            return
        self.trails[stream].offer(view.stamp_ns, view.pose2d, lambda: self.make_item(view))
        self.views[stream] = view
        self.received += 1

    def make_item(self, view):
        """Return what a path keeps of a pose: a ``geometry_msgs/PoseStamped``."""
        return pose_stamped(view)

    def newest(self):
        """Return ``{stream: (stamp_ns, (x, y, yaw))}`` of the newest pose, or ``None``."""
        return {s: (self.views[s].stamp_ns, self.trails[s].last)
                if self.views[s] is not None else None for s in STREAMS}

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

    def path(self, stream):
        """Return the ``nav_msgs/Path`` of the poses of ``stream`` kept so far."""
        return Path(header=header(self.views[stream]), poses=list(self.trails[stream].items))

    def markers(self):
        """Return the MarkerArray of the robot and the cart at their newest poses."""
        v = self.params.values
        markers = []
        if self.views['odom'] is not None:
            markers += shape_markers(
                robot_shapes(self.trails['odom'].last, v['wheel_radius'],
                             0.5 * v['wheel_separation']), 'robot', header(self.views['odom']))
        if self.views['reference'] is not None:
            markers += shape_markers(
                cart_shapes(self.trails['reference'].last, 0.5 * v['wheel_separation']),
                'reference', header(self.views['reference']))
        return MarkerArray(markers=markers)

    def send_last(self, executor, idle_spins=5, timeout_s=DELIVER_S):
        """
        At the node's end (:func:`~.executor.send_last`): draw the poses still waiting.

        Takes them (``executor``'s zero-timeout spins, until ``idle_spins`` in a row have
        brought none), waits until each publisher has matched every subscription the graph
        shows, then draws: the paths and markers end where the odometry did. Both within
        ``timeout_s``: poses that go on arriving (a loop still running) do not hold it.
        """
        deadline = time.monotonic() + timeout_s
        idle = 0
        while idle < idle_spins and time.monotonic() < deadline:
            before = self.received
            executor.spin_once(timeout_sec=0.0)
            idle = idle + 1 if self.received == before else 0
        pubs = [*self.pub_path.values(), self.pub_markers]
        while not all(listened(self, p, ()) for p in pubs) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        self.draw()

    def draw(self):
        """Publish the paths and markers that changed since the last call."""
        sent = self._sent
        for s in STREAMS:
            version = self.trails[s].version
            if self.views[s] is not None and version != sent['path'][s]:
                sent['path'][s] = version
                self.pub_path[s].publish(self.path(s))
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
