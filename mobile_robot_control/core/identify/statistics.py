# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Least squares with confidence intervals, and what the columns leave of each other.

``intervals='blocks'`` (the default of :func:`.estimates.identify`) is the delete-one-block
jackknife over contiguous blocks of ``block_s`` seconds: the residuals may be correlated
within a block (the filter correlates neighbouring rows) and are assumed independent between
blocks; the quantile is Student's t with ``B - 1`` degrees of freedom (``scipy.stats.t``).
``intervals='iid'`` is the textbook ``s^2 (X^T X)^-1`` with ``n - p`` degrees of freedom,
which assumes independent residuals and is optimistic here (``test_core_identify.py``
measures the coverage of both).

A solve works on the normal matrix of the column-equilibrated regressor (each column scaled
to unit norm, which keeps its condition number that of the scaled regressor squared),
summed in numpy (:func:`gram`), with one step of iterative refinement: a threaded BLAS call
on these tall, thin matrices (a QR, an SVD) waits for its threads on a loaded machine, 5
times as long as the same call on one thread (measured on 2 shared cores). The small matrix
is scipy's: its pseudo-inverse (``scipy.linalg.pinvh``) and null space
(``scipy.linalg.null_space``) at a relative threshold ``RCOND`` of the largest eigenvalue.
"""

from dataclasses import dataclass
import math

import numpy as np
import scipy.linalg
import scipy.stats

from .model import F_COLUMNS, IdentificationError, INTERVALS, N_COLUMNS, NAMES
from .regression import _times

# eigenvalues of the normal matrix below this share of the largest are a rank deficiency
# (singular values of the regressor below 1e-5 of its largest)
RCOND = 1e-10


@dataclass(frozen=True)
class LeastSquares:
    """
    A least-squares fit: ``theta``, its covariance, the residuals and the quantile used.

    ``undetermined``: per parameter, whether the data leave it free (infinite variance).
    """

    theta: np.ndarray
    cov: np.ndarray
    residual: np.ndarray
    quantile: float
    dof: float
    undetermined: np.ndarray = None


def t_quantile(p, dof):
    """
    Return Student's t quantile ``p`` with ``dof`` degrees of freedom (the normal's at inf).

    >>> round(t_quantile(0.975, 10), 3), round(t_quantile(0.975, math.inf), 3)
    (2.228, 1.96)
    """
    return float(scipy.stats.norm.ppf(p) if math.isinf(dof) else scipy.stats.t.ppf(p, dof))


def gram(a, b=None):
    """Return ``a^T b`` (``a^T a`` by default) summed in numpy, not in BLAS (see above)."""
    b = a if b is None else b
    return np.einsum('ij,ik->jk', a, b) if b.ndim == 2 else np.einsum('ij,i->j', a, b)


def _solve(g, moment, rcond):
    """Return ``(g^+, g^+ moment, null space of g)`` at ``rcond`` of ``g``'s largest eigenvalue."""
    g_inv = scipy.linalg.pinvh(g, rtol=rcond, check_finite=False)
    return g_inv, g_inv @ moment, scipy.linalg.null_space(g, rcond=rcond)


def least_squares(X, y, groups=None, intervals='blocks', confidence=0.95, rcond=RCOND):
    """
    Solve ``min ||y - X theta||`` and return a :class:`LeastSquares` with the covariance.

    The normal equations of the column-equilibrated ``X`` (module docstring); directions
    whose eigenvalue is below ``rcond`` of the largest are left out (a zero column,
    collinear columns): the parameters they involve are ``undetermined``, get the
    minimum-norm value and an infinite variance. ``intervals='iid'``: ``s^2 (X^T X)^-1``,
    ``s^2 = ||r||^2 / (n - p)``, Student's t with ``n - p`` degrees of freedom.
    ``'blocks'``: the delete-one-block jackknife over the row ``groups`` (an integer label
    per row: contiguous time blocks), ``(B - 1) / B sum_b (theta_-b - mean)^2``, t with
    ``B - 1`` degrees of freedom. It stays honest where the plain cluster sandwich does not:
    when one block (a start-up transient) carries most of what the run says about a
    parameter, the fit follows that block, its residual shrinks, and the sandwich with it;
    without the block the estimate moves as far as it is uncertain.
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    n, p = X.shape
    if n <= p:
        raise IdentificationError(f'{n} rows for {p} parameters')
    if intervals not in INTERVALS:
        raise ValueError(f'intervals must be one of {", ".join(INTERVALS)}, got {intervals!r}')
    norms = np.sqrt(np.einsum('ij,ij->j', X, X))
    scale = np.where(norms > 0.0, norms, 1.0)
    xs = X / scale
    g = gram(xs)
    g_inv, theta_s, null = _solve(g, gram(xs, y), rcond)
    theta_s = theta_s + g_inv @ gram(xs, y - _times(xs, theta_s))
    undetermined = np.any(np.abs(null) > 1e-6, axis=1) if null.size else np.zeros(p, bool)
    theta = theta_s / scale
    res = y - _times(X, theta)
    if intervals == 'iid':
        dof = n - p
        xtx_inv = g_inv / np.outer(scale, scale)
        cov = xtx_inv * float(np.sum(res * res)) / dof
    else:
        if groups is None:
            raise ValueError("intervals='blocks' needs the row groups")
        labels, inverse = np.unique(groups, return_inverse=True)
        b = len(labels)
        if b < 2:
            raise IdentificationError('one block only: a longer run or shorter blocks')
        moment = gram(xs, y)
        loo = np.empty((b, p))
        for i in range(b):
            rows = inverse == i
            sub = xs[rows]
            # what the other blocks do not determine moves (far), the rest does not
            loo[i] = _solve(g - gram(sub), moment - gram(sub, y[rows]), rcond)[1]
        dev = (loo - loo.mean(axis=0)) / scale
        cov = dev.T @ dev * ((b - 1.0) / b)
        dof = b - 1
    if np.any(undetermined):
        cov = cov.copy()
        cov[undetermined, :] = 0.0
        cov[:, undetermined] = 0.0
        cov[undetermined, undetermined] = np.inf
    return LeastSquares(theta, cov, res, t_quantile(0.5 + 0.5 * confidence, dof), dof,
                        undetermined)


def scaled_condition_number(X):
    """Return the condition number of ``X`` with each column scaled to unit norm."""
    norms = np.sqrt(np.einsum('ij,ij->j', X, X))
    if np.any(norms == 0.0):
        return math.inf
    return float(math.sqrt(np.linalg.cond(gram(X / norms))))


def remainder(X, rows, j):
    """
    Return ``||x_j - proj_others x_j||^2`` of column ``j`` over ``rows`` of ``X``.

    The others are every column of ``X`` not zero on ``rows`` (a collinear set of others is
    fine); 0 for a column that is zero there or a combination of the others.
    """
    sub = X[rows]
    xj = sub[:, j]
    if not np.any(xj != 0.0):
        return 0.0
    used = np.any(sub != 0.0, axis=0)
    used[j] = False
    others = sub[:, used]
    if others.shape[1] == 0:
        return float(xj @ xj)
    norms = np.sqrt(np.einsum('ij,ij->j', others, others))
    scaled = others / norms
    # the Schur complement of the others' normal matrix (a pseudo-inverse: collinear is fine)
    g_jo = gram(scaled, xj)
    g_inv = scipy.linalg.pinvh(gram(scaled), rtol=1e-12, check_finite=False)
    return max(float(xj @ xj - g_jo @ g_inv @ g_jo), 0.0)


def column_parts(X, n):
    """
    Return, per parameter of :data:`.model.NAMES`, what the other columns leave of its column.

    Over the rows of the column's channels (F: rows ``< n``, N: rows ``>= n``), against every
    other column used there (a disturbance found in the residual included): the RMS of the
    remainder and the inflation ``||x_j||^2 / ||remainder||^2`` (the variance inflation
    factor, uncentred: the constant is a column like the others).
    """
    p = len(NAMES)
    rms_perp = np.zeros(p)
    inflation = np.zeros(p)
    for j in range(p):
        rows = np.zeros(2 * n, dtype=bool)
        rows[:n] = j in F_COLUMNS
        rows[n:] = j in N_COLUMNS
        e = remainder(X, rows, j)
        xj = X[rows, j]
        rms_perp[j] = math.sqrt(e / len(xj))
        inflation[j] = float(np.sum(xj * xj)) / e if e > 0.0 else math.inf
    return rms_perp, inflation


def weighted_fit(X, y, n, groups, intervals, confidence):
    """
    Fit once unweighted, then with each channel divided by its residual RMS.

    ``F`` in N and ``N`` in N m are not commensurable; a channel that the first fit
    explains exactly (no residual) keeps the other's weight.
    """
    first = least_squares(X, y, groups, 'iid', confidence)
    rms = [float(np.sqrt(np.mean(first.residual[:n] ** 2))),
           float(np.sqrt(np.mean(first.residual[n:] ** 2)))]
    scale = max(rms)
    if not scale > 0.0:
        rms, scale = [1.0, 1.0], 1.0
    wts = np.concatenate([np.full(n, 1.0 / max(rms[0], 1e-12 * scale)),
                          np.full(n, 1.0 / max(rms[1], 1e-12 * scale))])
    return least_squares(X * wts[:, None], y * wts, groups, intervals, confidence), wts


def blocks(t, block_s):
    """Return the block label of each row of both channels: ``block_s`` seconds each."""
    labels = np.floor((t - t[0]) / block_s).astype(int)
    # a last block much shorter than the others joins the one before it
    if labels[-1] > 0 and np.sum(labels == labels[-1]) < 0.5 * np.sum(labels == 0):
        labels[labels == labels[-1]] -= 1
    return np.concatenate([labels, labels])
