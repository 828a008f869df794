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
``I = (I + m d^2) - (m d)^2 / m``. One job per module:

* :mod:`.model`: the parameters, what moves their columns, the flags, the reasons an
  interval is left out;
* :mod:`.signals`: the smoothed sign and its interval means, the zero-phase filter, held
  inputs, the noise of a sampled signal;
* :mod:`.regression`: the filtered rows of a run, with the saturated, standing-still and
  transient intervals left out;
* :mod:`.statistics`: least squares (``scipy.linalg``), jackknife and textbook intervals
  (``scipy.stats``), what the columns leave of each other;
* :mod:`.disturbances`: the steps and sinusoids the residual shows;
* :mod:`.estimates`: :func:`identify`, the estimates, flags and derived ``d``, ``I``;
* :mod:`.report`: the table, the warning lines and the parameter file.
"""

from .estimates import Identification, identify, singular_columns
from .model import Estimate, FLAGS, HOLDS, IdentificationError, INTERVALS, LEFT_OUT, NAMES, \
    PARAMETERS, UNITS
from .regression import regression, Regression
from .report import parameter_file
from .signals import gaussian_kernel, held_average, lowpass, noise_std, sign_mean, slipping, \
    smooth_sign
from .statistics import least_squares, LeastSquares, scaled_condition_number, t_quantile

__all__ = [
    'Estimate', 'FLAGS', 'gaussian_kernel', 'held_average', 'HOLDS', 'Identification',
    'IdentificationError', 'identify', 'INTERVALS', 'least_squares', 'LeastSquares', 'LEFT_OUT',
    'lowpass', 'NAMES', 'noise_std', 'parameter_file', 'PARAMETERS', 'regression', 'Regression',
    'scaled_condition_number', 'sign_mean', 'singular_columns', 'slipping', 'smooth_sign',
    't_quantile',
    'UNITS',
]
