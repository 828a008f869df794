# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
ROS parameters of every executable, declared and checked from the core's spec tables.

:func:`descriptor` turns a :class:`~mobile_robot_control.core.spec.ParamSpec` into the
``ParameterDescriptor`` a node declares (description with unit, range or choices,
``read_only``); :class:`ParamBinding` declares a node's table and checks every change
against it. The loop nodes, the recorder and the player all go through here.
"""

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException, \
    ParameterException
from rclpy.parameter import Parameter

from ..core.errors import ParameterError
from ..core.spec import check_values, NameListSpec
from ..text import one_line


def descriptor(spec):
    """Return the ``ParameterDescriptor`` of a core :class:`ParamSpec`."""
    d = ParameterDescriptor(description=spec.full_description, read_only=spec.read_only)
    default = spec.default
    notes = []
    if isinstance(default, bool) or isinstance(default, str):
        if spec.choices:
            notes.append('one of: ' + ', '.join(spec.choices))
    elif isinstance(default, int):
        if spec.lo is not None and spec.hi is not None:
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                            step=0)]
    elif isinstance(default, float):
        if spec.lo is not None and spec.hi is not None:
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.lo),
                                                         to_value=float(spec.hi), step=0.0)]
    elif isinstance(default, list):
        if spec.length:
            notes.append(f'{spec.length} elements')
        if spec.lo is not None and spec.hi is not None:
            notes.append(f'each in [{spec.lo}, {spec.hi}]')
    d.additional_constraints = '; '.join(notes)
    return d


def declared_value(spec):
    """
    Return what a node passes to ``declare_parameter`` for ``spec``: its default or a type.

    A list of names is declared by type (``STRING_ARRAY``): an empty list has no ROS type
    (rclpy would take it for a byte array and refuse ``-p topics:="[odom]"``).
    """
    if isinstance(spec, NameListSpec):
        return Parameter.Type.STRING_ARRAY
    return spec.default


def ros_value(value):
    """Turn a ROS parameter value into what the core specs check (arrays become lists)."""
    if hasattr(value, 'tolist'):
        return value.tolist()
    if isinstance(value, (tuple, list)) or type(value).__name__ == 'array':
        return list(value)
    return value


class ParamBinding:
    """
    Declares a node's parameters from the core specs and validates every change.

    ``builder(values)`` builds the core configuration or checks what the specs cannot (a
    required path, a topic name), raising :class:`ParameterError`; ``apply(values)``
    installs accepted values in the node. ``values`` holds the current, checked values.

    :raises ParameterError: at declaration, for a value the parameter file or the overrides
        give that rclpy or the specs refuse.
    """

    def __init__(self, node, node_key, specs, builder=None, apply=None):
        self.node = node
        self.node_key = node_key
        self.specs = {s.name: s for s in specs}
        self.builder = builder
        self.apply = apply
        values = {}
        for spec in specs:
            try:
                p = node.declare_parameter(spec.name, declared_value(spec), descriptor(spec))
            except (InvalidParameterValueException, InvalidParameterTypeException,
                    ParameterException) as e:
                raise ParameterError(spec.name, one_line(e)) from None
            # a parameter declared by type and never set has no value: its default applies
            values[spec.name] = spec.default if p.value is None else ros_value(p.value)
        self.values = check_values(node_key, values)
        if builder is not None:
            builder(self.values)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _proposed(self, params):
        merged = dict(self.values)
        for p in params:
            if p.name == 'use_sim_time':
                continue
            if p.name not in self.specs:
                raise ParameterError(p.name, 'not a parameter of this node')
            merged[p.name] = self.specs[p.name].check(ros_value(p.value))
        return merged

    def _on_set(self, params):
        try:
            merged = self._proposed(params)
            if self.builder is not None:
                self.builder(merged)
        except ParameterError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _post_set(self, params):
        merged = self._proposed(params)
        self.values = merged
        if self.apply is not None:
            self.apply(merged)
