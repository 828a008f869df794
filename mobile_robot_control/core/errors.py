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
