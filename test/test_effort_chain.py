# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The composed effort chain that ``make bench`` and docs/usage.md give a ros2_control robot.

``benchmarks/effort_chain.py`` (the four nodes on one executor, through the middleware or
on the intra-process bus) answers the hardware stand-in's joint states with efforts, as
processes over DDS: the stand-in reports answers (it exits 1 when none comes), every answer
is to a state it sent, and the chain is still running when the stand-in is done.
"""

import json
import os
import subprocess
import sys

import pytest

pytestmark = pytest.mark.ros

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH = os.path.join(REPO, 'benchmarks')
ROBOT = os.path.join(REPO, 'config', 'ros2_control', 'robot.yaml')


@pytest.mark.parametrize('intra', [False, True], ids=['middleware', 'intra-process'])
def test_the_composed_chain_answers_the_hardware(intra):
    rate = 100
    chain = subprocess.Popen(
        [sys.executable, os.path.join(BENCH, 'effort_chain.py'),
         *(['--intra-process'] if intra else []), '--ros-args', '--params-file', ROBOT,
         '-p', f'control_rate_hz:={float(rate)}'],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        standin = subprocess.run(
            [sys.executable, os.path.join(BENCH, 'hardware_standin.py'), '--rate', str(rate),
             '--seconds', '1', '--warmup', '0.5', '--timeout', '30'],
            capture_output=True, text=True, timeout=120, cwd=REPO)
        assert chain.poll() is None, f'the chain ended: {chain.communicate()[1][-2000:]}'
        assert standin.returncode == 0, standin.stderr[-2000:]
        measured = json.loads(standin.stdout.strip().splitlines()[-1])
        assert measured['periods'] > 0
        assert len(measured['latencies_ms']) > 0   # answers to the states of the window
        assert all(x >= 0 for x in measured['latencies_ms'])   # none before its state
    finally:
        chain.terminate()
        out, err = chain.communicate(timeout=30)
    assert chain.returncode == 0, err[-2000:]
