# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The package's Fast DDS profile (``config/fastdds.xml``), for its executables' processes.

A reliable Fast DDS writer learns that a subscriber has a message when the subscriber
answers its heartbeat, which Fast DDS sends every 3 s by default (or piggybacked after some
64 kB of data). A node at its end waits for its subscribers to acknowledge its last messages
(``nodes/executor.py``, :func:`~.nodes.executor.deliver`: a lost message is sent again only
while its publisher exists), at most 1 s: with the default period that wait ran out at two
normal ends in three (measured: acknowledgements 0.06-3 s after the last message), and the
node warned that a subscriber had stopped; a real-time plant that ends a run went silent
meanwhile, and the controller and the commander, still running, warned that its odometry had
stopped. The profile sets the heartbeat period of every writer to 0.1 s: acknowledged in
about 0.04 s (measured), at the cost of a small message per writer and subscriber every 0.1 s.
And it has every participant announce itself every 1 s, not every 3 s: with unicast
discovery (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) a participant does not answer a late
joiner, which learnt of it only from its next announcement (measured: 1.5-2.6 s for a node
started 1-2 s after another; 1 s at most with 1 s), and a lockstep loop started by hand
timed out its first step meanwhile. A shorter period (0.25 s) slowed a 1 kHz effort chain.

Only where the user has not configured Fast DDS: neither ``FASTRTPS_DEFAULT_PROFILES_FILE``
nor ``FASTDDS_DEFAULT_PROFILES_FILE`` is set, no ``DEFAULT_FASTRTPS_PROFILES.xml`` in the
working folder (which Fast DDS would load), ``SKIP_DEFAULT_XML`` unset, and the RMW is Fast
DDS (Jazzy's default). Standard library only: it runs before ``rclpy.init``.
"""

import os

from .paths import config_dirs

PROFILE_NAME = 'fastdds.xml'
ENVIRONMENT = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')
WORKING_FOLDER_PROFILE = 'DEFAULT_FASTRTPS_PROFILES.xml'
FAST_DDS = ('rmw_fastrtps_cpp', 'rmw_fastrtps_dynamic_cpp')


def package_profile():
    """Return the path of ``config/fastdds.xml`` (checkout or install), or ``None``."""
    for d in config_dirs():
        path = os.path.join(d, PROFILE_NAME)
        if os.path.isfile(path):
            return path
    return None


def use_package_profile(environ=None):
    """
    Point Fast DDS at :func:`package_profile` unless Fast DDS is configured otherwise.

    Sets ``FASTRTPS_DEFAULT_PROFILES_FILE`` in ``environ`` (``os.environ``: this process and
    the children it starts); return the path set, or ``None`` when left alone.
    """
    env = os.environ if environ is None else environ
    if env.get('RMW_IMPLEMENTATION', FAST_DDS[0]) not in FAST_DDS:
        return None
    if any(k in env for k in ENVIRONMENT) or env.get('SKIP_DEFAULT_XML') \
            or os.path.exists(WORKING_FOLDER_PROFILE):
        return None
    path = package_profile()
    if path is not None:
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = path
    return path
