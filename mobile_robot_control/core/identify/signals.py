# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The signal pieces of the regression: the smoothed sign, the zero-phase filter, held inputs.

``s(x) = tanh(x / coulomb_speed)`` is the plant's smoothed sign (eq. 12's friction); a
command is held from its stamp (a zero-order hold) and a measured effort reports the period
that ends at its stamp (:func:`held_average`).
"""

import math

import numpy as np

from .model import HOLDS, IdentificationError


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
    0.5504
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


def reach(mask, kernel):
    """
    Return, per row of :func:`lowpass`'s result, whether its taps touch a true ``mask`` row.

    >>> reach(np.array([False, False, True, False, False, False]), np.ones(3) / 3).tolist()
    [True, True, True, False]
    """
    hits = np.convolve(np.asarray(mask, dtype=float), np.ones(len(kernel)), mode='valid')
    return hits > 0.5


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


SLIP_SPEED_FLOOR = 0.1   # m/s: a slip ratio's denominator at least this (the MuJoCo plant's)
SLIP_NOISE_SIGMAS = 4.0  # a disagreement within this many noise stds is not slip


def slipping(t, wheel_t, wheel_twist, body_t, body_twist, half_axle, max_slip=0.05,
             speed_floor=SLIP_SPEED_FLOOR):
    """
    Return, per time of ``t``, whether a wheel slipped: its rim is not where the body goes.

    ``wheel_twist`` (at ``wheel_t``): the ``(v, w)`` of the wheels' speeds (``r`` times their
    mean and half difference over ``R``: what rolling wheels would give); ``body_twist`` (at
    ``body_t``): the robot's own motion (``odom``). Per wheel, the rim speed ``v +- R w`` of
    the first against the second's speed of the wheel's centre, as a slip ratio
    ``(rim - u) / max(|rim|, |u|, speed_floor)`` (the MuJoCo plant's, ``physics/
    mujoco_plant.py``): a wheel slips where its ratio exceeds ``max_slip`` and the
    disagreement exceeds ``SLIP_NOISE_SIGMAS`` times its own noise (two measurements of the
    same rolling motion differ by their noise: its std from the median absolute second
    difference, which the slipping minority does not move, :func:`robust_noise_std`). Both
    twists are
    interpolated linearly at ``t``; a time outside either's samples is not known to slip
    (False). Two twists of the same wheels (a robot whose ``odom`` is its wheel odometry)
    never slip.

    >>> t = np.arange(20.0)
    >>> wheels = np.ones((20, 2)) * (1.0, 0.0)
    >>> body = wheels.copy()
    >>> body[3, 0] = 0.8   # the wheels turn faster than the body goes: they spin
    >>> np.flatnonzero(slipping(t, t, wheels, t, body, 0.3)).tolist()
    [3]
    """
    t = np.asarray(t, dtype=float)

    def at_t(ts, twist):
        ts, twist = np.asarray(ts, dtype=float), np.asarray(twist, dtype=float)
        inside = (t >= ts[0]) & (t <= ts[-1])
        return np.column_stack([np.interp(t, ts, twist[:, j]) for j in range(2)]), inside

    wheels, in_w = at_t(wheel_t, wheel_twist)
    body, in_b = at_t(body_t, body_twist)
    out = np.zeros(len(t), dtype=bool)
    for sign in (1.0, -1.0):
        rim = wheels[:, 0] + sign * half_axle * wheels[:, 1]
        centre = body[:, 0] + sign * half_axle * body[:, 1]
        gap = np.abs(rim - centre)
        scale = np.maximum(np.maximum(np.abs(rim), np.abs(centre)), speed_floor)
        noise = SLIP_NOISE_SIGMAS * robust_noise_std(rim - centre)
        out |= (gap > max_slip * scale) & (gap > noise)
    return out & in_w & in_b


def robust_noise_std(x):
    """
    Estimate the std of white noise on a sampled signal, robust to a minority of outliers.

    :func:`noise_std` from the median absolute second difference instead of its RMS
    (``median |N(0, 6 sigma^2)| = 0.6745 sqrt(6) sigma``).
    """
    d2 = np.diff(np.asarray(x, dtype=float), 2)
    return float(np.median(np.abs(d2)) / (0.6745 * math.sqrt(6.0))) if len(d2) else 0.0


def noise_std(x):
    """
    Estimate the std of white measurement noise on a sampled signal from its 2nd differences.

    ``var(x_k+1 - 2 x_k + x_k-1) = 6 sigma^2`` for white noise; a smooth signal adds little at
    a control rate (what it adds is counted as noise: the estimate errs high).
    """
    d2 = np.diff(np.asarray(x, dtype=float), 2)
    return float(np.sqrt(np.mean(d2 * d2) / 6.0)) if len(d2) else 0.0
