# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Markdown parameter tables of the nodes, from the same specs the nodes declare.

``python -m mobile_robot_control.nodes.doc`` prints them; the README holds a copy that
``test/test_readme.py`` checks against the parameters the running nodes declare.
"""

from ..core.spec import ALL_SPECS


def _fmt(value):
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return f'`{value!r}`' if value == '' else f'`{value}`'
    if isinstance(value, list):
        return '`[' + ', '.join(_fmt(v).strip('`') for v in value) + ']`'
    return f'`{value}`'


def _range(spec):
    if spec.choices:
        return ', '.join(spec.choices)
    if spec.lo is not None and spec.hi is not None:
        return f'[{spec.lo:g}, {spec.hi:g}]'
    return ''


def parameter_table(node):
    """Return the markdown table of one node's parameters."""
    lines = [f'#### `{node}`', '', '| parameter | default | range | description |',
             '|---|---|---|---|']
    for s in ALL_SPECS[node]:
        desc = s.full_description.replace('|', '\\|')
        lines.append(f'| `{s.name}` | {_fmt(s.default)} | {_range(s)} | {desc} |')
    return '\n'.join(lines)


def all_tables():
    """Return the tables of every node: the loop's four, the recorder and the player."""
    return '\n\n'.join(parameter_table(n) for n in ALL_SPECS)


if __name__ == '__main__':
    print(all_tables())
