# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A lockstep node's first messages, held until the subscribers it was told of are matched.

``wait_for_subscribers`` (a loop node's start-up parameter) names nodes that must get every
message of the node's outputs from ``t = 0``: a recorder (``loop.launch.py record:=true``).
In lockstep each publisher of such a node is a :class:`HeldOutput`: what it is given to
publish waits, in order, until :func:`listened` holds for its topic, and is then sent; from
then on it publishes directly.

Why the publisher's side: a message sent before its publisher has matched a subscription
never reaches that subscription (the loop is volatile), and the two sides of a match are
made apart, each when its own process's discovery describes the other endpoint. The
subscriber's side comes first for a recorder (it subscribes to publishers it has seen) and
nothing in its graph shows the other side; only the publisher's process can tell, from the
publisher's own matched count. A named node that never subscribes to a topic holds that
output for :data:`HOLD_TIMEOUT_S` at most: then one warning, and the held messages go. A node
that ends by itself first sends what its outputs hold (``executor.release_held``).
"""

import time

from rclpy.clock import Clock, ClockType
from rclpy.serialization import serialize_message

from .qos import endpoint_mismatch, endpoint_node, type_name

RETRY_S = 0.005        # how often a held output looks at the graph again
HOLD_TIMEOUT_S = 30.0  # longest an output waits for a named subscriber, then sends anyway


def listened(node, publisher, names):
    """
    Whether ``publisher``'s messages reach each node of ``names`` from now on.

    The graph of ``node`` shows a subscription of each named node (its name, or its fully
    qualified name) on the topic, and the publisher has matched as many subscriptions as the
    graph shows that it can serve (type and QoS: :func:`.qos.endpoint_mismatch`). A side of a
    match and the graph are updated together when discovery describes an endpoint, so the
    count covers the named ones.
    """
    ours = type_name(publisher.msg_type)
    served = [i for i in node.get_subscriptions_info_by_topic(publisher.topic_name)
              if endpoint_mismatch(i, ours, offered=publisher.qos_profile,
                                   requested=i.qos_profile) is None]
    present = {i.node_name for i in served} | {endpoint_node(i) for i in served}
    return set(names) <= present and publisher.get_subscription_count() >= len(served)


class HeldOutput:
    """
    A publisher whose messages wait until :func:`listened` (or :data:`HOLD_TIMEOUT_S`).

    ``inner`` is what it publishes through (an rclpy publisher or a bus output); the
    attributes the nodes read of a publisher are passed on. Messages are held as CDR bytes:
    a node may reuse a message object for the next one.
    """

    def __init__(self, node, inner, names, timeout_s=HOLD_TIMEOUT_S):
        self.node, self.inner, self.names = node, inner, tuple(names)
        self.publisher = getattr(inner, 'publisher', inner)   # the rclpy publisher
        self.topic_name, self.msg_type = inner.topic_name, inner.msg_type
        self.timeout_s = timeout_s
        self.held = []     # None once released
        self._timer = None
        self._since = None

    def get_subscription_count(self):
        """
        Return the publisher's matched subscriptions; while held, the named ones it waits for too.

        They will get every message: a node that builds a message only while someone listens
        (the plant's ``joint_states``), or that starts once enough listen (the plant's
        ``start_min_subscribers``), counts them before they are matched.
        """
        count = self.inner.get_subscription_count()
        if self.held is None:
            return count
        infos = self.node.get_subscriptions_info_by_topic(self.topic_name)
        present = {i.node_name for i in infos} | {endpoint_node(i) for i in infos}
        return count + sum(1 for name in self.names if name not in present)

    def publish(self, msg):
        """Send ``msg`` now if the named subscribers listen, else hold it (in order)."""
        if self.held is None:
            self.inner.publish(msg)
            return
        self.held.append(msg if isinstance(msg, bytes) else serialize_message(msg))
        if self._since is None:
            self._since = time.monotonic()
        if not self._try_release() and self._timer is None:
            self._timer = self.node.create_timer(
                RETRY_S, self._try_release, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _try_release(self):
        if self.held is None:
            return True
        if not listened(self.node, self.publisher, self.names):
            if time.monotonic() - self._since < self.timeout_s:
                return False
            self.node.get_logger().warning(
                f"{self.topic_name}: no subscription of {', '.join(self.names)} matched "
                f'after {self.timeout_s:g} s (wait_for_subscribers); sending without it')
        held, self.held = self.held, None
        if self._timer is not None:
            self.node.destroy_timer(self._timer)
            self._timer = None
        self.publish = self.inner.publish
        self.get_subscription_count = self.inner.get_subscription_count
        for data in held:
            self.inner.publish(data)
        return True
