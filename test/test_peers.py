# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The benchmark's peers (python-control, scipy) compute the same closed loop as simulate().

``control`` is a benchmark-only dependency (``benchmarks/requirements.txt``; scipy is
the package's own): without it its test skips. Tolerance (``benchmarks/peers.py``): position
and yaw within 1e-4 (m, rad), twist within 1e-3 (m/s, rad/s) at every control instant; the
peers integrate with their own adaptive RK45 (rtol 1e-6, atol 1e-9), we with fixed-step RK4
at 1 kHz.
"""

import os
import sys

import numpy as np
import pytest

from conftest import CONFIG, REPO
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate

sys.path.insert(0, os.path.join(REPO, 'benchmarks'))
import peers  # noqa: E402

pytestmark = pytest.mark.slow

DURATION = 2.0


@pytest.fixture(scope='module')
def scenario_and_ours():
    scenario = load_scenario(os.path.join(CONFIG, 'uncertain.yaml'))
    return scenario, peers.ours(scenario, DURATION)


def test_scipy_peer_equals_ours(scenario_and_ours):
    """solve_ivp per control period reproduces simulate() within the stated tolerance."""
    scenario, ours = scenario_and_ours
    dev = peers.deviation(ours, peers.run_scipy(scenario, DURATION))
    assert peers.agrees(dev), f'deviation (position, yaw, twist) = {dev}'


def test_python_control_peer_equals_ours(scenario_and_ours):
    """control.input_output_response per control period reproduces simulate() too."""
    pytest.importorskip('control', reason='python-control is a benchmark-only dependency '
                                          '(pip install -r benchmarks/requirements.txt)')
    scenario, ours = scenario_and_ours
    dev = peers.deviation(ours, peers.run_python_control(scenario, DURATION))
    assert peers.agrees(dev), f'deviation (position, yaw, twist) = {dev}'


def test_deviation_detects_a_different_loop(scenario_and_ours):
    """The check is not vacuous: another controller's run is far outside the tolerance."""
    scenario, ours = scenario_and_ours
    r = simulate(scenario, DURATION, controller='computed_torque')
    other = (r.t, np.column_stack([r.pose, r.twist]))
    assert not peers.agrees(peers.deviation(ours, other))
