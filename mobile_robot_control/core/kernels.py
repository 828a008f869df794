# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The batch plant's inner loop, compiled: N robots' RK4 steps robot by robot (eqs. 4, 12).

:func:`integrate_batch` is the array twin of the scalar plant's integration. It does not write
the equations, nor the stepping loop, again: numba compiles the model's own functions
(:func:`.model.dynamics`, :func:`.model.unicycle`, :func:`.model.traction_dynamics`,
:func:`.model.net_input`, the RK4 step of :func:`.model.rk4` and the loop of
:func:`.model.integrator`), and runs them for each
robot with that robot's parameters, as the scalar plant runs them in Python. Robot ``i`` of a
batch therefore takes the very steps of the scalar plant, bit for bit (test_kernels.py; the
compiled ``sin``, ``cos`` and ``tanh`` are the C library's, as ``math``'s); test_batch.py
checks whole closed loops against ``simulate()`` to 1e-9.

Why compiled: as numpy array operations over the robots, each RK4 stage of 10,000 robots was
some twenty passes over memory, each with its own temporary array; compiled, a robot's state
stays in registers over its steps, and what is left is the C library's ``sin``, ``cos`` and
``tanh`` (benchmarks/RESULTS.md, the batch against its baseline); the robots are shared
among the machine's cores (:func:`integrate_batch`). numba is imported only by
this module, which only the batch simulator imports: the nodes and the scalar simulator run
the same loop in Python and never load it (test_kernels.py). Compiled code is
cached next to the sources, in a folder per version of this file and ``model.py``
(:func:`_cache_dir`; the first run of a new install or an edit compiles for a few seconds).
"""

import hashlib
import os

import numba

from . import model


def _cache_dir():
    """
    Return numba's cache folder for this module: one per version of this file and model.py.

    numba keys a cached function by its own file only, so that the compiled model of
    ``model.py`` (which the functions here inline) stayed the old one after an edit of
    ``model.py`` (test_kernels.py); a folder per digest of both files is never stale. Under
    ``NUMBA_CACHE_DIR`` if set, else beside the sources (``__pycache__``).
    """
    here = os.path.dirname(os.path.abspath(__file__))
    digest = hashlib.sha256()
    for name in ('kernels.py', 'model.py'):
        with open(os.path.join(here, name), 'rb') as f:
            digest.update(f.read())
    base = os.environ.get('NUMBA_CACHE_DIR') or os.path.join(here, '__pycache__')
    return os.path.join(base, 'numba-' + digest.hexdigest()[:16])


_USER_CACHE_DIR, numba.config.CACHE_DIR = numba.config.CACHE_DIR, _cache_dir()
_jit = numba.njit(cache=True)   # integrate_batch and _robot: module-level functions only
_inner = numba.njit             # what they call: compiled into them, never cached alone
# model.integrator's loop of eqs. 4 and 12 and of the velocity plant, compiled: robot i's
# steps in integrate_batch, the one function Python calls. The closures are not cached:
# numba names a closure's code by its name and a per-process counter, so that rk4(dynamics)
# and rk4(unicycle) (one closure, the same argument types) can be confused when a process
# compiles one and loads the other from the cache: wrong steps
integrate_dynamics = _inner(model.integrator(
    _inner(model.rk4(_inner(model.dynamics))),
    _inner(model.net_input(_inner(model.disturbance_at)))))
integrate_unicycle = _inner(model.integrator(_inner(model.rk4(_inner(model.unicycle))),
                                             _inner(model.held)))
integrate_traction = _inner(model.integrator(
    _inner(model.rk4(_inner(model.traction_dynamics(_inner(model.tyre_forces))))),
    _inner(model.net_input(_inner(model.disturbance_at)))))

slip_ratios = _inner(model.slip_ratios(_inner(model.tyre_forces),
                                       _inner(model.disturbance_at)))


@_jit
def slip_batch(state, p, dist, t, force, torque, out):
    """
    Write the wheels' slip ratios of every robot into ``out`` (``(2, N)``).

    :func:`.model.slip_ratios` (the scalar plant's ``slip``) robot by robot: ``state``,
    ``p`` and ``dist`` as :func:`integrate_batch` takes them under the traction limit,
    ``force`` and ``torque`` the applied wrench (``(N,)`` each), ``t`` the time.
    """
    for i in range(state.shape[1]):
        pt = (p[0, i], p[1, i], p[2, i], p[3, i], p[4, i], p[5, i], p[6, i], p[7, i],
              p[8, i], p[9, i], p[10, i], p[11, i], p[12, i], p[13, i], p[14, i], p[15, i],
              p[16, i], p[17, i])
        ci = (dist[0, i], dist[1, i], dist[2, i], dist[3, i], dist[4, i], dist[5, i],
              dist[6, i], dist[7, i])
        x = (state[0, i], state[1, i], state[2, i], state[3, i], state[4, i], state[5, i])
        out[0, i], out[1, i] = slip_ratios(pt, x, ci, t, force[i], torque[i])


@_jit
def _robot(state, p, dist, varies, command, noise, t_start, h, n, velocity, traction, i):
    """Robot ``i``'s ``n`` steps: :func:`.model.integrator`'s loop with its parameters."""
    x = (state[0, i], state[1, i], state[2, i], state[3, i], state[4, i], state[5, i])
    pi = (p[0, i], p[1, i], p[2, i], p[3, i], p[4, i], p[5, i], p[6, i], p[7, i])
    if velocity:
        return integrate_unicycle(pi, x, t_start, h, n, (command[0, i], command[1, i]),
                                  False, noise[i])
    ci = (dist[0, i], dist[1, i], dist[2, i], dist[3, i], dist[4, i], dist[5, i],
          dist[6, i], dist[7, i])
    if traction:
        pt = (p[0, i], p[1, i], p[2, i], p[3, i], p[4, i], p[5, i], p[6, i], p[7, i],
              p[8, i], p[9, i], p[10, i], p[11, i], p[12, i], p[13, i], p[14, i], p[15, i],
              p[16, i], p[17, i])
        return integrate_traction(pt, x, t_start, h, n, (command[0, i], command[1, i], ci),
                                  varies, noise[i])
    return integrate_dynamics(pi, x, t_start, h, n, (command[0, i], command[1, i], ci),
                              varies, noise[i])


@numba.njit(cache=True, parallel=True)   # the robots across the cores (prange)
def integrate_batch(state, p, dist, varies, command, noise, t_start, h, n, velocity,
                    traction=False):
    """
    Take ``n`` RK4 steps of ``h`` for every robot, in place (:func:`.model.integrator`).

    ``state``: ``(6, N)`` of point C ``(x_c, y_c, th, v, w, v_y)``; ``p``: ``(8, N)``, the
    per-robot tuple of :func:`.model.rhs_params` (``traction``: ``(18, N)``, that of
    :func:`.model.traction_params`, and the model is :func:`.model.traction_dynamics`);
    ``dist``: ``(8, N)``, that of :func:`.model.disturbance_params`, evaluated at the stage
    times when ``varies`` (else once); ``command``: ``(2, N)`` held ``(F, N)`` (or ``(v, w)``
    of a velocity plant, ``velocity``: no disturbance, no noise); ``noise``: ``(N, n, 2)``
    subtracted from the input, step by step (``(N, 0, 2)``: none).

    The robots are shared among numba's threads (``prange``; one per core unless
    ``NUMBA_NUM_THREADS`` says otherwise, as the Dask workers of
    :mod:`..analysis.distributed` are told: one each). A robot's steps are its own, whichever
    thread takes them: the result does not depend on the number of threads (test_kernels.py).
    """
    for i in numba.prange(state.shape[1]):
        xc, yc, th, v, w, vy = _robot(state, p, dist, varies, command, noise, t_start, h, n,
                                      velocity, traction, i)
        state[0, i] = xc
        state[1, i] = yc
        state[2, i] = th
        state[3, i] = v
        state[4, i] = w
        state[5, i] = vy


numba.config.CACHE_DIR = _USER_CACHE_DIR   # this module's functions have their folder
