# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The MuJoCo plants' compiled code: the forces' callback and the batch's odometry (numba).

:func:`control` is the ``mjcb_control`` of :mod:`.mujoco_forces` (a C function,
``numba.cfunc``): for a robot whose ``userdata`` ends with a switched-on forces' block it
writes eq. 12's friction, disturbance and noise of the physics step onto the base
(``xfrc_applied``), from :func:`.mujoco_forces.wrench_function` with
:func:`~..core.model.dynamics` and :func:`~..core.model.disturbance_at`, compiled. It calls
MuJoCo's ``mj_stateSize``, ``mj_getState`` and ``mj_setState`` by name in the C library the
bindings use (loaded for the linker here). :func:`sense` is the odometry of N robots of the
batch (:func:`.mujoco_plant._heading_and_rates` compiled, robot by robot).

Compiled once and cached, in a folder per version of this file, ``mujoco_forces.py``,
``mujoco_plant.py`` and ``core/model.py`` (the code compiled into it: numba keys a cache by
its own file only; :func:`_cache_dir`). The compiled ``sqrt``, ``tanh``, ``sin`` and
``atan2`` are the C library's, as Python's ``math``: the compiled steps equal the scalar
plant's Python ones bit for bit (test_mujoco_batch.py).
"""

import ctypes
import glob
import hashlib
import math
import os

import llvmlite.binding
import mujoco
import numba
from numba import types
import numpy as np

from . import mujoco_forces as F
from .mujoco_plant import _heading_and_rates
from ..core.model import disturbance_at, dynamics, wrap_angle


def library_path():
    """Return the path of MuJoCo's C library, the one the Python bindings are linked with."""
    folder = os.path.dirname(mujoco.__file__)
    found = sorted(glob.glob(os.path.join(folder, 'libmujoco.so*'))
                   + glob.glob(os.path.join(folder, 'libmujoco*.dylib'))
                   + glob.glob(os.path.join(folder, 'mujoco.dll')))
    if not found:
        raise ImportError(f'no MuJoCo C library in {folder}')
    return found[0]


def library():
    """Return MuJoCo's C library as ctypes has it (the process has it loaded already)."""
    return ctypes.CDLL(library_path())


def _cache_dir():
    """Return numba's cache folder for this module: one per version of the code it compiles."""
    here = os.path.dirname(os.path.abspath(__file__))
    digest = hashlib.sha256(mujoco.__version__.encode())
    for path in ('mujoco_compiled.py', 'mujoco_forces.py', 'mujoco_plant.py',
                 os.path.join('..', 'core', 'model.py')):
        with open(os.path.join(here, path), 'rb') as f:
            digest.update(f.read())
    base = os.environ.get('NUMBA_CACHE_DIR') or os.path.join(here, '__pycache__')
    return os.path.join(base, 'numba-' + digest.hexdigest()[:16])


llvmlite.binding.load_library_permanently(library_path())   # its symbols for the linker
_size = types.ExternalFunction('mj_stateSize', types.int32(types.uintp, types.int32))
_get = types.ExternalFunction('mj_getState',
                              types.void(types.uintp, types.uintp, types.uintp, types.int32))
_put = types.ExternalFunction('mj_setState',
                              types.void(types.uintp, types.uintp, types.uintp, types.int32))
_S = mujoco.mjtState
TIME, QPOS, QVEL = int(_S.mjSTATE_TIME), int(_S.mjSTATE_QPOS), int(_S.mjSTATE_QVEL)
XFRC, USERDATA = int(_S.mjSTATE_XFRC_APPLIED), int(_S.mjSTATE_USERDATA)
_wrench = numba.njit(F.wrench_function(numba.njit(dynamics)))
_disturbance = numba.njit(disturbance_at)
_heading = numba.njit(_heading_and_rates)
_wrap = numba.njit(wrap_angle)
_USER_CACHE_DIR, numba.config.CACHE_DIR = numba.config.CACHE_DIR, _cache_dir()


@numba.cfunc(types.void(types.uintp, types.uintp), cache=True)
def control(m, d):
    """Put the forces of the step on a robot whose block is on (MuJoCo's ``mjcb_control``)."""
    nu = _size(m, USERDATA)
    if nu < F.SIZE:
        return
    nq, nv, nx = _size(m, QPOS), _size(m, QVEL), _size(m, XFRC)
    # one copy of what the step reads: time, qpos, qvel, xfrc_applied, userdata
    state = np.empty(1 + nq + nv + nx + nu)
    _get(m, d, state.ctypes.data, TIME | QPOS | QVEL | XFRC | USERDATA)
    b = 1 + nq + nv + nx + nu - F.SIZE
    if state[b + F.AT_MARK] != F.MARK or state[b + F.AT_ON] != 1.0:
        return
    h = state[b + F.AT_H]
    k = int(math.floor((state[0] - state[b + F.AT_TIME0]) / h + 0.5))
    k = min(max(k, 0), int(state[b + F.AT_N]) - 1)
    c = b + F.AT_C
    fd, nd = _disturbance((state[c], state[c + 1], state[c + 2], state[c + 3], state[c + 4],
                           state[c + 5], state[c + 6], state[c + 7]),
                          state[b + F.AT_T0] + (state[b + F.AT_K0] + k) * h)
    u = b + F.AT_UNIT
    qa, da = 1 + int(state[b + F.AT_QPOS]), 1 + nq + int(state[b + F.AT_DOF])
    fx, fy, tz = _wrench(state[qa + 3:qa + 7], state[da:da + 6],
                         (state[u], state[u + 1], state[u + 2], state[u + 3], state[u + 4],
                          state[u + 5], state[u + 6], state[u + 7]),
                         state[b + F.AT_FRICTION] != 0.0, fd, nd,
                         state[b + F.AT_NOISE + 2 * k], state[b + F.AT_NOISE + 2 * k + 1])
    x = 1 + nq + nv
    body = x + 6 * int(state[b + F.AT_BODY])
    state[body] = fx
    state[body + 1] = fy
    state[body + 5] = tz
    _put(m, d, state[x:x + nx].ctypes.data, XFRC)


@numba.njit(nogil=True, cache=True)
def sense(qpos, qvel, qa, da, out):
    """Fill ``out`` (6, N): x, y, yaw, v, w, lateral of each robot's base_link (batch)."""
    for i in range(qpos.shape[0]):
        c, s, v, w, lateral = _heading(qpos[i, qa + 3:qa + 7], qvel[i, da:da + 6])
        out[0, i] = qpos[i, qa]
        out[1, i] = qpos[i, qa + 1]
        out[2, i] = _wrap(math.atan2(s, c))
        out[3, i] = v
        out[4, i] = w
        out[5, i] = lateral


numba.config.CACHE_DIR = _USER_CACHE_DIR   # this module's functions have their folder
