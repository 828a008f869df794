# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The reference cart: a unicycle ``x' = v_r cos th, y' = v_r sin th, th' = w_r(t)``.

Every shape is a velocity profile ``t -> (v_r, w_r, vdot_r, wdot_r)``; the pose is integrated
with RK4 in sub-steps no longer than ``max_step_s``, so that the reference node and the
offline simulator, advancing by the same control periods, produce identical poses.

Shapes:

* ``circle``: constant ``v_r, w_r`` (radius ``v_r / w_r``, 4 m with the paper's values),
* ``spiral``: the paper's literal ``th' = w_r t`` (``w_r(t) = w_r t``),
* ``line``: ``w_r = 0``,
* ``figure_eight``: ``th(t) = th0 + A sin(2 pi t / P)`` with ``A = j_{0,1} = 2.4048``, the
  first zero of the Bessel function ``J0``, which makes the path close on itself after one
  period ``P`` (a figure eight whose lobes are crossed in opposite senses),
* ``lane_change``: ``th(t) = th0 + s A sin^2(pi t / P)`` with ``s`` alternating +1, -1 every
  period ``P``: lane changes to the left and back, driven backwards when ``v_r < 0``,
* ``waypoints``: drive straight at ``v_r`` between points, turning in place at ``turn_rate``;
  a segment whose ``segment_directions`` entry is -1 is driven backwards (the cart faces
  away from the next point, ``v_r < 0``): a three-point turn, a parking manoeuvre,
* ``teleop``: ``v_r, w_r`` come from outside (:meth:`ReferenceCart.set_command`),
* ``excitation``: a multi-sine in ``v_r`` and ``w_r`` to record a run for identification
  (:func:`excitation_profile`): both signs of ``v`` and ``w``, speed changes for ``vdot``,
  turning for ``wdot``; the path closes after each period when its mean speed is 0.
"""

import math

from .errors import check_finite, check_positive, ParameterError
from .model import INTEGRATE_PROFILE, INTEGRATE_UNICYCLE, NO_NOISE, rhs_params
from .spec import SHAPES, spec_dataclass  # noqa: F401 (SHAPES re-exported)

_R = 'reference_cart'
BESSEL_J0_FIRST_ZERO = 2.404825557695773
# The excitation's harmonics of 1 / period_s: odd ones in v_r, even ones in w_r, so that
# v_r(t + P/2) = -v_r(t) and w_r(t + P/2) = w_r(t), and the heading repeats every P/2: the
# second half-period retraces the first one's displacement backwards (the path closes when
# the mean speed is 0). No sum or difference of two w_r harmonics is another one's double
# or 12 (0.2 Hz at the default 60 s period, the uncertain plant's disturbance): see
# docs/usage.md, identification.
EXCITATION_SPEED_HARMONICS = (3, 7, 15, 29)
EXCITATION_YAW_HARMONICS = (2, 8, 18, 28)
# The cart is a unicycle: the ideal velocity plant of eq. 4 with d = 0, driven by (v_r, w_r).
_CART = rhs_params(1.0, 1.0, 0.0)   # eq. 4 of a cart with d = 0 (unicycle)


@spec_dataclass(_R, ('shape', 'v_r', 'w_r', 'initial_pose_r', 'period_s',
                     'lane_change_heading', 'turn_rate', 'segment_directions',
                     'speed_amplitude', 'yaw_rate_amplitude'))
class ReferenceConfig:
    """
    Shape and parameters of the reference cart (SI units).

    ``waypoints`` is a flat list ``[x0, y0, x1, y1, ...]`` (base of a ``waypoints`` shape; the
    node can read it from a file). ``initial_pose_r = (x, y, yaw)``.
    """

    waypoints: tuple = ()
    max_step_s: float = 0.01

    def __post_init__(self):
        object.__setattr__(self, 'max_step_s', check_positive('max_step_s', self.max_step_s))
        if any(abs(x) != 1.0 for x in self.segment_directions) or not self.segment_directions:
            raise ParameterError('segment_directions', 'each must be 1 (forward) or -1 '
                                 f'(backwards), got {list(self.segment_directions)}')
        pts = tuple(check_finite('waypoints', p) for p in self.waypoints)
        if len(pts) % 2:
            raise ParameterError('waypoints', 'needs an even count (x, y pairs)')
        if self.shape == 'waypoints':
            if len(pts) < 4:
                raise ParameterError('waypoints', 'needs at least two points')
            if self.v_r <= 0.0:
                raise ParameterError('v_r', 'must be > 0 for the waypoints shape')
        object.__setattr__(self, 'waypoints', pts)


def _schroeder_phases(n):
    """Return Schroeder's phases ``-pi k (k + 1) / n``: a low crest factor for n sines."""
    return tuple(-math.pi * k * (k + 1) / n for k in range(n))


def multisine_peak(harmonics, samples=20000):
    """
    Return ``max |sum_k sin(2 pi h_k s + phi_k)|`` over one period (Schroeder phases).

    On a grid of ``samples`` points of ``s`` in ``[0, 1)`` (a lower bound of the peak).
    """
    phases = _schroeder_phases(len(harmonics))
    return max(abs(sum(math.sin(2.0 * math.pi * h * i / samples + p)
                       for h, p in zip(harmonics, phases))) for i in range(samples))


# multisine_peak of the two harmonic sets, refined to 1e-12 offline (test_core_reference.py
# checks them): computing them at import would cost a third of a second
EXCITATION_PEAKS = (3.696642287491837, 3.756802049424746)


def multisine(t, period_s, harmonics, amplitude, peak):
    """
    Return ``(s(t), s'(t))`` of ``s = (amplitude / peak) sum_k sin(2 pi h_k t / P + phi_k)``.

    Schroeder phases ``phi_k``; ``peak`` is the sum's largest magnitude, so that
    ``|s| <= amplitude``.
    """
    scale = amplitude / peak
    om = 2.0 * math.pi / period_s
    s = ds = 0.0
    for h, p in zip(harmonics, _schroeder_phases(len(harmonics))):
        a = om * h * t + p
        s += math.sin(a)
        ds += om * h * math.cos(a)
    return scale * s, scale * ds


def excitation_profile(t, v_mean, speed_amplitude, yaw_rate_amplitude, period_s):
    """
    Return ``(v_r, w_r, vdot_r, wdot_r)`` of the ``excitation`` shape at time ``t`` [s].

    ``v_r = v_mean + multi-sine`` of :data:`EXCITATION_SPEED_HARMONICS` bounded by
    ``speed_amplitude``, ``w_r`` the multi-sine of :data:`EXCITATION_YAW_HARMONICS` bounded
    by ``yaw_rate_amplitude`` (harmonics of ``1 / period_s``, Schroeder phases). Over whole
    periods every harmonic is orthogonal to the others, and the path of a zero-mean ``v_r``
    closes after each period.

    >>> [round(x, 6) + 0.0 for x in excitation_profile(0.0, 0.0, 0.6, 0.8, 60.0)]
    [0.0, 0.0, -0.441922, -0.579794]
    """
    v, dv = multisine(t, period_s, EXCITATION_SPEED_HARMONICS, speed_amplitude,
                      EXCITATION_PEAKS[0])
    w, dw = multisine(t, period_s, EXCITATION_YAW_HARMONICS, yaw_rate_amplitude,
                      EXCITATION_PEAKS[1])
    return v_mean + v, w, dv, dw


def _waypoint_schedule(cfg):
    """Return the segments ``(t_start, duration, v, w)`` of a waypoint path and the start yaw."""
    pts = [(cfg.waypoints[i], cfg.waypoints[i + 1]) for i in range(0, len(cfg.waypoints), 2)]
    heading = math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0])
    dirs = cfg.segment_directions
    if dirs[0] < 0:
        heading = math.atan2(-(pts[1][1] - pts[0][1]), -(pts[1][0] - pts[0][0]))
    schedule, t, yaw = [], 0.0, heading
    for i in range(len(pts) - 1):
        dx, dy = pts[i + 1][0] - pts[i][0], pts[i + 1][1] - pts[i][1]
        length = math.hypot(dx, dy)
        if length == 0.0:
            continue
        direction = dirs[min(i, len(dirs) - 1)]
        # a segment driven backwards: the robot faces away from where it goes
        target = math.atan2(direction * dy, direction * dx)
        turn = math.atan2(math.sin(target - yaw), math.cos(target - yaw))
        if abs(turn) > 1e-12:
            dur = abs(turn) / cfg.turn_rate
            schedule.append((t, dur, 0.0, math.copysign(cfg.turn_rate, turn)))
            t += dur
        dur = length / cfg.v_r
        schedule.append((t, dur, direction * cfg.v_r, 0.0))
        t += dur
        yaw = target
    return schedule, heading, pts[0]


class ReferenceCart:
    """Integrates the reference unicycle; :meth:`advance` moves it to a later time."""

    def __init__(self, config):
        self.config = config
        self._schedule = None
        pose = config.initial_pose_r
        if config.shape == 'waypoints':
            self._schedule, yaw, start = _waypoint_schedule(config)
            pose = (start[0], start[1], yaw)
        self.t = 0.0
        self.pose = tuple(float(p) for p in pose)
        self._command = (0.0, 0.0)

    def set_command(self, v, w):
        """Set the teleop velocity ``(v_r, w_r)``, held until the next call."""
        self._command = (float(v), float(w))

    @property
    def command(self):
        """Return the teleop velocity ``(v_r, w_r)`` last set."""
        return self._command

    def profile(self, t):
        """Return ``(v_r, w_r, vdot_r, wdot_r)`` at time ``t`` [s]."""
        cfg = self.config
        shape = cfg.shape
        if shape == 'circle':
            return cfg.v_r, cfg.w_r, 0.0, 0.0
        if shape == 'line':
            return cfg.v_r, 0.0, 0.0, 0.0
        if shape == 'spiral':
            return cfg.v_r, cfg.w_r * t, 0.0, cfg.w_r
        if shape == 'figure_eight':
            om = 2.0 * math.pi / cfg.period_s
            a = BESSEL_J0_FIRST_ZERO
            return cfg.v_r, a * om * math.cos(om * t), 0.0, -a * om * om * math.sin(om * t)
        if shape == 'lane_change':
            # th = th0 + s A sin^2(pi t / P), s = +1, -1, +1, ... per period: lane changes
            # to the left and back
            p = cfg.period_s
            s = 1.0 if int(t // p) % 2 == 0 else -1.0
            om = 2.0 * math.pi / p
            a = s * cfg.lane_change_heading
            return cfg.v_r, 0.5 * a * om * math.sin(om * t), 0.0, \
                0.5 * a * om * om * math.cos(om * t)
        if shape == 'teleop':
            return self._command[0], self._command[1], 0.0, 0.0
        if shape == 'excitation':
            return excitation_profile(t, cfg.v_r, cfg.speed_amplitude, cfg.yaw_rate_amplitude,
                                      cfg.period_s)
        for t0, dur, v, w in self._schedule:
            if t < t0 + dur:
                return v, w, 0.0, 0.0
        return 0.0, 0.0, 0.0, 0.0

    def state(self):
        """Return ``(pose, twist, accel)`` at the current time."""
        v, w, dv, dw = self.profile(self.t)
        return self.pose, (v, w), (dv, dw)

    def advance(self, t_new):
        """
        Integrate the pose up to ``t_new`` [s] (RK4 in equal sub-steps <= ``max_step_s``).

        A waypoint path's velocity jumps where a segment ends: each segment inside the span is
        integrated on its own with its velocity held, since an RK4 step straddling a jump
        would leave a heading error that the rest of the path carries on.
        """
        span = t_new - self.t
        if span <= 0.0:
            return self.state()
        edges = [self.t] + self._segment_ends(self.t, t_new) + [t_new]
        x, y, th = self.pose
        for a, b in zip(edges[:-1], edges[1:]):
            n = max(1, int(math.ceil((b - a) / self.config.max_step_s - 1e-9)))
            if self._schedule is None:   # the velocity profile at every RK4 stage
                x, y, th, _, _, _ = INTEGRATE_PROFILE(_CART, (x, y, th, 0.0, 0.0, 0.0), a,
                                                      (b - a) / n, n, self._velocity, True,
                                                      NO_NOISE)
            else:   # a segment's velocity, held
                x, y, th, _, _, _ = INTEGRATE_UNICYCLE(_CART, (x, y, th, 0.0, 0.0, 0.0), a,
                                                       (b - a) / n, n,
                                                       self.profile(0.5 * (a + b))[:2], False,
                                                       NO_NOISE)
        self.pose = (x, y, math.atan2(math.sin(th), math.cos(th)))
        self.t = t_new
        return self.state()

    def _velocity(self, t):
        return self.profile(t)[:2]

    def _segment_ends(self, t0, t1):
        if self._schedule is None:
            return []
        ends = (start + dur for start, dur, _, _ in self._schedule)
        return [t for t in ends if t0 + 1e-12 < t < t1 - 1e-12]


def load_waypoints(path):
    """
    Read waypoints from a text file: one ``x y`` (or ``x, y``) pair per line, ``#`` comments.

    Returns the flat tuple ``(x0, y0, x1, y1, ...)``; raises ``ParameterError`` naming the
    file and line on bad content, ``OSError`` when unreadable.
    """
    out = []
    with open(path, encoding='utf-8') as f:
        for lineno, line in enumerate(f, 1):
            line = line.split('#', 1)[0].replace(',', ' ').strip()
            if not line:
                continue
            parts = line.split()
            if len(parts) != 2:
                raise ParameterError('waypoints_file', f'{path}:{lineno}: expected "x y"')
            try:
                out.extend(float(p) for p in parts)
            except ValueError:
                raise ParameterError('waypoints_file',
                                     f'{path}:{lineno}: not a number') from None
    return tuple(out)
