# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Several parameter files as one: what ``--params-file a --params-file b`` gives the nodes.

rcl applies the files in order, each as :mod:`.scenario` reads one, a later file's value
overriding an earlier one's (whatever their sections: a later ``/**`` overrides an earlier
node section). :func:`load_scenarios` reads them so for the offline simulator, and
:func:`sections_text` writes one (the package's one writer): :func:`scenario_text` a whole
:class:`~.scenario.Scenario` (every node's every value, doubles as doubles), for the
executables that take one file; ``identify`` and ``tune`` what they found.
"""

import math

from . import params as P
from .scenario import check_sections, node_tables, node_values, parameter_overrides, \
    read_param_file, Scenario


def load_scenarios(paths, namespace=''):
    """
    Read and validate parameter files given in this order; return one :class:`Scenario`.

    As :func:`~.scenario.load_scenario` for each file (every section checked), the values
    of a later file overriding those of an earlier one for each node in ``namespace``.
    The scenario's ``path`` (which a relative ``waypoints_file`` is resolved against) is
    the first file's.
    """
    paths = list(paths)
    if not paths:
        raise ValueError('no parameter file')
    files = []
    for path in paths:
        sections = read_param_file(path)
        check_sections(sections, path)
        files.append(sections)
    ns = namespace.strip('/')
    values = {}
    for node in node_tables():
        merged = {}
        for sections in files:
            merged.update(parameter_overrides(sections, node, namespace))
        key = f'/{ns}/{node}' if ns else node
        checked = node_values({key: merged}, node, namespace)
        if node in P.NODE_SPECS:
            values[node] = checked
    return Scenario(paths[0], values).validate()


def format_value(value):
    """
    Return the YAML text of a parameter value that rcl reads back with the same type.

    >>> [format_value(v) for v in (65.0, 1e-4, 3, True, 'lockstep', [1.0, 2.0], '')]
    ['65.0', '0.0001', '3', 'true', "'lockstep'", '[1.0, 2.0]', "''"]
    """
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return ('.nan' if math.isnan(value) else '.inf' if value > 0 else '-.inf')
        return repr(float(value))
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    if isinstance(value, (list, tuple)):
        return '[' + ', '.join(format_value(v) for v in value) + ']'
    raise TypeError(f'not a parameter value: {value!r}')


def _nested(values):
    tree = {}
    for name, value in values.items():
        node = tree
        *path, leaf = name.split('.')
        for part in path:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


def _lines(tree, indent):
    out = []
    for key, value in tree.items():
        if isinstance(value, dict):
            out.append(f'{" " * indent}{key}:')
            out += _lines(value, indent + 2)
        else:
            out.append(f'{" " * indent}{key}: {format_value(value)}')
    return out


def sections_text(sections, header=()):
    """
    Return a ROS parameter file of ``{section: {parameter: value}}`` (dotted names nested).

    The one writer of the package's parameter files: ``header`` lines become comments
    first; every value is written as rcl reads it back with its type (:func:`format_value`:
    doubles as doubles).

    >>> print(sections_text({'/**': {'nominal.mass': 65.0}}, ['made here']))
    # made here
    /**:
      ros__parameters:
        nominal:
          mass: 65.0
    <BLANKLINE>
    """
    lines = [f'# {line}'.rstrip() for line in header]
    for key, values in sections.items():
        lines += [f'{key}:', '  ros__parameters:']
        lines += _lines(_nested(values), 4)
        lines.append('')
    return '\n'.join(lines)


def scenario_text(scenario, header=(), namespace=''):
    """
    Return a parameter file with every node's values of ``scenario`` (nested keys).

    ``header``: comment lines to put first; ``namespace`` prefixes each section
    (``/robot_0/plant_simulator``).
    """
    ns = namespace.strip('/')
    return sections_text({(f'/{ns}/{node}' if ns else node): values
                          for node, values in scenario.values.items()}, header)
