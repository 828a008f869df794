# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The ``viewer`` executable as a subprocess, for the tests that talk to it.

The tests never start a Foxglove server in their own process: the SDK's runtime threads stay
behind after the server stops, and a later test's rclpy node can then hang in its destroy,
in C code.
"""

import queue
import re
import subprocess
import threading
import time

from entry_points import command, source_env

PORT_LINE = re.compile(r'Foxglove WebSocket server on ws://([\d.]+):(\d+)')


class Viewer:
    """
    The ``viewer`` executable in a namespace of its own, on a free port.

    ``env``: its environment (default the source tree's); ``ros_args``: more ROS arguments.
    """

    def __init__(self, ns, *params, env=None, ros_args=()):
        self.ns = ns
        args = ['--ros-args', '-p', 'port:=0', '-r', f'__ns:={ns}', *ros_args]
        for p in params:
            args += ['-p', p]
        self.proc = subprocess.Popen(command('viewer') + args, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True,
                                     env=dict(env or source_env(), PYTHONUNBUFFERED='1'))
        self.lines = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        self.output = []
        self.host, self.port = None, None
        deadline = time.monotonic() + 60.0
        while self.port is None and time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.5)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            self.output.append(line)
            m = PORT_LINE.search(line)
            if m:
                self.host, self.port = m.group(1), int(m.group(2))
        assert self.port, 'the viewer did not say its port:\n' + ''.join(self.output)

    def _read(self):
        for line in self.proc.stdout:
            self.lines.put(line)

    @property
    def url(self):
        return f'ws://127.0.0.1:{self.port}'

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
