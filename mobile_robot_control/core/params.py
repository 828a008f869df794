# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Builders from parameter values to the core's configurations.

The parameter tables themselves (names, defaults, units, ranges, descriptions) live in
:mod:`.spec`, the single source of truth; they are re-exported here for the callers that
build configurations from them. Each builder turns a ``{name: value}`` dict (checked by
:func:`check_values`) into the validated core dataclasses and raises
:class:`~.errors.ParameterError` naming the bad parameter.
"""

from .dynamic import ControllerConfig, DynamicGains, NominalParams
from .kinematic import KinematicGains
from .model import Disturbance, Friction, PlantConfig, RobotParams
from .reference import ReferenceConfig
from .spec import (  # noqa: F401 (re-exported)
    check_values, COMMANDER, COMMON, CONTROLLER, CONTROLLERS, default, defaults, LAWS,
    NODE_SPECS, ParamSpec, PLANT, PLANT_MODES, PSI3_SOURCES, REFERENCE, SHAPES, spec,
    TIME_MODES, TIMEOUT_ACTIONS,
)


def reference_config(p, waypoints=None):
    """Build a :class:`ReferenceConfig` from ``reference_cart`` parameter values."""
    pts = waypoints if waypoints is not None else \
        (tuple(p['waypoints']) if p['shape'] == 'waypoints' else ())
    return ReferenceConfig(shape=p['shape'], v_r=p['v_r'], w_r=p['w_r'],
                           initial_pose=tuple(p['initial_pose']), period_s=p['period_s'],
                           waypoints=pts, turn_rate=p['turn_rate'],
                           max_step_s=min(0.01, 1.0 / p['control_rate_hz']))


def commander_gains(p):
    """Build :class:`KinematicGains` from ``kinematic_commander`` parameter values."""
    return KinematicGains(k1=p['k1'], k2=p['k2'], k3=p['k3'], v_max=p['v_max'],
                          w_max=p['w_max'])


def controller_config(p):
    """Build a :class:`ControllerConfig` from ``dynamic_controller`` parameter values."""
    gains = DynamicGains(k4=tuple(p['k4']), gamma=tuple(p['gamma']), sigma=p['sigma'],
                         eps=p['eps'], mu_max=tuple(p['mu_max']), mu_init=tuple(p['mu_init']),
                         boundary_layer_factor=p['boundary_layer_factor'],
                         psi3_source=p['psi3_source'], accel_filter_hz=p['accel_filter_hz'],
                         law=p['law'])
    nominal = NominalParams(p['nominal.mass'], p['nominal.inertia'], p['nominal.com_offset'])
    return ControllerConfig(kind=p['controller'], nominal=nominal, gains=gains)


def plant_config(p):
    """Build a :class:`PlantConfig` from ``plant_simulator`` parameter values."""
    robot = RobotParams(mass=p['mass'], inertia=p['inertia'], com_offset=p['com_offset'],
                        wheel_radius=p['wheel_radius'], half_axle_length=p['half_axle_length'])
    friction = Friction(viscous=tuple(p['friction.viscous']),
                        coulomb=tuple(p['friction.coulomb']),
                        coulomb_speed=p['friction.coulomb_speed'])
    dist = Disturbance(constant=tuple(p['disturbance.constant']),
                       amplitude=tuple(p['disturbance.amplitude']),
                       frequency_hz=p['disturbance.frequency_hz'],
                       step=tuple(p['disturbance.step']),
                       step_time_s=p['disturbance.step_time_s'],
                       noise_bound=tuple(p['disturbance.noise_bound']),
                       seed=int(p['disturbance.seed']))
    return PlantConfig(robot=robot, friction=friction, disturbance=dist,
                       wheel_torque_limit=p['wheel_torque_limit'],
                       physics_rate_hz=p['physics_rate_hz'], mode=p['mode'])


BUILDERS = {
    'reference_cart': reference_config,
    'kinematic_commander': commander_gains,
    'dynamic_controller': controller_config,
    'plant_simulator': plant_config,
}
