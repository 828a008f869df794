# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
N MuJoCo robots stepped together: the batch plant of ``simulate_batch`` on ``engine: mujoco``.

:class:`MujocoBatchPlant` is :class:`.mujoco_plant.MujocoPlant` for the N robots of a
:class:`~..core.batch.PlantBatch`. Each robot is made, settled on its wheels and put at its
initial pose by a MujocoPlant of its own parameters (its own model: mass, inertia, geometry,
floor friction, motor limit; its forces' block, :mod:`.mujoco_forces`); then MuJoCo's own
batch (``mujoco.batch.Batch``: the integration states of N simulations, each on its own
model, stepped by ``mj_step`` on a thread pool) steps them all, a control period (up to
:data:`.mujoco_forces.CHUNK` physics steps) per call. Eq. 12's friction, disturbance and
noise are added inside each step by the same compiled callback as the scalar plant's, from
each robot's block (its state's ``userdata``), which this class fills as the scalar plant
fills its own: the noise is each robot's stream, drawn as the scalar plant draws it
(:class:`~..core.batch._Noise`). Robot ``i`` therefore takes the very steps of the scalar
MujocoPlant of its parameters, bit for bit (test_mujoco_batch.py), whatever the number of
threads: MuJoCo's batch is bit-identical to one ``MjData`` per simulation at any count.

The cost of a robot-step: one ``mj_step`` as the scalar plant's, the callback, and what the
batch adds around a call (a state row loaded into and saved from an ``MjData``, and a robot's
model after another's); the controller's numpy arrays once per control period
(benchmarks/RESULTS.md: the MuJoCo Monte Carlo against ``mj_step`` alone).

Threads: ``threads`` (default: numba's, ``NUMBA_NUM_THREADS``: one per core unless the
environment says otherwise; a Dask worker of :mod:`..analysis.distributed` is given one).
"""

import math

import mujoco
import mujoco.batch
import numpy as np

from . import mujoco_forces as forces
from .mujoco_plant import MujocoPlant, UNSTABLE
from ..core.batch import _Noise
from ..core.errors import ParameterError
from ..core.model import generalized_force, wheel_torques
from ..core.params import plant_config

STATE = mujoco.mjtState.mjSTATE_INTEGRATION
DIVERGED_SPEED = 1e6   # m/s or rad/s, as the scalar plant's
SLIP_SPEED_FLOOR = 0.1


def default_threads():
    """Return the threads a batch plant uses by default: numba's (``NUMBA_NUM_THREADS``)."""
    import numba
    return int(numba.config.NUMBA_NUM_THREADS)


class MujocoBatchPlant:
    """
    N MuJoCo robots behind the batch plant's interface (``simulate_batch``'s ``plant``).

    ``plants`` is a :class:`~..core.batch.PlantBatch` whose base has ``engine: mujoco``;
    ``total_steps`` (physics steps of the run) caps the noise drawn ahead, ``sub`` is the
    physics steps per control period. ``odometry()``, ``step((F, N), duration)``,
    ``applied``, ``joint_state()``, ``slip()`` and ``diverged()`` are those of
    :class:`.mujoco_plant.MujocoPlant`, with an ``(N,)`` array for each number.

    :raises ParameterError: mode kinematic, a ``model_file`` (the robot is then the file's:
        its parameters cannot differ between robots), or a robot MuJoCo cannot have.
    """

    def __init__(self, plants, total_steps=1000, sub=1, threads=None):
        if plants.base.get('model_file'):
            raise ParameterError('model_file', 'a batch of MuJoCo robots is of the generated '
                                               "robot: a model file's robot is the file's, its "
                                               'mass and geometry cannot be drawn per robot')
        self.plants = plants
        n = plants.n
        robots = []
        for i in range(n):
            values = plants.values(i)
            robots.append(MujocoPlant(plant_config(values), pose=values['initial_pose'],
                                      twist=values['initial_twist']))
        first = robots[0]
        self.models = [r.model for r in robots]
        self.batch = batch = mujoco.batch.Batch(
            first.model, n, nthread=default_threads() if threads is None else int(threads))
        batch.set_models(self.models)
        for i, r in enumerate(robots):
            mujoco.mj_getState(r.model, r.data, batch.state[i], STATE)
        self._h = first._h
        # live (N, ...) views of the states' fields (every robot's model has the same layout)
        self._qpos, self._qvel = batch.bind('qpos'), batch.bind('qvel')
        self._xfrc, self._ctrl = batch.bind('xfrc_applied'), batch.bind('ctrl')
        self._time = batch.bind('time')
        self._block = batch.bind('userdata')[:, first.model.nuserdata - forces.SIZE:]
        self._qfrc = batch.bind('qfrc_actuator')   # an output, copied after every call
        self._qa, self._da = first._qadr, first._dadr
        self._actuators = list(first._actuators)
        self._wheel_q, self._wheel_dof = list(first._wheel_q), list(first._wheel_dof)
        # each robot's numbers, as its scalar plant has them
        col = (lambda f: np.array([f(r) for r in robots], dtype=float))
        self._r = col(lambda r: r._r)
        self._big_r = col(lambda r: r._big_r)
        self._limit = col(lambda r: r._limit)
        self._gain = np.array([r._ctrl_gain for r in robots], dtype=float)   # (N, 2)
        self._forced = np.array([r.forced for r in robots])
        self.noise = _Noise(plants, total_steps, sub)
        self.t = 0.0
        self.applied = (np.zeros(n), np.zeros(n))
        self._efforts = (np.zeros(n), np.zeros(n))
        self._sensed = None
        self._unstable_at_start = self._unstable()
        from .mujoco_compiled import sense   # loaded by the plants' forces (install)
        self._sense_all = sense

    def _unstable(self):
        """Return each robot's count of unstable steps (MuJoCo reset it) so far."""
        return self.batch.warning[:, list(UNSTABLE), 1].sum(axis=1)

    # --- state -------------------------------------------------------------------------
    def _sense(self):
        if self._sensed is None:
            out = np.empty((6, self.plants.n))
            self._sense_all(self._qpos, self._qvel, self._qa, self._da, out)
            self._sensed = out
        return self._sensed

    def odometry(self):
        """Return ``(x, y, yaw, v, w)`` arrays of the robots' ``base_link``: their motion."""
        x, y, yaw, v, w, _ = self._sense()
        return x, y, yaw, v, w

    def joint_state(self):
        """Return the wheels' ``(positions, velocities, efforts)``, each ``(right, left)``."""
        return (tuple(self._qpos[:, a].copy() for a in self._wheel_q),
                tuple(self._qvel[:, a].copy() for a in self._wheel_dof), self._efforts)

    def slip(self):
        """Return ``(lateral, (ratio_right, ratio_left))`` (:meth:`MujocoPlant.slip`)."""
        _, _, _, v, w, lateral = self._sense()
        r, big_r = self._r, self._big_r
        ratios = []
        for a, u in zip(self._wheel_dof, (v + big_r * w, v - big_r * w)):
            rim = self._qvel[:, a] * r
            ratios.append((rim - u) / np.maximum(np.maximum(np.abs(rim), np.abs(u)),
                                                 SLIP_SPEED_FLOOR))
        return lateral, tuple(ratios)

    def diverged(self):
        """Return the ``(N,)`` mask of robots that blew up (MuJoCo reset them, or a huge speed)."""
        with np.errstate(invalid='ignore'):
            wild = ~np.isfinite(self._qpos.sum(axis=1)) | ~(
                np.abs(self._qvel).max(axis=1) <= DIVERGED_SPEED)
        return (self._unstable() != self._unstable_at_start) | wild

    # --- stepping ----------------------------------------------------------------------
    def step(self, command, duration):
        """Advance every robot ``duration`` seconds holding the wheel torques of ``(F, N)``."""
        n = max(1, int(math.ceil(duration * self.plants.physics_rate_hz - 1e-9)))
        h = duration / n
        if h != self._h:
            for model in self.models:
                model.opt.timestep = h
            self.batch.set_models(self.models)   # the batch reads its models again
            self._h = h
        torques = wheel_torques(np.asarray(command[0], dtype=float),
                                np.asarray(command[1], dtype=float), self._r, self._big_r)
        limited, limit = self._limit > 0.0, self._limit
        for j, (a, tau) in enumerate(zip(self._actuators, torques)):
            self._ctrl[:, a] = np.where(limited, np.clip(tau, -limit, limit), tau) \
                / self._gain[:, j]
        noise = self.noise.draw(n)
        self._sensed = None
        block, forced = self._block, self._forced
        self._xfrc[~forced] = 0.0
        block[:, forces.AT_ON] = forced
        block[:, forces.AT_T0], block[:, forces.AT_H] = self.t, h
        for k0 in range(0, n, forces.CHUNK):
            m = min(forces.CHUNK, n - k0)
            block[:, forces.AT_TIME0] = self._time
            block[:, forces.AT_K0], block[:, forces.AT_N] = k0, m
            if noise.shape[1]:
                block[:, forces.AT_NOISE:forces.AT_NOISE + 2 * m] = \
                    noise[:, k0:k0 + m].reshape(-1, 2 * m)
            self.batch.step(nstep=m)
        block[:, forces.AT_ON] = 0.0
        self.t = self.t + duration
        self._efforts = tuple(self._qfrc[:, d].copy() for d in self._wheel_dof)
        self.applied = generalized_force(self._efforts[0], self._efforts[1], self._r,
                                         self._big_r)
        return self.odometry()
