# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
viewer: the live run in the Foxglove app, without RViz or foxglove_bridge.

Usage::

    viewer [--ros-args -p port:=8765 -p host:=127.0.0.1 -r __ns:=/robot_0]

then, in the Foxglove app, "Open connection" -> ``ws://127.0.0.1:8765``. An rclpy node that
subscribes ``odom`` and ``reference`` (nav_msgs/Odometry) and serves, over the Foxglove
WebSocket protocol (the official ``foxglove-sdk``; subprotocol ``foxglove.sdk.v1``), at
``publish_rate_hz`` and only what changed, on channels named as the ROS topics would be in
the node's namespace (``/robot_0/path`` ...):

* ``<ns>/path``, ``<ns>/reference_path`` (``foxglove.PosesInFrame``): the paths so far,
  thinned and bounded as path_visualizer's;
* ``<ns>/markers`` (``foxglove.SceneUpdate``): entities ``robot`` and ``reference``, the
  same shapes as path_visualizer's markers;
* ``/tf`` (``foxglove.FrameTransforms``): ``odom -> base_link`` and ``odom -> <the cart's
  frame>``, from the odometry frames;
* ``<ns>/odom``, ``<ns>/reference`` (JSON ``{"stamp", "x", "y", "yaw", "v", "w"}``): for
  the Plot panel.

Message log times are the odometry stamps. The server listens on ``host`` (127.0.0.1 by
default: this machine only) and advertises no capability: a client cannot publish, call a
service or set a parameter through it, so the viewer cannot drive the robot. The SDK is
imported here only.
"""

import ipaddress
import sys

import foxglove
from foxglove.channels import FrameTransformsChannel, PosesInFrameChannel, \
    SceneUpdateChannel
from foxglove.messages import ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, \
    FrameTransform, FrameTransforms, Pose, PosesInFrame, Quaternion, SceneEntity, \
    SceneUpdate, Timestamp, Vector3

from .executor import run
from .path_visualizer import DrawingNode, PATH_TOPICS, STREAMS
from ..core.errors import ParameterError
from ..core.spec import VIEWER
from ..core.stamps import split_ns
from ..core.view import cart_shapes, robot_shapes

ENTITIES = {'odom': 'robot', 'reference': 'reference'}
STATE_SCHEMA = {
    'type': 'object',
    'properties': {k: {'type': 'number'} for k in ('stamp', 'x', 'y', 'yaw', 'v', 'w')},
}


def check_host(host):
    """Raise :class:`ParameterError` unless ``host`` is an IP address or ``localhost``."""
    if host == 'localhost':
        return
    try:
        ipaddress.ip_address(host)
    except ValueError:
        raise ParameterError('host', f'not an IP address nor localhost: {host!r}') from None


def _timestamp(ns):
    return Timestamp(*split_ns(ns))


def _quaternion(q):
    return Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])


def _pose(position, orientation):
    return Pose(position=Vector3(x=position[0], y=position[1], z=position[2]),
                orientation=_quaternion(orientation))


def scene_entity(entity_id, frame_id, stamp_ns, shapes):
    """Return a ``foxglove.SceneEntity`` of core shapes (cubes, cylinders, arrows)."""
    cubes, cylinders, arrows = [], [], []
    for s in shapes:
        pose, color = _pose(s.position, s.orientation), Color(r=s.color[0], g=s.color[1],
                                                              b=s.color[2], a=s.color[3])
        size = Vector3(x=s.size[0], y=s.size[1], z=s.size[2])
        if s.kind == 'cube':
            cubes.append(CubePrimitive(pose=pose, size=size, color=color))
        elif s.kind == 'cylinder':
            cylinders.append(CylinderPrimitive(pose=pose, size=size, bottom_scale=1.0,
                                               top_scale=1.0, color=color))
        else:
            length, width = s.size[0], s.size[1]
            arrows.append(ArrowPrimitive(pose=pose, shaft_length=0.7 * length,
                                         shaft_diameter=width, head_length=0.3 * length,
                                         head_diameter=2.0 * width, color=color))
    return SceneEntity(timestamp=_timestamp(stamp_ns), frame_id=frame_id, id=entity_id,
                       cubes=cubes, cylinders=cylinders, arrows=arrows)


class ViewerNode(DrawingNode):
    """Serves the run to Foxglove clients; the server stops with the node."""

    def __init__(self, name='viewer', **kwargs):
        self.server = None
        super().__init__(name, 'viewer', VIEWER, **kwargs)
        v = self.params.values
        self.context_fg = foxglove.Context()
        try:
            # no capabilities: no clientPublish, no services, no parameters
            self.server = foxglove.start_server(name=self.get_fully_qualified_name(),
                                                host=v['host'], port=v['port'],
                                                capabilities=[], context=self.context_fg)
        except Exception as e:  # the SDK raises its own error for a port in use
            raise ParameterError('port', f"cannot listen on {v['host']}:{v['port']}: "
                                         f'{e}') from None
        self.port = self.server.port
        ctx = self.context_fg
        topic = self.resolve_topic_name
        self.channels = {
            'path': {s: PosesInFrameChannel(topic(PATH_TOPICS[s]), context=ctx)
                     for s in STREAMS},
            'markers': SceneUpdateChannel(topic('markers'), context=ctx),
            'tf': FrameTransformsChannel('/tf', context=ctx),
            'state': {s: foxglove.Channel(topic(s), schema=STATE_SCHEMA, context=ctx)
                      for s in STREAMS},
        }
        self._sent = {'path': {s: -1 for s in STREAMS}, 'newest': {s: None for s in STREAMS}}
        self.logged = {'path': 0, 'reference_path': 0, 'markers': 0, 'tf': 0, 'state': 0}
        open_to = 'this machine only' if v['host'] in ('127.0.0.1', 'localhost', '::1') \
            else 'the network'
        self.get_logger().info(f"Foxglove WebSocket server on ws://{v['host']}:{self.port} "
                               f'({open_to}; no client publishing)')

    def _check(self, values):
        check_host(values['host'])

    def make_item(self, view):
        """Return what a path keeps of a pose: a ``foxglove.Pose``."""
        return _pose(view.position, view.orientation)

    def redraw(self):
        """Send the scene again at the next draw."""
        self._sent['newest'] = {s: None for s in STREAMS}

    def draw(self):
        """Log what changed since the last call to the Foxglove channels."""
        v = self.params.values
        sent = self._sent
        for s in STREAMS:
            view, trail = self.views[s], self.trails[s]
            if view is not None and trail.version != sent['path'][s]:
                sent['path'][s] = trail.version
                self.channels['path'][s].log(
                    PosesInFrame(timestamp=_timestamp(view.stamp_ns), frame_id=view.frame_id,
                                 poses=list(trail.items)), log_time=view.stamp_ns)
                self.logged[PATH_TOPICS[s]] += 1
        newest = self.newest()
        changed = [s for s in STREAMS if newest[s] is not None and newest[s] != sent['newest'][s]]
        if not changed:
            return
        sent['newest'] = newest
        entities, transforms = [], []
        for s in STREAMS:
            view = self.views[s]
            if view is None:
                continue
            pose = self.trails[s].last
            shapes = robot_shapes(pose, v['wheel_radius'], 0.5 * v['wheel_separation']) \
                if s == 'odom' else cart_shapes(pose, 0.5 * v['wheel_separation'])
            entities.append(scene_entity(ENTITIES[s], view.frame_id, view.stamp_ns, shapes))
            transforms.append(FrameTransform(
                timestamp=_timestamp(view.stamp_ns), parent_frame_id=view.frame_id,
                child_frame_id=view.child_frame_id,
                translation=Vector3(x=view.position[0], y=view.position[1],
                                    z=view.position[2]),
                rotation=_quaternion(view.orientation)))
        log_time = max(newest[s][0] for s in changed)
        self.channels['markers'].log(SceneUpdate(entities=entities), log_time=log_time)
        self.channels['tf'].log(FrameTransforms(transforms=transforms), log_time=log_time)
        self.logged['markers'] += 1
        self.logged['tf'] += 1
        for s in changed:
            view, (x, y, yaw) = self.views[s], self.trails[s].last
            self.channels['state'][s].log({'stamp': view.stamp_ns * 1e-9, 'x': x, 'y': y,
                                           'yaw': yaw, 'v': view.twist[0],
                                           'w': view.twist[1]}, log_time=view.stamp_ns)
            self.logged['state'] += 1

    def destroy_node(self):
        """Stop the server, then destroy the node."""
        if self.server is not None:
            self.server.stop()
            self.server = None
        super().destroy_node()


def main(args=None):
    """Run the viewer until shutdown (Ctrl-C, SIGTERM); a bad host or a busy port exits 2."""
    return run(ViewerNode, args)


if __name__ == '__main__':
    sys.exit(main())
