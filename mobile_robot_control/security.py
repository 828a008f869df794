# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
security_policy: the SROS2 policy of the package's node graph, least privilege.

Usage::

    security_policy [--namespace robot_1] [--enclave /mobile_robot_control]
        [--odom TOPIC] [--joint-states TOPIC] [--effort-topic TOPIC] [--use-sim-time]
        [--output FILE]

Writes (to stdout, or ``--output``) a policy in sros2's schema (``policy.xsd``, version
0.2.0) with one enclave per node process, ``<enclave>/<node>``, each allowed what its node
publishes, subscribes and serves and nothing else (:data:`GRAPH`); ``<enclave>/bringup`` (the
four loop nodes in one process, and its ``--record`` recorder) has one profile per node it
runs. The shipped ``security/policy.xml`` is its output without options (a test checks it);
the other options write the policy of a robot in a namespace or on renamed topics, as the
launch files' arguments of the same names run it. ``ros2 security generate_artifacts -k
KEYSTORE -p policy.xml`` makes the keystore (docs/security.md). Standard library only.

A name in :data:`GRAPH` is relative (resolved in the robot's namespace), private (``~/name``,
the node's own, as a lifecycle node's ``~/change_state`` and ``~/transition_event``),
absolute (``/tf``), or ``/clock``: absolute in the root namespace, relative
(``<namespace>/clock``) in a namespace, where the launch files and ``bringup``'s robots remap
it so that each robot keeps its own lockstep time.
"""

import argparse
import collections
import sys
import xml.etree.ElementTree as ET

POLICY_VERSION = '0.2.0'
ENCLAVE_ROOT = '/mobile_robot_control'

# what every rclpy node has: its log, its parameter events and its parameter services
NODE_PUBLISH = ('/parameter_events', '/rosout')
NODE_SERVICES = ('describe_parameters', 'get_parameter_types', 'get_parameters',
                 'get_type_description', 'list_parameters', 'set_parameters',
                 'set_parameters_atomically')

EFFORT = 'effort_controller/commands'  # the default of the effort_topic parameter
LIFECYCLE_SERVICES = tuple(f'~/{s}' for s in (
    'change_state', 'get_available_states', 'get_available_transitions', 'get_state',
    'get_transition_graph'))


class Grants(collections.namedtuple('Grants', 'publish subscribe reply', defaults=((), ()))):
    """What one node may do beyond every node's (:data:`NODE_PUBLISH`, :data:`NODE_SERVICES`)."""


# each node's topics and services (docs/interfaces.md); a test compares them with the live graph
GRAPH = {
    'reference_cart': Grants(publish=('reference', 'reference/accel', '/tf', '/diagnostics'),
                             subscribe=('reference/cmd_vel', '/clock')),
    'kinematic_commander': Grants(publish=('cmd_vel', 'cmd_accel', 'tracking_error',
                                           '/diagnostics'),
                                  subscribe=('reference', 'reference/accel', 'odom')),
    # a lifecycle node: its state machine's services and transition events
    'dynamic_controller': Grants(publish=('cmd_wrench', EFFORT, 'controller_state',
                                          '/diagnostics', '~/transition_event'),
                                 subscribe=('cmd_vel', 'cmd_accel', 'odom'),
                                 reply=LIFECYCLE_SERVICES),
    'plant_simulator': Grants(publish=('odom', 'joint_states', 'plant_description', '/clock',
                                       '/tf', '/diagnostics'),
                              subscribe=('cmd_wrench', EFFORT)),
    'wheel_odometry': Grants(publish=('odom', '/tf', '/diagnostics'), subscribe=('joint_states',)),
    'path_visualizer': Grants(publish=('path', 'reference_path', 'markers'),
                              subscribe=('odom', 'reference')),
    'viewer': Grants(publish=(), subscribe=('odom', 'reference')),
    # a teleop node (teleop_twist_keyboard, a joystick's) steering shape: teleop's cart,
    # started as `--enclave <root>/teleop -r __node:=teleop -r cmd_vel:=reference/cmd_vel`
    'teleop': Grants(publish=('reference/cmd_vel',)),
}
# the recorder reads every topic the others publish (it records what it finds in the graph);
# a node's private topic (~/name) is <node>/name to the recorder
GRAPH['recorder'] = Grants(publish=(), subscribe=tuple(sorted(
    {f'{node}{t[1:]}' if t.startswith('~') else t
     for node, g in GRAPH.items() for t in g.publish} | set(NODE_PUBLISH))))
# enclave: the nodes of its process (one process, one DDS participant, one enclave)
PROCESSES = {name: (name,) for name in GRAPH}
PROCESSES['bringup'] = ('reference_cart', 'kinematic_commander', 'dynamic_controller',
                        'plant_simulator', 'recorder')


def normalize_namespace(namespace):
    """Return ``namespace`` as ROS writes it: ``/`` or ``/a/b`` (no trailing slash)."""
    parts = [p for p in (namespace or '').split('/') if p]
    return '/' + '/'.join(parts)


def check_enclave_root(root):
    """Raise ``ValueError`` unless ``root`` is an enclave root such as ``/a/b``."""
    names = root.split('/')[1:]
    if not root.startswith('/') or not all(n and (n[0].isalpha() or n[0] == '_') and
                                           all(c.isalnum() or c == '_' for c in n)
                                           for n in names):
        raise ValueError(f'--enclave: an enclave root is an absolute path of names such as '
                         f'/mobile_robot_control, got {root!r}')


def grants(node, namespace='/', renames=None, use_sim_time=False):
    """
    Return ``(publish, subscribe, reply)`` of ``node``: the names as the policy writes them.

    ``renames`` maps a topic of :data:`GRAPH` (``odom``, ``joint_states``, the effort topic)
    to the name the robot uses; ``use_sim_time`` adds the ``/clock`` every node then hears.
    """
    namespace = normalize_namespace(namespace)
    renames = renames or {}

    def name(topic):
        topic = renames.get(topic, topic)
        if topic == '/clock' and namespace != '/':
            return 'clock'
        return topic
    g = GRAPH[node]
    publish = {name(t) for t in g.publish} | set(NODE_PUBLISH)
    subscribe = {name(t) for t in g.subscribe}
    if use_sim_time:
        subscribe.add('/clock')
    reply = {f'~/{s}' for s in NODE_SERVICES} | set(g.reply)
    return sorted(publish), sorted(subscribe), sorted(reply)


def policy(namespace='/', enclave=ENCLAVE_ROOT, renames=None, use_sim_time=False):
    """Return the policy of the node graph: an ``xml.etree`` element ``<policy>``."""
    check_enclave_root(enclave)
    namespace = normalize_namespace(namespace)
    root = ET.Element('policy', version=POLICY_VERSION)
    enclaves = ET.SubElement(root, 'enclaves')
    for process in sorted(PROCESSES):
        element = ET.SubElement(enclaves, 'enclave', path=f'{enclave}/{process}')
        profiles = ET.SubElement(element, 'profiles')
        for node in sorted(PROCESSES[process]):
            publish, subscribe, reply = grants(node, namespace, renames, use_sim_time)
            profile = ET.SubElement(profiles, 'profile', node=node, ns=namespace)
            for tag, kind, qualifier, names in (('services', 'service', 'reply', reply),
                                                ('topics', 'topic', 'subscribe', subscribe),
                                                ('topics', 'topic', 'publish', publish)):
                if names:
                    group = ET.SubElement(profile, tag, {qualifier: 'ALLOW'})
                    for n in names:
                        ET.SubElement(group, kind).text = n
    return root


def policy_text(**kwargs):
    """Return :func:`policy` as the text of an XML file (what ``security_policy`` writes)."""
    root = policy(**kwargs)
    ET.indent(root)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<!-- SROS2 policy of mobile_robot_control, written by security_policy '
            '(mobile_robot_control/security.py; docs/security.md). An enclave is per process '
            '(one DDS participant): one for each node run alone, <root>/<node>, and one for '
            'bringup, <root>/bringup, with a profile for each node it runs. -->\n'
            + ET.tostring(root, encoding='unicode') + '\n')


def parser():
    """Return the command-line options of security_policy."""
    p = argparse.ArgumentParser(prog='security_policy', description=__doc__.splitlines()[1])
    p.add_argument('--namespace', default='/', help="the robot's namespace (default: /)")
    p.add_argument('--enclave', default=ENCLAVE_ROOT,
                   help=f'the enclave root; each process gets <root>/<node> (default: '
                        f'{ENCLAVE_ROOT})')
    p.add_argument('--odom', default='odom', help='the odometry topic the loop closes on')
    p.add_argument('--joint-states', default='joint_states', help='the joint states topic')
    p.add_argument('--effort-topic', default=EFFORT, help="the wheel efforts' topic")
    p.add_argument('--use-sim-time', action='store_true',
                   help='every node subscribes /clock (Gazebo)')
    p.add_argument('--output', default=None, help='write here instead of stdout')
    return p


def main(args=None):
    """Print or write the policy; a bad option is one line and exit 2."""
    opts = parser().parse_args(args)
    renames = {'odom': opts.odom, 'joint_states': opts.joint_states, EFFORT: opts.effort_topic}
    try:
        for option, topic in (('--odom', opts.odom), ('--joint-states', opts.joint_states),
                              ('--effort-topic', opts.effort_topic)):
            if not topic or topic.endswith('/') or '~' in topic or ' ' in topic:
                raise ValueError(f'{option}: not a topic name: {topic!r}')
        text = policy_text(namespace=opts.namespace, enclave=opts.enclave, renames=renames,
                           use_sim_time=opts.use_sim_time)
    except ValueError as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    if opts.output is None:
        sys.stdout.write(text)
        return 0
    try:
        with open(opts.output, 'w', encoding='utf-8') as f:
            f.write(text)
    except OSError as e:
        print(f'error: cannot write {opts.output}: {e.strerror or e}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    sys.exit(main())
