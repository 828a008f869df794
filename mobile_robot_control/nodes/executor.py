# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The executor the nodes spin on, and :func:`run`: the ``main()`` of every executable."""

import signal
import sys
import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from ..core.errors import ParameterError
from ..core.scenario import ScenarioError


def make_executor(context=None):
    """
    Return the executor the nodes spin on: a ``SingleThreadedExecutor``.

    rclpy's experimental EventsExecutor runs the lockstep loop about 3x faster in one process
    (benchmarks/RESULTS.md), but in this rclpy it ignored SIGINT/SIGTERM and missed timers,
    so the nodes do not use it.
    """
    return SingleThreadedExecutor() if context is None else SingleThreadedExecutor(
        context=context)


def run(node_factory, args=None):
    """
    Jazzy ``main()`` body: init, construct, spin, clean up; bad parameters exit 2.

    A node that finishes by itself sets a ``done`` future (``rclpy.task.Future``).

    A start-up :class:`ParameterError` or :class:`ScenarioError` is printed as one line on
    stderr and the process exits with status 2. Once the node is done or interrupted, a
    further SIGINT is ignored while it cleans up (:func:`_ignore_interrupts`).
    """
    rclpy.init(args=args)
    node = None
    executor = make_executor()
    try:
        node = node_factory()
        executor.add_node(node)
        done = getattr(node, 'done', None)
        if done is not None:
            executor.spin_until_future_complete(done)
        else:
            executor.spin()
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
        _ignore_interrupts()
        if node is not None:
            node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    return 0


def _ignore_interrupts():
    """
    Ignore SIGINT from now on: the node shuts down, cleans up and the process exits.

    Ctrl-C on ``ros2 launch`` interrupts every process of the terminal's group, and launch
    then sends each node a SIGINT of its own: a second one during the clean-up would break
    it off, or, once Python has begun to exit (which resets its handler to the default),
    kill the process (exit -2) instead of letting it finish cleanly.
    """
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
