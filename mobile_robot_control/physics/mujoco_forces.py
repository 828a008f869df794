# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Eq. 12's friction, disturbance and noise inside MuJoCo's step: a compiled control callback.

The MuJoCo plant adds to the wheels' input what eq. 12 adds (:mod:`.mujoco_plant`): the
friction ``-Fbar(v, w)``, the disturbance ``taubar_d(t)`` and the noise, as a force along the
heading and a torque about the vertical on the base, evaluated at the start of every physics
step. It is not computed in Python between two ``mj_step`` calls: MuJoCo calls
``mjcb_control`` in every ``mj_forward`` (so in every step), after the position and velocity
stages and before the actuators and the accelerations, and :func:`install` puts there a C
function compiled by numba from the package's own functions (:mod:`.mujoco_compiled`):
:func:`wrench_function` with :func:`~..core.model.dynamics`, and
:func:`~..core.model.disturbance_at`. One ``mj_step(model, data, n)`` then takes ``n`` steps
with the forces, and MuJoCo's batch (``mujoco.batch.Batch``, :mod:`.mujoco_batch`) steps N
robots so, the same function for one robot and for N.

What a step needs is in the robot's own ``userdata``: a block of :data:`SIZE` numbers at its
end (:func:`add_block` makes room for it in any model), laid out as the ``AT_*`` offsets say:
a mark (:data:`MARK`; a model without the block, or a block not switched on, is left alone),
where the base is, the robot's friction and disturbance, and, written by the plant before
each call, the time of the control period, the physics step ``h``, and the noise of up to
:data:`CHUNK` steps. The callback reads and writes the state through MuJoCo's own
``mj_getState`` and ``mj_setState`` (no layout of MuJoCo's structs in this package), and
computes physics step ``k`` of a call from MuJoCo's time, so that a step outside a plant's
call (an ``mj_forward``) changes nothing that the next step keeps.

numba (and :mod:`.mujoco_compiled`) is loaded by :func:`install`, with the first MuJoCo
plant; the nodes and the eq. 12 path never load it.
"""

import ctypes
import math

CHUNK = 10          # physics steps per call at most (their noise is in the block)
MARK = 20260120.5   # the block's first number: a block of this package
AT_MARK, AT_ON, AT_FRICTION, AT_QPOS, AT_DOF, AT_BODY = range(6)
AT_UNIT = 6         # 8 numbers: rhs_params with unit mass, unit inertia, no offset
AT_C = 14           # 8 numbers: disturbance_params
AT_T0, AT_H, AT_TIME0, AT_K0, AT_N = range(22, 27)
AT_NOISE = 27       # 2 * CHUNK numbers: (F, N) noise of each step of the call
SIZE = AT_NOISE + 2 * CHUNK
_INSTALLED = []


def wrench_function(friction_of):
    """
    Return ``wrench(q, vel, unit, friction, fd, nd, n0, n1)``: eq. 12's extra input on the base.

    What eq. 12 adds to the wheels' input, as a force along the heading in the ground plane
    and a torque about the vertical on the base: the friction ``-Fbar(v, w)``
    (``friction_of(unit, 0, v, w, 0, 0, 0)``, :func:`~..core.model.dynamics` with the unit
    parameters of :meth:`.mujoco_plant.MujocoPlant.block`; 0 unless ``friction``), minus the
    disturbance ``(fd, nd)``, minus the noise ``(n0, n1)``. ``q`` and ``vel`` are as in
    :func:`.mujoco_plant._heading_and_rates`; ``wrench`` returns ``(f_x, f_y, tau_z)`` in the
    world frame, what ``xfrc_applied`` takes. A factory, as :func:`~..core.model.rk4`: the
    callback is it compiled, with the compiled ``dynamics``.
    """
    def wrench(q, vel, unit, friction, fd, nd, n0, n1):
        qw, qx, qy, qz = q[0], q[1], q[2], q[3]
        hx, hy = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qw * qz + qx * qy)
        norm = math.sqrt(hx * hx + hy * hy)
        hc, hs = hx / norm, hy / norm
        force = 0.0
        torque = 0.0
        if friction:
            v = vel[0] * hc + vel[1] * hs
            w = (2.0 * (qx * qz - qw * qy) * vel[3] + 2.0 * (qy * qz + qw * qx) * vel[4]
                 + (1.0 - 2.0 * (qx * qx + qy * qy)) * vel[5])
            _, _, _, force, torque, _ = friction_of(unit, 0.0, v, w, 0.0, 0.0, 0.0)  # -Fbar
        f = force - fd - n0
        return f * hc, f * hs, torque - nd - n1
    return wrench


def add_block(spec):
    """Make room for the block at the end of ``spec``'s userdata (an ``MjSpec``); return it."""
    spec.nuserdata = spec.nuserdata + SIZE
    return spec


def install():
    """Make the compiled callback MuJoCo's ``mjcb_control`` (once per process)."""
    if not _INSTALLED:
        from . import mujoco_compiled
        lib = mujoco_compiled.library()
        ctypes.c_void_p.in_dll(lib, 'mjcb_control').value = mujoco_compiled.control.address
        _INSTALLED.append(lib)
