# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A node process's SIGINT and SIGTERM: taken from its first line, in its main thread only.

The executables (:mod:`.entry`) call :func:`interrupt_once` before they load anything
else: a stop signal that arrives while the node's modules load (a launch that ends at once)
marks the process stopped, and the node exits as it does when stopped running.

The kernel gives a signal sent to a process to any one of its threads that does not block
it, and a thread starts with the signal mask of the thread that started it. Python runs its
handlers in the main thread only, but the C part of a handler (Python's, rclpy's, which
wakes the executors) runs in whichever thread took the signal and interrupts that thread's
system call: the middleware's receive, event and discovery threads, OpenBLAS's workers.
Every thread a node process starts (by loading numpy and rclpy, by ``rclpy.init()``, by
creating the node and its executor) is started inside :func:`signals_to_the_main_thread`,
which blocks both signals in the main thread for the while: the new threads keep them
blocked, the main thread takes them again afterwards. No numpy or ROS import here, and
outside ``nodes``: that package's ``__init__`` loads numpy and rclpy through it.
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


_INTERRUPTED = []  # the first stop signal of the process, once taken (interrupt_once)


def interrupted():
    """Return True once the process has taken a stop signal (:func:`interrupt_once`)."""
    return bool(_INTERRUPTED)


def interrupt_once():
    """
    Take the first SIGINT or SIGTERM (:func:`interrupted`) and ignore every later one.

    It only marks the process interrupted: :func:`spin` (a node process) and
    :func:`spin_slice` (``bringup``) end between two callbacks. A ``KeyboardInterrupt``
    raised by the handler falls wherever the interpreter is, inside rclpy's executor too
    (a half-built ``rclpy.task.Task`` whose ``__del__`` prints a traceback at exit), and
    breaks a callback off midway.

    Called before ``rclpy.init``, which is then told to install no handler of its own:
    rclpy's handlers shut the context down at once, from their own thread, under the
    callback that runs (its publish failed, logged as FATAL; ``bringup`` exited 1 with a
    traceback). From the clean-up on, both signals are held (:func:`clean_up`). Ctrl-C on
    ``ros2 launch`` interrupts every process of the terminal's group, and launch then sends
    each node a SIGINT of its own, often within milliseconds. With Python's handler, and
    SIGINT set to be ignored before the node, executor and context were shut down, two
    SIGINTs 0-20 ms apart ended 8 of 25 four-node loops with a node killed by the signal
    (exit -2, nothing printed); in this order, none of 25 (100 processes).
    ``test_executors.py`` sends bursts.
    """
    if threading.current_thread() is not threading.main_thread():
        return

    def on_signal(signum, frame):
        if not _INTERRUPTED:
            _INTERRUPTED.append(signum)
    for signum in STOP_SIGNALS:
        signal.signal(signum, on_signal)
