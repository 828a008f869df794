# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
ROS parameters of every executable, declared and checked from the core's spec tables.

:func:`descriptor` turns a :class:`~mobile_robot_control.core.spec.ParamSpec` into the
``ParameterDescriptor`` a node declares (description with unit, range or choices,
``read_only``); :class:`ParamBinding` declares a node's table and checks every change
against it. The loop nodes, the recorder and the player all go through here.

A start-up parameter is read-only in its descriptor (its ``additional_constraints`` say
:data:`STARTUP_ONLY`); :class:`StartupParameters`, a ``Node`` mixin, makes a refused set say
so too, instead of rclpy's bare "Trying to set a read-only parameter".
"""

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException, \
    ParameterException
from rclpy.parameter import Parameter

from ..core.errors import ParameterError
from ..core.spec import check_values, NameListSpec, renamed
from ..text import one_line

# why a start-up parameter cannot change: the reason ``ros2 param set`` prints
STARTUP_ONLY = 'set at start-up; restart the node'
_RCLPY_READ_ONLY = 'Trying to set a read-only parameter'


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
    if spec.read_only:
        notes.append(STARTUP_ONLY + ' to change it')
    d.additional_constraints = '; '.join(notes)
    return d


def startup_only(name):
    """Return the reason a run-time change of the start-up parameter ``name`` is refused."""
    return f"'{name}' is read-only: {STARTUP_ONLY}"


class StartupParameters:
    """
    ``Node`` mixin: a refused change of a read-only parameter gives :func:`startup_only`.

    rclpy checks the descriptor's ``read_only`` before any callback of ours and answers
    "Trying to set a read-only parameter: <name>."; ``ros2 param set`` prints that reason.
    Both public setters (the parameter services call ``set_parameters_atomically``) keep
    rclpy's check and replace only its reason.
    """

    def set_parameters(self, parameter_list):
        """Set parameters one by one (rclpy), with the start-up reason on read-only ones."""
        results = super().set_parameters(parameter_list)
        return [self._startup_reason([p], r) for p, r in zip(parameter_list, results)]

    def set_parameters_atomically(self, parameter_list):
        """Set parameters all at once (rclpy), with the start-up reason on read-only ones."""
        return self._startup_reason(parameter_list,
                                    super().set_parameters_atomically(parameter_list))

    def _startup_reason(self, parameter_list, result):
        if result.successful or not result.reason.startswith(_RCLPY_READ_ONLY):
            return result
        names = [p.name for p in parameter_list if self.has_parameter(p.name)
                 and self.describe_parameter(p.name).read_only]
        if names:
            result.reason = '; '.join(startup_only(n) for n in names)
        return result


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
    required path, a topic name), raising :class:`ParameterError`; ``runtime_check(old,
    new)`` refuses, raising :class:`ParameterError`, a change that only a restart can make
    (one that depends on the value of another parameter, so that its descriptor cannot be
    read-only); ``apply(values)`` installs accepted values in the node. ``values`` holds the
    current, checked values.

    :raises ParameterError: at declaration, for a value the parameter file or the overrides
        give that rclpy or the specs refuse.
    """

    def __init__(self, node, node_key, specs, builder=None, apply=None, runtime_check=None):
        self.node = node
        self.node_key = node_key
        self.specs = {s.name: s for s in specs}
        self.builder = builder
        self.apply = apply
        self.runtime_check = runtime_check
        # a name the package has renamed (diff_drive_controller's): refused, with the new one
        for name in getattr(node, '_parameter_overrides', {}):
            if name not in self.specs and renamed(name) is not None:
                raise renamed(name, node_key)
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
            if self.runtime_check is not None:
                self.runtime_check(self.values, merged)
        except ParameterError as e:
            return SetParametersResult(successful=False, reason=str(e))
        return SetParametersResult(successful=True)

    def _post_set(self, params):
        merged = self._proposed(params)
        self.values = merged
        if self.apply is not None:
            self.apply(merged)
