# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Tracking metrics of a run (DESIGN section 7), from time series of any origin.

Inputs are arrays sampled at the control instants: ``t`` (K,), ``pose`` and ``ref_pose``
(K, 3) of ``base_link`` and the cart, ``twist`` and ``v_c`` (K, 2), ``wheel_torque`` (K, 2),
optionally ``mu_hat`` (K, 4) and ``rho_hat`` (K,).
"""

import numpy as np

STEADY_FRACTION = 0.5


def _trapz(y, t):
    if len(t) < 2:
        return 0.0
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))


def compute_metrics(t, pose, ref_pose, twist, v_c, wheel_torque=None, mu_hat=None,
                    rho_hat=None, steady_from_s=None):
    """
    Return a dict of metrics.

    * ``pos_err_rms_steady``, ``pos_err_final``, ``pos_err_max`` [m]: the norm of
      ``(x_r - x, y_r - y)``, RMS over the steady window (from ``steady_from_s``, by default
      the second half of the run), at the end, and its maximum;
    * ``vel_err_rms_steady``: RMS of ``||v_c - v||`` over the steady window (mixed units
      m/s and rad/s, as in the paper's ``e``), ``v_err_rms_steady`` [m/s] and
      ``w_err_rms_steady`` [rad/s] per channel;
    * ``iae`` [m s], ``ise`` [m^2 s]: integrals of the position error norm and its square;
    * ``effort`` [N^2 m^2 s]: integral of ``||tau||^2`` of the wheel torques,
      ``torque_rms`` and ``torque_peak`` [N m];
    * ``mu_hat_final`` and ``rho_hat_final``: the adaptation state at the end.
    """
    t = np.asarray(t, dtype=float)
    pose = np.asarray(pose, dtype=float)
    ref_pose = np.asarray(ref_pose, dtype=float)
    ep = np.hypot(ref_pose[:, 0] - pose[:, 0], ref_pose[:, 1] - pose[:, 1])
    ev = np.asarray(v_c, dtype=float) - np.asarray(twist, dtype=float)
    evn = np.hypot(ev[:, 0], ev[:, 1])
    if steady_from_s is None:
        steady_from_s = t[0] + STEADY_FRACTION * (t[-1] - t[0])
    win = t >= steady_from_s
    if not np.any(win):
        win = np.ones_like(t, dtype=bool)
    out = {
        'duration_s': float(t[-1] - t[0]),
        'steady_from_s': float(steady_from_s),
        'pos_err_rms_steady': float(np.sqrt(np.mean(ep[win] ** 2))),
        'pos_err_final': float(ep[-1]),
        'pos_err_max': float(np.max(ep)),
        'vel_err_rms_steady': float(np.sqrt(np.mean(evn[win] ** 2))),
        'v_err_rms_steady': float(np.sqrt(np.mean(ev[win, 0] ** 2))),
        'w_err_rms_steady': float(np.sqrt(np.mean(ev[win, 1] ** 2))),
        'iae': _trapz(ep, t),
        'ise': _trapz(ep ** 2, t),
    }
    if wheel_torque is not None:
        tau = np.asarray(wheel_torque, dtype=float)
        sq = np.sum(tau ** 2, axis=1)
        out['effort'] = _trapz(sq, t)
        out['torque_rms'] = float(np.sqrt(np.mean(sq)))
        out['torque_peak'] = float(np.max(np.abs(tau))) if tau.size else 0.0
    if mu_hat is not None:
        out['mu_hat_final'] = [float(x) for x in np.asarray(mu_hat)[-1]]
    if rho_hat is not None:
        out['rho_hat_final'] = float(np.asarray(rho_hat)[-1])
    return out


def metrics_of(result, steady_from_s=None):
    """Return :func:`compute_metrics` of a :class:`~.simulate.Result`."""
    return compute_metrics(result.t, result.pose, result.ref_pose, result.twist, result.v_c,
                           result.wheel_torque, result.mu_hat, result.rho_hat, steady_from_s)


ROWS = [
    ('pos_err_rms_steady', 'position error RMS (steady)', 'm'),
    ('pos_err_final', 'position error final', 'm'),
    ('pos_err_max', 'position error max', 'm'),
    ('vel_err_rms_steady', 'velocity error RMS (steady)', '-'),
    ('iae', 'IAE', 'm s'),
    ('ise', 'ISE', 'm^2 s'),
    ('effort', 'control effort', 'N^2 m^2 s'),
    ('torque_peak', 'peak wheel torque', 'N m'),
    ('rho_hat_final', 'rho_hat final', '-'),
]


def format_table(metrics_by_name):
    """Return a markdown table with one column per run (``{name: metrics}``)."""
    names = list(metrics_by_name)
    lines = ['| metric | unit | ' + ' | '.join(names) + ' |',
             '|---|---|' + '---|' * len(names)]
    for key, label, unit in ROWS:
        cells = []
        for n in names:
            v = metrics_by_name[n].get(key)
            cells.append('-' if v is None else f'{v:.4g}')
        lines.append(f'| {label} | {unit} | ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)
