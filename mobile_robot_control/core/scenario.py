# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Scenarios: ROS parameter files (``node_name: ros__parameters: ...``) as validated settings.

The same file is given to the nodes with ``--ros-args --params-file`` and to the offline
simulator, and it is read here as rcl reads it (``rcl_yaml_param_parser``, observed on Jazzy;
``test/test_yaml_rules.py`` runs every rule through rclpy and through this module):

* A scalar's type comes from its text, not from YAML 1.1: quoted or ``!!str`` is a string;
  otherwise ``y Y yes Yes YES true True TRUE on On ON`` (and the ``n no false off`` family)
  is a bool, what C ``strtol(s, 0)`` reads whole is an integer (``65``, ``-3``, ``0x10``,
  ``010`` = 8), what ``strtod`` reads whole without a range error is a double (``1e-4``,
  ``.5``, ``5.``, ``.inf``, ``nan``, ``0x1p3``; ``08`` is 8.0; ``1e400`` and subnormals are
  strings), anything else a string (``~``, ``null``, ``1_000``). An empty value is refused.
* A list's elements must have one type (``[1, 2.0]`` is refused); ``[]`` is "not set", and
  a node then keeps its default. Refused here although rcl takes them in some places, as
  it garbles them: lists of lists or of mappings, an empty mapping ``{}`` as a value, a
  parameter given twice in one section with two types. Aliases (``*name``) are refused.
* Nested keys become dotted names (``friction: {viscous: [...]}`` is ``friction.viscous``);
  nested section keys are namespaces (``robot_1: {plant_simulator: {ros__parameters: ...}}``
  is ``robot_1/plant_simulator``); every document of the file counts.
* A section applies to a node whose fully qualified name it matches (a leading ``/`` is
  implied, ``*`` is one name token, ``**`` any number of them); sections apply in the order
  in which their keys first appear, a later one overriding an earlier one, whether wildcard
  or not. A key repeated (in one document or several) adds to its first section.
* A node refuses a value of another type than the parameter's default has (no conversion:
  ``65`` for a double is an integer and refused, with rclpy's message).

On top of rcl, a section key that names no node of the package, or a parameter that its
node does not declare, is an error (rcl ignores them; the run would use the defaults).
"""

from dataclasses import dataclass
import difflib
import math
import os
import re

import yaml

from . import params as P
from . import spec as S
from .errors import ParameterError
from .reference import load_waypoints


class ScenarioError(ValueError):
    """A scenario file that cannot be read or is not a ROS parameter file (one line)."""


# --- rcl's typing of scalars -----------------------------------------------------------------

_TRUE = frozenset('Y y yes Yes YES true True TRUE on On ON'.split())
_FALSE = frozenset('N n no No NO false False FALSE off Off OFF'.split())
# the YAML spellings rcl takes for infinity and NaN before asking strtod
_SPECIAL = {**{s: math.inf for s in ('.inf', '.Inf', '.INF', '+.inf', '+.Inf', '+.INF')},
            **{s: -math.inf for s in ('-.inf', '-.Inf', '-.INF')},
            **{s: math.nan for s in ('.nan', '.NaN', '.NAN')}}
_WS = '[ \t\n\v\f\r]*'  # C isspace: strtol and strtod skip it in front
_STRTOL = re.compile(_WS + r'([+-]?)(?:0[xX]([0-9a-fA-F]+)|(0[0-7]*)|([1-9][0-9]*))\Z')
_STRTOD_DEC = re.compile(_WS + r'([+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\Z')
_STRTOD_HEX = re.compile(_WS + r'([+-]?0[xX](?:[0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)'
                         r'(?:[pP][+-]?[0-9]+)?)\Z')
_STRTOD_WORD = re.compile(_WS + r'([+-]?)(inf|infinity|nan(?:\([0-9A-Za-z_]*\))?)\Z',
                          re.IGNORECASE)
_STR_TAG = 'tag:yaml.org,2002:str'
_DBL_MIN = 2.2250738585072014e-308  # the smallest normal double
_QUOTED = ("'", '"')


def _strtol(text):
    """Return the int C ``strtol(text, &end, 0)`` reads from all of ``text``, or None."""
    m = _STRTOL.match(text)
    if m is None:
        return None
    sign, hex_digits, octal, decimal = m.groups()
    if hex_digits is not None:
        value = int(hex_digits, 16)
    elif octal is not None:
        value = int(octal, 8)
    else:
        value = int(decimal)
    value = -value if sign == '-' else value
    return value if -2 ** 63 <= value < 2 ** 63 else None  # ERANGE: not an integer


def _strtod(text):
    """Return the float C ``strtod`` reads from all of ``text`` with errno 0, or None."""
    m = _STRTOD_WORD.match(text)
    if m is not None:
        value = math.nan if m.group(2).lower().startswith('nan') else math.inf
        return -value if m.group(1) == '-' else value
    m = _STRTOD_DEC.match(text)
    try:
        if m is not None:
            value = float(m.group(1))
            mantissa = m.group(1).lower().lstrip('+-').split('e')[0]
        else:
            m = _STRTOD_HEX.match(text)
            if m is None:
                return None
            value = float.fromhex(m.group(1))
            mantissa = m.group(1).lower().lstrip('+-')[2:].split('p')[0]
    except OverflowError:
        return None
    if math.isinf(value):
        return None  # overflow: ERANGE
    if (value == 0.0 and mantissa.strip('0.')) or 0.0 < abs(value) < _DBL_MIN:
        return None  # underflow, to zero or to a subnormal: ERANGE
    return value


def rcl_scalar(text, quoted=False):
    """
    Return the value rcl gives the YAML scalar ``text`` (bool, int, float or str).

    ``quoted``: the scalar was quoted or tagged ``!!str`` (then it is a string whatever it
    says). An empty unquoted scalar has no value for rcl: the callers refuse it.
    """
    if quoted:
        return text
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    value = _strtol(text)
    if value is not None:
        return value
    if text in _SPECIAL:
        return _SPECIAL[text]
    value = _strtod(text)
    return text if value is None else value


def ros_type(value):
    """
    Return the ROS parameter type name of a value read from a file (``'DOUBLE_ARRAY'``).

    None is ``'NOT_SET'`` (``[]`` or ``{}`` in a file); a list has one element type.
    """
    if value is None:
        return 'NOT_SET'
    if isinstance(value, list):
        return ros_type(value[0]) + '_ARRAY'
    if isinstance(value, bool):
        return 'BOOL'
    if isinstance(value, int):
        return 'INTEGER'
    if isinstance(value, float):
        return 'DOUBLE'
    return 'STRING'


def declared_type(default):
    """Return the ROS type a node declares for a parameter with this default."""
    if isinstance(default, (list, tuple)):
        # an empty list has no ROS type: the nodes declare such a list of names by type
        return declared_type(default[0]) + '_ARRAY' if default else 'STRING_ARRAY'
    return ros_type(default)


# --- the file's structure, as rcl walks it -----------------------------------------------------

class _Refused(Exception):
    """What rcl refuses (or garbles) in a file: a line and a reason, made a ScenarioError."""

    def __init__(self, node, reason):
        super().__init__(reason)
        self.line = node.start_mark.line + 1 if node is not None else None
        self.reason = reason


class _Composer(yaml.SafeLoader):
    """YAML nodes with their scalars' text kept: rcl, not YAML 1.1, types them."""

    def resolve(self, kind, value, implicit):
        return None  # no implicit tag: an explicit one (``!!str``) stays

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            raise _Refused(self.peek_event(), 'aliases (*name) are not supported by ROS')
        return super().compose_node(parent, index)


_NAME_TOKEN = re.compile(r'[A-Za-z0-9_]*\Z')


def _name_problem(key):
    """Return why rcl refuses the section key ``key`` as a node name, or None."""
    *namespace, node = (key[1:] if key.startswith('/') else key).split('/')
    for token in namespace:
        if not token:
            return 'it contains a repeated forward slash'
        if token not in ('*', '**'):
            if not _NAME_TOKEN.match(token):
                return "namespace must not contain characters other than alphanumerics, '_', " \
                       "or '/' (a wildcard is a whole * or ** token)"
            if token[0].isdigit():
                return 'namespace must not have a token that starts with a number'
    if not node:
        return 'node name must not be empty'
    if node not in ('*', '**'):
        if not _NAME_TOKEN.match(node):
            return "node name must not contain characters other than alphanumerics or '_' " \
                   '(a wildcard is a whole * or ** token)'
        if node[0].isdigit():
            return 'node name must not start with a number'
    return None


def _key(node):
    if not isinstance(node, yaml.ScalarNode):
        raise _Refused(node, 'a key must be a name, not a list or a mapping')
    if node.value == '':
        raise _Refused(node, 'empty key')
    return node.value


def _scalar(node, name):
    if isinstance(node, yaml.ScalarNode):
        quoted = node.style in _QUOTED
        if node.value == '' and not quoted:
            raise _Refused(node, f"parameter '{name}' has no value")
        return rcl_scalar(node.value, quoted or node.tag == _STR_TAG)
    raise _Refused(node, f"parameter '{name}': a list of lists or of mappings is not a "
                         'parameter value')


def _sequence(node, name):
    values = [_scalar(item, name) for item in node.value]
    if not values:
        return None
    types = [ros_type(v) for v in values]
    for item, t in zip(node.value, types):
        if t != types[0]:
            hint = ' (write 1.0, not 1, in a list of doubles)' \
                if {t, types[0]} == {'INTEGER', 'DOUBLE'} else ''
            raise _Refused(item, f"list '{name}' mixes {types[0].lower()} and {t.lower()} "
                                 f'elements: ROS takes only lists of one type{hint}')
    return values


def _put(params, name, value, node):
    if name in params and params[name] is not None and value is not None \
            and ros_type(params[name]) != ros_type(value):
        raise _Refused(node, f"parameter '{name}' is given twice in one section, as "
                             f'{ros_type(params[name]).lower()} and as '
                             f'{ros_type(value).lower()} (ROS would keep one of them)')
    params[name] = value  # a repeated name takes the new value


def _parameters(node, prefix, params):
    for key_node, value in node.value:
        name = prefix + _key(key_node)
        if isinstance(value, yaml.MappingNode):
            if not value.value:
                # rcl takes it for "not set" at the end of a section, and refuses what follows
                raise _Refused(value, f"parameter '{name}' is an empty mapping {{}}: rcl "
                                      'misreads it (write [] for a value that is not set)')
            _parameters(value, name + '.', params)
        elif isinstance(value, yaml.SequenceNode):
            _put(params, name, _sequence(value, name), value)
        else:
            _put(params, name, _scalar(value, name), value)


def _sections(node, prefix, out):
    """Add the ``ros__parameters`` below the mapping ``node`` (named ``prefix``) to ``out``."""
    found = found_here = False
    for key_node, value in node.value:
        key = _key(key_node)
        if key == 'ros__parameters':
            if not prefix:
                raise _Refused(key_node, 'ros__parameters before any node name')
            if not isinstance(value, yaml.MappingNode):
                raise _Refused(value, f'section {prefix!r} has no ros__parameters mapping')
            if found_here:
                raise _Refused(key_node, f'section {prefix!r} has ros__parameters twice')
            found_here = True
            problem = _name_problem(prefix)
            if problem:
                raise _Refused(key_node, f'section {prefix!r}: {problem}')
            _parameters(value, '', out.setdefault(prefix, {}))
            found = True
            continue
        if not isinstance(value, yaml.MappingNode):
            outside = f' ({key!r} is outside it)' if prefix else ''
            raise _Refused(value, f'section {prefix or key!r} has no ros__parameters '
                                  f'mapping{outside}')
        name = f'{prefix}/{key}' if prefix else key
        if not _sections(value, name, out):
            raise _Refused(value, f'section {name!r} has no ros__parameters mapping')
        found = True
    return found


def read_param_file(path):
    """
    Return ``{section_key: {param: value}}`` of a ROS parameter file, as rcl reads it.

    Sections come in the order in which their keys first appear, parameter names are
    flattened (``friction.viscous``) and values typed by rcl's rules (module docstring);
    ``None`` is a value that is not set (``[]``). Raise :class:`ScenarioError` for a file
    that ROS refuses (or would read in a way that depends on rcl's internals).
    """
    try:
        with open(path, encoding='utf-8') as f:
            text = f.read()
    except OSError as e:
        raise ScenarioError(f'cannot read scenario {path}: {e.strerror or e}') from None
    except UnicodeDecodeError:
        raise ScenarioError(f'{path} is not valid YAML (not UTF-8 text)') from None
    return read_param_text(text, path)


def read_param_text(text, where):
    """:func:`read_param_file` of a parameter file's ``text``; ``where`` names it in errors."""
    out = {}
    loader = None
    try:
        loader = _Composer(text)
        documents = 0
        while loader.check_node():
            doc = loader.get_node()
            documents += 1
            if not isinstance(doc, yaml.MappingNode):
                raise ScenarioError(
                    f'{where}: expected "node_name: ros__parameters: ..." sections')
            _sections(doc, '', out)
    except yaml.YAMLError as e:
        mark = getattr(e, 'problem_mark', None)
        line = f' (line {mark.line + 1})' if mark else ''
        raise ScenarioError(f'{where} is not valid YAML{line}') from None
    except _Refused as e:
        line = f', line {e.line}' if e.line else ''
        raise ScenarioError(f'{where}{line}: {e.reason}') from None
    finally:
        if loader is not None:
            loader.dispose()
    if not documents:
        raise ScenarioError(f'{where}: expected "node_name: ros__parameters: ..." sections')
    return out


def parse_value(text, name='value'):
    """
    Return the value ROS gives ``-p name:=text`` (the same typing as in a file).

    ``'1e-4'`` is 0.0001, ``'65'`` is 65 (an integer), ``'[1.0, 2.0]'`` a list, ``'[]'``
    None (not set). Raise :class:`ScenarioError` for what rcl refuses (a mapping, a list
    of mixed types, an empty text).
    """
    loader = _Composer(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise _Refused(None, f"parameter '{name}' has no value")
        if isinstance(node, yaml.SequenceNode):
            return _sequence(node, name)
        if isinstance(node, yaml.MappingNode):
            raise _Refused(node, f"parameter '{name}': a mapping is not a parameter value")
        return _scalar(node, name)
    except yaml.YAMLError:
        raise ScenarioError(f"parameter '{name}': {text!r} is not valid YAML") from None
    except _Refused as e:
        raise ScenarioError(e.reason) from None
    finally:
        loader.dispose()


# --- which sections apply to a node ----------------------------------------------------------

def _match(pattern, tokens):
    if not pattern:
        return not tokens
    head, rest = pattern[0], pattern[1:]
    if head == '**':
        return any(_match(rest, tokens[i:]) for i in range(len(tokens) + 1))
    return bool(tokens) and head in ('*', tokens[0]) and _match(rest, tokens[1:])


def section_matches(key, node, namespace=''):
    """Return whether the section ``key`` applies to ``node`` in ``namespace`` (as rcl)."""
    pattern = (key[1:] if key.startswith('/') else key).split('/')
    return _match(pattern, [t for t in namespace.split('/') if t] + [node])


def _is_wildcard(key):
    return key.rsplit('/', 1)[-1] in ('*', '**')


def parameter_overrides(sections, node, namespace=''):
    """Return ``{param: value}`` that rclpy gives ``node`` in ``namespace`` from ``sections``."""
    out = {}
    for key, values in sections.items():
        if section_matches(key, node, namespace):
            out.update(values)
    return out


# --- the package's nodes and parameters --------------------------------------------------------

# what rclpy declares in every node itself (name: default)
ROS_OWN = {'use_sim_time': False, 'start_type_description_service': True}


def node_tables():
    """Return ``{node: [ParamSpec, ...]}`` of every executable with a parameter table."""
    return {**getattr(S, 'ALL_SPECS', {}), **S.NODE_SPECS}


def _did_you_mean(word, names):
    close = difflib.get_close_matches(word, names, n=1)
    return f' (did you mean {close[0]}?)' if close else ''


def check_sections(sections, path=''):
    """
    Refuse a section that names no node of the package and a parameter its node lacks.

    A wildcard section (``/**``, ``/robot_0/*``) may carry any node's parameters, but not a
    name that no node declares. Raise :class:`ScenarioError` for an unknown node,
    :class:`ParameterError` for an unknown parameter.
    """
    tables = node_tables()
    nodes = sorted(tables)
    names = {node: [s.name for s in specs] for node, specs in tables.items()}
    every = sorted(set(ROS_OWN).union(*names.values()))
    where = f'{path}: ' if path else ''
    for key, values in sections.items():
        node = key.rsplit('/', 1)[-1]
        if _is_wildcard(key):
            for name in values:
                if name not in every and S.renamed(name) is not None:
                    raise S.renamed(name)
                if name not in every:
                    raise ParameterError(name, f'not a parameter of any node (section {key!r})'
                                               f'{_did_you_mean(name, every)}')
            continue
        if node not in tables:
            raise ScenarioError(f'{where}section {key!r}: no node is called {node!r}'
                                f'{_did_you_mean(node, nodes)}; the nodes are '
                                f"{', '.join(nodes)} (or /** for every node)")
        for name in values:
            if name not in names[node] and name not in ROS_OWN:
                raise S.renamed(name, node) or ParameterError(
                    name, f'unknown parameter of {node}{_did_you_mean(name, names[node])}; its '
                          f"parameters are {', '.join(names[node])}")


def _hint(value, got, want):
    if got == 'INTEGER' and want == 'DOUBLE':
        return f'write {float(value)!r}: ROS does not turn an integer into a double'
    if got == 'INTEGER_ARRAY' and want == 'DOUBLE_ARRAY':
        doubles = ', '.join(repr(float(x)) for x in value)
        return f'write [{doubles}]: ROS does not turn integers into doubles'
    if got == 'DOUBLE' and want == 'INTEGER' and math.isfinite(value) and value == int(value):
        return f'write {int(value)}'
    if want.endswith('_ARRAY') and got == want[:-len('_ARRAY')]:
        return f'write a list: [{value}, ...]'
    if want == 'BOOL':
        return 'write true or false'
    if want == 'STRING':
        return 'quote it to make it a string'
    if want == 'DOUBLE':
        return 'write a number such as 1.0 or 1e-4'
    if want == 'INTEGER':
        return 'write an integer'
    return f"write a list of {want[:-len('_ARRAY')].lower()} values"


def check_type(name, value, default):
    """
    Refuse ``value`` unless it has the ROS type a node declares for ``default``.

    The message is the one a node gives at start-up (rclpy's), and how to write the value.
    A value that is not set (None) passes: the node keeps its default.
    """
    got, want = ros_type(value), declared_type(default)
    if got == want or value is None:
        return value
    raise ParameterError(name, f"Trying to set parameter '{name}' to '{value}' of type "
                               f"'{got}', expecting type '{want}': {name}; "
                               f'{_hint(value, got, want)}')


def node_values(sections, node, namespace=''):
    """
    Return ``node``'s checked parameter values in ``namespace``: the file's over the defaults.

    The sections that match the node apply in order (:func:`parameter_overrides`); a name
    not declared by the node is skipped (:func:`check_sections` refuses it where it is one
    in the node's own section); a value that is not set keeps the default.
    """
    specs = {s.name: s for s in node_tables()[node]}
    merged = {}
    for name, value in parameter_overrides(sections, node, namespace).items():
        if name in ROS_OWN:
            check_type(name, value, ROS_OWN[name])
        elif name in specs and value is not None:
            merged[name] = check_type(name, value, specs[name].default)
    if node in S.NODE_SPECS:
        return P.check_values(node, merged)
    out = {n: list(s.default) if isinstance(s.default, list) else s.default
           for n, s in specs.items()}
    out.update({n: specs[n].check(v) for n, v in merged.items()})
    return out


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
        """Return the :class:`PlantConfig` (a relative ``model_file``: the file's folder's)."""
        p = self.values['plant_simulator']
        path = p['model_file']
        if path and not os.path.isabs(path) and self.path:
            p = dict(p, model_file=os.path.join(os.path.dirname(self.path), path))
        return P.plant_config(p)

    def validate(self):
        """Build every configuration once, so that a bad value fails now, naming itself."""
        self.reference()
        self.commander()
        self.controller()
        self.plant()
        return self

    def without_envelope(self):
        """
        Return the paper's loop: eq. 9 saturated at V_max = 10 m/s, W_max = 5 rad/s, no envelope.

        The command envelope (:mod:`.envelope`) is not in the paper; with it off the
        controller follows ``v_c`` and the commander's ``vdot_c`` as eqs. 17-20 print them.
        For studies of the paper's own loop and of the safeguards it needs.
        """
        inf = math.inf
        paper = {'linear.x.max_velocity': 10.0, 'angular.z.max_velocity': 5.0}
        off = {f'{axis}.{name}': inf for axis in ('linear.x', 'angular.z')
               for name in ('max_velocity', 'max_acceleration', 'max_deceleration',
                            'max_jerk')}
        off.update({'linear.x.min_velocity': -inf, 'angular.z.min_velocity': -inf,
                    'max_lateral_acceleration': inf})
        return self.with_values('kinematic_commander', **paper).with_values(
            'dynamic_controller', **off)

    def with_values(self, node, **changes):
        """Return a copy with some of ``node``'s parameter values changed (checked)."""
        vals = {k: dict(v) for k, v in self.values.items()}
        merged = dict(vals[node])
        merged.update(changes)
        vals[node] = P.check_values(node, merged)
        return Scenario(self.path, vals).validate()


def load_scenario(path, namespace=''):
    """
    Read and validate a scenario file; raise ``ScenarioError`` or ``ParameterError``.

    Every section is checked (:func:`check_sections`), also those of other namespaces; the
    values are those of the nodes in ``namespace``.
    """
    sections = read_param_file(path)
    check_sections(sections, path)
    values = {node: node_values(sections, node, namespace) for node in P.NODE_SPECS}
    for node in node_tables():
        if node not in values:
            node_values(sections, node, namespace)  # the recorder's, the player's: checked
    return Scenario(path, values).validate()


def default_scenario():
    """Return the package defaults (the paper's gains and reference) with no file."""
    return Scenario('', {node: P.defaults(node) for node in P.NODE_SPECS}).validate()
