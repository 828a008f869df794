# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``/diagnostics`` of a node: what it accepted and dropped, its own state, bad endpoints.

:func:`node_status` builds the ``diagnostic_msgs/DiagnosticStatus`` (plain Python, tested
without ROS); :class:`Diagnostics` publishes it once a second on a steady timer, while
``/diagnostics`` has a subscriber.
"""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

HARDWARE_ID = 'mobile_robot_control'


def node_status(name, drops, extra=None, incompatible=(), previous_drops=0):
    """
    Return the ``DiagnosticStatus`` of the node ``name``.

    ``drops`` is its :class:`~.inputs.DropCounter`; ``extra`` the node's own ``{key:
    value}`` (keys ``_level`` and ``_message`` override the level and lead the message);
    ``incompatible`` the endpoints that cannot talk to it; ``previous_drops`` the drop total
    of the last report: new drops or incompatible endpoints make the level WARN.

    Keys: ``dropped_total``, ``dropped <topic>: <reason>``, ``accepted_total``,
    ``accepted <topic>``, the node's own keys, then ``incompatible_endpoints`` and
    ``incompatible <i>`` when there are any.
    """
    extra = dict(extra or {})
    level = extra.pop('_level', None)
    total = drops.total
    if level is None:
        level = DiagnosticStatus.WARN if total > previous_drops or incompatible else \
            DiagnosticStatus.OK
    if isinstance(level, int):
        # the field is a byte: rclpy stores an int unchecked and serialises garbage
        level = bytes([level])
    st = DiagnosticStatus(name=name, hardware_id=HARDWARE_ID, level=level)
    inputs = (f'{len(incompatible)} incompatible endpoints' if incompatible else None) or (
        f'{total} input messages dropped' if total else None)
    st.message = '; '.join(m for m in (extra.pop('_message', None), inputs) if m) or 'ok'
    values = [('dropped_total', total)]
    values += [(f'dropped {k}', v) for k, v in sorted(drops.counts.items())]
    values += [('accepted_total', drops.accepted_total)]
    values += [(f'accepted {k}', v) for k, v in sorted(drops.accepted.items())]
    values += list(extra.items())
    if incompatible:
        values.append(('incompatible_endpoints', len(incompatible)))
        values += [(f'incompatible {i}', e) for i, e in enumerate(incompatible)]
    st.values = [KeyValue(key=k, value=str(v)) for k, v in values]
    return st


def merge_status(status, more):
    """
    Add the ``{key: value}`` of ``more`` to ``status`` (both as :func:`node_status` takes them).

    Of the two ``_level`` (with its ``_message``) the higher one is kept. Returns ``status``.
    """
    more = dict(more)
    level, message = more.pop('_level', None), more.pop('_message', None)
    status.update(more)
    if level is not None and level > status.get('_level', -1):
        status['_level'], status['_message'] = level, message
    return status


def status_values(status):
    """Return a ``DiagnosticStatus``'s values as ``{key: value}`` (strings)."""
    return {kv.key: kv.value for kv in status.values}


class Diagnostics:
    """
    Publishes a node's :func:`node_status` on ``/diagnostics`` once a second (steady time).

    :param node: the rclpy node.
    :param drops: its :class:`~.inputs.DropCounter`.
    :param status: returns the node's own ``{key: value}`` at each report (or ``None``).
    :param endpoints: returns the incompatible endpoints (``LoopNode.check_endpoints``).
    :param now: returns the header stamp (``builtin_interfaces/Time``); default: the node's
        clock (``use_sim_time`` honoured).
    """

    PERIOD_S = 1.0

    def __init__(self, node, drops, status=None, endpoints=None, now=None):
        self.node = node
        self.drops = drops
        self.status = status
        self.endpoints = endpoints
        self.now = now or (lambda: node.get_clock().now().to_msg())
        self._reported_drops = 0
        self.pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        node.create_timer(self.PERIOD_S, self.publish,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self):
        """
        Publish one ``DiagnosticStatus`` for this node on ``/diagnostics``, if anyone listens.

        Nobody listening, nothing is built: a report asks the graph about every endpoint of
        the node (0.7 ms), which stalls a loop at 1 kHz (benchmarks/RESULTS.md, the effort
        chain). New drops are those since the last report sent.
        """
        if self.pub.get_subscription_count() == 0:
            return
        node = self.node
        st = node_status(node.get_fully_qualified_name(), self.drops,
                         self.status() if self.status is not None else None,
                         self.endpoints() if self.endpoints is not None else (),
                         self._reported_drops)
        self._reported_drops = self.drops.total
        arr = DiagnosticArray()
        arr.header.stamp = self.now()
        arr.status = [st]
        self.pub.publish(arr)
