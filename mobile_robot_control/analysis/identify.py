# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``identify``: the reduced model of paper eq. 12 estimated from a recorded run (MCAP).

Usage::

    identify RUN.mcap [--out identified.yaml] [--namespace NS] [--coulomb-speed S]
             [--source auto|odom|joint_states] [--scenario FILE [--merged FILE]] ...

The bag is read with the package's reader, as the report reads it: messages aligned by
header stamp, a repeated stamp (re-sent by a lockstep plant) counted once. The input and the
twist come from

* ``odom`` (``nav_msgs/Odometry``: twist ``(v, w)`` in ``base_link``) with ``cmd_wrench``
  (``geometry_msgs/WrenchStamped``: ``F = force.x``, ``N = torque.z``), a command held from
  its stamp until the next one; or
* ``joint_states`` (``sensor_msgs/JointState`` of the right and left wheel): the twist from
  the wheel speeds, ``(F, N) = Bbar tau`` from the wheel efforts, each effort being what
  acted over the period that ends at its stamp (the plant simulator's; a ros2_control
  robot's ``joint_state_broadcaster`` reports the effort it measured). Wheel radius and
  half axle from ``--scenario`` (its ``dynamic_controller`` nominal values), else the
  package defaults.

``--source auto`` takes ``odom`` and ``cmd_wrench`` when the bag has both, else
``joint_states``. The estimates go to stdout as a table (estimate, interval, unit, the
excitation seen, flags) with the condition number; a parameter that the run does not
identify gets a warning line on stderr and is left out of ``--out``, a ROS parameter file
``dynamic_controller: ros__parameters: nominal: ...`` for the controller. A bag that
cannot be read or lacks the topics is one line on stderr and exit code 2.
"""

import argparse
import math
import os
import sys

import numpy as np

from .files import UsageError, write_text
from ..bag.cdr import joint_state_from_cdr, odometry_from_cdr, vectors_from_cdr
from ..bag.reader import BagError, channels, read_parsed
from ..core import identify as ID
from ..core.dynamic import NominalParams
from ..core.errors import ParameterError
from ..core.model import generalized_force
from ..core.param_file import scenario_text
from ..core.scenario import load_scenario, ScenarioError

EXIT_NOT_IDENTIFIED = 1
EXIT_USAGE = 2
SOURCES = ('auto', 'odom', 'joint_states')
ODOMETRY = 'nav_msgs/msg/Odometry'
WRENCH = 'geometry_msgs/msg/WrenchStamped'
JOINT_STATE = 'sensor_msgs/msg/JointState'


def _topic(namespace, name):
    ns = namespace.strip('/')
    return f'/{ns}/{name}' if ns else f'/{name}'


def _by_stamp(items):
    """
    Return ``{stamp_ns: values}`` of ``[(header_ns, log_ns, values), ...]``, first one kept.

    Header stamps (a lockstep run's start at 0 is a stamp like any other); a topic whose
    stamps are all zero (a driver that leaves them unset) goes by its receive times.
    """
    unstamped = all(h == 0 for h, _, _ in items)
    out = {}
    for header_ns, log_ns, values in items:
        out.setdefault(log_ns if unstamped else header_ns, values)
    return out, unstamped


def _wheel_order(names):
    """Return the indices of the right and the left wheel in a JointState's names."""
    lower = [n.lower() for n in names]
    right = [i for i, n in enumerate(lower) if 'right' in n]
    left = [i for i, n in enumerate(lower) if 'left' in n]
    if len(right) == 1 and len(left) == 1:
        return right[0], left[0]
    if len(names) == 2:
        return 0, 1
    raise UsageError(f'joint_states: cannot tell the right and the left wheel in {names}')


def read_run(path, namespace='', source='auto', wheel_radius=None, half_axle_length=None):
    """
    Return ``{'t', 'twist', 't_u', 'wrench', 'hold', 'source'}`` of a recorded run.

    Times in seconds from the header stamps; see the module docstring for the sources.
    Raises :class:`UsageError` for a bag that cannot be read or lacks the topics.
    """
    if source not in SOURCES:
        raise UsageError(f'--source must be one of {", ".join(SOURCES)}, got {source!r}')
    try:
        present = {c.topic: c.message_count for c in channels(path)}
    except BagError as e:
        raise UsageError(str(e)) from None
    odom, wrench, joints = (_topic(namespace, n) for n in ('odom', 'cmd_wrench', 'joint_states'))
    has_odom = present.get(odom, 0) > 0 and present.get(wrench, 0) > 0
    has_joints = present.get(joints, 0) > 0
    if source == 'auto':
        source = 'odom' if has_odom else 'joint_states' if has_joints else None
        if source is None:
            raise UsageError(f'{path}: no {odom} with {wrench}, nor {joints} messages to '
                             f'identify from (topics: {", ".join(sorted(present)) or "none"})')
    if source == 'odom' and not has_odom:
        missing = [t for t in (odom, wrench) if not present.get(t)]
        raise UsageError(f'{path}: no {" or ".join(missing)} messages')
    if source == 'joint_states' and not has_joints:
        raise UsageError(f'{path}: no {joints} messages')
    try:
        if source == 'odom':
            return _read_odom(path, odom, wrench)
        nominal = NominalParams()
        r = wheel_radius or nominal.wheel_radius
        half = half_axle_length or nominal.half_axle_length
        return _read_joints(path, joints, r, half)
    except BagError as e:
        raise UsageError(str(e)) from None


def _odom_twist(data):
    view = odometry_from_cdr(data)
    return view.stamp_ns, view.twist


def _wrench_pair(data):
    stamp, _, force, torque = vectors_from_cdr(data)
    return stamp, (force[0], torque[2])


def _read_odom(path, odom_topic, wrench_topic):
    # the numbers straight from the CDR bytes (bag/cdr.py): deserialising each message
    # into rclpy objects was most of the time of an identification
    items = {odom_topic: [], wrench_topic: []}
    for log_ns, topic, (stamp, values) in read_parsed(
            path, {odom_topic: (ODOMETRY, _odom_twist), wrench_topic: (WRENCH, _wrench_pair)}):
        items[topic].append((stamp, log_ns, values))
    twist, odom_unstamped = _by_stamp(items[odom_topic])
    wrench, wrench_unstamped = _by_stamp(items[wrench_topic])
    if odom_unstamped != wrench_unstamped:
        raise UsageError(f'{path}: one of {odom_topic} and {wrench_topic} has header stamps, '
                         'the other none: they cannot be aligned')
    ts, tu = sorted(twist), sorted(wrench)
    return {'t': np.array(ts, dtype=np.int64) * 1e-9, 'twist': np.array([twist[s] for s in ts]),
            't_u': np.array(tu, dtype=np.int64) * 1e-9,
            'wrench': np.array([wrench[s] for s in tu]), 'hold': 'forward',
            'source': f'{odom_topic} twist, {wrench_topic} held from its stamp'
                      + (' (receive times: no header stamps)' if odom_unstamped else '')}


def _read_joints(path, topic, r, half):
    items = []
    order = None
    for log_ns, _, msg in read_parsed(path, {topic: (JOINT_STATE, joint_state_from_cdr)}):
        if order is None:
            order = _wheel_order(list(msg.name))
        i, j = order
        if len(msg.velocity) <= max(i, j) or len(msg.effort) <= max(i, j):
            raise UsageError(f'{path}: {topic} lacks wheel velocities or efforts')
        items.append((msg.stamp_ns, log_ns,
                      (msg.velocity[i], msg.velocity[j], msg.effort[i], msg.effort[j])))
    rows, _ = _by_stamp(items)
    ts = sorted(rows)
    a = np.array([rows[s] for s in ts])
    v = 0.5 * r * (a[:, 0] + a[:, 1])
    w = 0.5 * r * (a[:, 0] - a[:, 1]) / half
    force, torque = generalized_force(a[:, 2], a[:, 3], r, half)
    t = np.array(ts, dtype=np.int64) * 1e-9
    return {'t': t, 'twist': np.column_stack([v, w]), 't_u': t,
            'wrench': np.column_stack([force, torque]), 'hold': 'backward',
            'source': f'{topic} (r = {r:g} m, R = {half:g} m), each effort over the period '
                      'before its stamp'}


def window(run, start_s=None, end_s=None):
    """Return the run restricted to ``[start_s, end_s]`` seconds after its first sample."""
    if start_s is None and end_s is None:
        return run
    t0 = run['t'][0]
    lo = -math.inf if start_s is None else t0 + start_s
    hi = math.inf if end_s is None else t0 + end_s
    keep = (run['t'] >= lo) & (run['t'] <= hi)
    keep_u = (run['t_u'] >= lo - 1.0) & (run['t_u'] <= hi)
    return dict(run, t=run['t'][keep], twist=run['twist'][keep], t_u=run['t_u'][keep_u],
                wrench=run['wrench'][keep_u])


def identify_bag(path, namespace='', source='auto', coulomb_speed=0.01, start_s=None,
                 end_s=None, wheel_radius=None, half_axle_length=None, **options):
    """
    Identify eq. 12 from a bag: :func:`read_run`, then :func:`~.core.identify.identify`.

    Returns ``(identification, run)``; ``options`` go to the core function (``cutoff_hz``,
    ``intervals``, ``confidence``, ``disturbances``, ...).
    """
    run = window(read_run(path, namespace, source, wheel_radius, half_axle_length),
                 start_s, end_s)
    ident = ID.identify(run['t'], run['twist'], run['t_u'], run['wrench'],
                        coulomb_speed=coulomb_speed, hold=run['hold'], **options)
    return ident, run


def _parser():
    p = argparse.ArgumentParser(
        prog='identify', description='Estimate the reduced model of paper eq. 12 (m, m d, '
        'I + m d^2, friction, constant disturbance) from a recorded run, by least squares.')
    p.add_argument('bag', help='MCAP file of a run (odom with cmd_wrench, or joint_states)')
    p.add_argument('--out', metavar='FILE', help='write the identified nominal model as a ROS '
                   'parameter file (dynamic_controller: nominal.mass, nominal.inertia, '
                   'nominal.com_offset)')
    p.add_argument('--namespace', default='', help='robot namespace of the topics (/robot_0)')
    p.add_argument('--coulomb-speed', type=float, default=0.01, metavar='S',
                   help='speed that smooths the Coulomb sign, s(x) = tanh(x / S) [m/s, rad/s] '
                        '(default 0.01, the plant simulator\'s)')
    p.add_argument('--source', choices=SOURCES, default='auto',
                   help='odom with cmd_wrench, or joint_states (wheel speeds and efforts); '
                        'auto: the first that the bag has')
    p.add_argument('--scenario', metavar='FILE', help='scenario file: the wheel radius and '
                   'axle for joint_states (its dynamic_controller nominal values), and the '
                   'base of --merged')
    p.add_argument('--merged', metavar='FILE', help='with --scenario: write the scenario with '
                   'the identified nominal model as one file (for the offline simulate)')
    p.add_argument('--start', type=float, metavar='S', help='skip the first S seconds')
    p.add_argument('--end', type=float, metavar='S', help='stop S seconds after the start')
    p.add_argument('--cutoff', type=float, default=2.0, metavar='HZ',
                   help='cut-off of the low-pass applied to every column (default 2 Hz)')
    p.add_argument('--intervals', choices=ID.INTERVALS, default='blocks',
                   help='blocks: residuals correlated within blocks of --block seconds '
                        '(default); iid: independent residuals (optimistic here)')
    p.add_argument('--block', type=float, default=10.0, metavar='S',
                   help='block length of the intervals [s] (default 10)')
    p.add_argument('--confidence', type=float, default=0.95, help='of the intervals')
    p.add_argument('--no-disturbances', action='store_true',
                   help='fit eq. 12 alone, without the steps and sinusoids that the residual '
                        'shows')
    return p


def _positive(name, value):
    if value is not None and (not math.isfinite(value) or value <= 0.0):
        raise UsageError(f'{name} must be > 0, got {value}')


def _run(args):
    for name in ('coulomb_speed', 'cutoff', 'block'):
        _positive('--' + name.replace('_', '-'), getattr(args, name))
    if not 0.0 < args.confidence < 1.0:
        raise UsageError(f'--confidence must be in (0, 1), got {args.confidence}')
    if args.merged and not args.scenario:
        raise UsageError('--merged needs --scenario (the scenario to merge into)')
    r = half = None
    scenario = None
    if args.scenario:
        scenario = load_scenario(args.scenario, namespace=args.namespace)
        nominal = scenario.controller().nominal
        r, half = nominal.wheel_radius, nominal.half_axle_length
    try:
        ident, run = identify_bag(
            args.bag, args.namespace, args.source, args.coulomb_speed, args.start, args.end,
            r, half, cutoff_hz=args.cutoff, intervals=args.intervals, block_s=args.block,
            confidence=args.confidence,
            disturbances='none' if args.no_disturbances else 'auto')
    except ID.IdentificationError as e:
        raise UsageError(f'{args.bag}: {e}') from None
    print(f'# {args.bag}: {run["source"]}')
    print(ident.table())
    for w in ident.warnings:
        print(w, file=sys.stderr)
    code = 0
    if args.out:
        try:
            text = ID.parameter_file(ident, source=os.path.basename(args.bag),
                                     namespace=args.namespace)
        except ID.IdentificationError as e:
            print(f'error: {e}', file=sys.stderr)
            return EXIT_NOT_IDENTIFIED
        write_text(args.out, text)
    if args.merged:
        nominal = ident.nominal()
        if not nominal:
            print('error: nothing identified to merge', file=sys.stderr)
            return EXIT_NOT_IDENTIFIED
        merged = scenario.with_values('dynamic_controller', **nominal)
        header = [f'{os.path.basename(args.scenario)} with the nominal model identified from '
                  f'{os.path.basename(args.bag)} (identify):'] + \
            [f'  {k} = {v!r}' for k, v in nominal.items()]
        write_text(args.merged, scenario_text(merged, header, args.namespace))
    return code


def main(argv=None):
    """Entry point of ``identify``; return the exit code."""
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except (UsageError, ParameterError, ScenarioError) as e:
        print(f'error: {e}', file=sys.stderr)
        return EXIT_USAGE
