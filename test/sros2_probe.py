# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The intruders of the SROS2 enforcement test (test_security.py), run as processes of their own.

``python sros2_probe.py plain``: an unsecured process, as ``ros2 topic pub`` would be: a
participant that publishes plausible ``cmd_wrench`` commands (force ``FORCE``, stamps cycling
through the run's steps, so that a lockstep plant would take them) and a second participant
(another context) that listens to ``cmd_wrench`` and ``odom``. It prints ``ready`` once its
publisher matches its own listener (unsecured DDS works), then publishes until SIGINT or
SIGTERM and writes its result, as JSON, to ``RESULT``: the most subscriptions its publisher
ever matched, the forces its listener heard, the odometry messages it heard.

``python sros2_probe.py refused ENCLAVE RESULT``: a secured process in the valid ``ENCLAVE``
(its keystore from the environment) that tries to create a ``cmd_wrench`` publisher and a
``cmd_vel`` one; writes what became of each to ``RESULT``.

Both say which ``libfastrtps`` the process loaded. The result goes to a file written whole
(:func:`result_of` reads it), not to stdout: Fast DDS's logging thread writes its errors
there too, and one of its lines landed inside the JSON line (a refused writer's).
"""

import json
import os
import signal
import sys
import time

from geometry_msgs.msg import TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

FORCE = 123.0
PERIOD_NS = 10_000_000  # paper.yaml: 100 Hz
STEPS = 201
PUBLISH_PERIOD_S = 0.005  # 200 wrenches a second


def result_of(path, output=''):
    """Return the JSON result a probe wrote to ``path`` (``output``: what it printed)."""
    assert os.path.exists(path), f'the probe wrote no result:\n{output[-3000:]}'
    with open(path, encoding='utf-8') as f:
        return json.load(f)


def _write(path, result):
    with open(path + '.part', 'w', encoding='utf-8') as f:
        json.dump(result, f)
    os.replace(path + '.part', path)


def _libs():
    with open('/proc/self/maps') as f:
        return sorted({line.split()[-1] for line in f if 'libfastrtps' in line})


def _node(name, ctx):
    # only what the test asks for: no parameter or type description services
    return rclpy.create_node(name, context=ctx, start_parameter_services=False,
                             parameter_overrides=[Parameter('start_type_description_service',
                                                            value=False)])


def plain(path):
    """Publish wrenches unsecured; listen unsecured; report, on a stop signal, as JSON."""
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    contexts = [Context(), Context()]
    for ctx in contexts:
        rclpy.init(context=ctx)
    intruder, listener = _node('intruder', contexts[0]), _node('plain_listener', contexts[1])
    pub = intruder.create_publisher(WrenchStamped, 'cmd_wrench', 10)
    heard = {'forces': set(), 'odom': 0}
    listener.create_subscription(WrenchStamped, 'cmd_wrench',
                                 lambda m: heard['forces'].add(m.wrench.force.x), 10)
    listener.create_subscription(Odometry, 'odom',
                                 lambda m: heard.__setitem__('odom', heard['odom'] + 1), 10)
    executors = [SingleThreadedExecutor(context=c) for c in contexts]
    executors[1].add_node(listener)
    matched, k, ready = 0, 0, False
    start = time.monotonic()
    while not stop and time.monotonic() < start + 300.0:
        msg = WrenchStamped()
        msg.header.frame_id = 'base_link'
        t_ns = (k % STEPS) * PERIOD_NS
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        msg.wrench.force.x = FORCE
        pub.publish(msg)
        k += 1
        matched = max(matched, pub.get_subscription_count())
        while not stop and time.monotonic() < start + k * PUBLISH_PERIOD_S:
            executors[1].spin_once(timeout_sec=PUBLISH_PERIOD_S)
        if not ready and heard['forces']:
            ready = True
            print('ready', flush=True)
    result = {'matched_max': matched, 'forces': sorted(heard['forces']), 'odom': heard['odom'],
              'published': k, 'libs': _libs()}
    _write(path, result)
    for ex in executors:
        ex.shutdown()
    for ctx in contexts:
        rclpy.try_shutdown(context=ctx)


def refused(enclave, path):
    """Try to create the publishers in ``enclave``; report what happened as JSON."""
    ctx = Context()
    rclpy.init(args=['--ros-args', '--enclave', enclave], context=ctx)
    node = _node('intruder', ctx)
    result = {'libs': _libs()}
    for topic, cls in (('cmd_wrench', WrenchStamped), ('cmd_vel', TwistStamped)):
        try:
            node.create_publisher(cls, topic, 10)
            result[topic] = 'created'
        except Exception as e:  # rclpy's RCLError: the permissions refused the writer
            result[topic] = f'refused: {str(e).splitlines()[0]}'
    _write(path, result)
    node.destroy_node()
    rclpy.try_shutdown(context=ctx)


if __name__ == '__main__':
    if sys.argv[1] == 'plain':
        plain(sys.argv[2])
    else:
        refused(sys.argv[2], sys.argv[3])
