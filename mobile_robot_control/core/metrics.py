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


class MetricsAccumulator:
    """
    The metrics of :func:`compute_metrics`, accumulated block by block without the series.

    ``add(t, ep, ev_v, ev_w, tau)`` takes ``K`` control instants at once: ``t`` of shape
    ``(K,)`` and the position error norm ``ep``, the velocity errors ``ev_v``, ``ev_w`` and the
    wheel torques ``tau = (tau_R, tau_L)`` of shape ``(K,)`` for one robot or ``(K, N)`` for N
    robots (the batch simulator adds one instant per control period; :func:`compute_metrics`
    a whole run at once). Integrals are trapezoidal across blocks; the steady window is
    ``t >= steady_from_s`` (every sample if it holds none).
    """

    def __init__(self, steady_from_s):
        self.steady_from_s = float(steady_from_s)
        self.count = 0
        self.win = 0
        self.sums = None
        self.prev = None
        self.t_first = None

    def add(self, t, ep, ev_v, ev_w, tau=(0.0, 0.0)):
        """Accumulate ``K`` samples (time on axis 0)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ep = np.asarray(ep, dtype=float)
        evn2 = ev_v * ev_v + ev_w * ev_w
        sq = tau[0] * tau[0] + tau[1] * tau[1]
        rows = {'ep2': ep * ep, 'ev2': evn2, 'v2': ev_v * ev_v, 'w2': ev_w * ev_w}
        if self.sums is None:
            zero = np.zeros(ep.shape[1:])
            self.sums = {key: zero.copy() for key in
                         ('ep2', 'ev2', 'v2', 'w2', 'all_ep2', 'all_ev2', 'all_v2', 'all_w2',
                          'iae', 'ise', 'effort', 'sq')}
            self.ep_max = np.full(ep.shape[1:], -np.inf)
            self.tau_peak = zero.copy()
            self.t_first = float(t[0])
        sums = self.sums
        win = t >= self.steady_from_s
        for key, val in rows.items():
            val = np.broadcast_to(val, ep.shape)
            sums[key] += val[win].sum(axis=0)
            sums['all_' + key] += val.sum(axis=0)
        sq = np.broadcast_to(sq, ep.shape)
        tt, e, s2 = t, ep, sq
        if self.prev is not None:
            tt = np.concatenate(([self.prev[0]], t))
            e = np.concatenate((self.prev[1][None], ep))
            s2 = np.concatenate((self.prev[2][None], sq))
        if len(tt) > 1:
            dt = np.diff(tt).reshape((-1,) + (1,) * (ep.ndim - 1))
            sums['iae'] += (0.5 * (e[1:] + e[:-1]) * dt).sum(axis=0)
            sums['ise'] += (0.5 * (e[1:] ** 2 + e[:-1] ** 2) * dt).sum(axis=0)
            sums['effort'] += (0.5 * (s2[1:] + s2[:-1]) * dt).sum(axis=0)
        sums['sq'] += sq.sum(axis=0)
        self.prev = (float(t[-1]), ep[-1], sq[-1])
        self.count += len(t)
        self.win += int(win.sum())
        np.maximum(self.ep_max, ep.max(axis=0), out=self.ep_max)
        peak = np.maximum(np.abs(tau[0]), np.abs(tau[1]))
        np.maximum(self.tau_peak, np.broadcast_to(peak, ep.shape).max(axis=0), out=self.tau_peak)

    def result(self):
        """Return the metrics of :func:`compute_metrics` (arrays of the robots' shape)."""
        s = self.sums
        pre, n = ('', self.win) if self.win else ('all_', self.count)
        return {
            'duration_s': self.prev[0] - self.t_first,
            'steady_from_s': self.steady_from_s,
            'pos_err_rms_steady': np.sqrt(s[pre + 'ep2'] / n),
            'pos_err_final': self.prev[1],
            'pos_err_max': self.ep_max,
            'vel_err_rms_steady': np.sqrt(s[pre + 'ev2'] / n),
            'v_err_rms_steady': np.sqrt(s[pre + 'v2'] / n),
            'w_err_rms_steady': np.sqrt(s[pre + 'w2'] / n),
            'iae': s['iae'],
            'ise': s['ise'],
            'effort': s['effort'],
            'torque_rms': np.sqrt(s['sq'] / self.count),
            'torque_peak': self.tau_peak,
        }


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

    Computed by :class:`MetricsAccumulator` in one block (the batch simulator accumulates the
    same sums online).
    """
    t = np.asarray(t, dtype=float)
    pose = np.asarray(pose, dtype=float)
    ref_pose = np.asarray(ref_pose, dtype=float)
    ep = np.hypot(ref_pose[:, 0] - pose[:, 0], ref_pose[:, 1] - pose[:, 1])
    ev = np.asarray(v_c, dtype=float) - np.asarray(twist, dtype=float)
    if steady_from_s is None:
        steady_from_s = t[0] + STEADY_FRACTION * (t[-1] - t[0])
    acc = MetricsAccumulator(steady_from_s)
    tau = np.zeros((len(t), 2)) if wheel_torque is None else \
        np.asarray(wheel_torque, dtype=float)
    acc.add(t, ep, ev[:, 0], ev[:, 1], (tau[:, 0], tau[:, 1]))
    out = {k: float(v) for k, v in acc.result().items()}
    if wheel_torque is None:
        for key in ('effort', 'torque_rms', 'torque_peak'):
            del out[key]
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
