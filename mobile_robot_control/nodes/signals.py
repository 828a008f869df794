# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
SIGINT and SIGTERM of a node process go to its main thread, and wait during its clean-up.

The kernel gives a signal sent to a process to any one of its threads that does not block
it, and a thread starts with the signal mask of the thread that started it. Python runs its
handlers in the main thread only, but the C part of a handler (Python's, rclpy's, which
wakes the executors) runs in whichever thread took the signal and interrupts that thread's
system call: the middleware's receive, event and discovery threads, OpenBLAS's workers.
Every thread a node process starts (by loading numpy and rclpy, by ``rclpy.init()``, by
creating the node and its executor) is started inside :func:`signals_to_the_main_thread`,
which blocks both signals in the main thread for the while: the new threads keep them
blocked, the main thread takes them again afterwards. No ROS import here: ``nodes``'
``__init__`` loads numpy and rclpy through it.
"""

import contextlib
import signal
import threading

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _can():
    """Only the main thread, and only where the system has per-thread masks (POSIX)."""
    return hasattr(signal, 'pthread_sigmask') and \
        threading.current_thread() is threading.main_thread()


@contextlib.contextmanager
def signals_to_the_main_thread():
    """
    Run the block with SIGINT and SIGTERM blocked in the main thread, then restore its mask.

    Every thread started inside keeps them blocked; a signal sent meanwhile waits and is
    taken when the block ends. Elsewhere than in the main thread: does nothing.
    """
    if not _can():
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


def hold_signals():
    """
    Block SIGINT and SIGTERM in the main thread from now on: the clean-up has begun.

    With every other thread blocking them too, none takes them: a signal sent during the
    clean-up waits until the process has exited, and neither breaks the clean-up off (a
    ``KeyboardInterrupt``, or SIGTERM's default action once rclpy has put its handler away)
    nor interrupts a system call of the middleware's teardown. The ``bounded_cleanup``
    watchdog still bounds the clean-up; SIGKILL still ends it. Without per-thread masks (not
    POSIX), SIGINT is ignored instead.
    """
    if _can():
        signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    elif threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
