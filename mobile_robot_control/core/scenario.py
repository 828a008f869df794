# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Scenarios: ROS parameter files (``node_name: ros__parameters: ...``) as validated settings.

The same file is given to the nodes with ``--ros-args --params-file`` and to the offline
simulator. Sections may be keyed by the node name, by ``/**`` (every node) or by a
namespaced name (``/robot_0/plant_simulator``); nested keys become dotted parameter names,
as ROS does (``friction: {viscous: [...]}`` is ``friction.viscous``).
"""

from dataclasses import dataclass
import os

import yaml

from . import params as P
from .errors import ParameterError
from .reference import load_waypoints


class ScenarioError(ValueError):
    """A scenario file that cannot be read or is not a ROS parameter file (one line)."""


def _flatten(d, prefix=''):
    out = {}
    for k, v in d.items():
        key = f'{prefix}{k}'
        if isinstance(v, dict):
            out.update(_flatten(v, key + '.'))
        else:
            out[key] = v
    return out


def read_param_file(path):
    """Return ``{section_key: {param: value}}`` of a ROS parameter file (flattened names)."""
    try:
        with open(path, encoding='utf-8') as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise ScenarioError(f'cannot read scenario {path}: {e.strerror or e}') from None
    except yaml.YAMLError as e:
        mark = getattr(e, 'problem_mark', None)
        where = f' (line {mark.line + 1})' if mark else ''
        raise ScenarioError(f'{path} is not valid YAML{where}') from None
    if not isinstance(doc, dict):
        raise ScenarioError(f'{path}: expected "node_name: ros__parameters: ..." sections')
    out = {}
    for key, section in doc.items():
        if not isinstance(section, dict) or 'ros__parameters' not in section \
                or not isinstance(section['ros__parameters'], dict):
            raise ScenarioError(f'{path}: section {key!r} has no ros__parameters mapping')
        out[str(key)] = _flatten(section['ros__parameters'])
    return out


def _matches(key, node, namespace):
    if key in ('/**', '**'):
        return True
    key = key.strip('/')
    full = f'{namespace.strip("/")}/{node}'.strip('/')
    return key in (node, full) or key == f'**/{node}' or key == f'{namespace.strip("/")}/**'


def node_values(sections, node, namespace=''):
    """Merge the sections that apply to ``node`` (wildcards first), checked against its specs."""
    specs = {s.name for s in P.NODE_SPECS[node]}
    merged = {}
    ordered = sorted(sections.items(), key=lambda kv: '*' not in kv[0])
    for key, values in ordered:
        if not _matches(key, node, namespace):
            continue
        for name, value in values.items():
            if '*' in key and name not in specs:
                continue  # a wildcard section may carry parameters of other nodes
            merged[name] = value
    return P.check_values(node, merged)


@dataclass(frozen=True)
class Scenario:
    """Every node's validated parameter values and the core configurations built from them."""

    path: str
    values: dict

    @property
    def control_rate_hz(self):
        """Control rate [Hz] (of the plant: it owns lockstep time)."""
        return self.values['plant_simulator']['control_rate_hz']

    def reference(self):
        """Return the :class:`ReferenceConfig`."""
        p = self.values['reference_cart']
        wp = None
        if p['shape'] == 'waypoints' and p['waypoints_file']:
            path = p['waypoints_file']
            if not os.path.isabs(path) and self.path:
                path = os.path.join(os.path.dirname(self.path), path)
            try:
                wp = load_waypoints(path)
            except OSError as e:
                raise ParameterError('waypoints_file', f'cannot read {path}: {e.strerror}') \
                    from None
        return P.reference_config(p, wp)

    def commander(self):
        """Return the :class:`KinematicGains`."""
        return P.commander_gains(self.values['kinematic_commander'])

    def controller(self):
        """Return the :class:`ControllerConfig`."""
        return P.controller_config(self.values['dynamic_controller'])

    def plant(self):
        """Return the :class:`PlantConfig`."""
        return P.plant_config(self.values['plant_simulator'])

    def validate(self):
        """Build every configuration once, so that a bad value fails now, naming itself."""
        self.reference()
        self.commander()
        self.controller()
        self.plant()
        return self

    def with_values(self, node, **changes):
        """Return a copy with some of ``node``'s parameter values changed (checked)."""
        vals = {k: dict(v) for k, v in self.values.items()}
        merged = dict(vals[node])
        merged.update(changes)
        vals[node] = P.check_values(node, merged)
        return Scenario(self.path, vals).validate()


def load_scenario(path, namespace=''):
    """Read and validate a scenario file; raise ``ScenarioError`` or ``ParameterError``."""
    sections = read_param_file(path)
    values = {node: node_values(sections, node, namespace) for node in P.NODE_SPECS}
    return Scenario(path, values).validate()


def default_scenario():
    """Return the package defaults (the paper's gains and reference) with no file."""
    return Scenario('', {node: P.defaults(node) for node in P.NODE_SPECS}).validate()
