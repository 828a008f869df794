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
from .envelope import AngularLimits, EnvelopeConfig, LinearLimits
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
    return ReferenceConfig.from_values(p, waypoints=pts,
                                       max_step_s=min(0.01, 1.0 / p['control_rate_hz']))


def commander_gains(p):
    """Build :class:`KinematicGains` from ``kinematic_commander`` parameter values."""
    return KinematicGains.from_parameters(p)


def controller_config(p):
    """Build a :class:`ControllerConfig` from ``dynamic_controller`` parameter values."""
    envelope = EnvelopeConfig.from_values(p, linear=LinearLimits.from_values(p),
                                          angular=AngularLimits.from_values(p))
    return ControllerConfig(kind=p['controller'], nominal=NominalParams.from_values(p),
                            gains=DynamicGains.from_values(p), envelope=envelope)


def plant_config(p):
    """Build a :class:`PlantConfig` from ``plant_simulator`` parameter values."""
    return PlantConfig.from_values(p, robot=RobotParams.from_values(p),
                                   friction=Friction.from_values(p),
                                   disturbance=Disturbance.from_values(p))


BUILDERS = {
    'reference_cart': reference_config,
    'kinematic_commander': commander_gains,
    'dynamic_controller': controller_config,
    'plant_simulator': plant_config,
}
