# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The MJCF of a differential-drive robot, made from the plant's parameters (no mujoco here).

The robot of eq. 12 (docs/theory.md) as rigid bodies on a floor:

* ``base_link``, a body with a free joint whose frame is the axle midpoint at the height
  of the wheel centres (x forward, z up). It carries the chassis: mass
  ``m_c = m - 2 m_w`` at ``(x_c, 0, z_c)``, placed so that the centre of mass of the whole
  robot (chassis and wheels) is the paper's point C, ``com_offset`` ``d`` ahead of the axle,
  at ``com_height`` above the floor: ``x_c = m d / m_c``, ``z_c = m (h - r) / m_c``.
* Two driven wheels, cylinders of ``wheel_radius`` ``r``, ``wheel_width`` ``b`` and
  ``wheel_mass`` ``m_w``, at ``y = -R`` (right) and ``+R`` (left) on hinges with
  ``axis="0 1 0"`` (a positive torque rolls a wheel forward), named by
  ``right_wheel_names`` and ``left_wheel_names``, each driven by a ``motor`` limited to
  ``wheel_torque_limit`` (0: unlimited).
* Frictionless caster spheres at ``caster_positions`` (``condim="1"``, no friction, and a
  ``priority`` above the floor's, or the pair would take the floor's friction).
* A floor plane; wheel-floor contacts have the friction coefficient ``floor_friction``.

The robot's yaw inertia about C is ``inertia``; the chassis gets what is left after the
wheels' own (their yaw inertia about their centre ``m_w (3 r^2 + b^2) / 12``, plus
``m_w (R^2 + d^2)`` to C) and the chassis' own offset from C, ``m_c (x_c - d)^2``::

    I_c = I - 2 (m_w (3 r^2 + b^2) / 12 + m_w (R^2 + d^2)) - m_c (x_c - d)^2

Deviations from eq. 12 that are physics, not errors: the wheels spin (their inertia
``m_w r^2 / 2`` about the axle adds ``m_w`` to the forward mass and ``m_w R^2`` to the yaw
inertia), contacts are soft (a little rolling resistance), a wide wheel scrubs when the
robot turns, and beyond ``floor_friction`` the wheels skid.

A robot that cannot be built (no mass or no inertia left for the chassis, the centre of mass
outside the wheels and casters) raises :class:`~..core.errors.ParameterError` naming the
parameter, with "impossible robot: ..." as its reason.
"""

from dataclasses import dataclass
import math
from xml.sax.saxutils import quoteattr

from ..core.errors import ParameterError
from ..core.model import AUTO_CASTER, caster_points  # noqa: F401 (re-exported)

CHASSIS_TILT_INERTIA = 0.6  # the chassis' roll and pitch inertia as a share of its yaw one
CASTER_RADIUS_SHARE = 0.5   # caster sphere radius, as a share of the wheel radius
STABILITY_MARGIN_M = 1e-3   # the centre of mass at least this far inside the support polygon


@dataclass(frozen=True)
class Layout:
    """Masses, inertias and positions of the bodies of the generated robot (SI, base_link)."""

    chassis_mass: float
    chassis_com: tuple          # (x, y, z) in base_link
    chassis_inertia: tuple      # principal (roll, pitch, yaw) about its own centre of mass
    wheel_inertia: tuple        # (about a diameter, about the axle) of one wheel
    casters: tuple              # ((x, y), ...) in base_link
    caster_radius: float


def need_dynamic(config):
    """Refuse mode kinematic: a rigid-body robot is driven by torques."""
    if config.mode != 'dynamic':
        raise ParameterError('mode', f'the mujoco engine needs mode dynamic, not '
                                     f'{config.mode!r} (a rigid-body robot is driven by '
                                     'torques)')


def _impossible(name, why):
    return ParameterError(name, f'impossible robot: {why}')


def _hull(points):
    """Return the convex hull of 2-D points, counter-clockwise (Andrew's monotone chain)."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0.0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0.0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def inside_margin(point, polygon):
    """Return the distance of ``point`` inside the convex ``polygon`` (< 0: outside)."""
    if len(polygon) < 3:
        return -math.inf
    margin = math.inf
    for (ax, ay), (bx, by) in zip(polygon, polygon[1:] + polygon[:1]):
        ex, ey = bx - ax, by - ay
        length = math.hypot(ex, ey)
        margin = min(margin, (ex * (point[1] - ay) - ey * (point[0] - ax)) / length)
    return margin


def layout(config):
    """
    Return the :class:`Layout` of the robot of ``config`` (a ``PlantConfig``).

    :raises ParameterError: "impossible robot: ..." when no positive mass or yaw inertia is
        left for the chassis, or the centre of mass is not inside the support polygon.
    """
    rob = config.robot
    m, inertia, d = rob.mass, rob.inertia, rob.com_offset
    r, big_r = rob.wheel_radius, rob.half_axle_length
    mw, b, h = config.wheel_mass, config.wheel_width, config.com_height
    mc = m - 2.0 * mw
    if mc <= 0.0:
        raise _impossible('wheel_mass', f'two wheels of {mw:g} kg leave {mc:g} kg of the '
                                        f'{m:g} kg mass for the chassis')
    xc, zc = m * d / mc, m * (h - r) / mc
    i_diameter = mw * (3.0 * r * r + b * b) / 12.0
    i_axle = 0.5 * mw * r * r
    wheels = 2.0 * (i_diameter + mw * (big_r * big_r + d * d))
    izz = inertia - wheels - mc * (xc - d) ** 2
    if izz <= 0.0:
        raise _impossible('inertia', f'the wheels ({wheels:.4g} kg m^2 about C) and the '
                                     f'chassis offset ({mc * (xc - d) ** 2:.4g}) leave '
                                     f'{izz:.4g} kg m^2 of the {inertia:g} for the chassis')
    casters = caster_points(config)
    support = _hull([(0.0, -big_r), (0.0, big_r)] + list(casters))
    margin = inside_margin((d, 0.0), support)
    if margin < STABILITY_MARGIN_M:
        raise _impossible('caster_positions', f'the centre of mass ({d:g}, 0) is not inside '
                                              'the wheels and casters '
                                              f'{[tuple(p) for p in support]}: it would tip')
    tilt = CHASSIS_TILT_INERTIA * izz
    return Layout(chassis_mass=mc, chassis_com=(xc, 0.0, zc),
                  chassis_inertia=(tilt, tilt, izz), wheel_inertia=(i_diameter, i_axle),
                  casters=casters, caster_radius=CASTER_RADIUS_SHARE * r)


def _n(x):
    """Write a number in MJCF: every digit of a double (the model is the parameters exactly)."""
    return repr(float(x))


def _v(*xs):
    return ' '.join(_n(x) for x in xs)


def robot_mjcf(config):
    """
    Return the MJCF text of the robot of ``config`` (a ``PlantConfig``) on a floor.

    The time step is ``1 / physics_rate_hz``, the integrator ``implicitfast``.

    :raises ParameterError: for an impossible robot (:func:`layout`).
    """
    rob = config.robot
    lay = layout(config)
    r, big_r, mu = rob.wheel_radius, rob.half_axle_length, config.floor_friction
    right, left = config.wheel_joints
    limit = config.wheel_torque_limit
    i_d, i_a = lay.wheel_inertia
    friction = _v(mu, 0.0, 0.0)
    lines = [
        '<mujoco model="mobile_robot_control differential drive">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep={quoteattr(_n(1.0 / config.physics_rate_hz))} '
        'integrator="implicitfast"/>',
        '  <worldbody>',
        f'    <geom name="floor" type="plane" size="0 0 1" friction="{friction}"/>',
        f'    <body name="base_link" pos="{_v(0.0, 0.0, r)}">',
        '      <freejoint name="base_link_free"/>',
        f'      <inertial pos="{_v(*lay.chassis_com)}" mass="{_n(lay.chassis_mass)}" '
        f'diaginertia="{_v(*lay.chassis_inertia)}"/>',
    ]
    rc = lay.caster_radius
    for i, (x, y) in enumerate(lay.casters):
        lines.append(f'      <geom name="caster_{i}" type="sphere" size="{_n(rc)}" '
                     f'pos="{_v(x, y, rc - r)}" condim="1" friction="0 0 0" priority="1"/>')
    for side, joint, y in (('right', right, -big_r), ('left', left, big_r)):
        lines += [
            f'      <body name={quoteattr(side + "_wheel")} pos="{_v(0.0, y, 0.0)}">',
            f'        <joint name={quoteattr(joint)} type="hinge" axis="0 1 0"/>',
            f'        <inertial pos="0 0 0" mass="{_n(config.wheel_mass)}" '
            f'diaginertia="{_v(i_d, i_a, i_d)}"/>',
            f'        <geom name={quoteattr(side + "_wheel")} type="cylinder" '
            f'size="{_v(r, 0.5 * config.wheel_width)}" zaxis="0 1 0" condim="3" '
            f'friction="{friction}"/>',
            '      </body>',
        ]
    lines += ['    </body>', '  </worldbody>', '  <actuator>']
    ctrl = f' ctrlrange="{_v(-limit, limit)}"' if limit > 0.0 else ''
    for side, joint in (('right', right), ('left', left)):
        lines.append(f'    <motor name={quoteattr(side + "_wheel_motor")} '
                     f'joint={quoteattr(joint)} gear="1"{ctrl}/>')
    lines += ['  </actuator>', '</mujoco>', '']
    return '\n'.join(lines)
