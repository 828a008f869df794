# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Offline closed loop: reference cart -> commander (eqs. 8-9) -> controller (17-20) -> plant.

:func:`simulate` runs exactly the sequence the lockstep ROS graph runs at every control
period ``k`` (time ``t_k = k / control_rate_hz``)::

    plant odometry at t_k   (yaw through a quaternion, as in a message)
    reference at t_k        (the cart advanced to t_k)
    commander: v_c, vdot_c
    controller: wrench (F, N), mu_hat update          (kinematic: the plant takes v_c)
    plant: hold the command over [t_k, t_k+1]

so that a lockstep ROS run and this function agree to rounding.
"""

from collections import deque
from dataclasses import dataclass, replace
import math

import numpy as np

from .dynamic import DynamicController, substitute_baseline
from .errors import ParameterError
from .frames import through_quaternion
from .kinematic import commander_step
from .model import Plant, wheel_torques
from .reference import ReferenceCart

SERIES = {
    't': 1, 'pose': 3, 'twist': 2, 'ref_pose': 3, 'ref_twist': 2, 'ref_accel': 2,
    'e': 3, 'v_c': 2, 'vdot_c': 2, 'wrench': 2, 'wheel_torque': 2, 'mu_hat': 4,
    'rho_hat': 1, 'eps_eff': 1, 'torque_demand': 1, 'v_cmd': 2,
    # what the plant did: the torques its wheels applied over the period that ended at t
    # (after their limit), the lateral speed of the axle midpoint and the wheels' slip
    # ratios at t (all 0 on eq. 12 without its traction limit, whose wheels roll)
    'applied_torque': 2, 'slip': 1, 'wheel_slip': 2,
}


@dataclass
class Result:
    """Time series of a run, one row per control period (arrays of shape ``(K,)``/``(K, n)``)."""

    series: dict
    controller: str
    control_rate_hz: float

    def __getattr__(self, name):
        try:
            return self.__dict__['series'][name]
        except KeyError:
            raise AttributeError(name) from None

    def to_npz(self, path):
        """Write the series to an ``.npz`` file."""
        np.savez(path, **self.series)

    def to_csv(self, path):
        """Write the series to a CSV file with one column per component."""
        cols, names = [], []
        for key, arr in self.series.items():
            a = arr.reshape(len(arr), -1)
            for j in range(a.shape[1]):
                cols.append(a[:, j])
                names.append(key if a.shape[1] == 1 else f'{key}_{j}')
        np.savetxt(path, np.column_stack(cols), delimiter=',', header=','.join(names),
                   comments='')


class SimulationDiverged(ArithmeticError):
    """The closed loop blew up (non-finite or overflowing state); says when."""


class SeriesRecorder:
    """Preallocated storage of the :data:`SERIES` of one robot, a row per control instant."""

    def __init__(self, n):
        self.n = n
        self.k = 0
        self.data = {key: np.zeros((n, w)) if w > 1 else np.zeros(n) for key, w in SERIES.items()}

    def __call__(self, k, row):
        """Store the row of control instant ``k``."""
        data = self.data
        for key, value in row.items():
            data[key][k] = value
        self.k = k + 1

    def result(self, controller, rate):
        """Return the :class:`Result` of the rows stored so far."""
        return Result({k: v[:self.k] for k, v in self.data.items()}, controller, rate)


def eq12_plant(config, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
    """
    Return the eq. 12 :class:`~.model.Plant` of ``config``: the default plant factory.

    The core knows no other engine: ``engine: mujoco`` needs the factory of the physics
    package (``mobile_robot_control.physics.make_plant``), which the ``simulate`` command
    passes.
    """
    if config.engine != 'eq12':
        raise ParameterError('engine', f'{config.engine!r} needs a plant factory that makes '
                                       'it: simulate(..., plant_factory=mobile_robot_control.'
                                       'physics.make_plant)')
    return Plant(config, pose=pose, twist=twist, t=t)


def build_loop(scenario, controller=None, plant_factory=eq12_plant):
    """
    Return the core objects of a scenario: ``(cart, gains, ctrl_cfg, plant)``.

    ``controller`` overrides the scenario's choice; :func:`~.dynamic.substitute_baseline`
    gives ``oracle`` the plant's true model and ``kinematic`` an ideal velocity plant.
    ``plant_factory(config, pose, twist)`` makes the plant (:func:`eq12_plant`, or
    ``mobile_robot_control.physics.make_plant`` for every engine); ``oracle`` gets the
    robot of the plant it made (a MuJoCo model file's, measured).
    """
    plant_cfg = scenario.plant()
    ctrl_cfg = scenario.controller()
    if controller is not None:
        ctrl_cfg = replace(ctrl_cfg, kind=controller)
    ctrl_cfg, mode = substitute_baseline(ctrl_cfg, plant_cfg.mode)
    plant_cfg = replace(plant_cfg, mode=mode)
    pv = scenario.values['plant_simulator']
    plant = plant_factory(plant_cfg, pose=pv['initial_pose'], twist=pv['initial_twist'])
    ctrl_cfg, _ = substitute_baseline(ctrl_cfg, mode, plant.config.robot)
    return ReferenceCart(scenario.reference()), scenario.commander(), ctrl_cfg, plant


def period_ns(rate_hz):
    """Control period in integer nanoseconds (the stamps' resolution)."""
    return int(round(1e9 / rate_hz))


def closed_loop(cart, gains, ctrl, plant, steps, dt_ns, sink, r, half_axle, kinematic=False,
                xp=math, delay_periods=0, dead_time=0.0, watch=None, progress=None,
                duration_s=0.0):
    """
    Run ``steps`` control periods of the loop of the module docstring: the one loop.

    ``ctrl`` is a :class:`~.dynamic.DynamicController` (``kinematic``: the baseline whose
    plant takes ``v_c``; the controller is not stepped); ``plant`` a :class:`~.model.Plant`,
    another plant of its interface (``mobile_robot_control.physics``: its ``joint_state`` and
    ``slip`` are recorded) or the batch's vectorised plant (``xp=numpy``, one array entry per
    robot; its ``applied`` wrench and its ``slip`` are recorded).
    ``sink(k, row)`` receives every control instant's :data:`SERIES` row. ``watch(t)`` is
    called after every plant step (divergence checks). ``r``, ``half_axle`` map the wrench
    to wheel torques.
    """
    dt = dt_ns * 1e-9
    pending = deque([(0.0, 0.0)] * int(delay_periods))
    every = max(1, int(round(1e9 / dt_ns)))
    zero = (0.0, 0.0)
    # a plant that reports its wheels (eq. 12's, MuJoCo's); the batch plant: its wrench
    wheels = hasattr(plant, 'joint_state')
    for k in range(steps + 1):
        t = k * dt_ns * 1e-9
        x, y, yaw, v, w = plant.odometry()
        pose = (x, y, through_quaternion(yaw, xp))
        ref_pose, ref_twist, ref_accel = cart.advance(t)
        ref_pose = (ref_pose[0], ref_pose[1], through_quaternion(ref_pose[2]))
        cmd = commander_step(pose, (v, w), ref_pose, ref_twist, ref_accel, gains, xp)
        if kinematic:
            u = cmd.v_c
            row = {'wrench': zero, 'wheel_torque': zero, 'mu_hat': ctrl.mu_hat,
                   'rho_hat': 0.0, 'eps_eff': 0.0, 'torque_demand': 0.0, 'v_cmd': u}
        else:
            out = ctrl.step(cmd.v_c, cmd.vdot_c, (v, w), dt, dead_time)
            u = out.wrench
            row = {'wrench': u, 'wheel_torque': wheel_torques(u[0], u[1], r, half_axle),
                   'mu_hat': out.mu_hat, 'rho_hat': out.rho_hat, 'eps_eff': out.eps_eff,
                   'torque_demand': out.demand, 'v_cmd': out.command}
        row.update(t=t, pose=pose, twist=(v, w), ref_pose=ref_pose, ref_twist=ref_twist,
                   ref_accel=ref_accel, e=cmd.e, v_c=cmd.v_c, vdot_c=cmd.vdot_c)
        lateral, ratios = plant.slip()
        if wheels:
            row.update(applied_torque=plant.joint_state()[2], slip=lateral, wheel_slip=ratios)
        else:
            row.update(applied_torque=wheel_torques(*plant.applied, r, half_axle), slip=lateral,
                       wheel_slip=ratios)
        sink(k, row)
        if k == steps:
            break
        if pending:
            pending.append(u)
            u = pending.popleft()
        plant.step(u, dt)
        if watch is not None:
            watch(t)
        if progress is not None and k % every == 0:
            progress(t, duration_s)


def simulate(scenario, duration_s, controller=None, progress=None, delay_periods=0,
             compensate_delay=True, plant_factory=eq12_plant):
    """
    Run the closed loop for ``duration_s`` seconds of simulated time; return a :class:`Result`.

    ``progress(t, duration)`` is called about every simulated second when given.
    ``plant_factory`` makes the plant (:func:`build_loop`): the default knows eq. 12 only.

    ``delay_periods`` > 0 models a real-time loop that answers late: the command computed
    from the odometry at ``t_k`` is held over ``[t_k+d, t_k+d+1]`` (zero before the first
    one arrives), as the real-time plant does when the two hops to the controller take
    ``d`` more periods. With ``compensate_delay`` the controller is told that dead time, as
    the real-time node measures it (:func:`~mobile_robot_control.core.dynamic.control_law`).
    """
    cart, gains, ctrl_cfg, plant = build_loop(scenario, controller, plant_factory)
    rate = scenario.control_rate_hz
    dt_ns = period_ns(rate)
    steps = int(round(duration_s * 1e9 / dt_ns))
    ctrl = DynamicController(ctrl_cfg)
    rob = plant.config.robot
    rec = SeriesRecorder(steps + 1)
    dead_time = int(delay_periods) * dt_ns * 1e-9 if compensate_delay else 0.0

    def watch(t):
        if plant.diverged():
            raise SimulationDiverged(f'the loop diverged at t = {t:.3f} s')

    try:
        closed_loop(cart, gains, ctrl, plant, steps, dt_ns, rec, rob.wheel_radius,
                    rob.half_axle_length, ctrl_cfg.kind == 'kinematic',
                    delay_periods=delay_periods, dead_time=dead_time, watch=watch,
                    progress=progress, duration_s=duration_s)
    except (ValueError, OverflowError):
        raise SimulationDiverged(f'the loop diverged at t = {plant.t:.3f} s') from None
    return rec.result(ctrl_cfg.kind, rate)
