# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The parameters of eq. 12 in regression form, what their columns are made of, and the flags.

``theta = (m, m d, I + m d^2, f_v1, f_c1, c_1, f_v2, f_c2, c_2)`` (DESIGN section 10)::

    F = m vdot - (m d) w^2 + f_v1 v + f_c1 s(v) + c_1
    N = (I + m d^2) wdot + (m d) v w + f_v2 w + f_c2 s(w) + c_2
"""

from dataclasses import dataclass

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
# what moves each parameter's column (named when it does not move)
SIGNALS = {
    'm': 'the forward acceleration vdot',
    'm d': 'the turning terms w^2 and v w',
    'I + m d^2': 'the yaw acceleration wdot',
    'f_v1': 'the forward speed v',
    'f_c1': 'the sign of the forward speed',
    'c_1': 'the constant',
    'f_v2': 'the yaw rate w',
    'f_c2': 'the sign of the yaw rate',
    'c_2': 'the constant',
}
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
                   'what they can (or the column does not move at all: it is left out of the '
                   'fit)',
    'collinear': 'its column is nearly a combination of the others (variance inflation above '
                 'max_inflation)',
    'uncertain': 'its confidence interval is wider than max_relative_error of the estimate',
    'non-physical': 'its interval lies entirely where the parameter cannot be (a negative mass, '
                    'inertia or friction)',
}
HOLDS = ('forward', 'backward')
INTERVALS = ('blocks', 'iid')
# why an interval is left out of the fit (Identification.left_out)
LEFT_OUT = {
    'saturated': 'a wheel at the motors\' torque limit: what acted is not known',
    'slipping': 'the wheels\' speeds not the robot\'s motion (odom): they slip, which eq. 12\'s '
                'rolling wheels do not',
    'standing still': 'the robot at rest (v and w within their noise): friction at rest is '
                      'not eq. 12\'s',
    'transient': 'within the filter\'s half-width of an interval left out for those reasons',
}


class IdentificationError(ValueError):
    """Data that cannot be identified from (too short, not finite, no motion): one line."""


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
