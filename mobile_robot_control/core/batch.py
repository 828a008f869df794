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

with the *same* loop and equation functions as the scalar path: called with ``xp=numpy``,
:func:`~.simulate.closed_loop`, :func:`~.kinematic.commander_step`,
:class:`~.dynamic.DynamicController`, :func:`~.model.saturate_wrench` and
:class:`~.metrics.MetricsAccumulator`; compiled and run robot by robot
(:func:`~.kernels.integrate_batch`), the plant's :func:`~.model.dynamics`,
:func:`~.model.rk4` and :func:`~.model.disturbance_at`. Robot ``i`` of a batch therefore
reproduces ``simulate()`` of its own plant to rounding (numpy's and ``math``'s
``sin``/``cos``/``hypot`` may differ in the last bit; test_batch.py checks 1e-9).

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
from .dynamic import DynamicController, substitute_baseline
from .errors import ParameterError
from .metrics import MetricsAccumulator, STEADY_FRACTION
from .model import (
    base_link_pose, casters_at, disturbance_params, disturbance_varies, LATERAL_TAU_STEPS,
    point_c, rhs_params, saturate_wrench, traction_params, wheel_loads, wrap_angle,
    uniform_noise, yaw_inertia,
)
from .reference import ReferenceCart
from .simulate import closed_loop, period_ns, Result, SERIES

# plant_simulator parameters that may differ between robots, and their widths
PER_ROBOT = {
    'mass': 1, 'inertia': 1, 'com_offset': 1, 'wheel_radius': 1, 'wheel_separation': 1,
    'friction.viscous': 2, 'friction.coulomb': 2, 'friction.coulomb_speed': 1,
    'disturbance.constant': 2, 'disturbance.amplitude': 2, 'disturbance.frequency_hz': 1,
    'disturbance.step': 2, 'disturbance.step_time_s': 1, 'disturbance.noise_bound': 2,
    'disturbance.seed': 1, 'wheel_torque_limit': 1, 'initial_pose': 3, 'initial_twist': 2,
    'floor_friction': 1,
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
        self.traction_limit = bool(base.get('traction_limit', False))
        a = self.arrays
        self.mass, self.inertia, self.com_offset = a['mass'], a['inertia'], a['com_offset']
        self.wheel_radius = a['wheel_radius']
        self.half_axle_length = 0.5 * a['wheel_separation']  # R

    @classmethod
    def from_values(cls, values_list):
        """Return a batch of the ``plant_simulator`` value dicts given (one per robot)."""
        base = values_list[0]
        for v in values_list[1:]:
            for key in ('physics_rate_hz', 'mode', 'traction_limit', 'caster_positions',
                        'com_height'):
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


class _Noise:
    """
    Per-robot uniform noise, the same stream as the scalar plant's ``rng.uniform(-1, 1, 2)``.

    Drawn ahead in blocks of whole control periods into an ``(N, block, 2)`` buffer (each
    robot's draws contiguous, as :func:`.kernels.integrate_batch` reads them); robots without
    noise get zeros.
    """

    def __init__(self, plants, total_steps, sub):
        nb = plants.arrays['disturbance.noise_bound']
        self.idx = np.flatnonzero((nb[:, 0] > 0.0) | (nb[:, 1] > 0.0))
        self.active = self.idx.size > 0
        self.all = self.idx.size == plants.n
        self.bound = nb[self.idx][:, None, :]
        seeds = plants.arrays['disturbance.seed'][self.idx].astype(np.int64)
        self.rngs = [np.random.default_rng(int(s)) for s in seeds]
        periods = max(1, min(-(-total_steps // sub),
                             NOISE_BLOCK_BYTES // (16 * sub * max(1, self.idx.size))))
        self.block = periods * sub
        self.none = np.zeros((plants.n, 0, 2))
        self.buf = self.none
        self.j = 0

    def draw(self, n):
        """Return the ``(N, n, 2)`` noise of the next ``n`` physics steps (``(N, 0, 2)``: none)."""
        if not self.active:
            return self.none
        if self.j + n > self.buf.shape[1]:
            left = self.buf[:, self.j:]
            kept = left.shape[1]
            fresh = max(self.block, n) - kept
            buf = np.zeros((self.buf.shape[0], kept + fresh, 2))
            buf[:, :kept] = left
            new = buf[:, kept:] if self.all else np.empty((self.idx.size, fresh, 2))
            for k, rng in enumerate(self.rngs):   # each robot's stream goes on where it was
                uniform_noise(rng, self.bound[k], fresh, out=new[k])
            if not self.all:
                buf[self.idx, kept:] = new
            self.buf, self.j = buf, 0
        out = self.buf[:, self.j:self.j + n]
        self.j += n
        return out


def _traction_params(plants):
    """
    Return the ``(18, N)`` per-robot :func:`~.model.traction_params` of a batch.

    Each robot's wheel loads (:func:`~.model.wheel_loads`) from its mass, ``com_offset`` and
    ``half_axle_length`` on the batch's casters and ``com_height``, its friction circles
    from its own ``floor_friction``: loads are solved once per distinct geometry, per unit
    weight.
    """
    a = plants.arrays
    m, inertia, d = plants.mass, plants.inertia, plants.com_offset
    big_r = plants.half_axle_length
    flat, height = tuple(plants.base['caster_positions']), float(plants.base['com_height'])
    unique, which = np.unique(np.stack([d, big_r], axis=1), axis=0, return_inverse=True)
    solved = np.empty((len(unique), 6))
    for j, (dj, rj) in enumerate(unique):
        (n_r, n_l), ((xr, yr), (xl, yl)) = wheel_loads(1.0, dj, rj, casters_at(flat, dj, rj),
                                                       height)
        solved[j] = (n_r, n_l, xr, yr, xl, yl)
    per = solved[np.ravel(which)]
    loads = (per[:, 0] * m, per[:, 1] * m)
    transfer = ((per[:, 2], per[:, 3]), (per[:, 4], per[:, 5]))
    n = plants.n
    full = (lambda x: np.broadcast_to(np.asarray(x, dtype=float), (n,)))
    return np.array([full(x) for x in traction_params(
        m, inertia, d, (a['friction.viscous'][:, 0], a['friction.viscous'][:, 1]),
        (a['friction.coulomb'][:, 0], a['friction.coulomb'][:, 1]),
        a['friction.coulomb_speed'], big_r, LATERAL_TAU_STEPS / plants.physics_rate_hz,
        a['floor_friction'], loads, transfer)])


class BatchPlantSim:
    """
    RK4 integration of N plants with the input held over a control period (eqs. 4, 12).

    The vectorised twin of :class:`~.model.Plant`: the same :func:`~.model.dynamics`,
    :func:`~.model.rk4` and :func:`~.model.disturbance_at`, compiled and run robot by
    robot (:func:`~.kernels.integrate_batch`), and :func:`~.model.saturate_wrench` with
    ``xp=numpy``. ``total_steps`` (physics steps of the run) caps the noise drawn ahead;
    ``sub`` is the physics steps per control period. ``state`` is the ``(6, N)`` array
    ``(x_c, y_c, theta, v, w, v_y)`` of point C. With ``traction_limit`` (shared by the
    batch; mode dynamic) the model is :func:`~.model.traction_dynamics`, each robot with the
    friction circles of its own ``floor_friction``, mass and geometry.
    """

    def __init__(self, plants, total_steps=1000, sub=1):
        from .kernels import integrate_batch   # numba: loaded by the batch simulator only
        self._integrate = integrate_batch
        self.plants = plants
        a = plants.arrays
        d = plants.com_offset
        pose, twist = a['initial_pose'], a['initial_twist']
        xc, yc, th = point_c(pose[:, 0], pose[:, 1], pose[:, 2], d, xp=np)
        self.state = np.array([xc, yc, th, twist[:, 0], twist[:, 1], np.zeros(plants.n)],
                              dtype=float)
        self.t = 0.0
        self.d = d
        m = plants.mass
        self.kinematic = plants.mode == 'kinematic'
        n = plants.n
        full = (lambda x: np.broadcast_to(np.asarray(x, dtype=float), (n,)))
        self.p = np.array([full(x) for x in rhs_params(
            m, yaw_inertia(m, plants.inertia, d), d,
            (a['friction.viscous'][:, 0], a['friction.viscous'][:, 1]),
            (a['friction.coulomb'][:, 0], a['friction.coulomb'][:, 1]),
            a['friction.coulomb_speed'])])
        self.traction = plants.traction_limit and not self.kinematic
        if self.traction:
            self.p = _traction_params(plants)
        self.limit = a['wheel_torque_limit']
        self.noise = _Noise(plants, total_steps, sub)
        pair = (lambda name: (a[name][:, 0], a[name][:, 1]))
        self.dist = np.array([full(x) for x in disturbance_params(
            pair('disturbance.constant'), pair('disturbance.amplitude'),
            a['disturbance.frequency_hz'], pair('disturbance.step'),
            a['disturbance.step_time_s'])])
        self.varies = bool(np.any(disturbance_varies(self.dist)))
        self.applied = (np.zeros(n), np.zeros(n))

    def odometry(self):
        """Return ``(x, y, yaw, v, w)`` arrays of ``base_link`` (yaw wrapped to (-pi, pi])."""
        xc, yc, th, v, w, _ = self.state
        x, y, _ = base_link_pose(xc, yc, th, self.d, xp=np)
        return x, y, wrap_angle(th), v, w

    def step(self, command, duration):
        """Advance every robot ``duration`` seconds holding ``command = (F, N)`` or ``v_c``."""
        p = self.plants
        n = max(1, int(math.ceil(duration * p.physics_rate_hz - 1e-9)))
        h = duration / n
        # a new state array: what odometry() gave out (its v and w rows) stays as it was
        self.state = self.state.copy()
        if self.kinematic:
            u = np.empty((2, p.n))
            u[0], u[1] = command[0], command[1]
            self._integrate(self.state, self.p, self.dist, False, u, self.noise.none,
                            self.t, h, n, True, False)
            self.state[3:5] = u
        else:
            force, torque = saturate_wrench(command[0], command[1], p.wheel_radius,
                                            p.half_axle_length, self.limit, xp=np)
            self.applied = (force, torque)
            u = np.empty((2, p.n))
            u[0], u[1] = force, torque
            self._integrate(self.state, self.p, self.dist, self.varies, u, self.noise.draw(n),
                            self.t, h, n, False, self.traction)
        self.t += duration

    def slip(self):
        """
        Return ``(lateral, (ratio_right, ratio_left))``, each ``(N,)``: the scalar plant's.

        Under the traction limit, the side speed of each robot's axle midpoint and its
        wheels' slip ratios (:meth:`~.model.Plant.slip`, compiled); without it 0 (eq. 12's
        wheels roll).
        """
        if not self.traction:
            return 0.0, (0.0, 0.0)
        from .kernels import slip_batch
        out = np.empty((2, self.plants.n))
        force, torque = self.applied
        slip_batch(self.state, self.p, self.dist, self.t, np.asarray(force, dtype=float),
                   np.asarray(torque, dtype=float), out)
        return self.state[5].copy(), (out[0], out[1])

    def diverged(self):
        """Return the ``(N,)`` mask of robots whose state is not finite or runs away."""
        xs = self.state
        return ~np.isfinite(xs).all(axis=0) | (np.abs(xs[3]) > DIVERGED_SPEED)


@dataclass
class BatchResult:
    """
    Outcome of :func:`simulate_batch`.

    ``metrics``: the keys of :func:`~.metrics.compute_metrics`, each an ``(N,)`` array
    (``mu_hat_final`` is ``(N, 4)``), computed online over every control instant (NaN for a
    diverged robot), and two of the motor limit: ``torque_demand_peak``, the largest
    ``max(|tau_R|, |tau_L|) / limit`` the controller asked for before shaping, and
    ``saturated_fraction``, the share of control instants at which it was above 1
    (``saturated_fraction_steady``: of those in the steady window); ``lateral_slip_peak``
    [m/s], the largest side speed of the axle midpoint (0 without ``traction_limit``: eq.
    12's wheels roll). The limit is the
    controller's ``wheel_torque_limit`` (it shapes every command to it: above 1 the command
    was shaped); when the controller has none, the motors' (the plant's
    ``wheel_torque_limit``, or ``motor_limit``: above 1 the plant clipped what it was
    asked); 0 when neither has one. ``series``: the recorded :data:`~.simulate.SERIES`
    (``(K, N[, w])``, shared ones ``(K[, w])``), empty unless asked for. ``diverged``:
    ``(N,)`` bool; ``diverged_at``: the time [s] it was detected (NaN otherwise).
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


def simulate_batch(scenario, duration_s, plants=None, controller=None, record=False,
                   progress=None, steady_from_s=None, motor_limit=None, plant_factory=None):
    """
    Run N closed loops at once for ``duration_s`` seconds; return a :class:`BatchResult`.

    ``plants`` is a :class:`PlantBatch` (default: one robot, the scenario's plant);
    ``controller`` overrides the scenario's choice (``oracle`` gets each robot's true model,
    ``kinematic`` an ideal velocity plant). ``record``: ``False`` (metrics only), ``True``
    (every series) or a list of series names. ``progress(t, duration)`` is called about every
    simulated second. A robot whose state turns non-finite or whose speed exceeds 1e6 is
    flagged in ``diverged`` (the others go on). ``motor_limit`` [N m]: the motors' limit
    that the demand of a controller without a limit of its own is measured against
    (:class:`BatchResult`; default: each plant's ``wheel_torque_limit``).
    ``plant_factory(plants, total_steps, sub)`` makes the batch plant (default
    :class:`BatchPlantSim`, eq. 12; ``mobile_robot_control.physics.batch_plant`` for every
    engine: the core knows no other, as :func:`~.simulate.simulate`'s ``plant_factory``).
    """
    if plants is None:
        plants = PlantBatch(scenario.values['plant_simulator'], 1)
    cfg = scenario.controller()
    if controller is not None:
        cfg = replace(cfg, kind=controller)
    cfg, mode = substitute_baseline(cfg, plants.mode, plants)
    if mode != plants.mode:
        plants = PlantBatch({**plants.base, 'mode': mode}, plants.n, overrides=plants.arrays)
    n = plants.n
    rate = scenario.control_rate_hz
    dt_ns = period_ns(rate)
    steps = int(round(duration_s * 1e9 / dt_ns))
    t_end = steps * dt_ns * 1e-9
    if steady_from_s is None:
        steady_from_s = STEADY_FRACTION * t_end
    sub = max(1, int(math.ceil(dt_ns * 1e-9 * plants.physics_rate_hz - 1e-9)))
    sim = (plant_factory or BatchPlantSim)(plants, total_steps=steps * sub, sub=sub)
    ctrl = DynamicController(cfg, xp=np)
    ctrl.mu_hat = tuple(np.full(n, x) for x in cfg.gains.mu_init)
    names = list(SERIES) if record is True else list(record or ())
    series = {}
    for key in names:
        w = SERIES[key]
        shape = (steps + 1,) if key in SHARED_SERIES else (steps + 1, n)
        series[key] = np.zeros(shape + ((w,) if w > 1 else ()))
    acc = MetricsAccumulator(steady_from_s)
    diverged = np.zeros(n, dtype=bool)
    diverged_at = np.full(n, np.nan)
    last = {}
    demand = {'peak': np.zeros(n), 'saturated': np.zeros(n), 'count': 0,
              'steady': np.zeros(n), 'steady_count': 0, 'slip': np.zeros(n)}
    # without a limit of the controller's, the demand is of the motors: the plant's limit
    motors = None
    if not cfg.gains.wheel_torque_limit > 0.0:
        motors = np.broadcast_to(np.asarray(
            plants.arrays['wheel_torque_limit'] if motor_limit is None else motor_limit,
            dtype=float), (n,))
        motors = np.where(motors > 0.0, motors, np.inf)

    def sink(k, row):
        pose, ref = row['pose'], row['ref_pose']
        ep = np.hypot(ref[0] - pose[0], ref[1] - pose[1])
        tw, v_c, tau = row['twist'], row['v_c'], row['wheel_torque']
        acc.add(row['t'], ep[None], (v_c[0] - tw[0])[None], (v_c[1] - tw[1])[None],
                (np.asarray(tau[0])[None], np.asarray(tau[1])[None]))
        last.update(mu_hat=row['mu_hat'], rho_hat=row['rho_hat'])
        if motors is None:
            dem = np.asarray(row['torque_demand'], dtype=float)
        else:
            dem = np.maximum(np.abs(tau[0]), np.abs(tau[1])) / motors
        np.maximum(demand['peak'], dem, out=demand['peak'])
        demand['saturated'] += dem > 1.0
        demand['count'] += 1
        np.maximum(demand['slip'], np.abs(row['slip']), out=demand['slip'])
        if row['t'] >= steady_from_s:
            demand['steady'] += dem > 1.0
            demand['steady_count'] += 1
        for key in names:
            val = row[key]
            if key in SHARED_SERIES or SERIES[key] == 1:
                series[key][k] = val
            else:
                series[key][k] = np.stack(np.broadcast_arrays(*val), axis=-1)

    def watch(t):
        new = sim.diverged() & ~diverged
        if new.any():
            diverged_at[new] = t
            diverged[:] |= new

    with np.errstate(all='ignore'):
        closed_loop(ReferenceCart(scenario.reference()), scenario.commander(), ctrl, sim, steps,
                    dt_ns, sink, plants.wheel_radius, plants.half_axle_length,
                    cfg.kind == 'kinematic', xp=np, watch=watch, progress=progress,
                    duration_s=duration_s)
    zeros = np.zeros(n)
    metrics = acc.result()
    metrics['duration_s'] = t_end
    metrics['mu_hat_final'] = np.stack([np.asarray(m) + zeros for m in last['mu_hat']], axis=1)
    metrics['rho_hat_final'] = np.asarray(last['rho_hat']) + zeros   # as recorded at t_end
    metrics['torque_demand_peak'] = demand['peak']
    metrics['saturated_fraction'] = demand['saturated'] / max(1, demand['count'])
    metrics['saturated_fraction_steady'] = demand['steady'] / max(1, demand['steady_count'])
    metrics['lateral_slip_peak'] = demand['slip']
    if diverged.any():
        for key, arr in metrics.items():
            if isinstance(arr, np.ndarray) and arr.shape[:1] == (n,):
                arr = arr.astype(float)
                arr[diverged] = np.nan
                metrics[key] = arr
    return BatchResult(metrics, series, diverged, diverged_at, cfg.kind, rate, n)
