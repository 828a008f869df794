# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
pep257 as the ROS ament_python template runs it.

The ``ament`` convention ignores D100-D107 (docstrings are optional), D203, D212 and D404:
so a multi-line docstring starts its summary on the second line (D213).
"""

import os

from ament_pep257.main import main
import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.slow
@pytest.mark.linter
# linting every file takes ~20 s on a quiet machine, minutes on a loaded one
@pytest.mark.timeout(600)
@pytest.mark.pep257
def test_pep257(monkeypatch):
    monkeypatch.chdir(REPO)
    rc = main(argv=['.', 'test'])
    assert rc == 0, 'Found code style errors / warnings'
