# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The identification of eq. 12 from a run (:func:`identify`): estimates, intervals and flags.

The rows (:mod:`.regression`) are checked before anything is solved: a run with too little
left once the saturated, standing-still and transient intervals are out, or whose columns
of the inertias do not move at all, is one line (:class:`.model.IdentificationError`); a
column that does not move, or moves only with others (the regressor's rank, from its
singular values), gives no number: its parameter is named, with what did not move, and left
out. Then least squares with each channel weighted by its residual RMS, the disturbances the
model lacks found in the residual (:mod:`.disturbances`), and the intervals of
:mod:`.statistics`. On top of the statistical part, an interval holds the attenuation that
errors in the regressors can cause (``1 / excitation^2`` of the estimate) and is never
narrower than the interval form's resolution (``resolution``, 1e-3 of it).

Identifiability: the condition number of the regressor with its columns scaled to unit
norm, and per parameter the flags of :data:`.model.FLAGS`; a flagged parameter is *not
identified*: it gets a warning line, and is left out of the parameter file.
"""

from dataclasses import dataclass, field
import math

import numpy as np
import scipy.linalg

from . import report
from .disturbances import Component, components
from .model import Estimate, F_COLUMNS, IdentificationError, NAMES, NONNEGATIVE, POSITIVE, \
    RELATIVE, UNITS
from .regression import _times, regression
from .statistics import blocks, column_parts, gram, LeastSquares, RCOND, \
    scaled_condition_number, weighted_fit


@dataclass(frozen=True)
class Identification:
    """
    What :func:`identify` found: the estimates of :data:`PARAMETERS`, derived ``d`` and ``I``.

    ``condition_number`` of the column-scaled regressor; ``excitation`` per parameter: the
    RMS of its column left once the other columns have explained what they can, over the
    RMS the twist's noise adds to it (large is good); ``warnings``: one line each;
    ``left_out``: the intervals left out of the fit by reason (:data:`.model.LEFT_OUT`), of
    ``rows`` in all (``samples`` were used).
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
    left_out: dict = field(default_factory=dict)
    rows: int = 0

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
        return report.table(self)


def identify(t, twist, t_u, wrench, coulomb_speed=0.01, cutoff_hz=2.0, hold='forward',
             sign_cutoff_hz=10.0, intervals='blocks', block_s=10.0, confidence=0.95,
             max_relative_error=0.2, min_excitation=3.0, max_inflation=1000.0,
             disturbances='auto', max_components=3, min_share=0.05, resolution=1e-3,
             sign_calibration=True, saturated=None, slipping=None):
    """
    Estimate eq. 12's ``theta`` from a run; return an :class:`Identification`.

    ``t``, ``twist``: measured ``(v, w)``; ``t_u``, ``wrench``: the input ``(F, N)`` and its
    ``hold``; ``saturated``: the input samples at which a wheel was at the motors' limit
    (left out, :mod:`.regression`), ``slipping``: the twist samples at which the wheels
    slipped (left out too); ``cutoff_hz``, ``sign_cutoff_hz``: the filters
    (:func:`.regression.regression`). Least
    squares with each channel weighted by its residual RMS (of a first, unweighted fit);
    intervals as ``intervals`` says (module docstring), at ``confidence``, over blocks of
    ``block_s`` seconds.

    ``disturbances='auto'``: a disturbance that eq. 12's constant cannot describe (a step, a
    sinusoid) leaves a large, structured residual, which biases least squares in closed
    loop (the controller's reaction to it moves the regressors). Up to ``max_components``
    steps or sinusoids are then added to the model, greedily, while each explains at least
    ``min_share`` of the residual (:func:`.disturbances.components`); they are reported,
    not hidden.
    ``'none'``: eq. 12 alone.

    Flags (:data:`.model.FLAGS`): ``not excited`` when a parameter's excitation (the RMS of its
    column once the others have explained what they can, over the twist noise's RMS in that
    column) is below ``min_excitation``; ``collinear`` when its column's variance inflation
    exceeds ``max_inflation``; ``uncertain`` when the interval's half-width exceeds
    ``max_relative_error`` of ``|estimate|`` (the parameters of :data:`.model.RELATIVE`; a
    disturbance may well be zero); ``non-physical`` when the interval of a mass, inertia or
    friction lies below zero. Derived: ``d = (m d) / m`` and ``I = (I + m d^2) - (m d)^2 / m``
    with first-order (delta-method) intervals, flagged when what they are made of is
    (:func:`_derived`: a loose ``m d`` leaves ``I`` to its own interval).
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
                     twist_noise=(0.0, 0.0), saturated=saturated, slipping=slipping)
    _check_rows(reg)
    singular = singular_columns(reg.X)
    # the twist's noise, from a first fit, sets how much the smoothed sign is averaged
    first, _ = weighted_fit(reg.X, reg.y, reg.n, blocks(reg.t, block_s), 'iid', confidence)
    noise = reg.measured_noise(first.theta)
    reg = regression(t, twist, t_u, wrench, coulomb_speed, cutoff_hz, hold, sign_cutoff_hz,
                     twist_noise=noise, sign_calibration=sign_calibration,
                     saturated=saturated, slipping=slipping)
    _check_rows(reg)
    singular = singular_columns(reg.X)
    n = reg.n
    groups = blocks(reg.t, block_s)
    found, X = [], reg.X
    if disturbances == 'auto' and max_components > 0:
        found, X = components(reg, groups, confidence, max_components, min_share, 10.0)
    fit, wts = weighted_fit(X, reg.y, n, groups, intervals, confidence)
    res = reg.y - _times(X, fit.theta)
    residual_rms = (float(np.sqrt(np.mean(res[:n] ** 2))),
                    float(np.sqrt(np.mean(res[n:] ** 2))))
    free = fit.undetermined if fit.undetermined is not None else np.zeros(len(fit.theta), bool)
    for j in np.flatnonzero(free[:len(NAMES)]):
        singular.setdefault(NAMES[j], [])
    moving = [j for j, name in enumerate(NAMES) if name not in singular]
    cond = scaled_condition_number((reg.X * wts[:, None])[:, moving])
    rms_perp, inflation = column_parts(X, n)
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
    for j, name in enumerate(NAMES):
        if name in singular:   # no number from a singular problem
            nan = math.nan
            estimates[name] = Estimate(name, nan, nan, nan, nan, UNITS[name], ('not excited',))
            excitation[name], infl[name] = 0.0, math.inf
            warnings.append(report.still_warning(name, singular[name]))
            continue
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
            warnings.append(report.flag_warning(estimates[name], flags, exc, inflation[j],
                                                half[j], confidence))
    modelled = []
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
        modelled.append(Component(kind, at, force, torque))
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
        warnings=tuple(warnings), components=tuple(modelled), cov=fit.cov,
        left_out=dict(reg.left_out), rows=reg.rows)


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


def _check_rows(reg):
    """Raise the one line of a run with too little left once intervals are left out."""
    if reg.n < 3 * len(reg.kernel):
        raise report.left_out_error(reg.left_out, reg.rows)


def singular_columns(X, rcond=RCOND):
    """
    Return ``{parameter: [the parameters it moves with]}`` of the columns the run leaves singular.

    A zero column (``[]``: it did not move), or one of a set in the null space of the
    column-scaled regressor's normal matrix (eigenvalues below ``rcond`` of the largest: the
    rank test, before anything is solved).

    Raises :class:`.model.IdentificationError` when neither inertia (``m``, ``I + m d^2``)
    can be answered: the run does not excite the model.
    """
    p = len(NAMES)
    norms = np.sqrt(np.einsum('ij,ij->j', X[:, :p], X[:, :p]))
    out = {NAMES[j]: [] for j in range(p) if not norms[j] > 0.0}
    live = [j for j in range(p) if norms[j] > 0.0]
    if live:
        null = scipy.linalg.null_space(gram(X[:, live] / norms[live]), rcond=rcond)
        for vec in null.T:
            group = [live[k] for k in np.flatnonzero(np.abs(vec) > 0.1)]
            for j in group:
                out.setdefault(NAMES[j], [NAMES[i] for i in group if i != j])
    if 'm' in out and 'I + m d^2' in out:
        raise IdentificationError(
            f'the run does not excite the model: {report.SIGNALS["m"]} and '
            f'{report.SIGNALS["I + m d^2"]} did not move (nothing to identify from)')
    return out


def _derived(est, cov, quantile, max_relative_error, attenuation=0.0):
    """
    Return ``d = (m d) / m`` and ``I = (I + m d^2) - (m d)^2 / m`` with delta intervals.

    Flagged ``from unidentified`` when an ingredient is not excited, collinear or
    non-physical. An ingredient that is only ``uncertain`` (a wide interval) widens the
    derived one's interval: ``d`` is then ``uncertain`` too (its relative precision is
    ``m d``'s), ``I`` only when its own interval is wider than ``max_relative_error`` of it
    (``I`` is mostly ``I + m d^2``: a loose ``m d`` may leave it tight).
    """
    i_m, i_md, i_ic = NAMES.index('m'), NAMES.index('m d'), NAMES.index('I + m d^2')
    m, md, ic = est['m'].value, est['m d'].value, est['I + m d^2'].value
    sub = cov[np.ix_([i_m, i_md, i_ic], [i_m, i_md, i_ic])]
    out = {}
    if not m > 0.0:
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
        # an ingredient that is only imprecise ('uncertain') enters the interval (the delta
        # method): the derived value is judged by its own; one the run does not excite, or
        # that is collinear or non-physical, gives a number not to be used at all
        if any(set(est[p].flags) - {'uncertain'} for p in parts):
            flags.append('from unidentified')
        if name == 'd' and not 0.0 <= value <= 10.0:
            flags.append('out of range')
        if name == 'd' and any('uncertain' in est[p].flags for p in parts):
            flags.append('uncertain')   # d's relative precision is that of m d
        if name == 'I':
            if value <= 0.0:
                flags.append('non-physical')
            elif not half <= max_relative_error * value:
                flags.append('uncertain')
        out[name] = Estimate(name, value, std, value - half, value + half, unit, tuple(flags))
    return out


# --- the parameter file ------------------------------------------------------------------------
