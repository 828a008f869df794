# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
r"""
What rosbag2 (Jazzy) stores about a topic in an MCAP: schema text, QoS YAML, type hash.

The schema of a type ``pkg/msg/Type`` is, in the ``ros2msg`` encoding, the type's ``.msg``
text followed, for each dependency (depth first, each once, in the sorted order of the names
as they are written in the ``.msg`` text), by ``"\n" + "=" * 80 + "\nMSG: pkg/Type\n"`` and
that dependency's text. This is what ``rosbag2_cpp``'s ``LocalMessageDefinitionSource``
writes, including its fallback to the ``ros2idl`` encoding when a ``.msg`` file is missing.

The ``.msg`` files are looked up in ``<prefix>/share/<pkg>/msg/`` for each prefix of
``AMENT_PREFIX_PATH``, then in ``sys.prefix/share`` (a bare venv with the PyPI wheels).
"""

import functools
import importlib
import json
import os
import re
import sys
from typing import NamedTuple

from ..core.stamps import split_ns

SEPARATOR = '=' * 80

# What rosbag2 counts as a primitive: any other first word of a line is a dependency.
PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string'))

# The field type of a .msg line ('foo_msgs/Bar' in 'foo_msgs/Bar[<=3] bar'); comments,
# bounded strings ('string<=8 s') and blank lines do not match.
_MSG_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_IDL_INCLUDE = re.compile(r'(?:^|\n)#include\s+(?:"|<)([a-zA-Z0-9_/]+)\.idl(?:"|>)')
_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_TYPE_NAME = re.compile(rf'^({_NAME})/(?:({_NAME})/)?({_NAME})$')
_MAX_DEPTH = 50

# rmw's policy names (rmw_qos_*_policy_to_str), indexed by the enum value.
HISTORY_NAMES = {0: 'system_default', 1: 'keep_last', 2: 'keep_all', 3: 'unknown'}
RELIABILITY_NAMES = {0: 'system_default', 1: 'reliable', 2: 'best_effort', 3: 'unknown',
                     4: 'best_available'}
DURABILITY_NAMES = {0: 'system_default', 1: 'transient_local', 2: 'volatile', 3: 'unknown',
                    4: 'best_available'}
LIVELINESS_NAMES = {0: 'system_default', 1: 'automatic', 3: 'manual_by_topic', 4: 'unknown',
                    5: 'best_available'}
RMW_DURATION_INFINITE_NS = 2**63 - 1


class SchemaError(LookupError):
    """A type whose definition cannot be found or understood; ``str()`` is one line."""


class MessageDefinition(NamedTuple):
    """A complete message definition: ``encoding`` (``ros2msg`` or ``ros2idl``) and text."""

    encoding: str
    text: str


def split_type_name(type_name):
    """
    Return ``(package, namespace, name)`` of ``pkg/Type`` or ``pkg/msg/Type``.

    >>> split_type_name('std_msgs/Header')
    ('std_msgs', 'msg', 'Header')
    """
    m = _TYPE_NAME.match(type_name or '')
    if m is None:
        raise SchemaError(f'type name not understood: {type_name!r} (expected pkg/msg/Type)')
    return m.group(1), m.group(2) or 'msg', m.group(3)


def normalize_type_name(type_name):
    """Return ``pkg/msg/Type`` for ``pkg/Type`` or ``pkg/msg/Type``."""
    return '/'.join(split_type_name(type_name))


def share_directories():
    """Return the ``share`` directories searched for interface files, in priority order."""
    dirs = []
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            dirs.append(os.path.join(prefix, 'share'))
    dirs.append(os.path.join(sys.prefix, 'share'))
    seen = set()
    return [d for d in dirs if not (d in seen or seen.add(d))]


def find_interface_file(type_name, extension='.msg'):
    """Return the path of ``pkg/<ns>/Type<extension>``, or ``None`` when it is not installed."""
    package, namespace, name = split_type_name(type_name)
    for share in share_directories():
        path = os.path.join(share, package, namespace, name + extension)
        if os.path.isfile(path):
            return path
    return None


def msg_dependencies(text, package):
    """
    Return the sorted set of types a ``.msg`` text uses, qualified with ``package``.

    Names are kept as written (``geometry_msgs/Twist``); a bare ``Twist`` becomes
    ``<package>/Twist``; primitives are left out.
    """
    deps = set()
    for m in _MSG_FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in PRIMITIVE_TYPES:
            continue
        deps.add(t if '/' in t else f'{package}/{t}')
    return sorted(deps)


def idl_dependencies(text):
    """Return the sorted set of types an ``.idl`` text includes (``pkg/msg/Type``)."""
    return sorted(set(_IDL_INCLUDE.findall(text)))


class _NotFound(SchemaError):
    pass


@functools.lru_cache(maxsize=None)
def _load(type_name, extension):
    path = find_interface_file(type_name, extension)
    if path is None:
        raise _NotFound(f'no {extension} definition of {type_name} installed '
                        f'(searched {os.pathsep.join(share_directories())})')
    with open(path, encoding='utf-8', newline='') as f:
        return f.read()


def _full_text(root, extension, tag):
    seen = set()

    def append(type_name, depth):
        if depth <= 0:
            raise SchemaError(f'dependencies of {root} nest too deep')
        text = _load(type_name, extension)
        package = split_type_name(type_name)[0]
        deps = (msg_dependencies(text, package) if extension == '.msg'
                else idl_dependencies(text))
        parts = [text]
        for dep in deps:
            if dep in seen:
                continue
            seen.add(dep)
            parts.append(f'\n{SEPARATOR}\n{tag}: {dep}\n')
            parts.append(append(dep, depth - 1))
        return ''.join(parts)

    return append(root, _MAX_DEPTH)


@functools.lru_cache(maxsize=None)
def message_definition(type_name):
    """
    Return the :class:`MessageDefinition` rosbag2 stores for ``type_name``.

    ``ros2msg`` from the ``.msg`` files; if one of them is missing, ``ros2idl`` from the
    ``.idl`` files (the root preceded by its own ``IDL:`` delimiter), as rosbag2 does.
    Raises :class:`SchemaError` when neither is installed.
    """
    split_type_name(type_name)
    try:
        return MessageDefinition('ros2msg', _full_text(type_name, '.msg', 'MSG'))
    except _NotFound as msg_error:
        try:
            text = _full_text(type_name, '.idl', 'IDL')
        except _NotFound:
            raise SchemaError(str(msg_error)) from None
        return MessageDefinition('ros2idl', f'{SEPARATOR}\nIDL: {type_name}\n{text}')


def schema_text(type_name):
    """Return the complete ``ros2msg``/``ros2idl`` definition text of ``type_name``."""
    return message_definition(type_name).text


@functools.lru_cache(maxsize=None)
def type_hash(type_name):
    """
    Return the ``RIHS01_...`` type description hash installed for ``type_name``, or ``''``.

    It is read from the ``.json`` type description next to the ``.msg`` file; rclpy gives
    the same string for a live publisher (``str(TopicEndpointInfo.topic_type_hash)``).
    """
    try:
        name = normalize_type_name(type_name)
        path = find_interface_file(name, '.json')
    except SchemaError:
        return ''
    if path is None:
        return ''
    try:
        with open(path, encoding='utf-8') as f:
            hashes = json.load(f).get('type_hashes', [])
    except (OSError, ValueError, AttributeError):
        return ''
    for entry in hashes:
        if isinstance(entry, dict) and entry.get('type_name') == name:
            return str(entry.get('hash_string', ''))
    return ''


def type_name_of(message):
    """Return ``pkg/msg/Type`` of an rclpy message class or instance."""
    cls = message if isinstance(message, type) else type(message)
    parts = cls.__module__.split('.')
    if len(parts) < 2:
        raise SchemaError(f'{cls!r} is not a generated ROS message class')
    return f'{parts[0]}/{parts[1]}/{cls.__name__}'


@functools.lru_cache(maxsize=None)
def message_class(type_name):
    """
    Return the rclpy class of ``pkg/msg/Type`` (or ``pkg/Type``), or ``None``.

    ``None`` means the type is not installed here (no Python package or no such class).
    """
    try:
        package, namespace, name = split_type_name(type_name)
    except SchemaError:
        return None
    try:
        module = importlib.import_module(f'{package}.{namespace}')
    except ImportError:
        return None
    cls = getattr(module, name, None)
    if not isinstance(cls, type) or not hasattr(cls, '_TYPE_SUPPORT'):
        return None
    return cls


def _duration_ns(value):
    if hasattr(value, 'nanoseconds'):
        return int(value.nanoseconds)
    return int(value)


def _time_yaml(ns, indent):
    ns = max(0, min(int(ns), RMW_DURATION_INFINITE_NS))
    sec, nsec = split_ns(ns)
    pad = ' ' * indent
    return f'\n{pad}sec: {sec}\n{pad}nsec: {nsec}'


def qos_profile_fields(profile):
    """
    Return the policies of an rclpy ``QoSProfile`` as rosbag2 (metadata v9) names them.

    Durations become integer nanoseconds; enums become rmw's lower-case names.
    """
    return {
        'history': HISTORY_NAMES.get(int(profile.history), 'unknown'),
        'depth': int(profile.depth),
        'reliability': RELIABILITY_NAMES.get(int(profile.reliability), 'unknown'),
        'durability': DURABILITY_NAMES.get(int(profile.durability), 'unknown'),
        'deadline': _duration_ns(profile.deadline),
        'lifespan': _duration_ns(profile.lifespan),
        'liveliness': LIVELINESS_NAMES.get(int(profile.liveliness), 'unknown'),
        'liveliness_lease_duration': _duration_ns(profile.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def qos_profiles_to_yaml(profiles):
    """
    Return the ``offered_qos_profiles`` YAML of rclpy QoS profiles, as Jazzy writes it.

    The layout is yaml-cpp's (``YAML::Dump`` of a sequence of maps); no profiles is ``[]``.
    """
    items = []
    for profile in profiles:
        f = qos_profile_fields(profile)
        items.append(
            f"- history: {f['history']}\n"
            f"  depth: {f['depth']}\n"
            f"  reliability: {f['reliability']}\n"
            f"  durability: {f['durability']}\n"
            f"  deadline:{_time_yaml(f['deadline'], 4)}\n"
            f"  lifespan:{_time_yaml(f['lifespan'], 4)}\n"
            f"  liveliness: {f['liveliness']}\n"
            f"  liveliness_lease_duration:{_time_yaml(f['liveliness_lease_duration'], 4)}\n"
            '  avoid_ros_namespace_conventions: '
            f"{'true' if f['avoid_ros_namespace_conventions'] else 'false'}")
    return '\n'.join(items) if items else '[]'
