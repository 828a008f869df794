# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Disturbances the model lacks: steps and sinusoids found in the residual and modelled.

A step or a sinusoidal disturbance leaves a large, structured residual, which in closed loop
biases least squares (the controller's reaction moves the regressors with it). Such
components are found in the residual (a step by the residual it removes at every candidate
time at once, :func:`step_candidate`; a sinusoid by the periodogram, refined by a bounded
scalar search), added to the model as columns (a step's time and a sinusoid's frequency
refined on the whole model), and reported (:func:`components`).
"""

from dataclasses import dataclass
import math

import numpy as np
import scipy.linalg
import scipy.optimize

from .model import Estimate
from .regression import _times
from .statistics import gram as _gram, least_squares, remainder, weighted_fit


@dataclass(frozen=True)
class Component:
    """
    A disturbance that the residual showed and that was added to the model (not eq. 12's).

    ``kind`` is ``'step'`` (``at``: its time [s] after the run's first sample) or ``'sinusoid'``
    (``at``: its frequency [Hz]); ``force`` and ``torque`` are the step's size or the
    sinusoid's amplitude in each channel, as :class:`Estimate`.
    """

    kind: str
    at: float
    force: Estimate
    torque: Estimate

    def describe(self):
        """Return one line: what was found, where, and how large."""
        where = f'{self.at:.2f} s after the start' if self.kind == 'step' else \
            f'of {self.at:.4g} Hz'
        f, n = self.force, self.torque
        return (f'{self.kind} {where}: {f.value:.3g} N (+-{f.high - f.value:.2g}), '
                f'{n.value:.3g} N m (+-{n.high - n.value:.2g})')


def step_candidate(res, xw, kernel, t, n, margin=0.05):
    """
    Return ``(gain, time)`` of the step ``[t >= t*]`` that the model lacks most.

    ``res`` (2n) is the weighted residual of the weighted regressor ``xw``. Adding a step
    column ``s`` (filtered as the other columns) to least squares removes
    ``(r^T s)^2 / ||s - P s||^2`` (``P`` the projection on ``xw``'s columns: what of the step
    the model explains already) of the residual. For every ``t*`` at once: ``r^T s`` and
    ``xw^T s`` are tail sums of the filtered ``r`` and ``xw`` (the filter is symmetric), and
    ``||s||^2`` is the tail's length; each channel's gain is summed. ``t*`` keeps
    ``margin`` of the run on either side.
    """
    k = np.arange(int(margin * n), int((1.0 - margin) * n))
    if len(k) == 0:
        return 0.0, None
    g_inv = scipy.linalg.pinvh(_gram(xw), rtol=1e-12, check_finite=False)
    gain = np.zeros(len(k))
    for c in (0, 1):
        rows = slice(c * n, (c + 1) * n)
        rf = np.convolve(res[rows], kernel, mode='same')
        xf = np.column_stack([np.convolve(xw[rows, j], kernel, mode='same')
                              for j in range(xw.shape[1])])
        tail_r = np.cumsum(rf[::-1])[::-1][k]
        tail_x = np.cumsum(xf[::-1], axis=0)[::-1][k]
        explained = np.einsum('ij,jk,ik->i', tail_x, g_inv, tail_x)
        left = np.maximum((n - k) - explained, 1e-9 * n)
        gain += tail_r ** 2 / left
    i = int(np.argmax(gain))
    return float(gain[i]), float(t[k[i]])


def _sine_gain(res, t, n, f):
    """Return how much of ``res`` (both channels) a sinusoid of ``f`` Hz explains."""
    a = 2.0 * math.pi * f * t
    sn, cs = np.sin(a), np.cos(a)
    g = np.array([[np.sum(sn * sn), np.sum(sn * cs)], [np.sum(sn * cs), np.sum(cs * cs)]])
    gain = 0.0
    for c in (0, 1):
        r = res[c * n:(c + 1) * n]
        b = np.array([np.sum(sn * r), np.sum(cs * r)])
        gain += float(b @ np.linalg.solve(g, b))
    return gain


def sine_candidate(res, t, n, f_lo, f_hi):
    """
    Return ``(gain, frequency)`` of the sinusoid that explains most of ``res``.

    The periodogram of both channels (each row on its time's place in a uniform grid, the
    rows left out as zeros; zero-padded 8 times) gives the peak in ``[f_lo, f_hi]``; a
    bounded scalar search (``scipy.optimize.minimize_scalar``) of the gain on the exact times
    refines it within the periodogram's bin.
    """
    dt = float(np.median(np.diff(t)))
    slot = np.rint((t - t[0]) / dt).astype(int)
    length = int(slot[-1]) + 1
    size = 8 * (1 << int(math.ceil(math.log2(length))))
    freqs = np.fft.rfftfreq(size, dt)
    power = 0.0
    for c in (0, 1):
        grid = np.zeros(length)
        grid[slot] = res[c * n:(c + 1) * n]
        power = power + np.abs(np.fft.rfft(grid, size)) ** 2
    band = (freqs >= f_lo) & (freqs <= f_hi)
    if not np.any(band):
        return 0.0, None
    i = int(np.flatnonzero(band)[np.argmax(power[band])])
    step = freqs[1] - freqs[0]
    a, b = max(f_lo, freqs[i] - step), min(f_hi, freqs[i] + step)
    best = scipy.optimize.minimize_scalar(lambda f: -_sine_gain(res, t, n, f), bounds=(a, b),
                                          method='bounded', options={'xatol': 1e-9 * b})
    f = float(best.x)
    return _sine_gain(res, t, n, f), f


def _component_columns(reg, kind, at):
    """Return the filtered columns ``(2n, k)`` of a step or a sinusoid, one set per channel."""
    n = reg.n
    if kind == 'step':
        raw = [reg.column(lambda t: (t >= at).astype(float))]
    else:
        raw = [reg.column(lambda t: np.sin(2 * math.pi * at * t)),
               reg.column(lambda t: np.cos(2 * math.pi * at * t))]
    cols = np.zeros((2 * n, 2 * len(raw)))
    for i, col in enumerate(raw):
        cols[:n, i] = col
        cols[n:, len(raw) + i] = col
    return cols


def _max_inflation(X, new, n):
    """
    Return the largest variance inflation of the columns ``new`` against ``X`` (own rows).

    The first half of ``new`` is used in the F rows, the second in the N rows. Centred
    (``||x - mean(x)||^2`` over what ``X``, which holds the constants, leaves of ``x``): a
    step is not "explained" by the constant it differs from.
    """
    half = new.shape[1] // 2
    worst = 0.0
    for j in range(new.shape[1]):
        rows = np.zeros(2 * n, dtype=bool)
        if j < half:
            rows[:n] = True
        else:
            rows[n:] = True
        both = np.hstack([X, new[:, j:j + 1]])
        e = remainder(both, rows, both.shape[1] - 1)
        xj = new[rows, j]
        centred = xj - xj.mean()
        worst = max(worst, float(np.sum(centred * centred)) / e if e > 0.0 else math.inf)
    return worst


def _refine_frequency(reg, X, f, groups, confidence, iterations=5):
    """
    Refine a sinusoid's frequency by Gauss-Newton on the whole model (its columns included).

    The periodogram's peak is found on the residual of the model without the sinusoid, part
    of which the other columns absorbed; a frequency off by ``df`` leaves a residual
    growing as ``2 pi df t`` (a next "sinusoid" beside it). ``d/df (a sin + b cos) =
    2 pi t (a cos - b sin)`` linearises the fit in ``f``.
    """
    n = reg.n
    for _ in range(iterations):
        cols = _component_columns(reg, 'sinusoid', f)
        fit, _ = weighted_fit(np.hstack([X, cols]), reg.y, n, groups, 'iid', confidence)
        a_f, b_f, a_n, b_n = fit.theta[-4:]
        om = 2.0 * math.pi * f
        d_f = reg.column(lambda t: 2.0 * math.pi * t * (a_f * np.cos(om * t)
                                                        - b_f * np.sin(om * t)))
        d_n = reg.column(lambda t: 2.0 * math.pi * t * (a_n * np.cos(om * t)
                                                        - b_n * np.sin(om * t)))
        aug = np.hstack([X, cols, np.concatenate([d_f, d_n])[:, None]])
        step = float(weighted_fit(aug, reg.y, n, groups, 'iid', confidence)[0].theta[-1])
        if not math.isfinite(step):
            break
        # never further than a periodogram bin (the search's resolution)
        span = 1.0 / max(reg.t[-1] - reg.t[0], 1e-9)
        f = f + max(-span, min(span, step))
        if abs(step) < 1e-9 * f:
            break
    return f


def _large_enough(reg, X, cols, groups, confidence, min_size):
    """Whether a component's size (a step, an amplitude) is ``min_size`` of a channel's RMS."""
    n = reg.n
    fit, _ = weighted_fit(np.hstack([X, cols]), reg.y, n, groups, 'iid', confidence)
    coef = fit.theta[X.shape[1]:]
    half = len(coef) // 2
    for c, part in enumerate((coef[:half], coef[half:])):
        rows = reg.y[c * n:(c + 1) * n]
        if math.hypot(*part) >= min_size * float(np.sqrt(np.mean(rows * rows))):
            return True
    return False


def components(reg, groups, confidence, max_components, min_share, max_inflation,
               min_size=0.01):
    """
    Find the steps and sinusoids of the residual that the model lacks (greedy, largest first).

    A candidate is kept when it explains at least ``min_share`` of the weighted residual's
    sum of squares, its columns are not mostly the motion's own (variance inflation
    against the model's columns below ``max_inflation``: a residual at the excitation's
    frequencies is a model error, not a disturbance), and it is not negligible (a step or an
    amplitude of at least ``min_size`` of a channel's RMS force). Returns
    ``[(kind, at), ...]``.
    """
    n = reg.n
    found = []
    X = reg.X
    f_lo = 3.0 / max(reg.t[-1] - reg.t[0], 1e-9)
    f_hi = 0.5 / reg.dt
    for _ in range(max_components):
        fit, wts = weighted_fit(X, reg.y, n, groups, 'iid', confidence)
        res = (reg.y - _times(X, fit.theta)) * wts
        rss = float(np.sum(res * res))
        candidates = [(*step_candidate(res, X * wts[:, None], reg.kernel, reg.t, n), 'step'),
                      (*sine_candidate(res, reg.t, n, f_lo, f_hi), 'sinusoid')]
        added = False
        for gain, at, kind in sorted(candidates, key=lambda c: -c[0]):
            if at is None or gain < min_share * rss:
                continue
            if kind == 'sinusoid':
                at = _refine_frequency(reg, X, at, groups, confidence)
            cols = _component_columns(reg, kind, at)
            if _max_inflation(X, cols, n) > max_inflation:
                continue
            if not _large_enough(reg, X, cols, groups, confidence, min_size):
                continue
            found.append((kind, at))
            X = np.hstack([X, cols])
            added = True
            break
        if not added:
            break
    if found:
        found = _refine_all(reg, found, groups, confidence)
        X = np.hstack([reg.X] + [_component_columns(reg, kind, at) for kind, at in found])
    return found, X


def _refine_all(reg, found, groups, confidence, passes=2):
    """
    Refine every component with all the others in the model (each was found without the later).

    A sinusoid's frequency by :func:`_refine_frequency`; a step's time over the neighbouring
    intervals (the filter's half-width either side), by the whole model's residual.
    """
    n = reg.n
    found = list(found)
    half = len(reg.kernel) // 2
    for _ in range(passes):
        for i, (kind, at) in enumerate(found):
            others = [_component_columns(reg, k, a) for j, (k, a) in enumerate(found) if j != i]
            X = np.hstack([reg.X] + others)
            if kind == 'sinusoid':
                found[i] = (kind, _refine_frequency(reg, X, at, groups, confidence))
                continue
            # compare the candidates in the weights of the current step's fit
            _, wts = weighted_fit(np.hstack([X, _component_columns(reg, 'step', at)]),
                                  reg.y, n, groups, 'iid', confidence)
            xw, yw = X * wts[:, None], reg.y * wts

            def rss(k):
                col = _component_columns(reg, 'step', float(reg.t_raw[k])) * wts[:, None]
                aug = np.hstack([xw, col])
                r = least_squares(aug, yw, None, 'iid', confidence).residual
                return float(np.sum(r * r))

            k0 = int(np.argmin(np.abs(reg.t_raw - at)))
            ks = range(max(0, k0 - half), min(len(reg.t_raw), k0 + half + 1), 2)
            best = min((rss(k), k) for k in ks)
            for k in (best[1] - 1, best[1] + 1):   # the odd neighbours of the best even one
                if 0 <= k < len(reg.t_raw):
                    best = min(best, (rss(k), k))
            # the step's time: the start of the first interval it acts in
            k = best[1]
            best = (best[0], float(reg.t_raw[k] - 0.5 * (reg.t_raw[k] - reg.t_raw[max(k - 1, 0)])))
            found[i] = (kind, best[1])
    return found
