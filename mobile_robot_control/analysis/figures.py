# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The paper's figures (Figs. 2-7) and an overview, as PNG, from time series of any origin.

``series`` is a mapping with ``t`` (K,), ``pose``/``ref_pose`` (K, 3), ``twist``/``v_c``
(K, 2), optionally ``wrench`` (K, 2) and ``mu_hat`` (K, 4): what
:class:`~mobile_robot_control.core.simulate.Result` holds and what
:func:`~mobile_robot_control.analysis.report.series_from_bag` rebuilds from an MCAP.
The reference is dashed, as in the paper.
"""

import os

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

REF_STYLE = dict(color='tab:gray', linestyle='--', linewidth=1.6)
ROBOT_STYLE = dict(color='tab:blue', linewidth=1.4)
DPI = 110


def _path_axes(ax, title):
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)
    ax.set_title(title)


def _fig_reference_path(ax, s):
    ax.plot(s['ref_pose'][:, 0], s['ref_pose'][:, 1], label='reference cart', **REF_STYLE)
    ax.plot(*s['ref_pose'][0, :2], 'o', color='tab:gray', label='start')
    _path_axes(ax, 'Fig. 2: reference path')
    ax.legend(loc='best', fontsize=8)


def _fig_paths(ax, s):
    ax.plot(s['ref_pose'][:, 0], s['ref_pose'][:, 1], label='reference', **REF_STYLE)
    ax.plot(s['pose'][:, 0], s['pose'][:, 1], label='robot (base_link)', **ROBOT_STYLE)
    ax.plot(*s['pose'][0, :2], 'o', color='tab:blue', label='robot start')
    _path_axes(ax, 'Fig. 3: robot and reference paths')
    ax.legend(loc='best', fontsize=8)


def _fig_error(ax, s, i, name):
    err = s['ref_pose'][:, i] - s['pose'][:, i]
    ax.plot(s['t'], err, **ROBOT_STYLE)
    ax.axhline(0.0, **REF_STYLE)
    ax.set_xlabel('t [s]')
    ax.set_ylabel(f'{name}_r - {name} [m]')
    ax.set_title(f'Fig. {4 + i}: {name} error')
    ax.grid(True, alpha=0.3)


def _fig_velocity(ax, s, i):
    name, unit, fig = (('v', 'm/s', 6), ('w', 'rad/s', 7))[i]
    # the command dashed on top, so that it stays visible where tracking is perfect
    ax.plot(s['t'], s['twist'][:, i], label=f'{name} (robot)', **ROBOT_STYLE)
    ax.plot(s['t'], s['v_c'][:, i], label=f'{name}_c (commanded)', zorder=3, **REF_STYLE)
    ax.set_xlabel('t [s]')
    ax.set_ylabel(f'{name} [{unit}]')
    ax.set_title(f"Fig. {fig}: {'linear' if i == 0 else 'angular'} velocity")
    ax.legend(loc='best', fontsize=8)
    ax.grid(True, alpha=0.3)


PAPER_FIGURES = [
    ('fig2_reference_path', _fig_reference_path),
    ('fig3_paths', _fig_paths),
    ('fig4_x_error', lambda ax, s: _fig_error(ax, s, 0, 'x')),
    ('fig5_y_error', lambda ax, s: _fig_error(ax, s, 1, 'y')),
    ('fig6_linear_velocity', lambda ax, s: _fig_velocity(ax, s, 0)),
    ('fig7_angular_velocity', lambda ax, s: _fig_velocity(ax, s, 1)),
]


def _zoom_velocity(ax, s):
    """Limit a velocity plot to the bulk of the data so a start-up spike does not hide it."""
    lo, hi = np.percentile(np.concatenate([ax.lines[0].get_ydata(),
                                           ax.lines[1].get_ydata()]), [1, 99])
    pad = 0.2 * (hi - lo) + 1e-3
    ax.set_ylim(lo - pad, hi + pad)


def write_figures(series, out_dir, title='', paper=True):
    """
    Write Figs. 2-7 and ``overview.png`` into ``out_dir``; return the file paths.

    ``paper=False``: ``overview.png`` alone (it holds every panel of Figs. 2-7), about a
    seventh of the drawing time: for bags of many robots.
    """
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for name, draw in PAPER_FIGURES if paper else ():
        fig, ax = plt.subplots(figsize=(6.0, 4.5))
        draw(ax, series)
        if 'velocity' in name:
            _zoom_velocity(ax, series)
        if title:
            fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        path = os.path.join(out_dir, name + '.png')
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
        paths.append(path)
    paths.append(write_overview(series, os.path.join(out_dir, 'overview.png'), title))
    return paths


def write_overview(series, path, title=''):
    """One figure: paths, errors, velocities, wrench and adaptation state."""
    fig, axes = plt.subplots(3, 3, figsize=(15, 11))
    _fig_paths(axes[0, 0], series)
    _fig_error(axes[0, 1], series, 0, 'x')
    _fig_error(axes[0, 2], series, 1, 'y')
    _fig_velocity(axes[1, 0], series, 0)
    _zoom_velocity(axes[1, 0], series)
    _fig_velocity(axes[1, 1], series, 1)
    _zoom_velocity(axes[1, 1], series)
    t = series['t']
    ax = axes[1, 2]
    ep = np.hypot(series['ref_pose'][:, 0] - series['pose'][:, 0],
                  series['ref_pose'][:, 1] - series['pose'][:, 1])
    ax.semilogy(t, np.maximum(ep, 1e-9), **ROBOT_STYLE)
    ax.set_title('position error norm')
    ax.set_xlabel('t [s]')
    ax.set_ylabel('||p_r - p|| [m]')
    ax.grid(True, which='both', alpha=0.3)
    ax = axes[2, 0]
    if series.get('wrench') is not None:
        ax.plot(t, series['wrench'][:, 0], label='F [N]', color='tab:red', linewidth=1.0)
        ax.plot(t, series['wrench'][:, 1], label='N [N m]', color='tab:green', linewidth=1.0)
        ax.legend(loc='best', fontsize=8)
    ax.set_title('control wrench (taubar)')
    ax.set_xlabel('t [s]')
    ax.grid(True, alpha=0.3)
    ax = axes[2, 1]
    ev = series['v_c'] - series['twist']
    ax.semilogy(t, np.maximum(np.hypot(ev[:, 0], ev[:, 1]), 1e-12), **ROBOT_STYLE)
    ax.set_title('velocity error ||v_c - v||')
    ax.set_xlabel('t [s]')
    ax.grid(True, which='both', alpha=0.3)
    ax = axes[2, 2]
    if series.get('mu_hat') is not None:
        for i in range(4):
            ax.plot(t, series['mu_hat'][:, i], label=f'mu_hat_{i}', linewidth=1.0)
        ax.legend(loc='best', fontsize=8)
    ax.set_title('adaptation state mu_hat (eq. 20)')
    ax.set_xlabel('t [s]')
    ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    # fixed margins for this fixed grid: tight_layout drew the whole figure once more to
    # measure it (3.4 s of a 5-robot report's 4.6 s per robot, here)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.05, top=0.93 if title else 0.95,
                        wspace=0.28, hspace=0.32)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
