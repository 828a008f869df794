# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The offline closed loop written with other tools, for the benchmark and its accuracy test.

Both peers run the loop of :func:`mobile_robot_control.core.simulate.simulate` (reference
cart, commander eqs. 8-9, robust adaptive controller eqs. 17-20: the same core functions)
and differ from it only in how the plant (eqs. 4 and 12, friction, disturbance) is
integrated over each 10 ms control period with the wrench held:

* ``python_control``: the plant is a ``control.nlsys`` advanced with
  ``control.input_output_response`` over ``[t_k, t_k+1]``, as a python-control user steps
  a sampled-data loop (python-control cannot interconnect a discrete controller with a
  continuous plant in one simulation).
* ``scipy``: ``scipy.integrate.solve_ivp`` over each control period.

Both integrate with RK45 (adaptive; ``rtol``/``atol`` below). The disturbance noise is the
very same sequence as the core plant's (``default_rng(seed).uniform(-1, 1, 2)`` once per
1 ms physics step), held piecewise constant in time, so the three simulate the same plant.
``control`` and ``scipy`` are benchmark-only dependencies (benchmarks/requirements.txt).
The controller of all three is the core's :class:`~mobile_robot_control.core.dynamic.
DynamicController`, stepped once per period: eqs. 17-20 with the command envelope of
``core/envelope.py`` in the loop, as the nodes run it.
"""

import math

import numpy as np

from mobile_robot_control.core.dynamic import DynamicController
from mobile_robot_control.core.frames import through_quaternion
from mobile_robot_control.core.kinematic import commander_step
from mobile_robot_control.core.model import base_link_pose, plant_rhs, point_c, yaw_inertia, \
    saturate_wrench, wrap_angle
from mobile_robot_control.core.simulate import build_loop, period_ns

# Peer integrator tolerances: the loosest powers of ten at which both peers' pose stays within
# POSE_TOL of ours over the uncertain run (measured). Since the controller shapes its commands
# to the 20 N m motors and weights the robust term per channel (a stiffer loop), 1e-6/1e-9
# deviates by 1.7e-4 m over the first 2 s; 1e-7/1e-10 by 1.8e-5 m.
RTOL = 1e-7
ATOL = 1e-10
# Agreement required between a peer and simulate(): position [m], yaw [rad], twist [m/s, rad/s]
POSE_TOL = 1e-4
TWIST_TOL = 1e-3


class PlantModel:
    """Right-hand side of eqs. 4 and 12 with friction and disturbance, for ODE solvers."""

    def __init__(self, plant_cfg, n_steps, control_dt):
        rob = plant_cfg.robot
        self.cfg = plant_cfg
        self.m, self.d = rob.mass, rob.com_offset
        self.ic = yaw_inertia(self.m, rob.inertia, self.d)
        fr = plant_cfg.friction
        self.f = plant_rhs(self.m, self.ic, self.d, fr.viscous, fr.coulomb, fr.coulomb_speed)
        self.sub = max(1, int(math.ceil(control_dt * plant_cfg.physics_rate_hz - 1e-9)))
        self.h = control_dt / self.sub
        dist = plant_cfg.disturbance
        if dist.has_noise:
            u = np.random.default_rng(dist.seed).uniform(-1.0, 1.0, (n_steps * self.sub, 2))
            self.noise = u * np.array(dist.noise_bound)
        else:
            self.noise = np.zeros((n_steps * self.sub, 2))

    def rhs(self, t, x, wrench, k, t_k):
        """Return ``xdot`` at time ``t`` inside control period ``k`` (start ``t_k``)."""
        j = k * self.sub + min(self.sub - 1, max(0, int((t - t_k) / self.h)))
        df, dn = self.cfg.disturbance.deterministic(t)
        noise = self.noise[j]
        return self.f(x[2], x[3], x[4], wrench[0] - df - noise[0], wrench[1] - dn - noise[1])

    def odometry(self, x):
        """Return ``(x, y, yaw, v, w)`` of ``base_link`` from the state of point C."""
        bx, by, _ = base_link_pose(x[0], x[1], x[2], self.d)
        return bx, by, wrap_angle(x[2]), x[3], x[4]


def _setup(scenario, duration_s):
    cart, gains, ctrl_cfg, plant = build_loop(scenario, 'robust_adaptive')
    dt_ns = period_ns(scenario.control_rate_hz)
    dt = dt_ns * 1e-9
    steps = int(round(duration_s * 1e9 / dt_ns))
    model = PlantModel(plant.config, steps, dt)
    pv = scenario.values['plant_simulator']
    pose, twist = pv['initial_pose'], pv['initial_twist']
    xc, yc, th = point_c(pose[0], pose[1], pose[2], model.d)
    x0 = np.array([xc, yc, th, twist[0], twist[1]], dtype=float)
    return cart, gains, ctrl_cfg, model, x0, dt, dt_ns, steps


def _measure(model, x, cart, t):
    bx, by, yaw, v, w = model.odometry(x)
    ref_pose, ref_twist, ref_accel = cart.advance(t)
    ref_pose = (ref_pose[0], ref_pose[1], through_quaternion(ref_pose[2]))
    return (bx, by, through_quaternion(yaw)), (v, w), ref_pose, ref_twist, ref_accel


def _wrench(ctrl, gains, model, dt, pose, twist, ref_pose, ref_twist, ref_accel):
    """Return the wrench of one period: commander (eqs. 8-9), controller, motor limit."""
    cmd = commander_step(pose, twist, ref_pose, ref_twist, ref_accel, gains)
    wrench = ctrl.step(cmd.v_c, cmd.vdot_c, twist, dt).wrench
    rob = model.cfg.robot
    return saturate_wrench(wrench[0], wrench[1], rob.wheel_radius, rob.half_axle_length,
                           model.cfg.wheel_torque_limit)


def run_python_control(scenario, duration_s, rtol=RTOL, atol=ATOL):
    """Run the loop with python-control; return ``(t, odometry)``, arrays (K,), (K, 5)."""
    import control
    cart, gains, ctrl_cfg, model, x, dt, dt_ns, steps = _setup(scenario, duration_s)

    def plant_update(t, x, u, params):
        return np.array(model.rhs(t, x, u, params['k'], params['t_k']))

    plant = control.nlsys(plant_update, None, inputs=['F', 'N'],
                          states=['x_c', 'y_c', 'theta', 'v', 'w'], name='plant',
                          params={'k': 0, 't_k': 0.0})
    ctrl = DynamicController(ctrl_cfg)
    ts, odo = np.zeros(steps + 1), np.zeros((steps + 1, 5))
    for k in range(steps + 1):
        t = k * dt_ns * 1e-9
        pose, twist, ref_pose, ref_twist, ref_accel = _measure(model, x, cart, t)
        ts[k], odo[k] = t, pose + twist
        if k == steps:
            break
        wrench = _wrench(ctrl, gains, model, dt, pose, twist, ref_pose, ref_twist, ref_accel)
        resp = control.input_output_response(
            plant, [t, t + dt], np.array([[wrench[0]] * 2, [wrench[1]] * 2]), x,
            params={'k': k, 't_k': t}, solve_ivp_kwargs={'rtol': rtol, 'atol': atol})
        x = resp.states[:, -1]
    return ts, odo


def run_scipy(scenario, duration_s, rtol=RTOL, atol=ATOL):
    """Run the loop with ``scipy.integrate.solve_ivp``; return ``(t, odometry)``."""
    from scipy.integrate import solve_ivp
    cart, gains, ctrl_cfg, model, x, dt, dt_ns, steps = _setup(scenario, duration_s)
    ctrl = DynamicController(ctrl_cfg)
    ts, odo = np.zeros(steps + 1), np.zeros((steps + 1, 5))
    for k in range(steps + 1):
        t = k * dt_ns * 1e-9
        pose, twist, ref_pose, ref_twist, ref_accel = _measure(model, x, cart, t)
        ts[k], odo[k] = t, pose + twist
        if k == steps:
            break
        wrench = _wrench(ctrl, gains, model, dt, pose, twist, ref_pose, ref_twist, ref_accel)
        sol = solve_ivp(model.rhs, (t, t + dt), x, method='RK45', rtol=rtol, atol=atol,
                        args=(wrench, k, t))
        x = sol.y[:, -1]
    return ts, odo


def ours(scenario, duration_s):
    """Run :func:`~mobile_robot_control.core.simulate.simulate`; return ``(t, odometry)``."""
    from mobile_robot_control.core.simulate import simulate
    r = simulate(scenario, duration_s, controller='robust_adaptive')
    return r.t, np.column_stack([r.pose, r.twist])


def deviation(reference, other):
    """Return the largest deviations ``(position [m], yaw [rad], twist)`` of two runs."""
    (t0, a), (t1, b) = reference, other
    if len(t0) != len(t1) or np.max(np.abs(t0 - t1)) > 1e-12:
        raise ValueError('the runs have different time stamps')
    pos = float(np.max(np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])))
    dyaw = a[:, 2] - b[:, 2]
    yaw = float(np.max(np.abs(np.arctan2(np.sin(dyaw), np.cos(dyaw)))))
    twist = float(np.max(np.abs(a[:, 3:] - b[:, 3:])))
    return pos, yaw, twist


def agrees(dev):
    """Whether a :func:`deviation` is within the stated tolerances."""
    pos, yaw, twist = dev
    return pos <= POSE_TOL and yaw <= POSE_TOL and twist <= TWIST_TOL
