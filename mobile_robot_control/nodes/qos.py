# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The QoS of every endpoint, and the rules that decide whether two endpoints match.

The rules are pure functions of QoS profiles and endpoint descriptions (what
``get_publishers_info_by_topic`` returns): tested without a ROS graph.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# The control loop is reliable: in lockstep a lost message would stall a step, and in real
# time a lost command is worse than a late one at these rates. Keep-last 100, volatile: the
# depth absorbs a burst (a bag replayed faster than it was recorded) without losing samples.
LOOP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
# Real time, subscriptions of the loop: the newest sample only. Under overload a deeper queue
# turns into latency (at 1 kHz here, keep-last 100 made the controller answer 70 ms old
# odometry); depth 1 drops the old ones instead. Publishers keep LOOP_QOS (depth is not part
# of QoS compatibility).
REALTIME_INPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                                reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE)
# /clock: a reliable publisher (it matches the best-effort subscription of rclpy's time
# source too), keep-last as deep as the loop's topics: in lockstep each step's clock is a
# loop message, and a subscriber that fell behind (a loaded recorder) gets the steps it
# missed again from this history; with rosbag2's keep-last 10 a bag lost the clock of steps
# whose odometry it kept (test_recorder.py).
CLOCK_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=LOOP_QOS.depth,
                       reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
RECORD_DEPTH = 100  # the recorder's keep-last depth of a best-effort topic
HELD_DEPTH = 5000   # a lockstep output's history for its wait_for_subscribers (held_qos)


def held_qos(qos):
    """
    Return ``qos`` with a history of :data:`HELD_DEPTH`: a lockstep output's, for a recorder.

    A reliable writer sends again what a subscriber has lost (a socket buffer that overflowed
    while its process was starved or stopped) only while the message is in its history. A
    lockstep loop is not paced by its recorder, and at hundreds of steps a second keep-last
    100 is a fraction of a second of it: a recorder starved longer lost steps for good
    (``test_recorder.py``). 5000 messages (Fast DDS's own resource limit) are tens of
    seconds of a lockstep loop, and at most that many messages in memory; a keep-last
    history never blocks the publisher (keep-all does, then fails, once a stopped subscriber
    has filled it).
    """
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(qos.depth, HELD_DEPTH),
                      reliability=qos.reliability, durability=qos.durability)


def input_qos(lockstep):
    """Return the QoS of a loop subscription: LOOP_QOS in lockstep, newest-only in real time."""
    return LOOP_QOS if lockstep else REALTIME_INPUT_QOS


def incompatibility(offered, requested):
    """
    Return why a publisher's QoS ``offered`` cannot serve a subscription's ``requested``.

    The rules of the RMW for the policies the loop sets: a best-effort publisher cannot
    serve a reliable subscription, a volatile one cannot serve a transient-local one.
    Return ``None`` when they match.
    """
    if (requested.reliability == ReliabilityPolicy.RELIABLE
            and offered.reliability == ReliabilityPolicy.BEST_EFFORT):
        return 'RELIABILITY'
    if (requested.durability == DurabilityPolicy.TRANSIENT_LOCAL
            and offered.durability == DurabilityPolicy.VOLATILE):
        return 'DURABILITY'
    return None


def type_name(msg_type):
    """Return the ROS name of a message class: ``nav_msgs/msg/Odometry``."""
    module = msg_type.__module__.split('.')
    return f'{module[0]}/msg/{msg_type.__name__}'


def endpoint_node(info):
    """Return the fully qualified node name of an endpoint ``info`` (``TopicEndpointInfo``)."""
    if info.node_name == '_NODE_NAME_UNKNOWN_':
        return '(a node not yet discovered)'
    ns = info.node_namespace.rstrip('/')
    return f'{ns}/{info.node_name}'


def endpoint_mismatch(info, our_type, offered, requested):
    """
    Return why the endpoint ``info`` cannot talk to ours, or ``None``.

    ``our_type`` is our message type's ROS name; ``offered`` and ``requested`` are the
    publisher's and the subscription's QoS (one of them ``info.qos_profile``).
    """
    if info.topic_type != our_type:
        return f'type {info.topic_type} is not {our_type}'
    policy = incompatibility(offered, requested)
    return f'QoS {policy} incompatible' if policy else None


def adapt_request_to_offers(infos, depth=RECORD_DEPTH):
    """
    Return the subscription QoS that receives from every publisher in ``infos``.

    As rosbag2: reliable only if all publishers are reliable, transient-local only if all
    are (then their latched messages are received too). A reliable topic is kept whole
    (keep-all): a recorder that falls behind its publishers, a lockstep loop that runs faster
    than a bag is written, loses none of what it was sent (with keep-last 100 it lost all but
    the newest 100). A best-effort topic keeps the newest ``depth``.
    """
    profiles = [i.qos_profile for i in infos]
    reliable = bool(profiles) and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = bool(profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if reliable else HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def playback_qos(profiles):
    """
    Return the QoS to replay a topic whose publishers offered ``profiles``.

    Reliability and durability are the recorded ones when every profile agrees (reliable,
    volatile otherwise, as rosbag2's default); keep-last 10 for transient-local topics (what
    a late subscriber gets, as rosbag2) and 100 otherwise, so a fast replay does not overrun
    a reliable subscriber.
    """
    reliability = {p.reliability for p in profiles}
    durability = {p.durability for p in profiles}
    rel = ReliabilityPolicy.RELIABLE
    if len(reliability) == 1 and reliability <= {ReliabilityPolicy.BEST_EFFORT}:
        rel = ReliabilityPolicy.BEST_EFFORT
    dur = DurabilityPolicy.VOLATILE
    if len(durability) == 1 and durability <= {DurabilityPolicy.TRANSIENT_LOCAL}:
        dur = DurabilityPolicy.TRANSIENT_LOCAL
    depth = 10 if dur == DurabilityPolicy.TRANSIENT_LOCAL else 100
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=rel,
                      durability=dur)
