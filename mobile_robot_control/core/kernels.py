# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The batch plant's inner loop, compiled: N robots' RK4 steps robot by robot (eqs. 4, 12).

:func:`integrate_batch` is the array twin of :func:`.model.integrate`. It does not write the
equations again: numba compiles the model's own functions (:func:`.model.dynamics`,
:func:`.model.unicycle`, :func:`.model.disturbance_at`, :func:`.model.rk4`), and the loop
calls them for each robot with that robot's parameters, as the scalar plant calls them in
Python. Robot ``i`` of a batch therefore takes the very steps of the scalar plant, bit for bit
(test_kernels.py; the compiled ``sin``, ``cos`` and ``tanh`` are the C library's, as
``math``'s); test_batch.py checks whole closed loops against ``simulate()`` to 1e-9.

Why compiled: as numpy array operations over the robots, each RK4 stage of 10,000 robots was
some twenty passes over memory, each with its own temporary array; compiled, a robot's state
stays in registers over its steps, and what is left is the C library's ``sin``, ``cos`` and
``tanh`` (benchmarks/RESULTS.md, bench_baseline, before and after). numba is imported only by
this module, which only the batch simulator imports: the nodes and the scalar simulator never
load it. Compiled code is cached next to the sources (``cache=True``; the first run of a new
install compiles for a few seconds).
"""

import numba

from . import model

_jit = numba.njit(cache=True)
_disturbance_at = _jit(model.disturbance_at)
_rk4_dynamics = _jit(model.rk4(_jit(model.dynamics)))
_rk4_unicycle = _jit(model.rk4(_jit(model.unicycle)))


@_jit
def _robot(state, p, dist, varies, command, noise, t_start, h, n, velocity, i):
    pi = (p[0, i], p[1, i], p[2, i], p[3, i], p[4, i], p[5, i], p[6, i], p[7, i])
    xc, yc, th, v, w = state[0, i], state[1, i], state[2, i], state[3, i], state[4, i]
    if velocity:
        u = (command[0, i], command[1, i])
        for _ in range(n):
            xc, yc, th, v, w = _rk4_unicycle(pi, xc, yc, th, v, w, u, u, u, h)
        return xc, yc, th, v, w
    ci = (dist[0, i], dist[1, i], dist[2, i], dist[3, i], dist[4, i], dist[5, i],
          dist[6, i], dist[7, i])
    force, torque = command[0, i], command[1, i]
    d0, d1 = _disturbance_at(ci, t_start if varies else 0.0)
    u0 = u1 = u2 = u = (force - d0, torque - d1)
    hh = 0.5 * h
    noisy = noise.shape[1] > 0
    for k in range(n):
        if varies:
            t0 = t_start + k * h
            da, db = _disturbance_at(ci, t0 + hh)
            u0, u1 = u, (force - da, torque - db)
            da, db = _disturbance_at(ci, t0 + h)
            u = (force - da, torque - db)
            u2 = u
        if noisy:
            nf, nt = noise[i, k, 0], noise[i, k, 1]
            if varies:
                u0, u1, u2 = ((u0[0] - nf, u0[1] - nt), (u1[0] - nf, u1[1] - nt),
                              (u2[0] - nf, u2[1] - nt))
            else:
                u0 = u1 = u2 = (force - d0 - nf, torque - d1 - nt)
        xc, yc, th, v, w = _rk4_dynamics(pi, xc, yc, th, v, w, u0, u1, u2, h)
    return xc, yc, th, v, w


@_jit
def integrate_batch(state, p, dist, varies, command, noise, t_start, h, n, velocity):
    """
    Take ``n`` RK4 steps of ``h`` for every robot, in place; the array twin of ``integrate``.

    ``state``: ``(5, N)`` of point C ``(x_c, y_c, th, v, w)``; ``p``: ``(8, N)``, the
    per-robot tuple of :func:`.model.rhs_params`; ``dist``: ``(8, N)``, that of
    :func:`.model.disturbance_params`, evaluated at the stage times when ``varies`` (else
    once); ``command``: ``(2, N)`` held ``(F, N)`` (or ``(v, w)`` of a velocity plant,
    ``velocity``: no disturbance, no noise); ``noise``: ``(N, n, 2)`` subtracted from the
    input, step by step (``(N, 0, 2)``: none).
    """
    for i in range(state.shape[1]):
        xc, yc, th, v, w = _robot(state, p, dist, varies, command, noise, t_start, h, n,
                                  velocity, i)
        state[0, i] = xc
        state[1, i] = yc
        state[2, i] = th
        state[3, i] = v
        state[4, i] = w
