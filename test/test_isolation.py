# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The tests' isolation (``conftest.py``): the session's domain, and a test's own domain."""

import os
import subprocess
import sys
import tempfile

import conftest
import pytest

SESSION_DOMAIN = int(os.environ['ROS_DOMAIN_ID'])
SEEN = []


def _locked(domain):
    """Whether another process finds ``domain``'s lock taken."""
    path = os.path.join(tempfile.gettempdir(), f'mobile_robot_control_domain_{domain}.lock')
    probe = ('import fcntl, sys\nf = open(sys.argv[1], "w")\ntry:\n'
             '    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)\nexcept OSError:\n'
             '    sys.exit(3)\n')
    return subprocess.run([sys.executable, '-c', probe, path], timeout=60).returncode == 3


def test_the_session_holds_its_domain_and_discovers_on_localhost_only():
    assert 1 <= SESSION_DOMAIN <= 100 and _locked(SESSION_DOMAIN)
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'


@pytest.mark.ros
@pytest.mark.parametrize('attempt', range(2))
def test_a_test_of_its_own_domain_gets_an_unused_one(own_domain, ros_context, attempt):
    """Neither the session's nor any earlier test's; held; subprocesses and contexts use it."""
    assert own_domain != SESSION_DOMAIN and own_domain not in SEEN
    SEEN.append(own_domain)
    assert _locked(own_domain)
    assert ros_context.get_domain_id() == own_domain
    out = subprocess.run([sys.executable, '-c', 'import os; print(os.environ["ROS_DOMAIN_ID"])'],
                         capture_output=True, text=True, timeout=60).stdout
    assert int(out) == own_domain


def test_after_it_the_session_domain_is_back():
    assert int(os.environ['ROS_DOMAIN_ID']) == SESSION_DOMAIN
    # the domains claimed stay held (no later test reuses one): the session's and the tests'
    assert len(conftest._LOCKS) >= 1 + len(SEEN) and all(_locked(d) for d in SEEN)
