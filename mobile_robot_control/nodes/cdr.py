# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The plant simulator's import of the CDR codec, which lives in :mod:`..bag.cdr`.

Kept for that node's import alone (the node is edited on another branch): to be removed
when it imports ``..bag.cdr`` itself.
"""

from ..bag.cdr import clock_bytes, OdometryWriter, vectors_from_cdr, Writers  # noqa: F401
