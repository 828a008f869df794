# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A run's report from its MCAP: the paper's figures, ``metrics.json`` and ``report.md``.

The time series are rebuilt from the recorded ``odom``, ``reference``, ``cmd_vel``,
``cmd_wrench`` and ``controller_state`` messages, aligned by header stamp (a repeated stamp,
re-sent by a lockstep plant, counts once). Wheel torques follow from ``cmd_wrench`` with the
robot's ``r, R`` (from ``--scenario``, else the package defaults), so that the metrics of a
recorded lockstep run equal the offline simulator's for the same scenario.

The bag is read and every robot's series and metrics computed before anything is written:
a report that fails creates nothing (and removes the output folder if it created it).
"""

import functools
import json
import os
import shutil

import numpy as np

from ..bag.cdr import joint_state_from_cdr, odometry_from_cdr, vectors_from_cdr
from ..bag.reader import channels, normalize_topic, read_parsed
from ..core.metrics import compute_metrics, format_table
from ..core.model import RobotParams, wheel_torques

LOOP_TOPICS = ('odom', 'reference', 'cmd_vel', 'cmd_wrench', 'controller_state')


def _pose_twist(data):
    view = odometry_from_cdr(data)
    return view.stamp_ns, (*view.pose2d, *view.twist)


def _planar(data):
    """``(stamp, (linear or force x, angular or torque z))`` of a stamped vector pair."""
    stamp, _, a, b = vectors_from_cdr(data)
    return stamp, (a[0], b[2])


def _state(data):
    view = joint_state_from_cdr(data)
    return view.stamp_ns, dict(zip(view.name, view.position))


_READERS = {  # LOOP_TOPICS: (type, reader of the CDR bytes -> (stamp_ns, values))
    'odom': ('nav_msgs/msg/Odometry', _pose_twist),
    'reference': ('nav_msgs/msg/Odometry', _pose_twist),
    'cmd_vel': ('geometry_msgs/msg/TwistStamped', _planar),
    'cmd_wrench': ('geometry_msgs/msg/WrenchStamped', _planar),
    'controller_state': ('sensor_msgs/msg/JointState', _state),
}


def namespaces(path):
    """Return the namespaces of the robots recorded in a bag (``''`` for the root)."""
    found = set()
    for ch in channels(path):
        topic = normalize_topic(ch.topic)  # rosbag2 may record names without the /
        if topic.endswith('/odom'):
            found.add(topic[:-len('/odom')])
    return sorted(found)


def series_from_bag(path, namespace='', robot=None):
    """Rebuild the run's time series from an MCAP; ``namespace`` like ``/robot_0``."""
    robot = robot or RobotParams()
    ns = namespace.rstrip('/')
    topics = {f'{ns}/{name}': name for name in LOOP_TOPICS}
    data = {name: {} for name in LOOP_TOPICS}
    # the numbers straight from the CDR bytes (bag/cdr.py), as identify reads them
    for _, topic, (stamp, values) in read_parsed(
            path, {topic: _READERS[name] for topic, name in topics.items()}):
        data[topics[topic]][stamp] = values
    if not data['odom'] or not data['reference']:
        raise ValueError(f'{path}: no {ns}/odom and {ns}/reference messages to report on')
    stamps = sorted(set(data['odom']) & set(data['reference']) & set(data['cmd_vel']))
    if not stamps:
        raise ValueError(f'{path}: odom, reference and cmd_vel share no stamps')
    odom = np.array([data['odom'][s] for s in stamps])
    ref = np.array([data['reference'][s] for s in stamps])
    zero2 = (0.0, 0.0)
    wrench = np.array([data['cmd_wrench'].get(s, zero2) for s in stamps])
    tau = np.column_stack(wheel_torques(wrench[:, 0], wrench[:, 1], robot.wheel_radius,
                                        robot.half_axle_length))
    state = [data['controller_state'].get(s, {}) for s in stamps]
    mu = np.array([[st.get(f'mu_hat_{i}', 0.0) for i in range(4)] for st in state])
    rho = np.array([st.get('rho_hat', 0.0) for st in state])
    return {
        't': np.array(stamps, dtype=np.int64) * 1e-9,
        'pose': odom[:, :3], 'twist': odom[:, 3:], 'ref_pose': ref[:, :3],
        'ref_twist': ref[:, 3:], 'v_c': np.array([data['cmd_vel'][s] for s in stamps]),
        'wrench': wrench, 'wheel_torque': tau, 'mu_hat': mu, 'rho_hat': rho,
    }


def metrics_of_series(series):
    """Return :func:`~mobile_robot_control.core.metrics.compute_metrics` of a series dict."""
    return compute_metrics(series['t'], series['pose'], series['ref_pose'], series['twist'],
                           series['v_c'], series['wheel_torque'], series['mu_hat'],
                           series['rho_hat'])


def write_report(path, out_dir, robot=None, title=None, paper_figures=True):
    """
    Write figures, ``metrics.json`` and ``report.md`` for every robot in the bag.

    ``paper_figures=False`` writes ``overview.png`` alone per robot, not Figs. 2-7.

    Returns ``{namespace: metrics}``. One robot at the root goes straight into ``out_dir``;
    namespaced robots get a sub-folder each. Raises :class:`~..bag.reader.BagError` or
    ``ValueError`` before creating anything when the bag cannot be reported on.
    """
    from .figures import write_figures
    found = namespaces(path) or ['']
    runs = []
    for ns in found:  # everything is read and computed before the first file is made
        series = series_from_bag(path, ns, robot)
        runs.append((ns, series, metrics_of_series(series)))
    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise ValueError(f'{out_dir}: exists and is not a folder')
    created = not os.path.exists(out_dir)
    try:
        return _write(path, out_dir, runs, title,
                      functools.partial(write_figures, paper=paper_figures))
    except BaseException:
        if created:
            shutil.rmtree(out_dir, ignore_errors=True)
        raise


def _write(path, out_dir, runs, title, write_figures):
    os.makedirs(out_dir, exist_ok=True)
    all_metrics = {}
    lines = [f'# Report: {os.path.basename(path)}', '']
    for ns, series, metrics in runs:
        sub = out_dir if len(runs) == 1 else os.path.join(out_dir, ns.strip('/') or 'root')
        all_metrics[ns or '/'] = metrics
        label = title or os.path.basename(path)
        figs = write_figures(series, sub, f'{label} {ns}'.strip())
        with open(os.path.join(sub, 'metrics.json'), 'w', encoding='utf-8') as f:
            json.dump(metrics, f, indent=2)
        rel = os.path.relpath(sub, out_dir)
        lines += [f'## Robot `{ns or "/"}`', '',
                  f'{len(series["t"])} control periods, {metrics["duration_s"]:.2f} s; '
                  f'steady window from {metrics["steady_from_s"]:.1f} s.', '',
                  format_table({ns or '/': metrics}), '']
        for p in figs:
            name = os.path.basename(p)
            lines.append(f'![{name}]({os.path.join(rel, name) if rel != "." else name})')
        lines.append('')
    with open(os.path.join(out_dir, 'report.md'), 'w', encoding='utf-8') as f:
        f.write('\n'.join(lines))
    return all_metrics
