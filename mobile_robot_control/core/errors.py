# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Errors raised by the core when a setting is invalid."""

import math


class ParameterError(ValueError):
    """An invalid parameter: ``str(err)`` is one line that names it and says why."""

    def __init__(self, name, reason):
        super().__init__(f"invalid parameter '{name}': {reason}")
        self.name = name
        self.reason = reason


def check_finite(name, value):
    """Return ``float(value)`` or raise :class:`ParameterError` if it is not a finite number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f'expected a number, got {value!r}') from None
    if not math.isfinite(x):
        raise ParameterError(name, f'must be finite, got {x}')
    return x


def check_positive(name, value):
    """Return ``value`` as a float, requiring it finite and > 0."""
    x = check_finite(name, value)
    if x <= 0.0:
        raise ParameterError(name, f'must be > 0, got {x}')
    return x


def check_nonnegative(name, value):
    """Return ``value`` as a float, requiring it finite and >= 0."""
    x = check_finite(name, value)
    if x < 0.0:
        raise ParameterError(name, f'must be >= 0, got {x}')
    return x


def check_vector(name, value, length, nonnegative=False):
    """Return ``value`` as a tuple of ``length`` finite floats (a scalar is broadcast)."""
    if isinstance(value, (int, float)):
        value = [value] * length
    try:
        items = list(value)
    except TypeError:
        raise ParameterError(name, f'expected {length} numbers, got {value!r}') from None
    if len(items) != length:
        raise ParameterError(name, f'expected {length} numbers, got {len(items)}')
    check = check_nonnegative if nonnegative else check_finite
    return tuple(check(name, x) for x in items)


def check_choice(name, value, choices):
    """Return ``value`` if it is one of ``choices``."""
    if value not in choices:
        raise ParameterError(name, f"must be one of {', '.join(choices)}; got {value!r}")
    return value
