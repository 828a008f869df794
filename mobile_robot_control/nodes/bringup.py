# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
bringup: the four loop nodes in one process on one executor (ROS composition pattern).

Usage::

    bringup [--duration S] [--record RUN.mcap] [--overwrite] [--no-visualize] [--quiet]
            [--intra-process] [--enclave /mobile_robot_control]
            --ros-args --params-file config/paper.yaml [-r __ns:=/robot_0]

Every node reads its own section of the parameter file. Unless ``--no-visualize``, the
path_visualizer (``path``, ``reference_path``, ``markers`` for RViz and Foxglove; recorded
with ``--record``) runs beside them as a child process with the same ROS arguments: on the
loop's executor its two subscriptions' wake-ups cost each step about 30 % more CPU
(measured), in a process of its own nothing measurable. The plant holds ``t = 0`` until it
listens; when the run has ended, the path_visualizer is stopped first and sends its last
drawing (recorded). ``controller: oracle`` gets the
plant's true ``mass, inertia, com_offset`` as its nominal model; ``controller: kinematic``
switches the plant to the ideal velocity plant. ``--intra-process``: the four nodes hand
each other their messages directly (:mod:`.local_bus`), not through the middleware.
``--enclave ROOT``: SROS2 enclaves (docs/security.md), as the launch files' ``enclave``: the
process (one DDS participant: the four nodes and the ``--record`` recorder) runs in
``ROOT/bringup``, the path_visualizer in ``ROOT/path_visualizer``. Exits 0 when the plant has
reached ``duration`` seconds of simulated time.
"""

import argparse
import os
import signal
import subprocess
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args

from .dynamic_controller import DynamicControllerNode
from .executor import (before_init, clean_up, deliver, executor_kind, make_executor, RCLError,
                       refuse_bad_ros_args, said_undelivered, security_enabled,
                       set_priority, spin_slice, startup_error)
from .handshake import listened
from .kinematic_commander import KinematicCommanderNode
from .local_bus import LocalBus
from .plant_simulator import PlantSimulatorNode
from .reference_cart import ReferenceCartNode
from ..core.dynamic import substitute_baseline
from ..core.errors import ParameterError
from ..core.scenario import ScenarioError
from ..security import check_enclave_root
from ..signals import signals_to_the_main_thread


def parser():
    """Return the command-line options of bringup, which docs/usage.md lists."""
    parser = argparse.ArgumentParser(prog='bringup', description=__doc__.splitlines()[0])
    parser.add_argument('--duration', type=float, default=None,
                        help='simulated seconds to run (overrides plant duration_s)')
    parser.add_argument('--record', default=None, help='also record the loop to this MCAP')
    parser.add_argument('--overwrite', action='store_true', help='overwrite --record file')
    parser.add_argument('--visualize', action=argparse.BooleanOptionalAction, default=True,
                        help='run the path_visualizer too: path, reference_path, markers '
                             '(default: on)')
    parser.add_argument('--quiet', action='store_true', help='no progress line')
    parser.add_argument('--enclave', default=None, metavar='ROOT',
                        help='SROS2 enclave root: this process runs in ROOT/bringup, the '
                             'path_visualizer in ROOT/path_visualizer')
    parser.add_argument('--intra-process', action='store_true',
                        help='the four nodes hand each other their messages without the '
                             'middleware (subscribers outside the loop still get them over '
                             'DDS; the loop takes none from outside publishers)')
    return parser


def _parse(argv):
    refuse_bad_ros_args(argv)   # one line and exit 2 (rcl's parser would raise)
    opts = parser().parse_args(remove_ros_args(argv)[1:])
    if opts.record and not opts.overwrite and os.path.lexists(opts.record):
        # refused before anything starts (the path_visualizer, the loop's nodes)
        print(f'error: --record {opts.record} exists; refusing to overwrite it (--overwrite '
              'replaces it)', file=sys.stderr)
        raise SystemExit(2)
    return opts


class Loop:
    """
    The four nodes of one robot, on a given executor (or None: :meth:`add_to` later).

    ``namespace`` puts the robot in its own namespace (and its ``/clock`` at
    ``<namespace>/clock``); ``overrides`` is ``{node_name: {parameter: value}}`` on top of
    the parameter file.
    """

    def __init__(self, executor, duration_s=None, context=None, namespace=None,
                 overrides=None, intra_process=False):
        kw = {}
        if context is not None:
            kw['context'] = context
        if namespace:
            # each robot keeps its own lockstep time: /clock becomes <namespace>/clock
            kw['namespace'] = namespace
            kw['cli_args'] = ['--ros-args', '-r', '/clock:=clock']
        overrides = overrides or {}
        # intra_process: the nodes are built on a local bus, which carries their messages to
        # each other without the middleware once started (add_to)
        self.bus = LocalBus() if intra_process else None
        if self.bus is not None:
            kw['bus'] = self.bus

        def extra(node):
            return [Parameter(k, value=v) for k, v in overrides.get(node, {}).items()]
        self.controller = DynamicControllerNode(parameter_overrides=extra('dynamic_controller'),
                                                **kw)
        cfg, mode = substitute_baseline(self.controller.controller.config, 'dynamic')
        plant_overrides = extra('plant_simulator')
        if duration_s is not None:
            plant_overrides.append(Parameter('duration_s', value=float(duration_s)))
        if mode == 'kinematic':
            plant_overrides.append(Parameter('mode', value='kinematic'))
        self.reference = ReferenceCartNode(parameter_overrides=extra('reference_cart'), **kw)
        self.commander = KinematicCommanderNode(
            parameter_overrides=extra('kinematic_commander'), **kw)
        # The plant is created last: nothing moves before it exists.
        self.plant = PlantSimulatorNode(parameter_overrides=plant_overrides, **kw)
        plant_cfg = self.plant.plant.config
        true_cfg, _ = substitute_baseline(cfg, plant_cfg.mode, plant_cfg.robot)
        changes = []
        if true_cfg.kind != cfg.kind:
            changes.append(Parameter('controller', value=true_cfg.kind))
        if true_cfg.nominal != cfg.nominal:
            nominal = true_cfg.nominal
            changes += [Parameter(f'nominal.{k}', value=getattr(nominal, k))
                        for k in ('mass', 'inertia', 'com_offset', 'wheel_radius')]
            changes.append(Parameter('nominal.wheel_separation',
                                     value=2.0 * nominal.half_axle_length))
        for r in self.controller.set_parameters(changes):
            if not r.successful:
                raise ParameterError('controller', f'{true_cfg.kind}: {r.reason}')
        self.nodes = [self.reference, self.commander, self.controller, self.plant]
        if executor is not None:
            self.add_to(executor)

    def raise_if_failed(self):
        """Raise what a callback delivered by the bus raised (``intra_process``; else none)."""
        if self.bus is not None:
            self.bus.raise_if_failed()

    def add_to(self, executor):
        """Add every node of the loop to ``executor`` (which runs the bus's tasks too)."""
        if self.bus is not None:
            self.bus.start(executor)
        for n in self.nodes:
            executor.add_node(n)

    def wait_for_listeners(self, executor, timeout_s, recorder=None):
        """
        Spin until every publisher of the loop has a matched subscription (bounded).

        With ``recorder`` (a :class:`~.recorder.Recorder`), until it hears every loop topic
        itself, matched from its side: ``odom`` has other subscribers long before.
        """
        pubs = [p for n in self.nodes for p in n.publishers
                if p.topic_name not in ('/rosout', '/parameter_events', '/diagnostics')]
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in pubs) and (
                    recorder is None or all(recorder.hears(p.topic_name) for p in pubs)):
                return True
            spin_slice(executor, 0.05)
        return False

    def destroy(self):
        """Destroy every node of the loop."""
        for n in self.nodes:
            n.destroy_node()


VISUALIZER = 'path_visualizer'
# the executable's entry (..entry): its stop signals are taken before it loads rclpy, so that
# a bringup that ends at once (a refused parameter) stops it without a KeyboardInterrupt
VISUALIZER_MAIN = ('import sys; from mobile_robot_control.entry import path_visualizer; '
                   'sys.exit(path_visualizer())')
VISUALIZER_START_TIMEOUT_S = 60.0


def _die_with_parent():
    """In the child: get SIGTERM when bringup dies, even by SIGKILL (Linux's prctl)."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: stop_visualizer still stops it
        pass


def start_visualizer(argv, enclave_root=None):
    """
    Start the path_visualizer with bringup's ROS arguments (rclpy ignores the others).

    With ``enclave_root``, in the enclave ``<enclave_root>/path_visualizer`` (the last
    ``--enclave`` given wins). Called before ``rclpy.init()``: the child's set-up runs before
    any thread exists.
    """
    return subprocess.Popen([sys.executable, '-c', VISUALIZER_MAIN, *argv[1:],
                             *enclave_args(enclave_root, VISUALIZER)],
                            preexec_fn=_die_with_parent)


def enclave_args(root, name):
    """Return the ROS arguments that run a process in the enclave ``<root>/<name>``."""
    return [] if root is None else ['--ros-args', '--enclave', f'{root}/{name}']


def wait_for_visualizer(executor, loop, proc, recorder=None,
                        timeout_s=VISUALIZER_START_TIMEOUT_S):
    """
    Spin until the path_visualizer listens to ``odom`` and ``reference`` (and is recorded).

    It listens once the plant's and the cart's publishers have matched its subscriptions
    (:func:`.handshake.listened`, the publisher's side): from ``t = 0`` it then gets every
    pose, the robot's with the cart's. Return ``None``, or why it did not come (it exited,
    or the time ran out).
    """
    plant = loop.plant
    inputs = [getattr(p, 'publisher', p) for p in (plant.pub_odom, loop.reference.pub_ref)]
    outputs = [plant.resolve_topic_name(t) for t in ('path', 'reference_path', 'markers')]

    def ready():
        listens = all(listened(plant, pub, [VISUALIZER]) for pub in inputs)
        recorded = recorder is None or set(outputs) <= set(recorder.recorder.topics)
        return listens and recorded

    deadline = time.monotonic() + timeout_s
    while not ready():
        if proc.poll() is not None:
            return f'the path_visualizer exited with status {proc.returncode}'
        if time.monotonic() > deadline:
            return f'the path_visualizer did not start within {timeout_s:g} s'
        spin_slice(executor, 0.05)
    return None


def stop_visualizer(proc, timeout_s=10.0, executor=None):
    """
    Stop the path_visualizer: SIGINT, then SIGKILL if it has not exited in time.

    On SIGINT it sends its last drawing (:meth:`~.path_visualizer.PathVisualizerNode.send_last`)
    and waits for it to be acknowledged; ``executor`` (the recorder's) is spun meanwhile.
    """
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        deadline = time.monotonic() + timeout_s
        while proc.poll() is None and time.monotonic() < deadline:
            if executor is None:
                time.sleep(0.05)
            else:
                executor.spin_once(timeout_sec=0.05)
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _drain(executor, recorder, quiet_s=0.3, timeout_s=5.0):
    """Spin until the recorder has received nothing new for ``quiet_s`` (bounded)."""
    deadline = time.monotonic() + timeout_s
    last, since = None, time.monotonic()
    while time.monotonic() < deadline:
        spin_slice(executor, 0.05)
        counts = sum(recorder.recorder.message_counts.values())
        if counts != last:
            last, since = counts, time.monotonic()
        elif time.monotonic() - since > quiet_s:
            return


def main(args=None):
    """Run the closed loop in one process until the plant's duration is reached."""
    argv = sys.argv if args is None else ['bringup', *args]
    opts = _parse(argv)
    if opts.enclave is not None:
        try:
            check_enclave_root(opts.enclave)
        except ValueError as e:
            print(f'error: {e}', file=sys.stderr)
            return 2
    if not before_init(argv):  # stopped while its modules loaded (..entry): an interrupted run
        return 130
    visualizer = start_visualizer(argv, opts.enclave) if opts.visualize else None
    ros_argv = argv + enclave_args(opts.enclave, 'bringup')
    try:
        with signals_to_the_main_thread():
            # without rclpy's handlers, which shut the context down under the running callback
            rclpy.init(args=ros_argv, signal_handler_options=SignalHandlerOptions.NO)
    except RCLError as e:
        print(f'error: {startup_error(e, ros_argv)}', file=sys.stderr)
        if visualizer is not None:
            stop_visualizer(visualizer)
        return 2
    executor = None
    loop = None
    recorder = None
    starting = True
    try:
        with signals_to_the_main_thread():  # the middleware's threads start here
            loop = Loop(None, duration_s=opts.duration, intra_process=opts.intra_process)
            # one executor for the process: the plant's executor parameter (the file's /** one)
            executor = make_executor(executor_kind(loop.plant))
            loop.add_to(executor)
            loop.plant.hold = visualizer is not None or bool(opts.record)
            duration = loop.plant.params.values['duration_s']
            if duration <= 0.0:
                raise ParameterError('duration_s',
                                     'bringup needs --duration or a plant duration_s')
            if opts.record:
                from .recorder import RecorderNode
                recorder = RecorderNode(output=opts.record, overwrite=opts.overwrite)
                executor.add_node(recorder)
            executor.spin_once(timeout_sec=0.0)  # the EventsExecutor starts its timers' thread
            set_priority(loop.plant)  # the plant's, as its executor (the file's /** one)
        starting = False
        if opts.record:
            if not loop.wait_for_listeners(executor, timeout_s=30.0, recorder=recorder.recorder):
                print('error: the recorder did not subscribe to every loop topic',
                      file=sys.stderr)
                return 1
        if visualizer is not None:
            why = wait_for_visualizer(executor, loop, visualizer, recorder)
            if why is not None:
                print(f'error: {why} (--no-visualize runs without it)', file=sys.stderr)
                return 1
        loop.plant.hold = False
        tty = sys.stderr.isatty()
        step = 1 if tty else max(1, int(duration // 10))
        last = -1
        while not loop.plant.done.done():
            spin_slice(executor)  # slices: a stop signal ends the run between callbacks
            loop.raise_if_failed()
            sec = int(loop.plant.t_ns * 1e-9)
            if not opts.quiet and sec != last and sec % step == 0:
                last = sec
                print(f'{chr(13) if tty else ""}sim time {sec:5d} / {duration:.0f} s',
                      end='' if tty else '\n', file=sys.stderr, flush=True)
        if not opts.quiet and tty:
            print(file=sys.stderr)
        # as run() does for a node that ends by itself: the last step, lost on its way, is
        # sent again only while its publisher exists
        said_undelivered(loop.plant, deliver(*loop.nodes))
        if visualizer is not None:  # its last drawing, after the loop's last step
            stop_visualizer(visualizer, executor=executor)
        if recorder is not None:
            _drain(executor, recorder)
        return 0
    except (ParameterError, ScenarioError) as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        return 130
    except RCLError as e:
        if not (starting and security_enabled()):
            raise
        print(f'error: {startup_error(e, ros_argv)}', file=sys.stderr)  # refused by SROS2
        return 2
    finally:
        clean_up(executor, recorder and recorder.close, recorder and recorder.destroy_node,
                 loop and loop.destroy)
        if visualizer is not None:
            stop_visualizer(visualizer)  # bounded by itself


if __name__ == '__main__':
    sys.exit(main())
