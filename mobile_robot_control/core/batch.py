# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Vectorised batch simulator: N robots in one numpy state, one shared reference cart.

Every robot may have its own plant (mass, inertia, centre-of-mass offset, friction,
disturbance, torque limit, initial condition); all share the scenario's reference, commander
gains and controller configuration. Each control period runs, for all robots at once, the
sequence of :func:`~.simulate.simulate`::

    odometry at t_k -> reference at t_k (computed once) -> commander (eqs. 8-9)
    -> controller (eqs. 17-20, or a baseline) -> plant: RK4 over [t_k, t_k+1] (eqs. 4, 12)

with the *same* equation functions as the scalar path, called with ``xp=numpy``:
:func:`~.kinematic.tracking_error`, :func:`~.kinematic.velocity_command`,
:func:`~.kinematic.command_derivative`, :func:`~.dynamic.control_law`,
:func:`~.model.friction_force`, :func:`~.model.derivative`, :func:`~.model.wheel_torques`.
The arithmetic is written in the same order as :class:`~.model.Plant`, so robot ``i`` of a
batch reproduces ``simulate()`` of its own plant to rounding (numpy's and ``math``'s
``sin``/``cos``/``hypot`` may differ in the last bit; measured: ~1e-11 absolute on
``rho_hat``, ~1e-13 elsewhere, over 3 s; test_batch.py checks 1e-9).

Noise: robot ``i`` owns ``numpy.random.default_rng(disturbance.seed_i)`` and draws the same
uniform numbers in the same order as the scalar :class:`~.model.Plant` (two per physics
step, drawn ahead in blocks, which does not change the stream), so the noise of robot ``i``
is identical to the scalar run's. Robots with equal seeds get equal noise.

A *robot-step* (the unit of the benchmarks) is one physics RK4 step of one robot (1 ms at
the default 1 kHz); a control period (10 ms at 100 Hz) is ``physics_rate / control_rate``
robot-steps plus one controller evaluation.
"""

from dataclasses import dataclass, replace
import math

import numpy as np

from . import params as P
from .dynamic import control_law
from .errors import ParameterError
from .kinematic import command_derivative, tracking_error, velocity_command
from .metrics import STEADY_FRACTION
from .model import (
    base_link_pose, derivative, friction_force, generalized_force, point_c, wheel_torques,
)
from .reference import ReferenceCart
from .simulate import period_ns, Result, SERIES

# plant_simulator parameters that may differ between robots, and their widths
PER_ROBOT = {
    'mass': 1, 'inertia': 1, 'com_offset': 1, 'wheel_radius': 1, 'half_axle_length': 1,
    'friction.viscous': 2, 'friction.coulomb': 2, 'friction.coulomb_speed': 1,
    'disturbance.constant': 2, 'disturbance.amplitude': 2, 'disturbance.frequency_hz': 1,
    'disturbance.step': 2, 'disturbance.step_time_s': 1, 'disturbance.noise_bound': 2,
    'disturbance.seed': 1, 'wheel_torque_limit': 1, 'initial_pose': 3, 'initial_twist': 2,
}
SHARED_SERIES = ('t', 'ref_pose', 'ref_twist', 'ref_accel')
NOISE_BLOCK_BYTES = 64_000_000
DIVERGED_SPEED = 1e6


class PlantBatch:
    """
    The plants of N robots as arrays, from a scenario's ``plant_simulator`` values.

    ``PlantBatch(base, n, mass=array, ...)``: ``base`` is the ``plant_simulator`` parameter
    dict (``scenario.values['plant_simulator']``); keyword overrides are per-robot arrays
    of shape ``(n,)`` or ``(n, width)`` (or a scalar, broadcast), keyed by the parameter name
    with dots replaced by double underscores (``friction__viscous=...``) or given in
    ``overrides={'friction.viscous': ...}``. Values are checked against the parameter ranges
    of :mod:`.params`; an error names the parameter and the first bad robot.

    >>> from mobile_robot_control.core.scenario import default_scenario
    >>> b = PlantBatch(default_scenario().values['plant_simulator'], 3, mass=[40., 50., 60.])
    >>> b.n, b.mass.tolist()
    (3, [40.0, 50.0, 60.0])
    """

    def __init__(self, base, n, overrides=None, **kw):
        self.n = int(n)
        if self.n < 1:
            raise ParameterError('n', f'must be >= 1, got {n}')
        changes = dict(overrides or {})
        changes.update({k.replace('__', '.'): v for k, v in kw.items()})
        specs = {s.name: s for s in P.PLANT}
        self.base = dict(base)
        self.arrays = {}
        for name, width in PER_ROBOT.items():
            value = changes.pop(name, base[name])
            arr = np.array(value, dtype=float)
            shape = (self.n,) if width == 1 else (self.n, width)
            try:
                arr = np.broadcast_to(arr, shape).copy()
            except ValueError:
                raise ParameterError(name, f'expected shape {shape}, got {arr.shape}') from None
            spec = specs[name]
            bad = ~np.isfinite(arr)
            if spec.lo is not None:
                bad |= arr < spec.lo
            if spec.hi is not None:
                bad |= arr > spec.hi
            if width > 1:
                bad = bad.any(axis=1)
            if bad.any():
                i = int(np.argmax(bad))
                raise ParameterError(name, f'robot {i}: {arr[i]} outside [{spec.lo}, {spec.hi}]')
            self.arrays[name] = arr
        if changes:
            raise ParameterError(next(iter(changes)), 'not a per-robot plant parameter')
        seeds = self.arrays['disturbance.seed']
        if np.any(seeds != np.round(seeds)):
            raise ParameterError('disturbance.seed', 'must be integers')
        self.physics_rate_hz = float(base['physics_rate_hz'])
        self.mode = base['mode']
        a = self.arrays
        self.mass, self.inertia, self.com_offset = a['mass'], a['inertia'], a['com_offset']
        self.wheel_radius, self.half_axle = a['wheel_radius'], a['half_axle_length']

    @classmethod
    def from_values(cls, values_list):
        """Return a batch of the ``plant_simulator`` value dicts given (one per robot)."""
        base = values_list[0]
        for v in values_list[1:]:
            for key in ('physics_rate_hz', 'mode'):
                if v[key] != base[key]:
                    raise ParameterError(key, 'must be the same for every robot of a batch')
        over = {name: np.array([v[name] for v in values_list], dtype=float)
                for name in PER_ROBOT}
        return cls(base, len(values_list), overrides=over)

    def values(self, i):
        """Return the full ``plant_simulator`` value dict of robot ``i`` (for scalar runs)."""
        out = dict(self.base)
        for name, width in PER_ROBOT.items():
            x = self.arrays[name][i]
            if name == 'disturbance.seed':
                out[name] = int(x)
            else:
                out[name] = float(x) if width == 1 else [float(c) for c in x]
        return out

    def column(self, name, j=None):
        """Return the per-robot array of ``name`` (component ``j`` of a vector parameter)."""
        a = self.arrays[name]
        return a if j is None else a[:, j]


@dataclass
class _Nominal:
    """Per-robot nominal parameters (arrays) for the oracle, duck-typing ``NominalParams``."""

    mass: np.ndarray
    inertia: np.ndarray
    com_offset: np.ndarray


class _Noise:
    """Per-robot uniform noise, the same stream as the scalar plant's ``rng.uniform(-1, 1, 2)``."""

    def __init__(self, plants, total_steps):
        nb = plants.arrays['disturbance.noise_bound']
        self.idx = np.flatnonzero((nb[:, 0] > 0.0) | (nb[:, 1] > 0.0))
        self.active = self.idx.size > 0
        self.all = self.idx.size == plants.n
        self.n = plants.n
        self.bound = (nb[self.idx, 0], nb[self.idx, 1])
        seeds = plants.arrays['disturbance.seed'][self.idx].astype(np.int64)
        self.rngs = [np.random.default_rng(int(s)) for s in seeds]
        self.block = max(1, min(total_steps, NOISE_BLOCK_BYTES // (16 * max(1, self.idx.size))))
        self.buf = np.empty((self.block, 2, self.idx.size))
        self.j = self.block

    def draw(self):
        """Return ``(noise_F, noise_N)`` of the next physics step (zeros without noise)."""
        if not self.active:
            return 0.0, 0.0
        if self.j == self.block:
            for i, rng in enumerate(self.rngs):
                self.buf[:, :, i] = rng.uniform(-1.0, 1.0, (self.block, 2))
            self.j = 0
        u = self.buf[self.j]
        self.j += 1
        n0, n1 = u[0] * self.bound[0], u[1] * self.bound[1]
        if self.all:
            return n0, n1
        f, t = np.zeros(self.n), np.zeros(self.n)
        f[self.idx], t[self.idx] = n0, n1
        return f, t


class _Disturbance:
    """The deterministic part of ``taubar_d(t)`` per robot (:meth:`.Disturbance.deterministic`)."""

    def __init__(self, plants):
        a = plants.arrays
        self.constant = (a['disturbance.constant'][:, 0], a['disturbance.constant'][:, 1])
        self.amplitude = (a['disturbance.amplitude'][:, 0], a['disturbance.amplitude'][:, 1])
        self.freq = a['disturbance.frequency_hz']
        self.step = (a['disturbance.step'][:, 0], a['disturbance.step'][:, 1])
        self.step_time = a['disturbance.step_time_s']
        self.has_step = (self.step[0] != 0.0) | (self.step[1] != 0.0)
        self.sinusoid = bool(np.any(self.freq > 0.0))
        self.stepped = bool(np.any(self.has_step))
        self.varies = self.sinusoid or self.stepped

    def __call__(self, t):
        """Return ``(F_d, N_d)`` at time ``t`` [s] (same arithmetic as the scalar model)."""
        s = np.where(self.freq > 0.0, np.sin(2.0 * math.pi * self.freq * t), 0.0) \
            if self.sinusoid else 0.0
        on = np.where((t >= self.step_time) & self.has_step, 1.0, 0.0) if self.stepped else 0.0
        return (self.constant[0] + self.amplitude[0] * s + on * self.step[0],
                self.constant[1] + self.amplitude[1] * s + on * self.step[1])


class BatchPlantSim:
    """
    RK4 integration of N plants with the input held over a control period (eqs. 4, 12).

    The vectorised twin of :class:`~.model.Plant`: same stage order, same arithmetic.
    ``total_steps`` (physics steps of the run) caps the noise drawn ahead.
    ``state`` is a tuple of five ``(N,)`` arrays ``(x_c, y_c, theta, v, w)`` of point C.
    """

    def __init__(self, plants, total_steps=1000):
        self.plants = plants
        a = plants.arrays
        d = plants.com_offset
        pose, twist = a['initial_pose'], a['initial_twist']
        xc, yc, th = point_c(pose[:, 0], pose[:, 1], pose[:, 2], d, xp=np)
        self.state = (xc, yc, th, twist[:, 0].copy(), twist[:, 1].copy())
        self.t = 0.0
        self.m, self.d = plants.mass, d
        self.ic = plants.inertia + self.m * d * d
        self.viscous = (a['friction.viscous'][:, 0], a['friction.viscous'][:, 1])
        self.coulomb = (a['friction.coulomb'][:, 0], a['friction.coulomb'][:, 1])
        self.speed = a['friction.coulomb_speed']
        self.limit = a['wheel_torque_limit']
        self.limited = self.limit > 0.0
        self.any_limited = bool(np.any(self.limited))
        self.noise = _Noise(plants, total_steps)
        self.dist = _Disturbance(plants)
        self.kinematic = plants.mode == 'kinematic'
        self.applied = (np.zeros(plants.n), np.zeros(plants.n))

    def odometry(self):
        """Return ``(x, y, yaw, v, w)`` arrays of ``base_link`` (yaw wrapped to (-pi, pi])."""
        xc, yc, th, v, w = self.state
        x, y, _ = base_link_pose(xc, yc, th, self.d, xp=np)
        return x, y, math.pi - (math.pi - th) % (2.0 * math.pi), v, w   # model.wrap_angle

    def _saturate(self, force, torque):
        if not self.any_limited:
            return force, torque
        p = self.plants
        tr, tl = wheel_torques(force, torque, p.wheel_radius, p.half_axle)
        lim = self.limit
        sf, st = generalized_force(np.clip(tr, -lim, lim), np.clip(tl, -lim, lim),
                                   p.wheel_radius, p.half_axle)
        return np.where(self.limited, sf, force), np.where(self.limited, st, torque)

    def step(self, command, duration):
        """Advance every robot ``duration`` seconds holding ``command = (F, N)`` or ``v_c``."""
        n = max(1, int(math.ceil(duration * self.plants.physics_rate_hz - 1e-9)))
        h = duration / n
        if self.kinematic:
            self._step_kinematic(command[0], command[1], h, n)
            return
        force, torque = self._saturate(command[0], command[1])
        self.applied = (force, torque)
        x = self.state
        t = self.t
        for k in range(n):
            noise = self.noise.draw()
            t0 = self.t + k * h
            x = self._rk4(x, t0, h, force, torque, noise)
        self.state = x
        self.t = t + duration

    def _rk4(self, x, t0, h, force, torque, noise):
        m, ic, d = self.m, self.ic, self.d
        vis, cou, spd = self.viscous, self.coulomb, self.speed
        dist = self.dist

        def f(dd, s):
            ff, fn = friction_force(s[3], s[4], vis, cou, spd, xp=np)
            return derivative(s, force - ff - dd[0] - noise[0], torque - fn - dd[1] - noise[1],
                              m, ic, d, xp=np)

        if dist.varies:
            d0, d1, d2 = dist(t0), dist(t0 + 0.5 * h), dist(t0 + h)
        else:
            d0 = d1 = d2 = dist(t0)
        hh = 0.5 * h
        k1 = f(d0, x)
        x2 = tuple(a + hh * b for a, b in zip(x, k1))
        k2 = f(d1, x2)
        x3 = tuple(a + hh * b for a, b in zip(x, k2))
        k3 = f(d1, x3)
        x4 = tuple(a + h * b for a, b in zip(x, k3))
        k4 = f(d2, x4)
        h6 = h / 6.0
        return tuple(a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                     for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))

    def _step_kinematic(self, v, w, h, n):
        # The ideal velocity plant: eq. 4 alone (the first three rows of derivative()).
        m, ic, d = self.m, self.ic, self.d
        xc, yc, th, _, _ = self.state
        x = (xc, yc, th)

        def f(s):
            return derivative((s[0], s[1], s[2], v, w), 0.0, 0.0, m, ic, d, xp=np)[:3]

        hh, h6 = 0.5 * h, h / 6.0
        for _ in range(n):
            k1 = f(x)
            k2 = f(tuple(a + hh * b for a, b in zip(x, k1)))
            k3 = f(tuple(a + hh * b for a, b in zip(x, k2)))
            k4 = f(tuple(a + h * b for a, b in zip(x, k3)))
            x = tuple(a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                      for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))
        self.state = (x[0], x[1], x[2], np.array(v, dtype=float), np.array(w, dtype=float))
        self.applied = (np.zeros(self.plants.n), np.zeros(self.plants.n))
        self.t += n * h


def _through_quaternion(yaw):
    # frames.through_quaternion with numpy, in the same arithmetic (x = y = 0).
    z, w = np.sin(0.5 * yaw), np.cos(0.5 * yaw)
    return np.arctan2(2.0 * (w * z + 0.0 * 0.0), 1.0 - 2.0 * (0.0 * 0.0 + z * z))


class _OnlineMetrics:
    """:func:`~.metrics.compute_metrics` accumulated per robot without storing the series."""

    def __init__(self, n, steady_from_s):
        self.steady_from_s = steady_from_s
        z = np.zeros
        self.count = 0
        self.win = 0
        self.sum_ep2 = z(n)
        self.sum_ev2 = z(n)
        self.sum_v2 = z(n)
        self.sum_w2 = z(n)
        self.iae = z(n)
        self.ise = z(n)
        self.effort = z(n)
        self.sum_sq = z(n)
        self.ep_max = np.full(n, -np.inf)
        self.tau_peak = z(n)
        self.prev = None

    def add(self, t, ep, ev0, ev1, tau):
        evn = np.hypot(ev0, ev1)
        sq = tau[0] ** 2 + tau[1] ** 2
        if self.prev is not None:
            t_p, ep_p, sq_p = self.prev
            dt = t - t_p
            self.iae += 0.5 * (ep + ep_p) * dt
            self.ise += 0.5 * (ep ** 2 + ep_p ** 2) * dt
            self.effort += 0.5 * (sq + sq_p) * dt
        self.prev = (t, ep, sq)
        if t >= self.steady_from_s:
            self.win += 1
            self.sum_ep2 += ep ** 2
            self.sum_ev2 += evn ** 2
            self.sum_v2 += ev0 ** 2
            self.sum_w2 += ev1 ** 2
        self.count += 1
        self.sum_sq += sq
        np.maximum(self.ep_max, ep, out=self.ep_max)
        np.maximum(self.tau_peak, np.maximum(np.abs(tau[0]), np.abs(tau[1])), out=self.tau_peak)
        self.last_ep = ep

    def result(self, duration, mu, rho):
        w = max(1, self.win)
        return {
            'duration_s': duration,
            'steady_from_s': self.steady_from_s,
            'pos_err_rms_steady': np.sqrt(self.sum_ep2 / w),
            'pos_err_final': self.last_ep,
            'pos_err_max': self.ep_max,
            'vel_err_rms_steady': np.sqrt(self.sum_ev2 / w),
            'v_err_rms_steady': np.sqrt(self.sum_v2 / w),
            'w_err_rms_steady': np.sqrt(self.sum_w2 / w),
            'iae': self.iae,
            'ise': self.ise,
            'effort': self.effort,
            'torque_rms': np.sqrt(self.sum_sq / max(1, self.count)),
            'torque_peak': self.tau_peak,
            'mu_hat_final': np.stack(mu, axis=1),
            'rho_hat_final': rho,
        }


@dataclass
class BatchResult:
    """
    Outcome of :func:`simulate_batch`.

    ``metrics``: the keys of :func:`~.metrics.compute_metrics`, each an ``(N,)`` array
    (``mu_hat_final`` is ``(N, 4)``), computed online over every control instant (NaN for a
    diverged robot). ``series``: the recorded :data:`~.simulate.SERIES` (``(K, N[, w])``,
    shared ones ``(K[, w])``), empty unless asked for. ``diverged``: ``(N,)`` bool;
    ``diverged_at``: the time [s] it was detected (NaN otherwise).
    """

    metrics: dict
    series: dict
    diverged: np.ndarray
    diverged_at: np.ndarray
    controller: str
    control_rate_hz: float
    n: int

    def robot(self, i):
        """Return robot ``i``'s recorded series as a :class:`~.simulate.Result`."""
        if not self.series:
            raise ValueError('no series recorded: call simulate_batch(..., record=True)')
        out = {}
        for key, arr in self.series.items():
            out[key] = arr if key in SHARED_SERIES else arr[:, i]
        return Result(out, self.controller, self.control_rate_hz)


def _controller_config(scenario, controller, plants):
    cfg = scenario.controller()
    if controller is not None:
        cfg = replace(cfg, kind=controller)
    if plants.mode == 'kinematic':
        cfg = replace(cfg, kind='kinematic')
    nominal = cfg.nominal
    if cfg.kind == 'oracle':
        nominal = _Nominal(plants.mass, plants.inertia, plants.com_offset)
    return cfg, nominal


def simulate_batch(scenario, duration_s, plants=None, controller=None, record=False,
                   progress=None, steady_from_s=None):
    """
    Run N closed loops at once for ``duration_s`` seconds; return a :class:`BatchResult`.

    ``plants`` is a :class:`PlantBatch` (default: one robot, the scenario's plant);
    ``controller`` overrides the scenario's choice (``oracle`` gets each robot's true model,
    ``kinematic`` an ideal velocity plant). ``record``: ``False`` (metrics only), ``True``
    (every series) or a list of series names. ``progress(t, duration)`` is called about every
    simulated second. A robot whose state turns non-finite or whose speed exceeds 1e6 is
    flagged in ``diverged`` (the others go on).
    """
    if plants is None:
        plants = PlantBatch(scenario.values['plant_simulator'], 1)
    cfg, nominal = _controller_config(scenario, controller, plants)
    kinematic = cfg.kind == 'kinematic'
    if kinematic and plants.mode != 'kinematic':
        plants = PlantBatch({**plants.base, 'mode': 'kinematic'}, plants.n,
                            overrides=plants.arrays)
    n = plants.n
    g = cfg.gains
    robust = cfg.robust
    cart = ReferenceCart(scenario.reference())
    gains = scenario.commander()
    rate = scenario.control_rate_hz
    dt_ns = period_ns(rate)
    dt = dt_ns * 1e-9
    steps = int(round(duration_s * 1e9 / dt_ns))
    t_end = steps * dt_ns * 1e-9
    if steady_from_s is None:
        steady_from_s = STEADY_FRACTION * t_end
    sub = max(1, int(math.ceil(dt * plants.physics_rate_hz - 1e-9)))
    sim = BatchPlantSim(plants, total_steps=steps * sub)
    mu = tuple(np.full(n, x) for x in g.mu_init)
    zeros = np.zeros(n)
    measured = g.psi3_source == 'measured' and not kinematic
    accel = (zeros, zeros)
    prev_twist = None
    alpha = 1.0 - math.exp(-2.0 * math.pi * g.accel_filter_hz * dt) if dt > 0 else 0.0
    names = list(SERIES) if record is True else list(record or ())
    series = {}
    for key in names:
        w = SERIES[key]
        shape = (steps + 1,) if key in SHARED_SERIES else (steps + 1, n)
        series[key] = np.zeros(shape + ((w,) if w > 1 else ()))
    acc = _OnlineMetrics(n, steady_from_s)
    diverged = np.zeros(n, dtype=bool)
    diverged_at = np.full(n, np.nan)
    every = max(1, int(rate))
    rob_r, rob_R = plants.wheel_radius, plants.half_axle
    rho, eps_eff = zeros, zeros
    with np.errstate(all='ignore'):
        for k in range(steps + 1):
            t = k * dt_ns * 1e-9
            x, y, yaw, v, w = sim.odometry()
            yaw = _through_quaternion(yaw)
            ref_pose, ref_twist, ref_accel = cart.advance(t)
            ref_pose = (ref_pose[0], ref_pose[1], _through_quaternion(ref_pose[2]).item())
            v_r, w_r = ref_twist
            e = tracking_error((x, y, yaw), ref_pose, xp=np)
            v_c, sat = velocity_command(e, v_r, w_r, gains, xp=np)
            vdot_c = command_derivative(e, v, w, v_r, w_r, ref_accel[0], ref_accel[1], gains,
                                        sat, xp=np)
            if kinematic:
                u = v_c
                wrench = (zeros, zeros)
                tau = (zeros, zeros)
                mu_row, rho, eps_eff = mu, zeros, zeros
            else:
                if measured:
                    if prev_twist is not None and dt > 0.0:
                        raw = ((v - prev_twist[0]) / dt, (w - prev_twist[1]) / dt)
                        accel = tuple(a + alpha * (r - a) for a, r in zip(accel, raw))
                    prev_twist = (v, w)
                    a_vec = accel
                else:
                    a_vec = vdot_c
                a_norm = np.hypot(a_vec[0], a_vec[1])
                force, torque, mu_next, rho, eps_eff = control_law(
                    v_c[0], v_c[1], vdot_c[0], vdot_c[1], v, w, a_norm, mu, nominal, g, dt,
                    robust, xp=np)
                u = wrench = (force, torque)
                tau = wheel_torques(force, torque, rob_r, rob_R)
                mu_row = mu
                mu = tuple(np.asarray(m) for m in mu_next)
            ep = np.hypot(ref_pose[0] - x, ref_pose[1] - y)
            acc.add(t, ep, v_c[0] - v, v_c[1] - w, tau)
            if names:
                row = {'t': t, 'pose': (x, y, yaw), 'twist': (v, w), 'ref_pose': ref_pose,
                       'ref_twist': ref_twist, 'ref_accel': ref_accel, 'e': e, 'v_c': v_c,
                       'vdot_c': vdot_c, 'wrench': wrench, 'wheel_torque': tau,
                       'mu_hat': mu_row, 'rho_hat': rho, 'eps_eff': eps_eff}
                for key in names:
                    val = row[key]
                    if key in SHARED_SERIES or SERIES[key] == 1:
                        series[key][k] = val
                    else:
                        series[key][k] = np.stack(np.broadcast_arrays(*val), axis=-1)
            if k == steps:
                break
            sim.step(u, dt)
            xs = sim.state
            bad = ~(np.isfinite(xs[0]) & np.isfinite(xs[1]) & np.isfinite(xs[2])
                    & np.isfinite(xs[3]) & np.isfinite(xs[4])) | (np.abs(xs[3]) > DIVERGED_SPEED)
            new = bad & ~diverged
            if new.any():
                diverged_at[new] = t
                diverged |= new
            if progress is not None and k % every == 0:
                progress(t, duration_s)
    metrics = acc.result(t_end, mu_row, np.asarray(rho) + zeros)   # as recorded at t_end
    if diverged.any():
        for key, arr in metrics.items():
            if isinstance(arr, np.ndarray) and arr.shape[:1] == (n,):
                arr = arr.astype(float)
                arr[diverged] = np.nan
                metrics[key] = arr
    return BatchResult(metrics, series, diverged, diverged_at, cfg.kind, rate, n)
