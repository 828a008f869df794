# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Fast DDS shared-memory segments that a dead process left half-built, and that hang the rest.

No ROS import: the node executables look before ``rclpy.init`` (:func:`warn_half_built`),
and the tests remove them before each test (``test/conftest.py``).

Every Fast DDS participant on a machine, in every ROS domain, opens the shared-memory port
``/dev/shm/fastrtps_port7000`` (the first creates it, the last removes it). A segment is
created empty, sized, mapped, and then marked built by the first 32-bit word of its memory
(boost.interprocess ``managed_open_or_create_impl``: 0 not yet, 1 being built, 2 built).
A process that dies between the creation and the mark leaves a segment that every later
opener waits for without end: each new node of the machine hangs in ``rcl_node_init``
(gdb: ``boost::interprocess::spin_wait::yield`` under
``SharedMemGlobal::open_port_internal``). Seen on the development machine:
``fastrtps_port7000`` of size 0; a clean-clone CI run had two ``bringup`` processes in a row
print nothing for 120 s.
A segment is built within microseconds of its creation: one that is older than
:data:`MIN_AGE_S` and not marked built is such a remnant (Fast DDS's own tool for them is
``fastdds shm clean``, not installed by the PyPI wheels).
"""

import os
import struct
import sys
import time

SHM = '/dev/shm'
MIN_AGE_S = 10.0
BUILT = 2


def half_built_segments(folder=SHM, now=None, min_age_s=MIN_AGE_S):
    """Return the paths of the Fast DDS segments in ``folder`` left half-built (sorted)."""
    if not os.path.isdir(folder):
        return []
    now = time.time() if now is None else now
    found = []
    for name in sorted(os.listdir(folder)):
        if not name.startswith('fastrtps_') or name.endswith(('_el', '_sl')):
            continue
        path = os.path.join(folder, name)
        try:
            st = os.stat(path)
            if now - st.st_mtime < min_age_s:
                continue
            with open(path, 'rb') as f:
                word = f.read(4)
        except OSError:  # gone meanwhile, or not ours to read
            continue
        if len(word) < 4 or struct.unpack('=I', word)[0] != BUILT:
            found.append(path)
    return found


def remove_half_built_segments(folder=SHM):
    """Remove the half-built segments of ``folder``; return the paths removed."""
    removed = []
    for path in half_built_segments(folder):
        try:
            os.remove(path)
            removed.append(path)
        except OSError:
            pass
    return removed


def warn_half_built(folder=SHM):
    """
    Say, in one line on stderr, which half-built segments will hang this node's start.

    The node does not remove them (they are the machine's, not its own); it says what to do.
    Return the paths found.
    """
    found = half_built_segments(folder)
    if found:
        print(f"warning: {', '.join(found)} left half-built by a process that died: every new "
              'ROS 2 node of this machine (Fast DDS) waits for it without end; remove it '
              '(rm, or `fastdds shm clean`)', file=sys.stderr, flush=True)
    return found
