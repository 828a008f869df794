# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
A MuJoCo robot as the plant: the interface of :class:`~..core.model.Plant`, real contacts.

With :mod:`.mujoco_compiled` and :mod:`.mujoco_batch`, the only modules of the
package that import ``mujoco``. The robot is the MJCF made from the
parameters (:mod:`.mjcf`) or the user's own file (``model_file``). Where eq. 12 puts the
input ``taubar = (F, N)`` straight into the reduced dynamics, here it becomes the two wheel
torques ``tau = Bbar^-1 taubar`` with the robot's true ``r`` and ``R`` (eq. 12's ``Bbar``),
the ``ctrl`` of the wheels' motors; the floor pushes the wheels, and they can skid.

What eq. 12 adds to the input is added here too, as a force along the heading and a torque
about the vertical on the base (``xfrc_applied``): the friction ``Fbar(v)`` (viscous and
smooth Coulomb, per channel) and the disturbance ``taubar_d(t)``, both with the functions of
:mod:`~..core.model`, evaluated at the start of every physics step, and the bounded noise
drawn from the same seeded stream as the eq. 12 plant draws it (one pair per physics step).
They are computed inside MuJoCo's step, by a compiled control callback that reads them from
the robot's ``userdata`` (:mod:`.mujoco_forces`): ``mj_step(model, data, n)`` takes a control
period's steps at once, with no Python between them, as the batch of N robots does
(:mod:`.mujoco_batch`).

The odometry is the body's true motion: ``base_link``'s position and yaw, its forward speed
``v`` and yaw rate ``w``; :meth:`MujocoPlant.slip` says how far that is from rolling
(the lateral speed of the axle midpoint, which eq. 12 holds at 0, and the wheels' slip
ratios), :meth:`MujocoPlant.joint_state` gives the wheels' angles, speeds and the torque
their motors actually applied.
"""

from dataclasses import replace
import math

import mujoco
import numpy as np

from . import mujoco_forces as forces
from .mjcf import need_dynamic, robot_mjcf
from ..core.errors import ParameterError
from ..core.model import generalized_force, rhs_params, RobotParams, wheel_torques, \
    uniform_noise, wrap_angle
from ..text import one_line

SETTLE_S = 0.3          # the robot comes to rest on its wheels for this long, once per model
SLIP_SPEED_FLOOR = 0.1  # m/s: the slip ratio's denominator at least this (no 0 / 0 at rest)
DIVERGED_SPEED = 1e6    # m/s or rad/s: beyond any physical robot's
BASE_BODY = 'base_link'
STATE = mujoco.mjtState.mjSTATE_INTEGRATION  # what a snapshot holds: all that a step reads
# an unstable step, which MuJoCo answers by resetting the simulation: a bad position,
# velocity or acceleration
UNSTABLE = tuple(int(w) for w in (mujoco.mjtWarning.mjWARN_BADQPOS,
                                  mujoco.mjtWarning.mjWARN_BADQVEL,
                                  mujoco.mjtWarning.mjWARN_BADQACC))
# the fields of a PlantConfig that the generated MJCF is made of (a model file has its own)
MODEL_FIELDS = ('wheel_width', 'wheel_mass', 'com_height', 'caster_positions',
                'floor_friction')


def _warned(text):
    """
    Keep a MuJoCo warning instead of printing it (and appending it to MUJOCO_LOG.TXT).

    MuJoCo's default handler prints it and appends it to a log file in the working folder.
    The one that matters, an unstable step that MuJoCo answers by resetting the simulation,
    is :meth:`MujocoPlant.diverged`, and the closed loop reports that.
    """
    global LAST_WARNING
    LAST_WARNING = text


LAST_WARNING = ''
mujoco.set_mju_user_warning(_warned)


def _heading_and_rates(q, vel):
    """
    Return ``(c, s, v, w, lateral)`` of a free joint: heading, forward, yaw and side speeds.

    ``q`` is the orientation ``(qw, qx, qy, qz)``, ``vel`` the free joint's velocity (the
    origin's linear velocity in the world frame, then the angular velocity in the body
    frame), both lists of floats. ``(c, s)`` is the unit heading, the body's x axis in the
    ground plane (``yaw = atan2(s, c)``), ``w`` the yaw rate about the world vertical.
    """
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    hx, hy = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qw * qz + qx * qy)
    norm = math.sqrt(hx * hx + hy * hy)
    c, s = hx / norm, hy / norm
    vx, vy = vel[0], vel[1]
    w = (2.0 * (qx * qz - qw * qy) * vel[3] + 2.0 * (qy * qz + qw * qx) * vel[4]
         + (1.0 - 2.0 * (qx * qx + qy * qy)) * vel[5])
    return c, s, vx * c + vy * s, w, vy * c - vx * s


def _yaw_quat(yaw):
    return np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])


class MujocoPlant:
    """
    A MuJoCo robot behind :class:`~..core.model.Plant`'s interface (``engine: mujoco``).

    ``step((F, N), duration)`` holds the wheel torques ``Bbar^-1 (F, N)`` (true ``r``,
    ``R``) over ``ceil(duration * physics_rate_hz)`` MuJoCo steps; ``applied`` is the
    ``(F, N)`` of the torques the motors gave (after their limit). Mode ``kinematic`` is
    refused: a rigid-body robot is driven by torques.
    """

    def __init__(self, config, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
        need_dynamic(config)
        forces.install()
        self._rng = np.random.default_rng(config.disturbance.seed)
        self._build(config)
        self.reset(pose, twist, t)

    # --- the model ---------------------------------------------------------------------
    def _load(self, config):
        """Return the compiled model of ``config``, with room for the forces' block."""
        try:
            spec = (mujoco.MjSpec.from_file(config.model_file) if config.model_file else
                    mujoco.MjSpec.from_string(robot_mjcf(config)))
            return forces.add_block(spec).compile()
        except ValueError as e:
            if not config.model_file:
                raise   # a bug of mjcf.py
            raise ParameterError('model_file', f'{config.model_file}: '
                                               f'{one_line(str(e).strip())}') from None

    def _build(self, config):
        model = self._load(config)
        self.model, self.data = model, mujoco.MjData(model)
        bad = self._file_error if config.model_file else self._generated_error
        self._base = self._find_base(model, bad)
        self._qadr = model.jnt_qposadr[model.body_jntadr[self._base]]
        self._dadr = model.jnt_dofadr[model.body_jntadr[self._base]]
        joints = [self._wheel_joint(model, name, bad) for name in config.wheel_joints]
        self._wheel_q = [int(model.jnt_qposadr[j]) for j in joints]
        self._wheel_dof = [int(model.jnt_dofadr[j]) for j in joints]
        self._actuators = [self._actuator(model, j, name, bad)
                           for j, name in zip(joints, config.wheel_joints)]
        # the joint torque one unit of ctrl gives (a motor: gear times gain)
        self._ctrl_gain = [float(model.actuator_gear[a, 0] * model.actuator_gainprm[a, 0])
                           for a in self._actuators]
        model.opt.timestep = self._h = 1.0 / config.physics_rate_hz
        # views into the data that the steps read and write (MuJoCo updates them in place)
        data = self.data
        self._xfrc = data.xfrc_applied[self._base]
        self._ctrl = data.ctrl
        self._block = data.userdata[model.nuserdata - forces.SIZE:]   # the forces' block
        self._state_size = mujoco.mj_stateSize(model, STATE)
        self._rest = self._settle()
        if config.model_file:
            self._given = config  # the parameters as given; the robot is the file's
            config = self._measured(config, joints, bad)
        self._configure(config)

    @staticmethod
    def _generated_error(what):
        return AssertionError(f'the generated MJCF lacks {what}')  # a bug of mjcf.py

    @staticmethod
    def _file_error(what):
        return ParameterError('model_file', what)

    @staticmethod
    def _find_base(model, bad):
        free = [b for b in range(1, model.nbody) if model.body_jntnum[b] > 0
                and model.jnt_type[model.body_jntadr[b]] == mujoco.mjtJoint.mjJNT_FREE]
        named = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, BASE_BODY)
        if named in free:
            return named
        if len(free) == 1:
            return free[0]
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in free]
        raise bad(f'no body {BASE_BODY!r} with a free joint' +
                  (f' and {len(free)} others with one ({", ".join(map(str, names))}): name '
                   f'the robot\'s {BASE_BODY!r}' if free else ' (the robot needs one: '
                   '<freejoint/>)'))

    def _wheel_joint(self, model, name, bad):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if j < 0:
            raise bad(f'no joint {name!r} (left_wheel_names, right_wheel_names)')
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            raise bad(f'joint {name!r} (a wheel) is not a hinge')
        body = model.jnt_bodyid[j]
        while body not in (0, self._base):
            body = model.body_parentid[body]
        if body != self._base:
            raise bad(f'joint {name!r} (a wheel) is not on the body of the free joint')
        return j

    @staticmethod
    def _actuator(model, joint, name, bad):
        found = [a for a in range(model.nu) if model.actuator_trntype[a] ==
                 mujoco.mjtTrn.mjTRN_JOINT and model.actuator_trnid[a, 0] == joint]
        if len(found) != 1:
            raise bad(f'{len(found)} actuators on joint {name!r}, not one (a <motor>)')
        a = found[0]
        if (model.actuator_dyntype[a] != mujoco.mjtDyn.mjDYN_NONE
                or model.actuator_gaintype[a] != mujoco.mjtGain.mjGAIN_FIXED
                or model.actuator_biastype[a] != mujoco.mjtBias.mjBIAS_NONE
                or model.actuator_gear[a, 0] * model.actuator_gainprm[a, 0] == 0.0):
            raise bad(f'the actuator on joint {name!r} is not a motor (a torque: <motor>)')
        return a

    def _settle(self):
        """Let the robot come to rest at the origin; return its qpos (the rest pose)."""
        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        mujoco.mj_forward(model, data)
        mujoco.mj_step(model, data, max(1, int(round(SETTLE_S / model.opt.timestep))))
        rest = data.qpos.copy()
        q = rest[self._qadr + 3:self._qadr + 7]
        c, s, _, _, _ = _heading_and_rates(q.tolist(), [0.0] * 6)
        yaw = math.atan2(s, c)
        # the rest pose without its yaw: the tilt of the robot on its wheels and casters
        tilt = np.zeros(4)
        mujoco.mju_mulQuat(tilt, _yaw_quat(-yaw), q)
        rest[self._qadr + 3:self._qadr + 7] = tilt
        for a in self._wheel_q:
            rest[a] = 0.0
        return rest

    def _measured(self, config, joints, bad):
        """Return ``config`` with the true robot of its model file (m, I about C, d, r, R)."""
        model, data = self.model, self.data
        base = self._base
        mujoco.mj_resetData(model, data)
        data.qpos[:] = self._rest
        mujoco.mj_forward(model, data)
        tree = [b for b in range(model.nbody) if self._in_tree(model, b)]
        mass = float(model.body_subtreemass[base])
        com = data.subtree_com[base]
        rot = data.xmat[base].reshape(3, 3)
        origin = data.xpos[base]
        d = float((rot.T @ (com - origin))[0])
        izz = 0.0
        for b in tree:
            r_b = data.ximat[b].reshape(3, 3)
            izz += float((r_b @ np.diag(model.body_inertia[b]) @ r_b.T)[2, 2])
            off = data.xipos[b] - com
            izz += float(model.body_mass[b]) * float(off[0] ** 2 + off[1] ** 2)
        anchors = [rot.T @ (data.xanchor[j] - origin) for j in joints]
        half_axle = 0.5 * abs(float(anchors[0][1] - anchors[1][1]))
        radii = []
        for j, name in zip(joints, config.wheel_joints):
            wheel = model.jnt_bodyid[j]
            zs = [data.contact[i].pos[2] for i in range(data.ncon)
                  if wheel in (model.geom_bodyid[data.contact[i].geom1],
                               model.geom_bodyid[data.contact[i].geom2])]
            if not zs:
                raise bad(f'the wheel of joint {name!r} does not touch the floor at rest')
            radii.append(float(data.xanchor[j][2] - np.mean(zs)))
        robot = RobotParams(mass=mass, inertia=izz, com_offset=abs(d),
                            wheel_radius=float(np.mean(radii)), half_axle_length=half_axle)
        return replace(config, robot=robot, wheel_torque_limit=self._motor_limit(model))

    def _motor_limit(self, model):
        """Return the smaller wheel motor's torque limit of the file (0: unlimited)."""
        limits = []
        for a, gain in zip(self._actuators, self._ctrl_gain):
            wheel = math.inf
            if model.actuator_ctrllimited[a]:
                wheel = min(wheel, abs(gain) * min(abs(float(x))
                                                   for x in model.actuator_ctrlrange[a]))
            if model.actuator_forcelimited[a]:
                wheel = min(wheel, min(abs(float(x)) for x in model.actuator_forcerange[a]))
            limits.append(wheel)
        limit = min(limits)
        return 0.0 if limit == math.inf else limit

    def _in_tree(self, model, b):
        while b > 0:
            if b == self._base:
                return True
            b = model.body_parentid[b]
        return False

    def _configure(self, config):
        self.config = config
        rob, fr, dist = config.robot, config.friction, config.disturbance
        # dynamics() with unit mass and inertia and no offset returns -Fbar(v, w): the one
        # friction equation of the package (eq. 12), evaluated here as a force on the base
        self._unit = rhs_params(1.0, 1.0, 0.0, fr.viscous, fr.coulomb, fr.coulomb_speed)
        self._frictionless = not any(fr.viscous) and not any(fr.coulomb)
        self._c, self._varies = dist.params(), dist.varies
        self._undisturbed = not self._varies and not any(dist.constant)
        self._bound = np.array(dist.noise_bound, dtype=float)
        self._noisy = dist.has_noise
        self._r, self._big_r = rob.wheel_radius, rob.half_axle_length
        self._limit = config.wheel_torque_limit
        self._write_block()

    def block(self):
        """
        Return the forces' block of this robot and its configuration (:mod:`.mujoco_forces`).

        Switched off: :meth:`step` switches it on for each call that needs the forces.
        """
        block = np.zeros(forces.SIZE)
        block[forces.AT_MARK] = forces.MARK
        block[forces.AT_FRICTION] = 0.0 if self._frictionless else 1.0
        block[forces.AT_QPOS], block[forces.AT_DOF] = self._qadr, self._dadr
        block[forces.AT_BODY] = self._base
        block[forces.AT_UNIT:forces.AT_UNIT + 8] = self._unit
        block[forces.AT_C:forces.AT_C + 8] = self._c
        return block

    @property
    def forced(self):
        """Whether a step needs the forces (friction, a disturbance or noise)."""
        return not (self._frictionless and self._undisturbed and not self._noisy)

    def _write_block(self):
        self._block[:] = self.block()

    def check_config(self, config):
        """
        Raise :class:`ParameterError` if ``config`` cannot replace the current one.

        ``mode``, ``engine``, ``model_file``, the wheels' names and ``disturbance.seed`` are
        the start-up ones; with a model file the robot is the file's (its parameters are not
        used, a change is refused); a generated robot must be possible
        (:func:`.mjcf.layout`).
        """
        old = self.config
        need_dynamic(config)
        for name, a, b in (('engine', old.engine, config.engine),
                           ('model_file', old.model_file, config.model_file),
                           ('right_wheel_names', old.wheel_joints, config.wheel_joints),
                           ('disturbance.seed', old.disturbance.seed,
                            config.disturbance.seed)):
            if a != b:
                raise ParameterError(name, f'fixed when the plant is made ({a!r}, not {b!r})')
        if old.model_file:
            given = self._given
            for name, field in (('mass',) * 2, ('inertia',) * 2, ('com_offset',) * 2,
                                ('wheel_radius',) * 2, ('wheel_separation', 'half_axle_length')):
                if getattr(config.robot, field) != getattr(given.robot, field):
                    raise ParameterError(name, f'the robot is {old.model_file}\'s (model_file): '
                                               'change the file')
            for name in MODEL_FIELDS:
                if getattr(config, name) != getattr(given, name):
                    raise ParameterError(name, f'the robot is {old.model_file}\'s (model_file): '
                                               'change the file')
        else:
            robot_mjcf(config)  # an impossible robot raises

    def set_config(self, config):
        """
        Change the robot, friction, disturbance or rates, keeping the motion and the noise.

        A generated robot whose MJCF changes (mass, inertia, geometry, floor friction, motor
        limit) is rebuilt and put down where it was, moving as it was (its lateral speed
        and the contact forces start anew); time, applied torques and the noise stream go
        on. Refused (:meth:`check_config`): the start-up fields, a model file's robot.
        """
        self.check_config(config)
        if self.config.model_file:
            self._given = config
            self._configure(replace(config, robot=self.config.robot))
            return
        # the time step is set at every step: a new physics rate needs no new model
        same = (robot_mjcf(replace(config, physics_rate_hz=1.0))
                == robot_mjcf(replace(self.config, physics_rate_hz=1.0)))
        if same:
            self._configure(config)
            return
        x, y, yaw, v, w = self.odometry()
        angles, speeds, _ = self.joint_state()
        t, applied, efforts = self.t, self.applied, self._efforts
        self._build(config)
        self._place((x, y, yaw), (v, w), angles, speeds)
        self.t, self.applied, self._efforts = t, applied, efforts

    # --- state -------------------------------------------------------------------------
    def reset(self, pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0), t=0.0):
        """Place the ``base_link`` at ``pose = (x, y, yaw)`` moving at ``twist = (v, w)``."""
        r, big_r = self.config.robot.wheel_radius, self.config.robot.half_axle_length
        v, w = float(twist[0]), float(twist[1])
        self._place(pose, (v, w), (0.0, 0.0), ((v + big_r * w) / r, (v - big_r * w) / r))
        self.t = float(t)
        self.applied = (0.0, 0.0)
        self._efforts = (0.0, 0.0)

    def _place(self, pose, twist, angles, speeds):
        """Put the robot at rest on the floor at ``pose``, then give it its velocities."""
        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        data.qpos[:] = self._rest
        a = self._qadr
        x, y, yaw = (float(p) for p in pose)
        data.qpos[a] = x
        data.qpos[a + 1] = y
        q = np.zeros(4)
        mujoco.mju_mulQuat(q, _yaw_quat(yaw), self._rest[a + 3:a + 7])
        data.qpos[a + 3:a + 7] = q
        v, w = twist
        dv = self._dadr
        data.qvel[dv] = v * math.cos(yaw)
        data.qvel[dv + 1] = v * math.sin(yaw)
        # the yaw rate about the world vertical, in the body frame
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, q)
        data.qvel[dv + 3:dv + 6] = rot.reshape(3, 3).T @ np.array([0.0, 0.0, w])
        for qa, da, angle, speed in zip(self._wheel_q, self._wheel_dof, angles, speeds):
            data.qpos[qa] = angle
            data.qvel[da] = speed
        self._write_block()   # the reset cleared it
        mujoco.mj_forward(model, data)
        self._bad_at_start = self._unstable_steps()
        self._sensed = None

    def _sense(self):
        """Return ``(x, y, yaw, v, w, lateral)`` of the state now (kept until it changes)."""
        if self._sensed is None:
            a, dv = self._qadr, self._dadr
            pose = self.data.qpos[a:a + 7].tolist()
            c, s, v, w, lateral = _heading_and_rates(pose[3:],
                                                     self.data.qvel[dv:dv + 6].tolist())
            self._sensed = (pose[0], pose[1], wrap_angle(math.atan2(s, c)), v, w, lateral)
        return self._sensed

    def odometry(self):
        """Return ``(x, y, yaw, v, w)`` of ``base_link``: the body's true motion."""
        return self._sense()[:5]

    def joint_state(self):
        """
        Return the wheels' ``(positions, velocities, efforts)``, each ``(right, left)``.

        Positions [rad] and velocities [rad/s] of the wheel hinges; efforts [N m]: the torque
        each motor applied over the last step (after its limit).
        """
        data = self.data
        return (tuple(data.qpos.take(self._wheel_q).tolist()),
                tuple(data.qvel.take(self._wheel_dof).tolist()), self._efforts)

    def slip(self):
        """
        Return ``(lateral, (ratio_right, ratio_left))``: how far the wheels are from rolling.

        ``lateral`` [m/s]: the side speed of the axle midpoint (eq. 12's constraint holds it
        at 0); a wheel's slip ratio is ``(omega r - u) / max(|omega r|, |u|, 0.1 m/s)``, with
        ``u`` the forward speed of its centre (``v + R w`` right, ``v - R w`` left): 0
        rolling, 1 spinning on the spot, -1 locked and sliding.
        """
        _, _, _, v, w, lateral = self._sense()
        r, big_r = self._r, self._big_r
        ratios = []
        for spin, u in zip(self.data.qvel.take(self._wheel_dof).tolist(),
                           (v + big_r * w, v - big_r * w)):
            rim = spin * r
            ratios.append((rim - u) / max(abs(rim), abs(u), SLIP_SPEED_FLOOR))
        return lateral, tuple(ratios)

    def snapshot(self):
        """Return what :meth:`restore` needs to put the plant back as it is now."""
        state = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, state, STATE)
        return state, self.t, self.applied, self._efforts

    def restore(self, snap):
        """Put the plant back as :meth:`snapshot` found it (the noise stream goes on)."""
        state, self.t, self.applied, self._efforts = snap
        mujoco.mj_setState(self.model, self.data, state, STATE)
        self._write_block()   # this configuration's, not the snapshot's
        mujoco.mj_forward(self.model, self.data)
        self._sensed = None
        self._bad_at_start = self._unstable_steps()

    # --- stepping ----------------------------------------------------------------------
    def step(self, command, duration):
        """
        Advance ``duration`` seconds holding the wheel torques of ``command = (F, N)``.

        Return the new odometry.
        """
        cfg = self.config
        model, data = self.model, self.data
        n = max(1, int(math.ceil(duration * cfg.physics_rate_hz - 1e-9)))
        h = duration / n
        if h != self._h:
            model.opt.timestep = self._h = h
        torques = wheel_torques(float(command[0]), float(command[1]), self._r, self._big_r)
        limit, ctrl = self._limit, self._ctrl
        for a, gain, tau in zip(self._actuators, self._ctrl_gain, torques):
            if limit > 0.0:
                tau = min(max(tau, -limit), limit)
            ctrl[a] = tau / gain
        self._sensed = None
        if not self.forced:
            self._xfrc[:] = 0.0
            mujoco.mj_step(model, data, n)
        else:
            noise = uniform_noise(self._rng, self._bound, n) if self._noisy else None
            block = self._block
            block[forces.AT_ON], block[forces.AT_T0], block[forces.AT_H] = 1.0, self.t, h
            for k0 in range(0, n, forces.CHUNK):
                m = min(forces.CHUNK, n - k0)
                block[forces.AT_TIME0], block[forces.AT_K0], block[forces.AT_N] = \
                    data.time, k0, m
                if noise is not None:
                    block[forces.AT_NOISE:forces.AT_NOISE + 2 * m] = noise[k0:k0 + m].ravel()
                mujoco.mj_step(model, data, m)
            block[forces.AT_ON] = 0.0
        self.t = self.t + duration
        efforts = tuple(data.qfrc_actuator.take(self._wheel_dof).tolist())
        self._efforts = efforts
        self.applied = generalized_force(efforts[0], efforts[1], self._r, self._big_r)
        return self.odometry()

    def _unstable_steps(self):
        """Return how many steps MuJoCo found unstable (and reset) so far."""
        warning = self.data.warning
        return sum(warning[w].number for w in UNSTABLE)

    def diverged(self):
        """Whether the simulation blew up (MuJoCo reset it, or a non-finite or huge speed)."""
        data = self.data
        if self._unstable_steps() != self._bad_at_start:
            return True
        # a NaN fails both comparisons, an infinity the first or the second
        return not (math.isfinite(float(data.qpos.sum()))
                    and float(np.abs(data.qvel).max()) <= DIVERGED_SPEED)
