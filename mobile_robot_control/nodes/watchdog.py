# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The input watchdogs of the loop's nodes: one log line when one fires, WARN until it clears.

A node decides, at each check, what is stale and what it does about it (``reason``: "no
cmd_wrench for 0.5 s (cmd_timeout_s): braking to rest", or ``None`` when its inputs are
fresh); :class:`Watchdog` turns that into one warning when it fires (or its reason changes),
one line when it clears, and the ``/diagnostics`` values and level meanwhile. Plain Python:
tested without ROS.
"""

import time

WARN = 1  # diagnostic_msgs/DiagnosticStatus.WARN
ERROR = 2  # diagnostic_msgs/DiagnosticStatus.ERROR


class Watchdog:
    """
    The state of one node's input watchdog.

    :param logger: the node's logger (``warning`` and ``info`` are called).
    :param what: the inputs watched, for the line that says they are back ("cmd_wrench").
    :param level: the ``/diagnostics`` level while it is fired (WARN, or ERROR where the
        robot is being stopped).
    :param period_s: how often the node checks: a check that comes more than four periods
        (at least 0.2 s) after the previous one is not taken. The node itself did not run
        meanwhile (a loaded machine): its inputs may be waiting in its queues, and would be
        found stale.
    """

    def __init__(self, logger, what, period_s=0.05, level=WARN):
        self.logger = logger
        self.level = level     # of /diagnostics while fired
        self.what = what
        self.reason = None     # what is stale and what the node does, while it is fired
        self.fired = 0         # times it fired
        self.stalls = 0        # checks not taken: the node was not running
        self._since_ns = None
        self._stall_ns = max(0.2, 4.0 * period_s) * 1e9
        self._last_check_ns = None

    @property
    def active(self):
        """Whether the watchdog is fired now."""
        return self.reason is not None

    def update(self, reason, now_ns, say=True):
        """
        Set the watchdog's state: ``reason`` while inputs are stale, ``None`` when fresh.

        ``say=False``: clear it without the line that the inputs are back (the node stopped
        watching them: a controller that is not controlling).
        """
        steady = time.monotonic_ns()
        last, self._last_check_ns = self._last_check_ns, steady
        if last is not None and steady - last > self._stall_ns:
            self.stalls += 1
            return
        if reason == self.reason:
            return
        if reason is None:
            if say:
                self.logger.info(f'{self.what} back after '
                                 f'{(now_ns - self._since_ns) * 1e-9:.1f} s: watchdog cleared')
        else:
            if self.reason is None:
                self._since_ns = now_ns
            self.fired += 1
            self.logger.warning(f'watchdog: {reason}')
        self.reason = reason

    def status(self):
        """Return the ``/diagnostics`` values (``_level`` while fired, with the reason)."""
        st = {'watchdog': self.reason or 'ok', 'watchdog_fired': self.fired}
        if self.reason is not None:
            st['_level'] = self.level
            st['_message'] = f'watchdog: {self.reason}'
        return st
