# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The plant's description: its own parameters as one ROS parameter file, for a bag to keep.

The plant simulator publishes it once, latched (``std_msgs/String`` on ``plant_description``,
reliable and transient-local, as ``robot_state_publisher`` latches ``robot_description``),
so that a recorder started at any time records it, and whoever reads the bag knows the
robot that ran: ``identify`` takes the wheel radius, the half axle length and the motors'
torque limit from it, never from a guess. ``robot_description`` is not used for it: by
convention it holds URDF, which the tools that subscribe to it (``robot_state_publisher``,
RViz) would try to parse. The text is the plant's section of a parameter file
(:func:`~.param_file.sections_text`: every value typed as rcl reads it), with the plant's
engine in a comment line; any plant (another physics engine, a robot's driver) that
publishes its ``wheel_radius``, ``wheel_separation`` and ``wheel_torque_limit`` so is read
the same way.
"""

import os
from typing import NamedTuple

from . import spec as S
from .param_file import sections_text
from .scenario import check_sections, node_values, parameter_overrides, read_param_file, \
    read_param_text, ScenarioError

TOPIC = 'plant_description'
SECTION = 'plant_simulator'


class Geometry(NamedTuple):
    """What a run's robot is: wheel radius and half axle length [m], motor limit [N m]."""

    wheel_radius: float
    half_axle_length: float
    wheel_torque_limit: float   # 0: none (or not known)
    source: str                 # where the numbers come from, in words


def describe(values, engine='eq12'):
    """
    Return the description text of a plant with parameter ``values`` (``{name: value}``).

    >>> text = describe({'wheel_radius': 0.25, 'wheel_separation': 0.8,
    ...                  'wheel_torque_limit': 150.0})
    >>> read_description(text)['wheel_radius']
    0.25
    """
    header = ['the plant\'s own parameters (mobile_robot_control plant_description)',
              f'engine: {engine}']
    return sections_text({SECTION: dict(values)}, header)


class DescriptionError(ValueError):
    """A description that cannot be read (one line)."""


def read_description(text):
    """Return the ``{name: value}`` of a description's text; :class:`DescriptionError`."""
    try:
        sections = read_param_text(text, TOPIC)
    except ScenarioError as e:
        raise DescriptionError(str(e)) from None
    if len(sections) != 1:
        raise DescriptionError(f'{TOPIC}: expected one section, got {len(sections)}')
    (values,) = sections.values()
    return {k: v for k, v in values.items() if v is not None}


def geometry_of(values, source):
    """
    Return the :class:`Geometry` in a plant's parameter ``values``, or ``None``.

    ``None`` when the wheel radius or the half axle length is missing or not a positive
    number; a missing or unusable torque limit counts as none.
    """
    try:
        r = float(values['wheel_radius'])
        half = 0.5 * float(values['wheel_separation'])
    except (KeyError, TypeError, ValueError):
        return None
    if not (r > 0.0 and half > 0.0):
        return None
    try:
        limit = max(0.0, float(values.get('wheel_torque_limit', 0.0)))
    except (TypeError, ValueError):
        limit = 0.0
    return Geometry(r, half, limit, source)


# the parameters that say a file describes that node's robot (not the controller's beliefs)
_OWN = {'plant_simulator': tuple(s.name for s in S.PLANT if s not in S.COMMON),
        'wheel_odometry': ('wheel_radius', 'wheel_separation')}


def file_geometry(path, namespace=''):
    """
    Return the robot's own :class:`Geometry` in a parameter file, or ``None``.

    The plant simulator's values when the file sets any of the plant's own parameters for it
    (its defaults are then the simulated plant's), else the wheel odometry's when the file
    sets its wheel radius or half axle length; never the controller's ``nominal.*`` (what
    it believes, not what the robot is). ``None``: the file describes neither.
    """
    sections = read_param_file(path)
    check_sections(sections, path)
    for node, own in _OWN.items():
        if any(name in own for name in parameter_overrides(sections, node, namespace)):
            return geometry_of(node_values(sections, node, namespace),
                               f'{node} of {os.path.basename(path)}')
    return None
