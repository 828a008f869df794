# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""What every offline command shares: the one-line usage error and writing a text file."""

import os
import sys


class UsageError(Exception):
    """A command-line value that cannot be used (reported in one line, exit code 2)."""


def write_text(path, text):
    """Write ``text`` to ``path`` (its folder made); say so on stderr; UsageError if not."""
    parent = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(parent, exist_ok=True)
        with open(path, 'w', encoding='utf-8') as f:
            f.write(text)
    except OSError as e:
        raise UsageError(f'cannot write {path}: {e.strerror or e}') from None
    print(f'wrote {path}', file=sys.stderr, flush=True)
