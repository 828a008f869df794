# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The executor the nodes spin on, :func:`spin`, and :func:`run`: the ``main()`` of every node.

Two executors, chosen by the read-only ``executor`` parameter at start-up:

- ``events``: rclpy's ``rclpy.experimental.EventsExecutor``. Its middleware events queue
  replaces the wait set that ``SingleThreadedExecutor`` rebuilds from every entity of every
  node on each wake-up, which is most of a step's cost in one process (benchmarks/RESULTS.md,
  lockstep). Its ``spin()`` runs in C++ and never returns to the interpreter, so that
  SIGINT and SIGTERM were not served (measured: both ignored); :func:`spin` spins it
  in slices of at most :data:`SLICE_S` instead, between which the interpreter runs the
  signal handlers: the first SIGINT or SIGTERM ends the spin (:func:`interrupt_once`).
- ``single``: ``rclpy.executors.SingleThreadedExecutor``, the classic one.
"""

import contextlib
import faulthandler
import os
import re
import sys
import time

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from ..core.errors import ParameterError
from ..core.scenario import ScenarioError
from ..core.spec import EXECUTOR, EXECUTORS
from ..dds import use_package_profile
from ..signals import hold_signals, interrupt_once, interrupted, signals_to_the_main_thread

DEFAULT = EXECUTOR.default
SLICE_S = 0.1   # longest time spin() stays in the executor without a look at signals
CLEANUP_S = 10.0  # longest clean-up of a node process (bounded_cleanup)
DELIVER_S = 1.0  # longest wait, at a node's own end, for its last messages to be acknowledged
STOP_S = 3.0  # longest a node takes, after a stop signal, to bring the robot to rest
RCLError = _rclpy.RCLError  # what rcl's failures raise (a RuntimeError)
_WHERE = re.compile(r',? at [\w./-]+:\d+')  # the C source locations rcl appends to messages


def security_enabled():
    """Whether SROS2 is on for this process (``ROS_SECURITY_ENABLE=true``)."""
    return os.environ.get('ROS_SECURITY_ENABLE', '').lower() == 'true'


def enclave_of(argv):
    """Return the enclave the ROS arguments of ``argv`` give (the last one wins), or ``/``."""
    enclave, ros = '/', False
    for i, arg in enumerate(argv):
        if arg == '--ros-args':
            ros = True
        elif arg == '--':
            ros = False
        elif ros and arg in ('--enclave', '-e') and i + 1 < len(argv):
            enclave = argv[i + 1]
    return enclave


def startup_error(error, argv=None):
    """
    Return the one line that says why rcl refused to start a node process.

    At ``rclpy.init``: a bad ``--enclave``, or (SROS2 on) an enclave the keystore lacks; while
    the nodes are built (SROS2 on): a topic or service the enclave's permissions do not allow
    (Fast DDS has named it on stderr just before) or security files that are missing.
    """
    text = _WHERE.sub('', (str(error) or repr(error)).splitlines()[0])
    if not security_enabled():
        return text
    enclave = enclave_of(sys.argv if argv is None else argv)
    keystore = os.environ.get('ROS_SECURITY_KEYSTORE', '(unset)')
    strategy = os.environ.get('ROS_SECURITY_STRATEGY', 'Permissive')
    return f'{text} (SROS2: enclave {enclave}, keystore {keystore}, {strategy}: docs/security.md)'


RCLInvalidROSArgsError = _rclpy.RCLInvalidROSArgsError  # rcl refused the ROS arguments


def make_executor(kind=DEFAULT, context=None):
    """Return an executor of ``kind`` (``events`` or ``single``) on ``context``."""
    if kind not in EXECUTORS:
        raise ParameterError('executor', f'{kind!r} is not one of {", ".join(EXECUTORS)}')
    kw = {} if context is None else {'context': context}
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(**kw)
    return SingleThreadedExecutor(**kw)


def set_priority(node):
    """
    Put every thread of the process under ``SCHED_FIFO`` at ``node``'s ``realtime_priority``.

    Called once the executor runs (the middleware's and the EventsExecutor's threads exist;
    threads made later inherit the policy of the thread that makes them). Return the priority
    set, or 0: none asked for (0, or a node without the parameter), or refused (no
    ``CAP_SYS_NICE`` and an ``rtprio`` limit below it): one warning, and the process stays on
    the default scheduler. A real-time loop under load then keeps its period: the kernel runs
    its callbacks before any ordinary process (benchmarks/RESULTS.md, real time).
    """
    prio = node.get_parameter('realtime_priority').value \
        if node.has_parameter('realtime_priority') else 0
    if prio <= 0:
        return 0
    tids = sorted(int(t) for t in os.listdir('/proc/self/task'))
    done = []
    try:
        for tid in tids:
            try:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(prio))
                done.append(tid)
            except ProcessLookupError:  # a thread that ended meanwhile
                pass
    except OSError as e:
        for tid in done:  # all or none: back to the default scheduler
            with contextlib.suppress(OSError):
                os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        node.get_logger().warning(
            f'realtime_priority {prio}: SCHED_FIFO refused ({e.strerror}); running on the '
            'default scheduler (needs CAP_SYS_NICE, or an rtprio limit of at least '
            f'{prio}: /etc/security/limits.conf)')
        return 0
    node.get_logger().info(f'SCHED_FIFO priority {prio} on the {len(done)} threads of the '
                           'process')
    return prio


def default_scheduler():
    """
    Put every thread of the process back on the default scheduler (``SCHED_OTHER``).

    :func:`clean_up` calls it first: a teardown is not real-time work, and under
    ``SCHED_FIFO`` (no time slices) a middleware thread that waits busily for another while
    the participant is deleted can keep it from ever running; a commander at priority 3 hung
    in ``destroy_node`` until its clean-up timed out (CI, a loaded 2-core machine).
    """
    for tid in os.listdir('/proc/self/task'):
        with contextlib.suppress(OSError):   # a thread that ended meanwhile
            if os.sched_getscheduler(int(tid)) != os.SCHED_OTHER:
                os.sched_setscheduler(int(tid), os.SCHED_OTHER, os.sched_param(0))


def executor_kind(node):
    """Return the ``executor`` parameter of ``node`` (the default if it has none)."""
    if node.has_parameter('executor'):
        return node.get_parameter('executor').value
    return DEFAULT


def spin(executor, done=None, context=None):
    """
    Spin ``executor`` until ``done`` (an ``rclpy.task.Future``, or None), shutdown or SIGINT.

    In slices of :data:`SLICE_S` at most, so that signals are served with either executor;
    a SIGINT or SIGTERM taken by :func:`interrupt_once` ends it after the callback that runs.
    """
    ok = (context or rclpy.get_default_context()).ok
    while ok() and not interrupted() and (done is None or not done.done()):
        executor.spin_once(timeout_sec=SLICE_S)


def spin_slice(executor, timeout_s=SLICE_S):
    """
    Spin ``executor`` once (at most ``timeout_s``), then stop if a stop signal was taken.

    For programs that spin in loops of their own (``bringup``): the signal, taken by
    :func:`interrupt_once` without raising, becomes a ``KeyboardInterrupt`` here, between
    two callbacks, never inside one.
    """
    executor.spin_once(timeout_sec=timeout_s)
    if interrupted():
        raise KeyboardInterrupt


def run(node_factory, args=None):
    """
    Jazzy ``main()`` body: init, construct, spin, clean up; bad parameters exit 2.

    A node that finishes by itself sets a ``done`` future (``rclpy.task.Future``); it then
    sends what its outputs still hold for ``wait_for_subscribers`` (:func:`release_held`)
    and gives its subscribers :data:`DELIVER_S` at most to acknowledge its last messages
    (:func:`deliver`). A node that moves a robot stops it first (:func:`stop_robot`). The
    executor is the node's ``executor`` parameter.

    A start-up :class:`ParameterError` or :class:`ScenarioError` is printed as one line on
    stderr and the process exits with status 2; so is rcl's refusal to start it
    (:func:`startup_error`: a bad ``--enclave``; with SROS2 on, an enclave or a permission
    that the keystore lacks). The first SIGINT or SIGTERM ends the spin
    after the callback that runs, later ones are ignored (:func:`interrupt_once`), and the
    clean-up holds both (:func:`clean_up`); one taken while the executable still loaded its
    modules (:mod:`..entry`) ends it here, with status 0, before ``rclpy.init``. rclpy's own
    handlers are not installed: they shut the context down at once, from their own thread, so
    that the running callback's publish failed and the executor logged it as FATAL. The
    middleware's threads never take a signal (:func:`signals_to_the_main_thread`).
    """
    if not before_init(args):
        return 0
    try:
        with signals_to_the_main_thread():
            # without rclpy's handlers: they shut the context down from their own thread at
            # once, and the callback that runs fails to publish its step
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as e:  # a bad --enclave, or one the keystore lacks
        print(f'error: {startup_error(e, args)}', file=sys.stderr)
        return 2
    node = None
    executor = None
    starting = True
    try:
        with signals_to_the_main_thread():  # the middleware's threads start here
            node = node_factory()
            executor = make_executor(executor_kind(node))
            executor.add_node(node)
            executor.spin_once(timeout_sec=0.0)  # the EventsExecutor starts its timers' thread
        starting = False
        set_priority(node)
        done = getattr(node, 'done', None)
        spin(executor, done)
        if done is not None and done.done() and rclpy.ok():
            release_held(executor, node)
            said_undelivered(node, deliver(node))
        stop_robot(executor, node)
        send_last(executor, node)
    except (ParameterError, ScenarioError) as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError as e:  # RCLError is one
        if starting and security_enabled() and isinstance(e, RCLError):
            # its permissions refused an endpoint the node makes, or its security files
            print(f'error: {startup_error(e, args)}', file=sys.stderr)
            return 2
        if rclpy.ok():
            raise  # a real error
        # after a shutdown signal, a late publish is not, nor the pybind11 error of a take
        # that the signal broke off ('Unable to convert call argument')
    finally:
        clean_up(executor, node.destroy_node if node is not None else None)
    return 0


def stop_robot(executor, node, timeout_s=STOP_S):
    """
    Let a node that moves a robot bring it to rest before its process ends.

    A node with ``stop_on_exit()`` (the real-time dynamic controller) returns a ``Future``
    done once the robot is at rest and zero efforts are sent: a ros2_control effort
    controller holds the last command it received, and it must not be a torque. Spun until
    then, at most ``timeout_s`` (stop signals are not looked at meanwhile: the first one
    asked for this), then its subscribers get :data:`DELIVER_S` to acknowledge the zeros.
    """
    stopping = getattr(node, 'stop_on_exit', None)
    if stopping is None or not rclpy.ok():
        return
    future = stopping()
    if future is None:
        return
    deadline = time.monotonic() + timeout_s
    while rclpy.ok() and not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=SLICE_S)
    if rclpy.ok():
        said_undelivered(node, deliver(node))


def release_held(executor, node):
    """
    Spin a node that ended by itself until its held outputs have sent what they hold.

    A lockstep node's outputs wait for the subscribers of its ``wait_for_subscribers``
    (:class:`~.handshake.HeldOutput`), each one on its own: a recorder that has subscribed
    to ``odom`` but not yet to ``/clock`` gets the run's ``odom`` while its ``/clock``
    waits. A run that ends meanwhile must not take the waiting messages with it: spun until
    each output has let them go, when the named subscriber listens, or after the output's
    own time-out with its warning (:data:`~.handshake.HOLD_TIMEOUT_S`); a stop signal ends
    the wait.
    """
    held = [out for out in getattr(node, 'held_outputs', ()) if out.held]
    if not held or not rclpy.ok():
        return
    node.get_logger().info(
        'ending: waiting for ' + ', '.join(sorted({n for out in held for n in out.names}))
        + ' to subscribe to ' + ', '.join(out.topic_name for out in held)
        + f' ({sum(len(out.held) for out in held)} messages held: wait_for_subscribers)')
    while rclpy.ok() and not interrupted() and any(out.held for out in held):
        executor.spin_once(timeout_sec=SLICE_S)


def send_last(executor, node):
    """
    Let a node that sends what it has received (the path_visualizer) send it before it ends.

    A node with ``send_last(executor)`` takes what is still waiting for it and publishes it;
    its subscribers (a recorder) then get :data:`DELIVER_S` to acknowledge it: without this
    a run's last drawing waited for the next tick of its timer, which never came.
    """
    last = getattr(node, 'send_last', None)
    if last is not None and rclpy.ok():
        last(executor)
        said_undelivered(node, deliver(node))


def before_init(argv=None):
    """
    Prepare a node process for ``rclpy.init``; return False if it was stopped already.

    Takes the stop signals (:func:`interrupt_once`): one taken while the executable still
    loaded its modules (:mod:`..entry`) stops it here. Refuses ROS arguments that rcl cannot
    parse, in one line (:func:`refuse_bad_ros_args`). Sets the package's Fast DDS profile
    unless one is configured (:func:`..dds.use_package_profile`).
    """
    interrupt_once()
    if interrupted():
        return False
    refuse_bad_ros_args(argv)
    use_package_profile()
    return True


def refuse_bad_ros_args(argv=None):
    """
    Exit with status 2 and one line on stderr if rcl cannot parse the ROS arguments.

    rcl's own parser (``rcl_parse_arguments``, through ``rclpy.utilities.remove_ros_args``)
    on ``argv`` (``sys.argv`` by default) before ``rclpy.init``: a ``--params-file`` that
    does not exist or does not parse, a bad remap, ``-p`` or log level. ``rclpy.init`` would
    raise a traceback after rcl's own ``[ERROR] [rcl]: Failed to parse global arguments``.
    """
    try:
        remove_ros_args(sys.argv if argv is None else argv)
    except RCLInvalidROSArgsError as e:
        text = _WHERE.sub('', ' '.join(str(e).split()))
        text = text.removeprefix('Failed to parse ROS arguments: ')
        print(f'error: bad ROS argument: {text}', file=sys.stderr)
        raise SystemExit(2) from None


def deliver(*nodes, timeout_s=DELIVER_S):
    """
    Wait until every subscriber has acknowledged the messages of the ``nodes``' publishers.

    At most ``timeout_s`` in all; return the topics whose messages were not all acknowledged.
    :func:`run` calls it when a node has ended by itself (its ``done``), ``bringup`` when its
    run has: a reliable message lost on its way (a queue that overflowed under load) is sent
    again only while its publisher exists, so that the last step of a run would otherwise be
    missing from what its subscribers (a recorder, a viewer) received. Best-effort
    publishers have nothing to wait for.
    """
    deadline = time.monotonic() + timeout_s
    late = []
    for pub in [p for node in nodes for p in node.publishers]:
        left = max(0.0, deadline - time.monotonic())
        if not pub.wait_for_all_acked(Duration(seconds=left)):
            late.append(pub.topic_name)
    return late


def said_undelivered(node, topics, timeout_s=DELIVER_S):
    """Warn once that the last messages on ``topics`` were not acknowledged (if any)."""
    if topics:
        node.get_logger().warning(
            f'ending: the last messages on {", ".join(topics)} were not acknowledged by every '
            f'subscriber within {timeout_s:g} s (a subscriber stopped or gone)')


def clean_up(executor, *steps):
    """
    End a node process: the executor first, then ``steps`` (None: skipped), then rclpy.

    On the default scheduler (:func:`default_scheduler`), whatever ``realtime_priority`` was.

    Bounded (:func:`bounded_cleanup`). SIGINT and SIGTERM are held from its start
    (:func:`hold_signals`): a signal that arrives during the clean-up neither breaks it off
    nor interrupts the middleware's teardown; the process exits without taking it.
    """
    hold_signals()
    default_scheduler()
    with bounded_cleanup():
        if executor is not None:
            executor.shutdown()
        for step in steps:
            if step is not None:
                step()
        rclpy.try_shutdown()


@contextlib.contextmanager
def bounded_cleanup(timeout_s=CLEANUP_S):
    """
    Bound a node process's clean-up: stuck for ``timeout_s``, it prints where and exits 1.

    A clean-up stuck in the middleware would otherwise answer neither SIGINT nor SIGTERM
    (rclpy's handler only shuts the context down) until something kills it. faulthandler's
    watchdog runs in C, without the interpreter's lock: it writes every thread's Python stack
    to stderr, then ends the process with status 1. Set below ``ros2 launch``'s 15 s SIGKILL.

    Where it was seen: in rclpy's ``destroy_node``, at the node's last ``rcl_node_fini``,
    which deletes the process's DDS participant. gdb showed Fast DDS 2.14.5's
    ``DomainParticipant::set_listener(nullptr)`` (in ``rmw_fastrtps_shared_cpp``'s
    ``destroy_participant``) spinning on ``steady_clock::now`` until no participant-listener
    callback runs, while the receive thread that runs one (a peer participant's removal: the
    peers end at the same moment) waits for the lock that loop holds. About one node process
    in two hundred, when all of a loop's processes end at once (bursts of SIGINTs, under
    load); nothing in this package can release it.
    """
    faulthandler.dump_traceback_later(timeout_s, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
