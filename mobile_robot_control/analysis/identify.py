# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``identify``: the reduced model of paper eq. 12 estimated from a recorded run (MCAP).

Usage::

    identify RUN.mcap [--out identified.yaml] [--namespace NS] [--coulomb-speed S]
             [--source auto|odom|joint_states] [--wheel-radius M --wheel-separation M]
             [--torque-limit NM] [--scenario FILE [--merged FILE]] ...

The bag is read with the package's reader and its CDR codec (no ROS needed), as the report
reads it: messages aligned by header stamp, a repeated stamp (re-sent by a lockstep plant)
counted once. The input and the twist come from

* ``joint_states`` (``sensor_msgs/JointState`` of the right and left wheel): the torque the
  wheels received. The twist from the wheel speeds, ``(F, N) = Bbar tau`` from the wheel
  efforts, each effort being what acted over the period that ends at its stamp (the plant
  simulator's; a ros2_control robot's ``joint_state_broadcaster`` reports the effort its
  hardware measured); or
* ``odom`` (``nav_msgs/Odometry``: twist ``(v, w)`` in ``base_link``) with ``cmd_wrench``
  (``geometry_msgs/WrenchStamped``: ``F = force.x``, ``N = torque.z``): what was
  commanded, held from its stamp until the next one, clipped to the motors' limit when it
  is known.

``--source auto`` (the default) takes ``joint_states`` when the bag has wheel efforts, else
``odom`` with ``cmd_wrench``. With the motors' torque limit known, every sample at which a
wheel is at it is left out (what acted is then not known), as are the stretches where the
robot stood still and the filter's reach of both (:mod:`..core.identify.regression`); the
table says how many and why.

When the bag has both, the wheels' speeds (``joint_states``) are checked against the robot's
own motion (``odom``): where a wheel's rim does not move with the body (a slip ratio above
``--max-slip``, 0.05, and beyond the two twists' noise: :func:`~..core.identify.slipping`),
the wheels slip, which eq. 12's rolling wheels do not, and those samples are left out too
(``slipping``). A simulated robot's ``odom`` is the body's true motion (MuJoCo's wheels
creep and skid); a robot whose ``odom`` is its wheel odometry never slips by this test.

The robot's geometry (wheel radius, half axle length: ``joint_states`` needs them, and the
limit test of ``cmd_wrench``) and its motors' limit are never guessed: they come from
``--wheel-radius`` with ``--wheel-separation`` (``--torque-limit``), else from the plant's
description recorded in the bag (``plant_description``, :mod:`..core.description`), else
from ``--scenario``'s robot (its ``plant_simulator`` values, or its ``wheel_odometry``'s;
not the controller's ``nominal.*``). Without any, a source that needs them is refused in one
line.

The estimates go to stdout as a table (estimate, interval, unit, the excitation seen,
flags) with the condition number; a parameter that the run does not identify gets a warning
line on stderr and is left out of ``--out``, a ROS parameter file ``dynamic_controller:
ros__parameters: nominal: ...`` for the controller. A bag that cannot be read or lacks the
topics, or an option that cannot be used, is one line on stderr and exit code 2; a run that
identifies nothing (too short, standing still, saturated throughout, no motion that excites
the model) one line and exit code 1.
"""

import argparse
import math
import os
import sys

import numpy as np

from .files import UsageError, write_text
from ..bag.cdr import joint_state_from_cdr, odometry_from_cdr, string_from_cdr, \
    vectors_from_cdr
from ..bag.reader import BagError, channels, normalize_topic, read_parsed
from ..core import identify as ID
from ..core.description import DescriptionError, file_geometry, Geometry, geometry_of, \
    read_description, TOPIC as DESCRIPTION
from ..core.errors import ParameterError
from ..core.model import generalized_force, saturate_wrench, wheel_torques
from ..core.param_file import scenario_text
from ..core.scenario import load_scenario, ScenarioError

EXIT_NOT_IDENTIFIED = 1
EXIT_USAGE = 2
SOURCES = ('auto', 'odom', 'joint_states')
ODOMETRY = 'nav_msgs/msg/Odometry'
WRENCH = 'geometry_msgs/msg/WrenchStamped'
JOINT_STATE = 'sensor_msgs/msg/JointState'
MAX_SLIP = 0.05   # a wheel whose slip ratio exceeds this slips (left out)
STRING = 'std_msgs/msg/String'
# a wheel this close to the motors' limit is at it (a simulated effort is clipped exactly;
# a measured one hovers below the limit while the current is)
AT_LIMIT = 1.0 - 1e-3
NO_GEOMETRY = ('the wheel radius and half axle length are not known (no {topic} in the bag, '
               'no --scenario with the robot\'s plant_simulator or wheel_odometry values): '
               'give --wheel-radius and --wheel-separation')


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


def bag_geometry(path, namespace=''):
    """
    Return the :class:`~..core.description.Geometry` of the plant's description in a bag.

    ``None`` when the bag has none (or it lacks the wheel geometry); the first message
    (it is latched: one per plant). Raises :class:`UsageError` for one that cannot be read.
    """
    topic = _topic(namespace, DESCRIPTION)
    try:
        if topic not in {normalize_topic(c.topic) for c in channels(path) if c.message_count}:
            return None
        rows = read_parsed(path, {topic: (STRING, string_from_cdr)})
    except BagError as e:
        raise UsageError(str(e)) from None
    try:
        values = read_description(rows[0][2])
    except DescriptionError as e:
        raise UsageError(f'{path}: {e}') from None
    return geometry_of(values, f'{topic} in the bag')


def robot_geometry(path, namespace='', wheel_radius=None, wheel_separation=None,
                   torque_limit=None, scenario=None):
    """
    Return the run's robot as a :class:`~..core.description.Geometry`, or ``None``.

    The explicit values first (a radius and a wheel separation, or neither), then the bag's
    description, then ``scenario``'s robot (:func:`~..core.description.file_geometry`);
    ``torque_limit`` (when given) replaces the limit of whichever gives the geometry; a
    geometry from the options alone takes the limit of the first other source that has one.
    """
    if (wheel_radius is None) != (wheel_separation is None):
        raise UsageError('give both --wheel-radius and --wheel-separation, or neither')
    found = [bag_geometry(path, namespace)]
    if scenario:
        found.append(file_geometry(scenario, namespace))
    found = [g for g in found if g is not None]
    if wheel_radius is not None:
        limit = next((g.wheel_torque_limit for g in found if g.wheel_torque_limit), 0.0)
        found.insert(0, Geometry(wheel_radius, 0.5 * wheel_separation, limit, 'the options'))
    if not found:
        return None
    geometry = found[0]
    if torque_limit is not None:
        geometry = geometry._replace(wheel_torque_limit=torque_limit)
    return geometry


def read_run(path, namespace='', source='auto', geometry=None, max_slip=MAX_SLIP):
    """
    Return ``{'t', 'twist', 't_u', 'wrench', 'hold', 'saturated', 'slipping', 'source'}``.

    Times in seconds from the header stamps; see the module docstring for the sources;
    ``geometry``: the robot's :class:`~..core.description.Geometry` (:func:`robot_geometry`),
    or ``None``. ``slipping`` (one per twist sample): where the wheels' speeds and ``odom``
    disagree by a slip ratio above ``max_slip`` (``inf``: not checked), when the bag has
    both and the geometry is known; else all false. Raises :class:`UsageError` for a bag
    that cannot be read or lacks the topics, or a source that needs the geometry without it.
    """
    if source not in SOURCES:
        raise UsageError(f'--source must be one of {", ".join(SOURCES)}, got {source!r}')
    try:
        listed = channels(path)
    except BagError as e:
        raise UsageError(str(e)) from None
    present = {normalize_topic(c.topic): c.message_count for c in listed}
    types = {normalize_topic(c.topic): c.msgtype for c in listed}
    odom, wrench, joints = (_topic(namespace, n) for n in ('odom', 'cmd_wrench', 'joint_states'))
    has_odom = present.get(odom, 0) > 0 and present.get(wrench, 0) > 0
    has_joints = present.get(joints, 0) > 0
    if source == 'auto':
        source = 'joint_states' if has_joints else 'odom' if has_odom else None
        if source is None:
            raise UsageError(f'{path}: no {joints}, nor {odom} with {wrench} messages to '
                             f'identify from (topics: {", ".join(sorted(present)) or "none"})')
    if source == 'odom' and not has_odom:
        missing = [t for t in (odom, wrench) if not present.get(t)]
        raise UsageError(f'{path}: no {" or ".join(missing)} messages')
    if source == 'joint_states' and not has_joints:
        raise UsageError(f'{path}: no {joints} messages')
    wanted = {joints: JOINT_STATE} if source == 'joint_states' else \
        {odom: ODOMETRY, wrench: WRENCH}
    for topic, msgtype in wanted.items():
        if types[topic] != msgtype:
            raise UsageError(f'{path}: {topic} is {types[topic] or "of no type"}, not {msgtype}')
    if source == 'joint_states' and geometry is None:
        raise UsageError(f'{path}: cannot read {joints}: ' +
                         NO_GEOMETRY.format(topic=_topic(namespace, DESCRIPTION)) +
                         (f' (or --source odom: {wrench}, what was commanded)'
                          if has_odom else ''))
    try:
        if source == 'odom':
            run = _read_odom(path, odom, wrench, geometry)
        else:
            run = _read_joints(path, joints, geometry)
        checkable = (geometry is not None and max_slip < math.inf
                     and present.get(odom, 0) > 0 and types.get(odom) == ODOMETRY
                     and has_joints and types.get(joints) == JOINT_STATE)
        return _check_slip(run, path, joints, odom, geometry, max_slip) if checkable else \
            dict(run, slipping=np.zeros(len(run['t']), dtype=bool))
    except BagError as e:
        raise UsageError(str(e)) from None


def _odom_twist(data):
    view = odometry_from_cdr(data)
    return view.stamp_ns, view.twist


def _wrench_pair(data):
    stamp, _, force, torque = vectors_from_cdr(data)
    return stamp, (force[0], torque[2])


def _at_limit(tau_right, tau_left, limit):
    """Return the samples at which a wheel torque is at the motors' limit (none: no limit)."""
    if not limit:
        return np.zeros(len(tau_right), dtype=bool)
    return np.maximum(np.abs(tau_right), np.abs(tau_left)) >= AT_LIMIT * limit


def _describe(geometry):
    if geometry is None:
        return 'robot geometry not known'
    limit = f'{geometry.wheel_torque_limit:g} N m motors' if geometry.wheel_torque_limit \
        else 'no motor limit'
    return (f'wheel radius {geometry.wheel_radius:g} m, half axle {geometry.half_axle_length:g}'
            f' m, {limit}: {geometry.source}')


def _odom_rows(path, topic):
    """Return ``(stamps_ns, twists, unstamped)`` of an ``odom`` topic, by stamp."""
    items = [(stamp, log_ns, values) for log_ns, _, (stamp, values)
             in read_parsed(path, {topic: (ODOMETRY, _odom_twist)})]
    twist, unstamped = _by_stamp(items)
    ts = sorted(twist)
    return ts, np.array([twist[s] for s in ts]), unstamped


def _joint_rows(path, topic):
    """
    Return ``(stamps_ns, rows, unstamped)`` of a ``joint_states`` topic, by stamp.

    ``rows``: ``(velocity right, velocity left, effort right, effort left)`` per stamp.
    """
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
    rows, unstamped = _by_stamp(items)
    ts = sorted(rows)
    return ts, np.array([rows[s] for s in ts]), unstamped


def _wheel_twist(rows, geometry):
    """Return the ``(v, w)`` that rolling wheels of ``geometry`` give at their speeds."""
    r, half = geometry.wheel_radius, geometry.half_axle_length
    return np.column_stack([0.5 * r * (rows[:, 0] + rows[:, 1]),
                            0.5 * r * (rows[:, 0] - rows[:, 1]) / half])


def _check_slip(run, path, joints_topic, odom_topic, geometry, max_slip):
    """Return ``run`` with ``slipping``: the wheels' speeds against ``odom``'s twist."""
    if run['hold'] == 'backward':   # the wheels' run: odom is the other one
        other_t, other, other_unstamped = _odom_rows(path, odom_topic)
    else:
        other_t, other, other_unstamped = _joint_rows(path, joints_topic)
    if other_unstamped != run['unstamped'] or len(other_t) < 2:
        why = 'not stamped alike' if len(other_t) >= 2 else 'too few samples'
        return dict(run, slipping=np.zeros(len(run['t']), dtype=bool),
                    source=run['source'] + f'; slip not checked ({joints_topic} and '
                                           f'{odom_topic}: {why})')
    other_t = np.array(other_t, dtype=np.int64) * 1e-9
    if run['hold'] == 'backward':
        wheels, body = (run['t'], run['twist']), (other_t, other)
    else:
        wheels, body = (other_t, _wheel_twist(other, geometry)), (run['t'], run['twist'])
    slip = ID.slipping(run['t'], *wheels, *body, geometry.half_axle_length, max_slip)
    return dict(run, slipping=slip,
                source=run['source'] + f'; slip: {joints_topic} wheels against {odom_topic} '
                                       f'(ratio {max_slip:g})')


def _read_odom(path, odom_topic, wrench_topic, geometry):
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
    u = np.array([wrench[s] for s in tu])
    limit = geometry.wheel_torque_limit if geometry is not None else 0.0
    if limit:
        r, half = geometry.wheel_radius, geometry.half_axle_length
        saturated = _at_limit(*wheel_torques(u[:, 0], u[:, 1], r, half), limit)
        u = np.column_stack(saturate_wrench(u[:, 0], u[:, 1], r, half, limit, xp=np))
    else:
        saturated = np.zeros(len(u), dtype=bool)
    return {'t': np.array(ts, dtype=np.int64) * 1e-9, 'twist': np.array([twist[s] for s in ts]),
            't_u': np.array(tu, dtype=np.int64) * 1e-9, 'wrench': u, 'hold': 'forward',
            'saturated': saturated, 'limit_known': bool(limit), 'unstamped': odom_unstamped,
            'source': f'{odom_topic} twist, {wrench_topic} held from its stamp'
                      + (', clipped to the motors' if limit else '')
                      + (' (receive times: no header stamps)' if odom_unstamped else '')
                      + f'; {_describe(geometry)}'}


def _read_joints(path, topic, geometry):
    r, half = geometry.wheel_radius, geometry.half_axle_length
    ts, a, unstamped = _joint_rows(path, topic)
    force, torque = generalized_force(a[:, 2], a[:, 3], r, half)
    t = np.array(ts, dtype=np.int64) * 1e-9
    return {'t': t, 'twist': _wheel_twist(a, geometry), 't_u': t,
            'wrench': np.column_stack([force, torque]), 'hold': 'backward',
            'saturated': _at_limit(a[:, 2], a[:, 3], geometry.wheel_torque_limit),
            'limit_known': bool(geometry.wheel_torque_limit), 'unstamped': unstamped,
            'source': f'{topic}, each effort over the period before its stamp; '
                      f'{_describe(geometry)}'}


def window(run, start_s=None, end_s=None):
    """Return the run restricted to ``[start_s, end_s]`` seconds after its first sample."""
    if start_s is None and end_s is None:
        return run
    t0 = run['t'][0]
    lo = -math.inf if start_s is None else t0 + start_s
    hi = math.inf if end_s is None else t0 + end_s
    keep = (run['t'] >= lo) & (run['t'] <= hi)
    keep_u = (run['t_u'] >= lo - 1.0) & (run['t_u'] <= hi)
    out = dict(run, t=run['t'][keep], twist=run['twist'][keep], t_u=run['t_u'][keep_u],
               wrench=run['wrench'][keep_u])
    if 'saturated' in run:
        out['saturated'] = run['saturated'][keep_u]
    if 'slipping' in run:
        out['slipping'] = run['slipping'][keep]
    return out


def identify_bag(path, namespace='', source='auto', coulomb_speed=0.01, start_s=None,
                 end_s=None, geometry=None, max_slip=MAX_SLIP, **options):
    """
    Identify eq. 12 from a bag: :func:`read_run`, then :func:`~.core.identify.identify`.

    ``geometry``: the robot (:func:`robot_geometry`), by default what the bag's description
    says; ``max_slip``: the slip ratio above which a wheel slips (:func:`read_run`). Returns
    ``(identification, run)``; ``options`` go to the core function (``cutoff_hz``,
    ``intervals``, ``confidence``, ``disturbances``, ...).
    """
    if geometry is None:
        geometry = robot_geometry(path, namespace)
    run = window(read_run(path, namespace, source, geometry, max_slip), start_s, end_s)
    ident = ID.identify(run['t'], run['twist'], run['t_u'], run['wrench'],
                        coulomb_speed=coulomb_speed, hold=run['hold'],
                        saturated=run['saturated'], slipping=run['slipping'], **options)
    return ident, run


def _parser():
    p = argparse.ArgumentParser(
        prog='identify', description='Estimate the reduced model of paper eq. 12 (m, m d, '
        'I + m d^2, friction, constant disturbance) from a recorded run, by least squares.')
    p.add_argument('bag', help='MCAP file of a run (joint_states, or odom with cmd_wrench)')
    p.add_argument('--out', metavar='FILE', help='write the identified nominal model as a ROS '
                   'parameter file (dynamic_controller: nominal.mass, nominal.inertia, '
                   'nominal.com_offset)')
    p.add_argument('--namespace', default='', help='robot namespace of the topics (/robot_0)')
    p.add_argument('--coulomb-speed', type=float, default=0.01, metavar='S',
                   help='speed that smooths the Coulomb sign, s(x) = tanh(x / S) [m/s, rad/s] '
                        '(default 0.01, the plant simulator\'s)')
    p.add_argument('--source', choices=SOURCES, default='auto',
                   help='joint_states (the torque the wheels received) or odom with cmd_wrench '
                        '(what was commanded); auto: joint_states when the bag has it')
    p.add_argument('--wheel-radius', type=float, metavar='M',
                   help="the robot's wheel radius r [m] (with --wheel-separation; default: "
                        "the plant's description in the bag, else --scenario's robot)")
    p.add_argument('--wheel-separation', type=float, metavar='M',
                   help="the distance between the robot's wheels 2 R [m]")
    p.add_argument('--torque-limit', type=float, metavar='NM',
                   help="the motors' torque limit per wheel [N m], 0 for none (default: the "
                        "plant's description, else --scenario's plant)")
    p.add_argument('--scenario', metavar='FILE', help="scenario file: the robot's wheel "
                   'radius, wheel separation and motor limit when the bag has no description (its '
                   'plant_simulator values, or its wheel_odometry\'s; never the controller\'s '
                   'nominal ones), and the base of --merged')
    p.add_argument('--merged', metavar='FILE', help='with --scenario: write the scenario with '
                   'the identified nominal model as one file (for the offline simulate)')
    p.add_argument('--max-slip', type=float, default=MAX_SLIP, metavar='RATIO',
                   help='with joint_states and odom in the bag: leave out the samples at which '
                        "a wheel's rim and the robot's motion (odom) differ by more than this "
                        'slip ratio (default 0.05; inf: keep them)')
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
    for name in ('coulomb_speed', 'cutoff', 'block', 'wheel_radius', 'wheel_separation'):
        _positive('--' + name.replace('_', '-'), getattr(args, name))
    if args.torque_limit is not None and not (math.isfinite(args.torque_limit)
                                              and args.torque_limit >= 0.0):
        raise UsageError(f'--torque-limit must be >= 0, got {args.torque_limit}')
    if math.isnan(args.max_slip) or args.max_slip <= 0.0:
        raise UsageError(f'--max-slip must be > 0 (inf: no slip test), got {args.max_slip}')
    if not 0.0 < args.confidence < 1.0:
        raise UsageError(f'--confidence must be in (0, 1), got {args.confidence}')
    if args.merged and not args.scenario:
        raise UsageError('--merged needs --scenario (the scenario to merge into)')
    scenario = None
    if args.scenario:
        scenario = load_scenario(args.scenario, namespace=args.namespace)
    geometry = robot_geometry(args.bag, args.namespace, args.wheel_radius,
                              args.wheel_separation, args.torque_limit, args.scenario)
    try:
        run = window(read_run(args.bag, args.namespace, args.source, geometry, args.max_slip),
                     args.start, args.end)
        ident = ID.identify(
            run['t'], run['twist'], run['t_u'], run['wrench'], hold=run['hold'],
            saturated=run['saturated'], slipping=run['slipping'],
            coulomb_speed=args.coulomb_speed,
            cutoff_hz=args.cutoff, intervals=args.intervals, block_s=args.block,
            confidence=args.confidence,
            disturbances='none' if args.no_disturbances else 'auto')
    except ID.IdentificationError as e:
        print(f'error: {args.bag}: {e}', file=sys.stderr)
        return EXIT_NOT_IDENTIFIED
    print(f'# {args.bag}: {run["source"]}')
    print(ident.table())
    if not run['limit_known']:
        print("warning: the motors' torque limit is not known (no description in the bag, no "
              '--torque-limit): a sample at it is taken for what acted', file=sys.stderr)
    for w in ident.warnings:
        print(w, file=sys.stderr)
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
    return 0


def main(argv=None):
    """Entry point of ``identify``; return the exit code."""
    args = _parser().parse_args(argv)
    try:
        return _run(args)
    except (UsageError, ParameterError, ScenarioError) as e:
        print(f'error: {e}', file=sys.stderr)
        return EXIT_USAGE
