# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Where the package's scenario files are, in a checkout, a colcon install or a pip install."""

import os
import sys

PACKAGE = 'mobile_robot_control'


def config_dirs():
    """
    Return the folders where bare scenario names are looked up, in order.

    The source tree's ``config/`` (a checkout or an editable install), then the installed
    ``share/mobile_robot_control/config`` found by ``ament_index_python`` (a colcon
    workspace), then ``<sys.prefix>/share/mobile_robot_control/config`` (a pip install).
    """
    dirs = [os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                         'config')]
    try:
        from ament_index_python.packages import get_package_share_directory
        dirs.append(os.path.join(get_package_share_directory(PACKAGE), 'config'))
    except Exception:  # not installed, no AMENT_PREFIX_PATH, or not in the index
        pass
    dirs.append(os.path.join(sys.prefix, 'share', PACKAGE, 'config'))
    out = []
    for d in dirs:
        if d not in out and os.path.isdir(d):
            out.append(d)
    return out


def config_dir():
    """Return the first scenario folder (see :func:`config_dirs`)."""
    dirs = config_dirs()
    if not dirs:
        raise FileNotFoundError('no config folder of mobile_robot_control found')
    return dirs[0]
