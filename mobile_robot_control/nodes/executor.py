# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The executor the nodes spin on, :func:`spin`, and :func:`run`: the ``main()`` of every node.

Two executors, chosen by the read-only ``executor`` parameter at start-up:

- ``events``: rclpy's ``rclpy.experimental.EventsExecutor``. Its middleware events queue
  replaces the wait set that ``SingleThreadedExecutor`` rebuilds from every entity of every
  node on each wake-up, which is most of a step's cost in one process
  (benchmarks/RESULTS.md). Its ``spin()`` runs in C++ and never returns to the interpreter,
  so that SIGINT and SIGTERM were not served (measured: both ignored); :func:`spin` spins it
  in slices of at most :data:`SLICE_S` instead, between which the interpreter runs rclpy's
  signal handling: SIGINT raises ``KeyboardInterrupt``, SIGTERM (rclpy's handler shuts the
  context down) ends the spin with ``ExternalShutdownException`` or ``rclpy.ok()`` false.
- ``single``: ``rclpy.executors.SingleThreadedExecutor``, the classic one.
"""

import contextlib
import faulthandler
import signal
import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from ..core.errors import ParameterError
from ..core.scenario import ScenarioError
from ..core.spec import EXECUTOR, EXECUTORS

DEFAULT = EXECUTOR.default
SLICE_S = 0.1   # longest time spin() stays in the executor without a look at signals
CLEANUP_S = 10.0  # longest clean-up of a node process (bounded_cleanup)


def make_executor(kind=DEFAULT, context=None):
    """Return an executor of ``kind`` (``events`` or ``single``) on ``context``."""
    if kind not in EXECUTORS:
        raise ParameterError('executor', f'{kind!r} is not one of {", ".join(EXECUTORS)}')
    kw = {} if context is None else {'context': context}
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(**kw)
    return SingleThreadedExecutor(**kw)


def executor_kind(node):
    """Return the ``executor`` parameter of ``node`` (the default if it has none)."""
    if node.has_parameter('executor'):
        return node.get_parameter('executor').value
    return DEFAULT


def spin(executor, done=None, context=None):
    """
    Spin ``executor`` until ``done`` (an ``rclpy.task.Future``, or None) or shutdown.

    In slices of :data:`SLICE_S` at most, so that signals are served with either executor.
    """
    ok = (context or rclpy.get_default_context()).ok
    while ok() and (done is None or not done.done()):
        executor.spin_once(timeout_sec=SLICE_S)


def run(node_factory, args=None):
    """
    Jazzy ``main()`` body: init, construct, spin, clean up; bad parameters exit 2.

    A node that finishes by itself sets a ``done`` future (``rclpy.task.Future``). The
    executor is the node's ``executor`` parameter.

    A start-up :class:`ParameterError` or :class:`ScenarioError` is printed as one line on
    stderr and the process exits with status 2. SIGINT interrupts the node once; later ones
    are ignored while it cleans up and exits (:func:`interrupt_once`).
    """
    interrupt_once()
    rclpy.init(args=args)
    node = None
    executor = None
    try:
        node = node_factory()
        executor = make_executor(executor_kind(node))
        executor.add_node(node)
        spin(executor, getattr(node, 'done', None))
    except (ParameterError, ScenarioError) as e:
        print(f'error: {e}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:  # RCLError is one
        if rclpy.ok():
            raise  # a real error
        # after a shutdown signal, a late publish is not, nor the pybind11 error of a take
        # that the signal broke off ('Unable to convert call argument')
    finally:
        clean_up(executor, node.destroy_node if node is not None else None)
    return 0


def clean_up(executor, *steps):
    """
    End a node process: the executor first, then ``steps`` (None: skipped), then rclpy.

    Bounded (:func:`bounded_cleanup`); SIGINT is ignored from then on (:func:`interrupt_once`).
    """
    with bounded_cleanup():
        if executor is not None:
            executor.shutdown()
        for step in steps:
            if step is not None:
                step()
        rclpy.try_shutdown()
    ignore_interrupts()


@contextlib.contextmanager
def bounded_cleanup(timeout_s=CLEANUP_S):
    """
    Bound a node process's clean-up: stuck for ``timeout_s``, it prints where and exits 1.

    A clean-up stuck in the middleware would otherwise answer neither SIGINT nor SIGTERM
    (rclpy's handler only shuts the context down) until something kills it. faulthandler's
    watchdog runs in C, without the interpreter's lock: it writes every thread's Python stack
    to stderr, then ends the process with status 1. Set below ``ros2 launch``'s 15 s SIGKILL.
    """
    faulthandler.dump_traceback_later(timeout_s, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


def interrupt_once():
    """
    Make the first SIGINT raise ``KeyboardInterrupt`` and ignore every later one.

    Called before ``rclpy.init`` (whose handler wakes the executors, then calls this one);
    :func:`ignore_interrupts` ends it once the clean-up is done. Ctrl-C on ``ros2 launch``
    interrupts every process of the terminal's group, and launch then sends each node a
    SIGINT of its own, often within milliseconds. With Python's handler, and SIGINT set to
    be ignored before the node, executor and context were shut down, two SIGINTs 0-20 ms
    apart ended 8 of 25 four-node loops with a node killed by the signal (exit -2, nothing
    printed); in this order, none of 25 (100 processes). ``test_executors.py`` sends bursts.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    fired = []

    def on_sigint(signum, frame):
        if not fired:
            fired.append(signum)
            raise KeyboardInterrupt
    signal.signal(signal.SIGINT, on_sigint)


def ignore_interrupts():
    """Ignore SIGINT from now on: the clean-up is done and the process exits."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
