# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Helpers of the tests that run ROS: isolation, bounded waits, subprocesses, sample messages.

Isolation (:func:`isolate`, called by ``conftest.py`` when pytest imports it): a claimed
``ROS_DOMAIN_ID`` (:func:`claim_domain`, shared with the benchmarks) and the middleware of
``fastdds_localhost.xml`` for every participant of the run; subprocesses inherit both.
"""

import fcntl
import inspect
import itertools
import os
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
FIXTURES = os.path.join(os.path.dirname(REPO), 'shared', 'fixtures', 'external')
FIXTURE_BAG = os.path.join(FIXTURES, 'replay_testing_cmd_vel_only.mcap')
SEPARATOR = '\n' + '=' * 80 + '\n'
PROFILE = os.path.join(HERE, 'fastdds_localhost.xml')
# ROS's recommended domain ids on Linux are 0-101 (above, the ports of a domain's participants
# can fall into the kernel's ephemeral range); 0 is everyone's default
DOMAINS = range(1, 102)
# the environment of the middleware that isolate() sets (and ros2_cli_env passes on)
MIDDLEWARE_KEYS = ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE',
                   'FASTRTPS_DEFAULT_PROFILES_FILE')
# what would override the profile: a transport list, static peers, the XML QoS of endpoints
OVERRIDES = ('FASTDDS_BUILTIN_TRANSPORTS', 'ROS_STATIC_PEERS', 'ROS_LOCALHOST_ONLY',
             'RMW_FASTRTPS_USE_QOS_FROM_XML', 'FASTDDS_DEFAULT_PROFILES_FILE')

_LOCKS = []  # the domains this process holds (claim_domain), to release_domains()
_COUNTER = itertools.count()


def claim_domain():
    """
    Take a free ``ROS_DOMAIN_ID`` of :data:`DOMAINS` and return it; held by this process.

    Free: no other process holds its lock file (``mobile_robot_control_domain_<id>.lock`` in
    the temp directory, an exclusive ``flock``), so that two test runs, or a test run and a
    benchmark, never share a domain. Held until :func:`release_domains` or the process's end.
    """
    start = os.getpid() % len(DOMAINS)
    for i in range(len(DOMAINS)):
        domain = DOMAINS[(start + i) % len(DOMAINS)]
        path = os.path.join(tempfile.gettempdir(), f'mobile_robot_control_domain_{domain}.lock')
        f = open(path, 'w')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _LOCKS.append((domain, f))
        return domain
    raise RuntimeError(f'no free ROS_DOMAIN_ID in {DOMAINS.start}..{DOMAINS.stop - 1}')


def held_domains():
    """Return the domains this process holds, in the order claimed."""
    return [domain for domain, _ in _LOCKS]


def release_domains():
    """Release every domain this process holds."""
    while _LOCKS:
        _LOCKS.pop()[1].close()


def isolate(env=None):
    """
    Put a claimed domain and the test middleware into ``env`` (``os.environ``); return the id.

    The middleware: Fast DDS reads its participant from :data:`PROFILE` (UDP on the loopback
    interface, no shared memory, unicast discovery of the machine's participants), and
    ``SYSTEM_DEFAULT`` leaves it to that profile (``LOCALHOST`` would replace its transports
    by rmw_fastrtps' own, shared memory among them). A domain already claimed by this process
    is kept.
    """
    env = os.environ if env is None else env
    held = held_domains()
    if not held or env.get('ROS_DOMAIN_ID') not in {str(d) for d in held}:
        env['ROS_DOMAIN_ID'] = str(claim_domain())
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
    env['FASTRTPS_DEFAULT_PROFILES_FILE'] = PROFILE
    for key in OVERRIDES:
        env.pop(key, None)
    return int(env['ROS_DOMAIN_ID'])


def make_context():
    """Return a private, initialised rclpy ``Context`` on the process's domain."""
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ['ROS_DOMAIN_ID']))
    return ctx


def shutdown_context(ctx):
    """Shut a context down (idempotent)."""
    import rclpy
    rclpy.try_shutdown(context=ctx)


def spin_until(executor, predicate, timeout_s=30.0):
    """
    Spin ``executor`` until ``predicate()`` holds or ``timeout_s`` of wall time pass.

    Return the last value of ``predicate()``: a bounded wait, never a hang. The predicate is
    evaluated after every callback (or every 20 ms when none runs): one that goes over much
    data should throttle itself.
    """
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return predicate()
        executor.spin_once(timeout_sec=0.02)
    return True


def wait_until(predicate, timeout_s=20.0, period_s=0.02):
    """Poll ``predicate()`` (no spinning) until it holds or ``timeout_s`` pass; return it."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return predicate()
        time.sleep(period_s)
    return True


def unique(prefix):
    """Return a name unique to this process and call, for topics and namespaces."""
    return f'{prefix}_{os.getpid()}_{next(_COUNTER)}'


def node_command(module, *ros_args):
    """Return the command line running ``python -m mobile_robot_control.nodes.<module>``."""
    cmd = [sys.executable, '-m', f'mobile_robot_control.nodes.{module}']
    if ros_args:
        cmd += ['--ros-args', *ros_args]
    return cmd


def start_node(module, *ros_args, env=None):
    """Start a node executable as a subprocess (text pipes, the test environment + ``env``)."""
    env = dict(os.environ, PYTHONUNBUFFERED='1', **(env or {}))
    return subprocess.Popen(node_command(module, *ros_args), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=REPO)


def msg_file_text(package, name):
    """Return the text of an installed ``<package>/msg/<name>.msg``, found independently."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes + [sys.prefix]:
        path = os.path.join(prefix, 'share', package, 'msg', name + '.msg')
        if os.path.isfile(path):
            with open(path, encoding='utf-8', newline='') as f:
                return f.read()
    raise FileNotFoundError(f'{package}/msg/{name}.msg')


def hand_schema(root, dependencies):
    """Concatenate a root ``pkg/Type`` and its ``pkg/Type`` dependencies, in the given order."""
    package, name = root.split('/')
    parts = [msg_file_text(package, name)]
    for dep in dependencies:
        package, name = dep.split('/')
        parts.append(f'{SEPARATOR}MSG: {dep}\n{msg_file_text(package, name)}')
    return ''.join(parts)


# --- sample messages ---------------------------------------------------------------------

SAMPLE_TYPES = {
    'odom': 'nav_msgs/msg/Odometry',
    'cmd_vel': 'geometry_msgs/msg/TwistStamped',
    'cmd_wrench': 'geometry_msgs/msg/WrenchStamped',
    'cmd_accel': 'geometry_msgs/msg/AccelStamped',
    '/clock': 'rosgraph_msgs/msg/Clock',
    'joint_states': 'sensor_msgs/msg/JointState',
    'chatter': 'std_msgs/msg/String',
}
STAMPED = ('odom', 'cmd_vel', 'cmd_wrench', 'cmd_accel', 'joint_states')
BASE_STAMP_NS = 1_000_000_000_123


def sample_stamp_ns(i):
    """Return the header stamp of the ``i``-th sample message (ns)."""
    return BASE_STAMP_NS + i * 10_000_000


def sample_message(name, i):
    """Return the ``i``-th sample message of topic ``name`` (values depend on ``i``)."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import AccelStamped, TwistStamped, WrenchStamped
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String
    ns = sample_stamp_ns(i)
    stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
    x = 0.5 + i
    if name == 'odom':
        m = Odometry()
        m.header.frame_id, m.child_frame_id = 'odom', 'base_link'
        m.pose.pose.position.x, m.pose.pose.position.y = x, -x
        m.pose.pose.orientation.z, m.pose.pose.orientation.w = 0.6, 0.8
        m.pose.covariance = [0.01 * k + i for k in range(36)]
        m.twist.twist.linear.x, m.twist.twist.angular.z = 0.25 * x, -0.125 * x
    elif name == 'cmd_vel':
        m = TwistStamped()
        m.header.frame_id = 'base_link'
        m.twist.linear.x, m.twist.angular.z = x, -2.0 * x
    elif name == 'cmd_wrench':
        m = WrenchStamped()
        m.header.frame_id = 'base_link'
        m.wrench.force.x, m.wrench.torque.z = 3.0 * x, 0.1 * x
    elif name == 'cmd_accel':
        m = AccelStamped()
        m.header.frame_id = 'base_link'
        m.accel.linear.x, m.accel.angular.z = -x, x / 3.0
    elif name == '/clock':
        return Clock(clock=stamp)
    elif name == 'joint_states':
        m = JointState()
        m.name = ['left_wheel', 'right_wheel']
        m.position, m.velocity, m.effort = [x, -x], [2 * x, 2 * x], [0.0, 1.5]
    elif name == 'chatter':
        return String(data=f'hello {i}')
    else:
        raise KeyError(name)
    m.header.stamp = stamp
    return m


def plain(obj, like):
    """
    Return ``obj`` (rclpy, rosbags or mcap_ros2 message) as nested plain values.

    The fields are those of the rclpy message ``like``, so that messages decoded by
    different libraries compare equal when their values are.
    """
    if hasattr(like, 'get_fields_and_field_types'):
        return {name: plain(getattr(obj, name), getattr(like, name))
                for name in like.get_fields_and_field_types()}
    if isinstance(like, bool):
        return bool(obj)
    if isinstance(like, float):
        return float(obj)
    if isinstance(like, int):
        return int(obj)
    if isinstance(like, (str, bytes)):
        return obj
    items, likes = list(obj), list(like)  # sequences: list, array.array, numpy
    if len(items) != len(likes):
        return {'length': len(items)}
    return [plain(o, k) for o, k in zip(items, likes)]


class WarningLogger:
    """A node's logger that keeps the warnings it is given."""

    def __init__(self, real):
        self.real, self.warnings = real, []

    def warning(self, text, **kwargs):
        self.warnings.append(text)
        return self.real.warning(text, **kwargs)

    def __getattr__(self, name):
        return getattr(self.real, name)


def in_the_participant_deletion(err):
    """
    Whether ``err`` is the clean-up watchdog's dump with rclpy's last ``rcl_node_fini`` innermost.

    That call deletes the process's DDS participant, where Fast DDS 2.14.5 can livelock when
    peers leave at the same moment (``bounded_cleanup``'s docstring says what gdb showed):
    about one node process in two hundred here. Any other stack, or status, is a failure.
    """
    from rclpy.node import Node
    source, first = inspect.getsourcelines(Node.destroy_node)
    line = first + next(i for i, text in enumerate(source)
                        if '__node.destroy_when_not_in_use()' in text)
    dump = re.split(r'Timeout \(\d+:\d\d:\d\d\)!', err, maxsplit=1)
    frames = [f.strip() for f in dump[-1].splitlines() if f.strip().startswith('File ')]
    return len(dump) == 2 and bool(frames) and \
        frames[0].endswith(f'line {line} in destroy_node') and 'rclpy' in frames[0]
