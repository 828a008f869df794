# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Identification of the reduced model (paper eq. 12) from a recorded run, by least squares.

With ``Mbar = diag(m, I + m d^2)`` and ``Vbar v = (-m d w^2, m d v w)``, eq. 12 with the
plant's friction and a constant disturbance is linear in
``theta = (m, m d, I + m d^2, f_v1, f_c1, c_1, f_v2, f_c2, c_2)`` (DESIGN section 10)::

    F = m vdot - (m d) w^2 + f_v1 v + f_c1 s(v) + c_1
    N = (I + m d^2) wdot + (m d) v w + f_v2 w + f_c2 s(w) + c_2

``s(x) = tanh(x / coulomb_speed)`` is the plant's smoothed sign. ``m d`` is in both rows:
the two are stacked into one least-squares problem. ``d`` alone is ``(m d) / m`` and
``I = (I + m d^2) - (m d)^2 / m``. How the rows are made (:func:`regression`):

* **Interval form.** A command stamped ``t_k`` is held until the next one (a zero-order
  hold), so between two odometry samples ``m (v_k+1 - v_k) / (t_k+1 - t_k)`` equals the
  interval's mean force exactly, and the other terms are their interval means (trapezoidal;
  the smoothed sign's exactly for a twist linear over the interval, :func:`sign_mean`): no
  sample is differentiated across a jump of the input, and no half-period delay is left
  between the force and the acceleration.
* **Filter.** Every column, and ``F``, ``N``, goes through the same zero-phase low-pass
  (a Gaussian FIR, ``cutoff_hz`` at half power): a linear combination of true equations is a
  true equation, so the filter adds no bias and the same (no) delay to every column; it
  removes the measurement noise of the differenced twist above the cut-off (an error in the
  regressors, which biases least squares toward zero) and the model errors above it.
* **Smoothed sign of a noisy twist.** Noise blurs ``s`` around zero speed. A noisy twist
  (its noise estimated from what the input does not explain, :meth:`Regression.
  measured_noise`) is filtered at ``sign_cutoff_hz`` before ``s`` is taken of it, and ``s``
  is averaged over the noise that is left (regression calibration, :func:`sign_mean`).
* **Weights.** Each channel's rows are divided by that channel's residual RMS of a first,
  unweighted fit (``F`` in N and ``N`` in N m are not commensurable).
* **Disturbances the model lacks.** A step or a sinusoidal disturbance leaves a large,
  structured residual, which in closed loop biases least squares (the controller's reaction
  moves the regressors with it). Such components are found in the residual, added to the
  model as columns (a step's time and a sinusoid's frequency refined on the whole model),
  and reported (:func:`identify`, ``disturbances='auto'``).

Confidence intervals (:func:`least_squares`): ``intervals='blocks'`` (the default) is the
delete-one-block jackknife over contiguous blocks of ``block_s`` seconds: the residuals may
be correlated within a block (the filter correlates neighbouring rows) and are assumed
independent between blocks; the quantile is Student's t with ``B - 1`` degrees of freedom.
``intervals='iid'`` is the textbook ``s^2 (X^T X)^-1`` with ``n - p`` degrees of freedom,
which assumes independent residuals and is optimistic here (``test_core_identify.py``
measures the coverage of both). On top of the statistical part, an interval holds the
attenuation that errors in the regressors can cause (``1 / excitation^2`` of the estimate)
and is never narrower than the interval form's resolution (``resolution``, 1e-3 of it).

Identifiability (:func:`identify`): the condition number of the regressor with its columns
scaled to unit norm, and per parameter the flags of :data:`FLAGS`; a flagged parameter is
*not identified*: it gets a warning line, and is left out of the parameter file.
"""

from dataclasses import dataclass, field
import math
from statistics import NormalDist

import numpy as np

# name, meaning, unit: the order of theta
PARAMETERS = (
    ('m', 'mass', 'kg'),
    ('m d', 'mass times the offset d of C', 'kg m'),
    ('I + m d^2', 'yaw inertia about the axle midpoint', 'kg m^2'),
    ('f_v1', 'viscous friction, forward', 'N s/m'),
    ('f_c1', 'Coulomb friction, forward', 'N'),
    ('c_1', 'constant disturbance force', 'N'),
    ('f_v2', 'viscous friction, yaw', 'N m s'),
    ('f_c2', 'Coulomb friction, yaw', 'N m'),
    ('c_2', 'constant disturbance torque', 'N m'),
)
NAMES = tuple(p[0] for p in PARAMETERS)
UNITS = dict((p[0], p[2]) for p in PARAMETERS)
# the columns of theta that belong to each row: F rows, N rows
F_COLUMNS = (0, 1, 3, 4, 5)
N_COLUMNS = (1, 2, 6, 7, 8)
# parameters whose size must be known to a fraction (the others may well be zero)
RELATIVE = ('m', 'm d', 'I + m d^2', 'f_v1', 'f_c1', 'f_v2', 'f_c2')
POSITIVE = ('m', 'I + m d^2')
NONNEGATIVE = ('f_v1', 'f_c1', 'f_v2', 'f_c2')
FLAGS = {
    'not excited': 'the run hardly moves this column: the measurement noise of the twist is a '
                   'large share of what is left of it once the other columns have explained '
                   'what they can',
    'collinear': 'its column is nearly a combination of the others (variance inflation above '
                 'max_inflation)',
    'uncertain': 'its confidence interval is wider than max_relative_error of the estimate',
    'non-physical': 'its interval lies entirely where the parameter cannot be (a negative mass, '
                    'inertia or friction)',
}
HOLDS = ('forward', 'backward')
INTERVALS = ('blocks', 'iid')


class IdentificationError(ValueError):
    """Data that cannot be identified from (too short, not finite, no input): one line."""


# --- signals ----------------------------------------------------------------------------------

def smooth_sign(x, coulomb_speed):
    """Return the plant's smoothed sign ``tanh(x / coulomb_speed)`` (eq. 12's friction)."""
    return np.tanh(np.asarray(x, dtype=float) / coulomb_speed)


def sign_mean(x, coulomb_speed, blur=0.0):
    """
    Return the mean of ``s(x(t))`` over each interval between samples, ``x`` linear in it.

    ``c (ln cosh(x_1 / c) - ln cosh(x_0 / c)) / (x_1 - x_0)`` with ``c = coulomb_speed``: the
    trapezoidal mean errs where ``x`` crosses zero within an interval (``s`` turns over in
    ``x ~ c``, a step of the twist at a control rate).

    ``blur > 0``: ``x`` is a measurement with Gaussian noise of that std; the result is then
    ``E[s(true) | x]`` for a true value spread as flat over a few ``blur`` around ``x``
    (regression calibration: least squares on it is unbiased where ``s(x)`` itself, less
    blurred than the truth it stands for, is not), by 24-point Gauss-Hermite quadrature.

    >>> [round(float(m), 6) for m in sign_mean(np.array([-1.0, 1.0, 1.0]), 0.01)]
    [0.0, 1.0]
    >>> round(float(sign_mean(np.array([0.01, 0.01]), 0.01, blur=0.01)[0]), 4)
    0.5705
    """
    x = np.asarray(x, dtype=float)
    if blur <= 0.0:
        return _sign_mean(x / coulomb_speed)
    nodes, weights = np.polynomial.hermite.hermgauss(24)
    out = np.zeros(len(x) - 1)
    for u, wt in zip(nodes, weights):
        out += wt * _sign_mean((x - math.sqrt(2.0) * blur * u) / coulomb_speed)
    return out / math.sqrt(math.pi)


def _sign_mean(x):
    x0, x1 = x[:-1], x[1:]
    dx = x1 - x0
    with np.errstate(invalid='ignore', divide='ignore'):
        exact = (_log_cosh(x1) - _log_cosh(x0)) / dx
    return np.where(np.abs(dx) < 1e-6, np.tanh(0.5 * (x0 + x1)), exact)


def _log_cosh(x):
    """Return ``ln cosh(x)`` without overflow: ``|x| + ln(1 + e^(-2|x|)) - ln 2``."""
    a = np.abs(x)
    return a + np.log1p(np.exp(-2.0 * a)) - math.log(2.0)


def gaussian_kernel(cutoff_hz, dt):
    """
    Return the taps of a zero-phase Gaussian low-pass of half-power frequency ``cutoff_hz``.

    ``|H(f)|^2 = exp(-4 pi^2 sigma^2 f^2)`` with ``sigma = sqrt(ln 2) / (2 pi cutoff_hz)``
    seconds, sampled every ``dt`` and cut at ``4 sigma``; the taps sum to 1.

    >>> k = gaussian_kernel(2.0, 0.01)
    >>> len(k), round(float(k.sum()), 12), bool(k[0] == k[-1])
    (55, 1.0, True)
    """
    sigma = math.sqrt(math.log(2.0)) / (2.0 * math.pi * cutoff_hz)
    half = max(1, int(math.ceil(4.0 * sigma / dt)))
    x = np.arange(-half, half + 1) * dt / sigma
    taps = np.exp(-0.5 * x * x)
    return taps / taps.sum()


def lowpass(x, kernel):
    """
    Filter the columns of ``x`` (axis 0) with the symmetric ``kernel``, without padding.

    The result is ``len(kernel) - 1`` rows shorter: row ``i`` is centred on input row
    ``i + len(kernel) // 2`` (zero phase: the same delay, none, on every column).
    """
    x = np.asarray(x, dtype=float)
    if x.ndim == 1:
        return np.convolve(x, kernel, mode='valid')
    return np.column_stack([np.convolve(x[:, j], kernel, mode='valid')
                            for j in range(x.shape[1])])


def held_average(t, t_u, u, hold='forward', max_gap_s=None):
    """
    Return the mean over each interval ``[t_k, t_k+1]`` of a piecewise-constant input.

    ``u`` (shape ``(M,)`` or ``(M, n)``) is sampled at the increasing times ``t_u``.
    ``hold='forward'``: ``u_i`` acts from ``t_u_i`` until ``t_u_i+1`` (a command, which a
    plant holds from its stamp on); ``'backward'``: ``u_i`` is what acted over the period that
    ends at ``t_u_i`` (a measured wheel effort, as ``joint_states`` reports it). Returns the
    means, shape ``(K - 1, ...)``, and a mask of the intervals that the input covers (not
    before its first sample, nor more than ``max_gap_s`` past its last one: by default the
    median spacing of ``t_u``).
    """
    t = np.asarray(t, dtype=float)
    t_u = np.asarray(t_u, dtype=float)
    u = np.asarray(u, dtype=float)
    if len(t_u) < 2:
        raise IdentificationError('the input has fewer than two samples')
    if max_gap_s is None:
        max_gap_s = float(np.median(np.diff(t_u)))
    if hold == 'backward':
        # u_i acted over [t_u_i-1, t_u_i]: a forward hold from t_u_i-1 of the next value
        start, values, end = t_u[:-1], u[1:], t_u[-1]
    elif hold == 'forward':
        start, values, end = t_u, u, t_u[-1] + max_gap_s
    else:
        raise ValueError(f'hold must be one of {", ".join(HOLDS)}, got {hold!r}')
    span = np.diff(np.append(start, end))
    shape = (-1,) + (1,) * (values.ndim - 1)
    cumulative = np.concatenate([np.zeros((1,) + values.shape[1:]),
                                 np.cumsum(values * span.reshape(shape), axis=0)])

    def integral(x):
        i = np.clip(np.searchsorted(start, x, side='right') - 1, 0, len(start) - 1)
        return cumulative[i] + values[i] * (np.minimum(x, end) - start[i]).reshape(shape)

    lo, hi = t[:-1], t[1:]
    mean = (integral(hi) - integral(lo)) / (hi - lo).reshape(shape)
    covered = (lo >= start[0]) & (hi <= end + 1e-9 * max(1.0, abs(end)))
    return mean, covered


def noise_std(x):
    """
    Estimate the std of white measurement noise on a sampled signal from its 2nd differences.

    ``var(x_k+1 - 2 x_k + x_k-1) = 6 sigma^2`` for white noise; a smooth signal adds little at
    a control rate (what it adds is counted as noise: the estimate errs high).
    """
    d2 = np.diff(np.asarray(x, dtype=float), 2)
    return float(np.sqrt(np.mean(d2 * d2) / 6.0)) if len(d2) else 0.0


# --- the regression ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Regression:
    """
    The stacked, filtered rows of eq. 12 in regression form: ``y = X theta + r``.

    Rows ``0 .. n-1`` are the F channel, rows ``n .. 2n-1`` the N channel, at the times
    ``t`` (centres of the intervals); ``noise`` is the std of each column's part that the
    twist's measurement noise contributes (an estimate, see :func:`noise_std`).
    """

    X: np.ndarray
    y: np.ndarray
    t: np.ndarray
    noise: np.ndarray
    twist_noise: tuple
    dt: float
    t_raw: np.ndarray = field(repr=False, default=None)
    kernel: np.ndarray = field(repr=False, default=None)
    keep: np.ndarray = field(repr=False, default=None)
    raw: np.ndarray = field(repr=False, default=None)

    @property
    def n(self):
        """Rows per channel."""
        return len(self.t)

    def measured_noise(self, theta):
        """
        Estimate the twist's measurement noise ``(v, w)`` from the unfiltered rows' residual.

        What the input ``(F, N)`` does not explain of the differenced twist, above the
        filter's band, is measurement noise: the motion follows the input (the controller's
        chatter included) and the noise does not. With ``theta`` a first fit, the F row's
        residual there is ``m`` times the differenced noise of ``v`` (the N row's,
        ``I + m d^2`` times that of ``w``); a channel whose inertia is not positive keeps
        :func:`noise_std`'s estimate.
        """
        raw = self.raw
        k = len(self.kernel)
        # the high-pass complement of the filter, applied to a differenced white noise
        response = np.convolve(-self.kernel, [1.0, -1.0]) / self.dt
        response[k // 2:k // 2 + 2] += np.array([1.0, -1.0]) / self.dt
        gain = float(np.sqrt(np.sum(response * response)))
        out = list(self.twist_noise)
        for c, (cols, j_inertia) in enumerate(((F_COLUMNS, 0), (N_COLUMNS, 2))):
            inertia = float(theta[j_inertia])
            if inertia <= 0.0:
                continue
            block = raw[:, 5 * c:5 * c + 5]
            res = raw[:, 10 + c] - _times(block, np.asarray(theta)[list(cols)])
            high = res[k // 2:len(res) - k // 2] - lowpass(res, self.kernel)
            high = high[np.isfinite(high)]
            if len(high):
                out[c] = float(np.sqrt(np.mean(high * high))) / (inertia * gain)
        return tuple(out)

    def column(self, fn):
        """Return ``fn`` of the intervals' centre times, filtered as the columns are: ``(n,)``."""
        return lowpass(fn(self.t_raw), self.kernel)[self.keep]


def regression(t, twist, t_u, wrench, coulomb_speed=0.01, cutoff_hz=2.0, hold='forward',
               sign_cutoff_hz=10.0, twist_noise=None, sign_calibration=True):
    """
    Build the rows of eq. 12 in regression form (module docstring) from a run.

    ``t`` (K,) and ``twist`` (K, 2): the measured ``(v, w)`` at increasing times [s];
    ``t_u`` (M,) and ``wrench`` (M, 2): the input ``(F, N)`` [N, N m] with its ``hold``
    (:func:`held_average`). Only the intervals the input covers are used; they must be one
    contiguous stretch. ``twist_noise``: the std of the twist's white measurement noise
    ``(v, w)``, by default :func:`noise_std`'s estimate; the smoothed sign is averaged over
    what the ``sign_cutoff_hz`` filter leaves of it (:func:`sign_mean`) unless
    ``sign_calibration`` is false. Returns a :class:`Regression`.
    """
    t = np.asarray(t, dtype=float)
    twist = np.asarray(twist, dtype=float)
    if t.ndim != 1 or twist.shape != (len(t), 2) or len(t) < 3:
        raise IdentificationError('expected at least 3 twist samples (v, w)')
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(twist))):
        raise IdentificationError('the twist is not finite')
    if np.any(np.diff(t) <= 0.0):
        raise IdentificationError('the twist samples are not in increasing time order')
    wrench = np.asarray(wrench, dtype=float)
    if not np.all(np.isfinite(wrench)):
        raise IdentificationError('the wrench is not finite')
    u, covered = held_average(t, t_u, wrench, hold)
    idx = np.flatnonzero(covered)
    if len(idx) == 0:
        raise IdentificationError('the input covers no interval of the twist')
    first, last = int(idx[0]), int(idx[-1])
    if len(idx) != last - first + 1:
        raise IdentificationError('the input has gaps: identify a stretch without them')
    # intervals first..last use samples first..last+1
    ts = t[first:last + 2]
    v, w = twist[first:last + 2, 0], twist[first:last + 2, 1]
    u = u[first:last + 1]
    dts = np.diff(ts)
    dt = float(np.median(dts))
    kernel = gaussian_kernel(cutoff_hz, dt)
    if len(u) < 3 * len(kernel):
        raise IdentificationError(f'the run is too short: {len(u)} intervals for a filter of '
                                  f'{len(kernel)} taps ({cutoff_hz:g} Hz at {1.0 / dt:g} Hz)')
    sigma = (noise_std(v), noise_std(w)) if twist_noise is None else \
        (float(twist_noise[0]), float(twist_noise[1]))
    vf, blur_v = _sign_argument(v, sigma[0], coulomb_speed, sign_cutoff_hz, dt)
    wf, blur_w = _sign_argument(w, sigma[1], coulomb_speed, sign_cutoff_hz, dt)
    blur = (blur_v, blur_w) if sign_calibration else (0.0, 0.0)

    def mean(x):
        return 0.5 * (x[:-1] + x[1:])

    one = np.ones(len(u))
    # per interval, the F row and the N row (theta order of PARAMETERS)
    f_cols = np.column_stack([np.diff(v) / dts, -mean(w * w), mean(v),
                              sign_mean(vf, coulomb_speed, blur[0]), one])
    n_cols = np.column_stack([mean(v * w), np.diff(w) / dts, mean(w),
                              sign_mean(wf, coulomb_speed, blur[1]), one])
    raw = np.column_stack([f_cols, n_cols, u])
    both = lowpass(raw, kernel)
    # rows whose smoothed sign needed samples beyond the filtered twist are dropped
    keep = np.all(np.isfinite(both), axis=1)
    both = both[keep]
    t_raw = mean(ts)
    tc = lowpass(t_raw, kernel)[keep]
    n = len(both)
    X = np.zeros((2 * n, len(NAMES)))
    X[:n, F_COLUMNS] = both[:, 0:5]
    X[n:, N_COLUMNS] = both[:, 5:10]
    y = np.concatenate([both[:, 10], both[:, 11]])
    return Regression(X, y, tc, _column_noise(kernel, dt, sigma), sigma, dt, t_raw, kernel,
                      keep, raw)


def _sign_argument(x, sigma, coulomb_speed, cutoff_hz, dt, quiet=0.1):
    """
    Return the twist component that the smoothed sign is taken of, and the noise left in it.

    A twist whose noise ``sigma`` is below ``quiet`` times ``coulomb_speed`` is used as it is
    (noise then hardly blurs ``s``). A noisier one is filtered at ``cutoff_hz`` first: the
    noise would blur ``s`` around zero speed, and a heavier filter would move its zero
    crossings (by ``sigma_t^2 x'' / 2 x'``); what noise is left (``sigma`` times the
    filter's noise gain) is averaged over by :func:`sign_mean`. The result is NaN where the
    filter lacks samples.
    """
    if cutoff_hz is None or sigma <= quiet * coulomb_speed:
        return np.asarray(x, dtype=float), 0.0
    kernel = gaussian_kernel(cutoff_hz, dt)
    pad = len(kernel) // 2
    out = np.full(len(x), np.nan)
    out[pad:len(x) - pad] = lowpass(x, kernel)
    return out, sigma * float(np.sqrt(np.sum(kernel * kernel)))


def _column_noise(kernel, dt, sigma):
    """Std of the part of each filtered column that white twist noise ``sigma`` makes."""
    diff = np.convolve(kernel, [1.0, -1.0]) / dt        # the filtered difference quotient
    avg = np.convolve(kernel, [0.5, 0.5])               # the filtered interval mean
    g_diff = float(np.sqrt(np.sum(diff * diff)))
    g_avg = float(np.sqrt(np.sum(avg * avg)))
    sv, sw = sigma
    noise = np.zeros(len(NAMES))
    noise[0] = sv * g_diff                 # vdot
    noise[2] = sw * g_diff                 # wdot
    noise[3] = sv * g_avg                  # v
    noise[6] = sw * g_avg                  # w
    return noise


# --- least squares -----------------------------------------------------------------------------

def t_quantile(p, dof):
    """
    Return Student's t quantile ``p`` with ``dof`` degrees of freedom (no scipy).

    Hill's Cornish-Fisher expansion about the normal quantile: within 1e-3 for ``dof >= 3``
    at the usual ``p``; ``dof = inf`` gives the normal quantile.

    >>> round(t_quantile(0.975, 10), 3), round(t_quantile(0.975, math.inf), 3)
    (2.228, 1.96)
    """
    z = NormalDist().inv_cdf(p)
    if math.isinf(dof):
        return z
    if dof == 1:
        return math.tan(math.pi * (p - 0.5))
    if dof == 2:
        a = 2.0 * p - 1.0
        return a * math.sqrt(2.0 / (1.0 - a * a))
    g1 = (z ** 3 + z) / 4.0
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96.0
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384.0
    g4 = (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / 92160.0
    return z + g1 / dof + g2 / dof ** 2 + g3 / dof ** 3 + g4 / dof ** 4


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


def _gram(a, b=None):
    """
    Return ``a^T b`` (``a^T a`` by default) summed in numpy, not in BLAS.

    A threaded BLAS call on these tall, thin matrices waits for its threads on a loaded
    machine (tens of ms for one dot product measured on 2 shared cores); ``einsum`` does not.
    """
    b = a if b is None else b
    return np.einsum('ij,ik->jk', a, b) if b.ndim == 2 else np.einsum('ij,i->j', a, b)


def _times(X, theta):
    """Return ``X theta`` (see :func:`_gram`)."""
    return np.einsum('ij,j->i', X, theta)


def least_squares(X, y, groups=None, intervals='blocks', confidence=0.95, rcond=1e-10):
    """
    Solve ``min ||y - X theta||`` and return a :class:`LeastSquares` with the covariance.

    Normal equations of the column-equilibrated ``X`` (each column scaled to unit norm, which
    keeps their condition number that of the scaled regressor squared) with one step of
    iterative refinement; directions whose eigenvalue is below ``rcond`` of the largest are
    left out (a zero column, collinear columns): the parameters they involve are
    ``undetermined``, get the minimum-norm value and an infinite variance.
    ``intervals='iid'``: ``s^2 (X^T X)^-1``, ``s^2 = ||r||^2 / (n - p)``, Student's t with
    ``n - p`` degrees of freedom. ``'blocks'``: the delete-one-block jackknife over the row
    ``groups`` (an integer label per row: contiguous time blocks),
    ``(B - 1) / B sum_b (theta_-b - mean)^2``, t with ``B - 1`` degrees of freedom. It stays
    honest where the plain cluster sandwich does not: when one block (a start-up transient)
    carries most of what the run says about a parameter, the fit follows that block, its
    residual shrinks, and the sandwich with it; without the block the estimate moves as far
    as it is uncertain.
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    n, p = X.shape
    if n <= p:
        raise IdentificationError(f'{n} rows for {p} parameters')
    norms = np.sqrt(np.einsum('ij,ij->j', X, X))
    scale = np.where(norms > 0.0, norms, 1.0)
    xs = X / scale

    def solve(gram, moment):
        lam, vec = np.linalg.eigh(gram)
        keep = lam > rcond * max(float(lam[-1]), 1e-300)
        pinv = (vec[:, keep] / lam[keep]) @ vec[:, keep].T
        return pinv, pinv @ moment, vec[:, ~keep]

    gram = _gram(xs)
    g_inv, theta_s, null = solve(gram, _gram(xs, y))
    theta_s = theta_s + g_inv @ _gram(xs, y - _times(xs, theta_s))
    undetermined = np.any(np.abs(null) > 1e-6, axis=1) if null.size else np.zeros(p, bool)
    theta = theta_s / scale
    xtx_inv = g_inv / np.outer(scale, scale)
    res = y - _times(X, theta)
    if intervals == 'iid':
        dof = n - p
        cov = xtx_inv * float(np.sum(res * res)) / dof
    elif intervals == 'blocks':
        if groups is None:
            raise ValueError("intervals='blocks' needs the row groups")
        labels, inverse = np.unique(groups, return_inverse=True)
        b = len(labels)
        if b < 2:
            raise IdentificationError('one block only: a longer run or shorter blocks')
        moment = _gram(xs, y)
        loo = np.empty((b, p))
        for i in range(b):
            rows = inverse == i
            sub = xs[rows]
            # what the other blocks do not determine moves (far), the rest does not
            loo[i] = solve(gram - _gram(sub), moment - _gram(sub, y[rows]))[1]
        dev = (loo - loo.mean(axis=0)) / scale
        cov = dev.T @ dev * ((b - 1.0) / b)
        dof = b - 1
    else:
        raise ValueError(f'intervals must be one of {", ".join(INTERVALS)}, got {intervals!r}')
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
    ev = np.linalg.eigvalsh(_gram(X / norms))
    return float(math.sqrt(ev[-1] / ev[0])) if ev[0] > 0.0 else math.inf


def _remainders(X, rows, columns):
    """
    Return ``||x_j - proj_others x_j||^2`` of each of ``columns`` over ``rows`` of ``X``.

    The others are every column of ``X`` not zero on ``rows``: the Schur complement of their
    equilibrated Gram matrix (a pseudo-inverse: a collinear set of others is fine); 0 for a
    column that is zero or a combination of the others.
    """
    sub = X[rows]
    used = np.flatnonzero(np.any(sub != 0.0, axis=0))
    sub = sub[:, used]
    norms = np.sqrt(np.einsum('ij,ij->j', sub, sub))
    gram = _gram(sub / norms)
    out = []
    for j in columns:
        hits = np.flatnonzero(used == j)
        if len(hits) == 0:
            out.append(0.0)   # a zero column
            continue
        k = int(hits[0])
        others = np.delete(np.arange(len(used)), k)
        g_o = gram[np.ix_(others, others)]
        g_jo = gram[k, others]
        rest = gram[k, k] - g_jo @ np.linalg.pinv(g_o, rcond=1e-12, hermitian=True) @ g_jo
        out.append(max(float(rest), 0.0) * norms[k] ** 2)
    return np.array(out)


def _column_parts(X, n):
    """
    Return, per parameter of :data:`NAMES`, what the other columns leave of its column.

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
        e = _remainders(X, rows, [j])[0]
        xj = X[rows, j]
        rms_perp[j] = math.sqrt(e / len(xj))
        inflation[j] = float(np.sum(xj * xj)) / e if e > 0.0 else math.inf
    return rms_perp, inflation


# --- the identification ------------------------------------------------------------------------

@dataclass(frozen=True)
class Estimate:
    """One parameter: estimate, standard error, interval, unit and flags (empty: identified)."""

    name: str
    value: float
    std: float
    low: float
    high: float
    unit: str
    flags: tuple = ()

    @property
    def identified(self):
        """Whether no flag is raised."""
        return not self.flags

    def covers(self, truth):
        """Whether ``truth`` is inside the confidence interval."""
        return self.low <= truth <= self.high


@dataclass(frozen=True)
class Identification:
    """
    What :func:`identify` found: the estimates of :data:`PARAMETERS`, derived ``d`` and ``I``.

    ``condition_number`` of the column-scaled regressor; ``excitation`` per parameter: the
    RMS of its column left once the other columns have explained what they can, over the
    RMS the twist's noise adds to it (large is good); ``warnings``: one line each.
    """

    estimates: dict
    derived: dict
    condition_number: float
    excitation: dict
    inflation: dict
    residual_rms: tuple
    twist_noise: tuple
    duration_s: float
    samples: int
    confidence: float
    intervals: str
    coulomb_speed: float
    cutoff_hz: float
    warnings: tuple = ()
    components: tuple = ()
    cov: np.ndarray = field(default=None, repr=False)

    def __getitem__(self, name):
        return self.estimates[name] if name in self.estimates else self.derived[name]

    def value(self, name):
        """Return the estimate of ``name`` (a parameter of theta, ``d`` or ``I``)."""
        return self[name].value

    @property
    def theta(self):
        """Return the estimates in the order of :data:`NAMES`."""
        return np.array([self.estimates[n].value for n in NAMES])

    def nominal(self):
        """
        Return the controller's ``{nominal.mass, nominal.inertia, nominal.com_offset}``.

        Only those whose ingredients are identified, ``d`` in the controller's range
        ``[0, 10] m`` and ``I`` positive: ``m``; ``d = (m d) / m``; ``I = (I + m d^2) - m d^2``.
        """
        out = {}
        e, dv = self.estimates, self.derived
        if e['m'].identified:
            out['nominal.mass'] = e['m'].value
        if dv['d'].identified:
            out['nominal.com_offset'] = dv['d'].value
        if dv['I'].identified:
            out['nominal.inertia'] = dv['I'].value
        return out

    def table(self):
        """Return a text table of the estimates: estimate, interval, unit, excitation, flags."""
        pct = f'{100.0 * self.confidence:g} %'
        rows = [('parameter', 'estimate', f'{pct} interval', 'unit', 'excitation', 'flags')]
        for name in NAMES + ('d', 'I'):
            est = self[name]
            exc = self.excitation.get(name)
            # '-': a column that the twist's noise does not enter (its excitation is moot)
            exc = '' if exc is None else '-' if math.isinf(exc) else _fmt_ratio(exc)
            rows.append((name, f'{est.value:.5g}', f'[{est.low:.5g}, {est.high:.5g}]',
                         est.unit, exc, ', '.join(est.flags) or 'ok'))
        widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
        lines = ['  '.join(c.ljust(wd) for c, wd in zip(r, widths)).rstrip() for r in rows]
        lines.insert(1, '  '.join('-' * wd for wd in widths))
        lines.append('')
        lines.append(f'condition number (columns scaled to unit norm): '
                     f'{self.condition_number:.3g}')
        lines.append(f'{self.samples} intervals over {self.duration_s:.1f} s; filter '
                     f'{self.cutoff_hz:g} Hz; s(x) = tanh(x / {self.coulomb_speed:g}); '
                     f'intervals: {self.intervals}')
        for c in self.components:
            lines.append(f'disturbance found in the residual and modelled: {c.describe()}')
        lines.append(f'residual RMS: F {self.residual_rms[0]:.3g} N, N '
                     f'{self.residual_rms[1]:.3g} N m; twist noise (estimated): v '
                     f'{self.twist_noise[0]:.2g} m/s, w {self.twist_noise[1]:.2g} rad/s')
        return '\n'.join(lines)


def _fmt_ratio(x):
    return 'inf' if math.isinf(x) else f'{x:.3g}'


def _blocks(t, block_s):
    """Return the block label of each row of both channels: ``block_s`` seconds each."""
    blocks = np.floor((t - t[0]) / block_s).astype(int)
    # a last block much shorter than the others joins the one before it
    if blocks[-1] > 0 and np.sum(blocks == blocks[-1]) < 0.5 * np.sum(blocks == 0):
        blocks[blocks == blocks[-1]] -= 1
    return np.concatenate([blocks, blocks])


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


def _weighted_fit(X, y, n, groups, intervals, confidence):
    """Fit once unweighted, then with each channel divided by its residual RMS."""
    first = least_squares(X, y, groups, 'iid', confidence)
    rms = [float(np.sqrt(np.mean(first.residual[:n] ** 2))),
           float(np.sqrt(np.mean(first.residual[n:] ** 2)))]
    scale = max(max(rms), 1e-300)
    wts = np.concatenate([np.full(n, 1.0 / max(rms[0], 1e-12 * scale)),
                          np.full(n, 1.0 / max(rms[1], 1e-12 * scale))])
    return least_squares(X * wts[:, None], y * wts, groups, intervals, confidence), wts


def _step_candidate(res, xw, kernel, t, n, margin=0.05):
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
    g_inv = np.linalg.pinv(_gram(xw), rcond=1e-12, hermitian=True)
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


def _sine_candidate(res, t, n, f_lo, f_hi):
    """
    Return ``(gain, frequency)`` of the sinusoid that explains most of ``res``.

    The periodogram of both channels (zero-padded 8 times) gives the peak in
    ``[f_lo, f_hi]``; a golden-section search on the exact times refines it.
    """
    dt = float(np.median(np.diff(t)))
    size = 8 * (1 << int(math.ceil(math.log2(n))))
    freqs = np.fft.rfftfreq(size, dt)
    power = sum(np.abs(np.fft.rfft(res[c * n:(c + 1) * n], size)) ** 2 for c in (0, 1))
    band = (freqs >= f_lo) & (freqs <= f_hi)
    if not np.any(band):
        return 0.0, None
    i = int(np.flatnonzero(band)[np.argmax(power[band])])
    step = freqs[1] - freqs[0]
    a, b = max(f_lo, freqs[i] - step), min(f_hi, freqs[i] + step)
    golden = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(40):
        c, d = b - golden * (b - a), a + golden * (b - a)
        if _sine_gain(res, t, n, c) > _sine_gain(res, t, n, d):
            b = d
        else:
            a = c
    f = 0.5 * (a + b)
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
        e = _remainders(both, rows, [both.shape[1] - 1])[0]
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
        fit, _ = _weighted_fit(np.hstack([X, cols]), reg.y, n, groups, 'iid', confidence)
        a_f, b_f, a_n, b_n = fit.theta[-4:]
        om = 2.0 * math.pi * f
        d_f = reg.column(lambda t: 2.0 * math.pi * t * (a_f * np.cos(om * t)
                                                        - b_f * np.sin(om * t)))
        d_n = reg.column(lambda t: 2.0 * math.pi * t * (a_n * np.cos(om * t)
                                                        - b_n * np.sin(om * t)))
        aug = np.hstack([X, cols, np.concatenate([d_f, d_n])[:, None]])
        step = float(_weighted_fit(aug, reg.y, n, groups, 'iid', confidence)[0].theta[-1])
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
    fit, _ = _weighted_fit(np.hstack([X, cols]), reg.y, n, groups, 'iid', confidence)
    coef = fit.theta[X.shape[1]:]
    half = len(coef) // 2
    for c, part in enumerate((coef[:half], coef[half:])):
        rows = reg.y[c * n:(c + 1) * n]
        if math.hypot(*part) >= min_size * float(np.sqrt(np.mean(rows * rows))):
            return True
    return False


def _components(reg, groups, confidence, max_components, min_share, max_inflation,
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
        fit, wts = _weighted_fit(X, reg.y, n, groups, 'iid', confidence)
        res = (reg.y - _times(X, fit.theta)) * wts
        rss = float(np.sum(res * res))
        candidates = [(*_step_candidate(res, X * wts[:, None], reg.kernel, reg.t, n), 'step'),
                      (*_sine_candidate(res, reg.t, n, f_lo, f_hi), 'sinusoid')]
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
            _, wts = _weighted_fit(np.hstack([X, _component_columns(reg, 'step', at)]),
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


def identify(t, twist, t_u, wrench, coulomb_speed=0.01, cutoff_hz=2.0, hold='forward',
             sign_cutoff_hz=10.0, intervals='blocks', block_s=10.0, confidence=0.95,
             max_relative_error=0.2, min_excitation=3.0, max_inflation=1000.0,
             disturbances='auto', max_components=3, min_share=0.05, resolution=1e-3,
             sign_calibration=True):
    """
    Estimate eq. 12's ``theta`` from a run; return an :class:`Identification`.

    ``t``, ``twist``: measured ``(v, w)``; ``t_u``, ``wrench``: the input ``(F, N)`` and its
    ``hold``; ``cutoff_hz``, ``sign_cutoff_hz``: the filters (:func:`regression`). Least
    squares with each channel weighted by its residual RMS (of a first, unweighted fit);
    intervals as ``intervals`` says (module docstring), at ``confidence``, over blocks of
    ``block_s`` seconds.

    ``disturbances='auto'``: a disturbance that eq. 12's constant cannot describe (a step, a
    sinusoid) leaves a large, structured residual, which biases least squares in closed
    loop (the controller's reaction to it moves the regressors). Up to ``max_components``
    steps or sinusoids are then added to the model, greedily, while each explains at least
    ``min_share`` of the residual (:func:`_components`); they are reported, not hidden.
    ``'none'``: eq. 12 alone.

    Flags (:data:`FLAGS`): ``not excited`` when a parameter's excitation (the RMS of its
    column once the others have explained what they can, over the twist noise's RMS in that
    column) is below ``min_excitation``; ``collinear`` when its column's variance inflation
    exceeds ``max_inflation``; ``uncertain`` when the interval's half-width exceeds
    ``max_relative_error`` of ``|estimate|`` (the parameters of :data:`RELATIVE`; a
    disturbance may well be zero); ``non-physical`` when the interval of a mass, inertia or
    friction lies below zero. Derived: ``d = (m d) / m`` and ``I = (I + m d^2) - (m d)^2 / m``
    with first-order (delta-method) intervals, flagged when what they are made of is.
    """
    if disturbances not in ('auto', 'none'):
        raise ValueError(f"disturbances must be 'auto' or 'none', got {disturbances!r}")
    # times from the run's start: a bag's stamps may be wall-clock times (1.7e9 s), too
    # large for the phase of a sinusoid
    t = np.asarray(t, dtype=float)
    if len(t) == 0:
        raise IdentificationError('no twist samples')
    start = float(t[0])
    t = t - start
    t_u = np.asarray(t_u, dtype=float) - start
    reg = regression(t, twist, t_u, wrench, coulomb_speed, cutoff_hz, hold, sign_cutoff_hz,
                     twist_noise=(0.0, 0.0))
    # the twist's noise, from a first fit, sets how much the smoothed sign is averaged
    first, _ = _weighted_fit(reg.X, reg.y, reg.n, _blocks(reg.t, block_s), 'iid', confidence)
    noise = reg.measured_noise(first.theta)
    reg = regression(t, twist, t_u, wrench, coulomb_speed, cutoff_hz, hold, sign_cutoff_hz,
                     twist_noise=noise, sign_calibration=sign_calibration)
    n = reg.n
    groups = _blocks(reg.t, block_s)
    found, X = [], reg.X
    if disturbances == 'auto' and max_components > 0:
        found, X = _components(reg, groups, confidence, max_components, min_share, 10.0)
    fit, wts = _weighted_fit(X, reg.y, n, groups, intervals, confidence)
    res = reg.y - _times(X, fit.theta)
    residual_rms = (float(np.sqrt(np.mean(res[:n] ** 2))),
                    float(np.sqrt(np.mean(res[n:] ** 2))))
    cond = scaled_condition_number(reg.X * wts[:, None])
    rms_perp, inflation = _column_parts(X, n)
    var = np.diag(fit.cov).copy()
    # the interval form's own resolution: its quadrature over a control period (trapezoidal
    # means of the nonlinear terms) errs by O(dt^2), up to ~2e-4 of an estimate on noise-free
    # runs of the plant simulator; no interval is narrower than `resolution` of the estimate
    # (of the channel's RMS force for a disturbance, which may be zero)
    y_rms = (float(np.sqrt(np.mean(reg.y[:n] ** 2))), float(np.sqrt(np.mean(reg.y[n:] ** 2))))
    floor = np.array([resolution * abs(float(fit.theta[j])) if name in RELATIVE else
                      resolution * y_rms[0 if j in F_COLUMNS else 1]
                      for j, name in enumerate(NAMES)] +
                     [resolution * abs(float(x)) for x in fit.theta[len(NAMES):]])
    extra = np.where(np.isfinite(var), np.maximum((floor / fit.quantile) ** 2 - var, 0.0), 0.0)
    fit = LeastSquares(fit.theta, fit.cov + np.diag(extra), fit.residual, fit.quantile,
                       fit.dof, fit.undetermined)
    std = np.sqrt(np.maximum(np.diag(fit.cov), 0.0))
    exc_all = np.array([0.0 if rms_perp[j] == 0.0 else
                        rms_perp[j] / reg.noise[j] if reg.noise[j] > 0.0 else math.inf
                        for j in range(len(NAMES))])
    # errors in the regressors (the twist's noise in its columns) attenuate an estimate by
    # up to 1 / excitation^2 of it (open loop; a tight closed loop moves the noise into the
    # equation error instead): the interval covers that bias too
    attenuation = np.zeros(len(fit.theta))
    with np.errstate(divide='ignore', invalid='ignore'):  # undetermined: nan
        attenuation[:len(NAMES)] = np.where(exc_all > 0.0, np.abs(fit.theta[:len(NAMES)])
                                            / np.maximum(exc_all, 1e-300) ** 2, 0.0)
    half = fit.quantile * std + attenuation
    estimates, excitation, infl = {}, {}, {}
    warnings = []
    free = fit.undetermined if fit.undetermined is not None else np.zeros(len(std), bool)
    for j, name in enumerate(NAMES):
        value = float(fit.theta[j])
        exc = float(exc_all[j])
        flags = []
        if exc < min_excitation:
            flags.append('not excited')
        if inflation[j] > max_inflation and exc > 0.0:
            flags.append('collinear')
        if name in RELATIVE and half[j] > max_relative_error * abs(value) or free[j]:
            flags.append('uncertain')
        if (name in POSITIVE or name in NONNEGATIVE) and value + half[j] < 0.0:
            flags.append('non-physical')
        elif name in POSITIVE and value <= 0.0 and not free[j]:
            flags.append('non-physical')
        estimates[name] = Estimate(name, value, float(std[j]), value - half[j], value + half[j],
                                   UNITS[name], tuple(flags))
        excitation[name] = float(exc)
        infl[name] = float(inflation[j])
        if flags:
            warnings.append(_warning(estimates[name], flags, exc, inflation[j], half[j],
                                     confidence))
    components = []
    j = len(NAMES)
    for kind, at in found:
        if kind == 'step':
            force = _plain(f'step F at {at:.2f} s', fit, j, 'N')
            torque = _plain(f'step N at {at:.2f} s', fit, j + 1, 'N m')
            j += 2
        else:
            force = _amplitude(f'sinusoid F {at:.4g} Hz', fit, (j, j + 1), 'N')
            torque = _amplitude(f'sinusoid N {at:.4g} Hz', fit, (j + 2, j + 3), 'N m')
            j += 4
        components.append(Component(kind, at, force, torque))
    derived = _derived(estimates, fit.cov, fit.quantile, max_relative_error,
                       attenuation[NAMES.index('I + m d^2')])
    for name, key in (('d', 'com_offset'), ('I', 'inertia')):
        if derived[name].flags:
            warnings.append(f'warning: {name} = {derived[name].value:.4g} {derived[name].unit} '
                            f'is not identified ({", ".join(derived[name].flags)}): '
                            f'nominal.{key} left out of the parameter file')
    if cond > 1e4:
        warnings.append(f'warning: the regressor is ill-conditioned (condition number '
                        f'{cond:.3g}): the run does not excite every parameter')
    return Identification(
        estimates=estimates, derived=derived, condition_number=cond, excitation=excitation,
        inflation=infl, residual_rms=residual_rms, twist_noise=reg.twist_noise,
        duration_s=float(reg.t[-1] - reg.t[0]), samples=n, confidence=confidence,
        intervals=intervals, coulomb_speed=coulomb_speed, cutoff_hz=cutoff_hz,
        warnings=tuple(warnings), components=tuple(components), cov=fit.cov)


def _plain(name, fit, j, unit):
    value, std = float(fit.theta[j]), float(math.sqrt(max(fit.cov[j, j], 0.0)))
    half = fit.quantile * std
    return Estimate(name, value, std, value - half, value + half, unit)


def _amplitude(name, fit, idx, unit):
    """Return the amplitude ``sqrt(a^2 + b^2)`` of ``a sin + b cos`` (delta-method interval)."""
    a, b = float(fit.theta[idx[0]]), float(fit.theta[idx[1]])
    amp = math.hypot(a, b)
    grad = np.array([a, b]) / amp if amp > 0.0 else np.zeros(2)
    std = float(math.sqrt(max(grad @ fit.cov[np.ix_(idx, idx)] @ grad, 0.0)))
    half = fit.quantile * std
    return Estimate(name, amp, std, amp - half, amp + half, unit)


def _warning(est, flags, exc, inflation, half, confidence):
    why = []
    if 'not excited' in flags:
        why.append(f'excitation {_fmt_ratio(exc)}: the run hardly moves its column')
    if 'collinear' in flags:
        why.append(f'its column is a combination of the others (inflation {inflation:.3g})')
    if 'uncertain' in flags:
        rel = half / abs(est.value) if est.value else math.inf
        why.append(f'{100 * confidence:g} % interval +-{_fmt_ratio(100 * rel)} % of it')
    if 'non-physical' in flags:
        why.append('its interval is below zero')
    return (f'warning: {est.name} is not identified from this run ({"; ".join(why)}): '
            f'estimate {est.value:.4g} {est.unit} left out')


def _derived(est, cov, quantile, max_relative_error, attenuation=0.0):
    """Return ``d = (m d) / m`` and ``I = (I + m d^2) - (m d)^2 / m`` with delta intervals."""
    i_m, i_md, i_ic = NAMES.index('m'), NAMES.index('m d'), NAMES.index('I + m d^2')
    m, md, ic = est['m'].value, est['m d'].value, est['I + m d^2'].value
    sub = cov[np.ix_([i_m, i_md, i_ic], [i_m, i_md, i_ic])]
    out = {}
    if m <= 0.0:
        nan = math.nan
        return {'d': Estimate('d', nan, nan, nan, nan, 'm', ('non-physical',)),
                'I': Estimate('I', nan, nan, nan, nan, 'kg m^2', ('non-physical',))}
    d = md / m
    grad_d = np.array([-md / m ** 2, 1.0 / m, 0.0])
    inertia = ic - md * md / m
    grad_i = np.array([md * md / m ** 2, -2.0 * md / m, 1.0])
    for name, value, grad, unit, parts in (
            ('d', d, grad_d, 'm', ('m', 'm d')),
            ('I', inertia, grad_i, 'kg m^2', ('m', 'm d', 'I + m d^2'))):
        if np.all(np.isfinite(sub)):
            std = float(np.sqrt(max(grad @ sub @ grad, 0.0)))
        else:
            std = math.inf
        half = quantile * std + (attenuation if name == 'I' else 0.0)
        flags = []
        if any(est[p].flags for p in parts):
            flags.append('from unidentified')
        if name == 'd' and not 0.0 <= value <= 10.0:
            flags.append('out of range')
        if name == 'I':
            if value <= 0.0:
                flags.append('non-physical')
            elif half > max_relative_error * value:
                flags.append('uncertain')
        out[name] = Estimate(name, value, std, value - half, value + half, unit, tuple(flags))
    return out


# --- the parameter file ------------------------------------------------------------------------

def parameter_file(ident, source='', namespace=''):
    """
    Return the text of a ROS parameter file with the identified nominal model.

    ``dynamic_controller: ros__parameters: nominal: {mass, inertia, com_offset}`` (doubles
    written as doubles), only those identified (:meth:`Identification.nominal`); the whole
    table, intervals and warnings as comments. Give it after a scenario file
    (``--params-file scenario.yaml --params-file identified.yaml``): it overrides the
    scenario's nominal model. ``namespace`` prefixes the section (``/robot_0``).
    """
    nominal = ident.nominal()
    lines = ['# The nominal model identified (paper eq. 12 by least squares; '
             'mobile_robot_control identify)']
    if source:
        lines.append(f'# from {source}')
    lines += ['#'] + [f'# {line}'.rstrip() for line in ident.table().splitlines()]
    for w in ident.warnings:
        lines.append(f'# {w}')
    if not nominal:
        raise IdentificationError('no parameter of the nominal model is identified from this '
                                  'run: no parameter file written')
    missing = [k for k in ('nominal.mass', 'nominal.inertia', 'nominal.com_offset')
               if k not in nominal]
    if missing:
        lines.append(f'# not identified, left to the scenario: {", ".join(missing)}')
    ns = namespace.strip('/')
    key = f'/{ns}/dynamic_controller' if ns else 'dynamic_controller'
    lines += [f'{key}:', '  ros__parameters:', '    nominal:']
    for k in ('mass', 'inertia', 'com_offset'):
        if f'nominal.{k}' in nominal:
            lines.append(f'      {k}: {float(nominal["nominal." + k])!r}')
    return '\n'.join(lines) + '\n'
