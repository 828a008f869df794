# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""What an identification says: its table, its warning lines and its parameter file."""

import math

from .model import IdentificationError, LEFT_OUT, NAMES, SIGNALS
from ..param_file import sections_text


def fmt_ratio(x):
    """Return ``x`` with 3 significant digits, ``inf`` as such."""
    return 'inf' if math.isinf(x) else f'{x:.3g}'


def _number(x, digits=5):
    return '-' if not math.isfinite(x) else f'{x:.{digits}g}'


def left_out_line(left_out, rows):
    """Return the line that says how many intervals were left out and why, or ``''``."""
    total = sum(left_out.values())
    if not total:
        return ''
    parts = [f'{n} {why}' for why, n in left_out.items() if n]
    return f'left out: {total} of {rows} intervals ({", ".join(parts)})'


def table(ident):
    """Return a text table of the estimates: estimate, interval, unit, excitation, flags."""
    pct = f'{100.0 * ident.confidence:g} %'
    rows = [('parameter', 'estimate', f'{pct} interval', 'unit', 'excitation', 'flags')]
    for name in NAMES + ('d', 'I'):
        est = ident[name]
        exc = ident.excitation.get(name)
        # '-': a column that the twist's noise does not enter (its excitation is moot)
        exc = '' if exc is None else '-' if math.isinf(exc) else fmt_ratio(exc)
        interval = '-' if not math.isfinite(est.value) else \
            f'[{_number(est.low)}, {_number(est.high)}]'
        rows.append((name, _number(est.value), interval, est.unit, exc,
                     ', '.join(est.flags) or 'ok'))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ['  '.join(c.ljust(wd) for c, wd in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, '  '.join('-' * wd for wd in widths))
    lines.append('')
    lines.append(f'condition number (columns scaled to unit norm): '
                 f'{ident.condition_number:.3g}')
    lines.append(f'{ident.samples} intervals over {ident.duration_s:.1f} s; filter '
                 f'{ident.cutoff_hz:g} Hz; s(x) = tanh(x / {ident.coulomb_speed:g}); '
                 f'intervals: {ident.intervals}')
    why = left_out_line(ident.left_out, ident.rows)
    if why:
        lines.append(why)
        lines += [f'  {reason}: {LEFT_OUT[reason]}' for reason, n in ident.left_out.items()
                  if n]
    for c in ident.components:
        lines.append(f'disturbance found in the residual and modelled: {c.describe()}')
    lines.append(f'residual RMS: F {ident.residual_rms[0]:.3g} N, N '
                 f'{ident.residual_rms[1]:.3g} N m; twist noise (estimated): v '
                 f'{ident.twist_noise[0]:.2g} m/s, w {ident.twist_noise[1]:.2g} rad/s')
    return '\n'.join(lines)


def flag_warning(est, flags, exc, inflation, half, confidence):
    """Return the warning line of a parameter that the run does not identify."""
    why = []
    if 'not excited' in flags:
        why.append(f'excitation {fmt_ratio(exc)}: the run hardly moves its column')
    if 'collinear' in flags:
        why.append(f'its column is a combination of the others (inflation {inflation:.3g})')
    if 'uncertain' in flags:
        rel = half / abs(est.value) if est.value else math.inf
        why.append(f'{100 * confidence:g} % interval +-{fmt_ratio(100 * rel)} % of it')
    if 'non-physical' in flags:
        why.append('its interval is below zero')
    return (f'warning: {est.name} is not identified from this run ({"; ".join(why)}): '
            f'estimate {est.value:.4g} {est.unit} left out')


def still_warning(name, others):
    """Return the warning line of a parameter whose column the run does not move at all."""
    what = SIGNALS[name]
    if others:
        cause = f'{what} moves only with {" and ".join(SIGNALS[o] for o in others)}'
    else:
        cause = f'{what} did not move'
    return f'warning: {name} is not identified from this run ({cause}): left out of the fit'


def left_out_error(left_out, rows):
    """Return the :class:`.model.IdentificationError` of a run with too little left."""
    reasons = '; '.join(f'{why}: {LEFT_OUT[why]}' for why, n in left_out.items() if n)
    return IdentificationError(f'{left_out_line(left_out, rows) or "no interval left"}: too '
                               f'little left to identify from ({reasons})')


def parameter_file(ident, source='', namespace=''):
    """
    Return the text of a ROS parameter file with the identified nominal model.

    ``dynamic_controller: ros__parameters: nominal: {mass, inertia, com_offset}`` (doubles
    written as doubles, :func:`..param_file.sections_text`), only those identified
    (:meth:`.estimates.Identification.nominal`); the whole table, intervals and warnings as
    comments. Give it after a scenario file (``--params-file scenario.yaml --params-file
    identified.yaml``): it overrides the scenario's nominal model. ``namespace`` prefixes
    the section (``/robot_0``).
    """
    nominal = ident.nominal()
    if not nominal:
        raise IdentificationError('no parameter of the nominal model is identified from this '
                                  'run: no parameter file written')
    header = ['The nominal model identified (paper eq. 12 by least squares; '
              'mobile_robot_control identify)']
    if source:
        header.append(f'from {source}')
    header += [''] + ident.table().splitlines() + list(ident.warnings)
    missing = [k for k in ('nominal.mass', 'nominal.inertia', 'nominal.com_offset')
               if k not in nominal]
    if missing:
        header.append(f'not identified, left to the scenario: {", ".join(missing)}')
    ns = namespace.strip('/')
    key = f'/{ns}/dynamic_controller' if ns else 'dynamic_controller'
    values = {k: float(nominal[k]) for k in ('nominal.mass', 'nominal.inertia',
                                             'nominal.com_offset') if k in nominal}
    return sections_text({key: values}, header)
