# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The rows of eq. 12 in regression form, built from a recorded run (:func:`regression`).

* **Interval form.** A command stamped ``t_k`` is held until the next one (a zero-order
  hold), so between two odometry samples ``m (v_k+1 - v_k) / (t_k+1 - t_k)`` equals the
  interval's mean force exactly, and the other terms are their interval means (trapezoidal;
  the smoothed sign's exactly for a twist linear over the interval, :func:`.signals.
  sign_mean`): no sample is differentiated across a jump of the input, and no half-period
  delay is left between the force and the acceleration.
* **Filter.** Every column, and ``F``, ``N``, goes through the same zero-phase low-pass
  (a Gaussian FIR, ``cutoff_hz`` at half power): a linear combination of true equations is a
  true equation, so the filter adds no bias and the same (no) delay to every column; it
  removes the measurement noise of the differenced twist above the cut-off (an error in the
  regressors, which biases least squares toward zero) and the model errors above it.
* **Smoothed sign of a noisy twist.** Noise blurs ``s`` around zero speed. A noisy twist
  (its noise estimated from what the input does not explain, :meth:`Regression.
  measured_noise`) is filtered at ``sign_cutoff_hz`` before ``s`` is taken of it, and ``s``
  is averaged over the noise that is left (regression calibration, :func:`.signals.
  sign_mean`).
* **Intervals left out** (:data:`.model.LEFT_OUT`). An interval in which a wheel was at the
  motors' torque limit (``saturated``: the input is then not known to be what acted), or in
  which the robot stood still for at least the filter's length (friction at rest is not
  eq. 12's smoothed sign), or at either end of which the wheels slipped (``slipping``: their
  speeds are not the robot's motion, which eq. 12's rolling wheels assume; a MuJoCo robot's
  wheels creep and skid), is left out, with every filtered row whose taps reach it
  (``transient``). The rows kept need not be contiguous: least squares does not care.
"""

from dataclasses import dataclass, field

import numpy as np

from .model import F_COLUMNS, IdentificationError, N_COLUMNS, NAMES
from .signals import gaussian_kernel, held_average, lowpass, noise_std, reach, sign_mean


def _times(X, theta):
    """
    Return ``X theta`` summed in numpy, not in BLAS.

    A threaded BLAS call on these tall, thin matrices waits for its threads on a loaded
    machine (tens of ms for one product measured on 2 shared cores); ``einsum`` does not.
    """
    return np.einsum('ij,j->i', X, theta)


@dataclass(frozen=True)
class Regression:
    """
    The stacked, filtered rows of eq. 12 in regression form: ``y = X theta + r``.

    Rows ``0 .. n-1`` are the F channel, rows ``n .. 2n-1`` the N channel, at the times
    ``t`` (centres of the intervals); ``noise`` is the std of each column's part that the
    twist's measurement noise contributes (an estimate, see :func:`.signals.noise_std`).
    ``left_out``: how many filtered rows were left out, by reason (:data:`.model.LEFT_OUT`),
    of ``rows`` in all.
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
    left_out: dict = field(default_factory=dict)
    rows: int = 0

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
        ``I + m d^2`` times that of ``w``), over the rows kept; a channel whose inertia is not
        positive keeps :func:`.signals.noise_std`'s estimate.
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
            if not inertia > 0.0:
                continue
            block = raw[:, 5 * c:5 * c + 5]
            res = raw[:, 10 + c] - _times(block, np.asarray(theta)[list(cols)])
            high = res[k // 2:len(res) - k // 2] - lowpass(res, self.kernel)
            high = high[self.keep & np.isfinite(high)]
            if len(high):
                out[c] = float(np.sqrt(np.mean(high * high))) / (inertia * gain)
        return tuple(out)

    def column(self, fn):
        """Return ``fn`` of the intervals' centre times, filtered as the columns are: ``(n,)``."""
        return lowpass(fn(self.t_raw), self.kernel)[self.keep]


def standing_still(v, w, coulomb_speed, min_length):
    """
    Return, per interval between the samples ``v``, ``w``, whether the robot stood still.

    At rest: ``|v|`` and ``|w|`` below ``max(coulomb_speed, 4 sigma)`` at both ends of the
    interval (``sigma`` the noise of :func:`.signals.noise_std`), for at least
    ``min_length`` consecutive intervals (a zero crossing of a moving robot is not rest).
    """
    quiet = np.ones(len(v), dtype=bool)
    for x in (v, w):
        quiet &= np.abs(x) <= max(coulomb_speed, 4.0 * noise_std(x))
    still = quiet[:-1] & quiet[1:]
    out = np.zeros(len(still), dtype=bool)
    # runs of consecutive still intervals at least min_length long
    edges = np.flatnonzero(np.diff(np.concatenate([[0], still.astype(np.int8), [0]])))
    for start, end in zip(edges[::2], edges[1::2]):
        if end - start >= min_length:
            out[start:end] = True
    return out


def regression(t, twist, t_u, wrench, coulomb_speed=0.01, cutoff_hz=2.0, hold='forward',
               sign_cutoff_hz=10.0, twist_noise=None, sign_calibration=True, saturated=None,
               slipping=None):
    """
    Build the rows of eq. 12 in regression form (module docstring) from a run.

    ``t`` (K,) and ``twist`` (K, 2): the measured ``(v, w)`` at increasing times [s];
    ``t_u`` (M,) and ``wrench`` (M, 2): the input ``(F, N)`` [N, N m] with its ``hold``
    (:func:`.signals.held_average`); ``saturated`` (M,): the input samples at which a wheel
    was at the motors' limit, or ``None``; ``slipping`` (K,): the twist samples at which the
    wheels slipped (an interval with one at either end is left out), or ``None``. Only the
    intervals the input covers are used;
    they must be one contiguous stretch. ``twist_noise``: the std of the twist's white
    measurement noise ``(v, w)``, by default :func:`.signals.noise_std`'s estimate; the
    smoothed sign is averaged over what the ``sign_cutoff_hz`` filter leaves of it
    (:func:`.signals.sign_mean`) unless ``sign_calibration`` is false. Returns a
    :class:`Regression`.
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
    if saturated is None:
        at_limit = np.zeros(len(u), dtype=bool)
    else:
        at_limit = held_average(t, t_u, np.asarray(saturated, dtype=float), hold)[0] > 0.0
    if slipping is None:
        slip = np.zeros(len(u), dtype=bool)
    else:
        slipping = np.asarray(slipping, dtype=bool)
        if slipping.shape != t.shape:
            raise ValueError(f'slipping must have one entry per twist sample ({len(t)}), got '
                             f'shape {slipping.shape}')
        slip = slipping[:-1] | slipping[1:]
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
    at_limit = at_limit[first:last + 1]
    slip = slip[first:last + 1]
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
    # rows whose smoothed sign needed samples beyond the filtered twist are dropped, and
    # those whose taps reach an interval left out
    still = standing_still(v, w, coulomb_speed, len(kernel))
    finite = np.all(np.isfinite(both), axis=1)
    out = reach(at_limit | slip | still, kernel) & finite
    keep = finite & ~out
    centre = np.arange(len(both)) + len(kernel) // 2
    sat_c, slip_c = at_limit[centre], slip[centre] & ~at_limit[centre]
    left_out = {'saturated': int(np.sum(out & sat_c)),
                'slipping': int(np.sum(out & slip_c)),
                'standing still': int(np.sum(out & still[centre] & ~sat_c & ~slip_c))}
    left_out['transient'] = int(np.sum(out)) - sum(left_out.values())
    both = both[keep]
    t_raw = mean(ts)
    tc = lowpass(t_raw, kernel)[keep]
    n = len(both)
    X = np.zeros((2 * n, len(NAMES)))
    X[:n, F_COLUMNS] = both[:, 0:5]
    X[n:, N_COLUMNS] = both[:, 5:10]
    y = np.concatenate([both[:, 10], both[:, 11]])
    return Regression(X, y, tc, _column_noise(kernel, dt, sigma), sigma, dt, t_raw, kernel,
                      keep, raw, left_out, int(np.sum(finite)))


def _sign_argument(x, sigma, coulomb_speed, cutoff_hz, dt, quiet=0.1):
    """
    Return the twist component that the smoothed sign is taken of, and the noise left in it.

    A twist whose noise ``sigma`` is below ``quiet`` times ``coulomb_speed`` is used as it is
    (noise then hardly blurs ``s``). A noisier one is filtered at ``cutoff_hz`` first: the
    noise would blur ``s`` around zero speed, and a heavier filter would move its zero
    crossings (by ``sigma_t^2 x'' / 2 x'``); what noise is left (``sigma`` times the
    filter's noise gain) is averaged over by :func:`.signals.sign_mean`. The result is NaN
    where the filter lacks samples.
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
