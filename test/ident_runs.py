# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Bags of the plant simulator with known truth, for the identification tests.

:func:`record_run` runs the lockstep loop offline (the very loop of ``core.simulate``, which
a lockstep ROS run equals to rounding: ``test_nodes_equivalence.py``) and writes what the
nodes publish, in their message types and stamps, with the package's MCAP writer: ``odom``
and ``joint_states`` (the plant), ``reference``, ``cmd_vel``, ``cmd_wrench``. Optionally the
odometry's twist carries white sensor noise, which the controller sees too (the plant
itself has no such option): the run is then as a real robot's, where the wheel encoders'
noise reaches the commands.
"""

from mobile_robot_control.bag.writer import BagWriter
from mobile_robot_control.core.description import describe, TOPIC
from mobile_robot_control.core.dynamic import DynamicController
from mobile_robot_control.core.model import wheel_speeds, wheel_torques
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import build_loop, closed_loop, period_ns
from mobile_robot_control.core.frames import yaw_to_quaternion
from mobile_robot_control.bag.cdr import OdometryWriter, VectorsWriter
from mobile_robot_control.nodes.conversions import ns_to_stamp
from mobile_robot_control.nodes.description import DESCRIPTION_QOS
from mobile_robot_control.nodes.qos import LOOP_QOS
import numpy as np
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

EXCITATION = dict(shape='excitation', v_r=0.0, speed_amplitude=0.6, yaw_rate_amplitude=0.8,
                  period_s=60.0, initial_pose_r=[0.0, 0.0, 0.0])


class NoisyOdometry:
    """A plant whose odometry twist carries white noise of std ``noise = (v, w)``."""

    def __init__(self, plant, noise, seed):
        self.plant = plant
        self.noise = noise
        self.rng = np.random.default_rng(seed)
        self.applied_before = (0.0, 0.0)   # the wrench of the period that ended now

    def odometry(self):
        x, y, yaw, v, w = self.plant.odometry()
        nv, nw = self.rng.normal(0.0, 1.0, 2) * self.noise
        return x, y, yaw, v + nv, w + nw

    def step(self, command, duration):
        out = self.plant.step(command, duration)
        self.applied_before = self.plant.applied
        return out

    def __getattr__(self, name):
        # the rest of the plant's interface (applied, joint_state, slip, ...) is the plant's
        return getattr(self.plant, name)


def truth(scenario):
    """Return the true ``theta`` of eq. 12 (and ``d``, ``I``) of a scenario's plant."""
    plant = scenario.plant()
    rob, fr, dist = plant.robot, plant.friction, plant.disturbance
    m, d = rob.mass, rob.com_offset
    return {'m': m, 'm d': m * d, 'I + m d^2': rob.inertia + m * d * d,
            'f_v1': fr.viscous[0], 'f_c1': fr.coulomb[0], 'c_1': dist.constant[0],
            'f_v2': fr.viscous[1], 'f_c2': fr.coulomb[1], 'c_2': dist.constant[1],
            'd': d, 'I': rob.inertia}


def mujoco_totals(plant):
    """
    Return the MJCF model's reduced inertias ``{'m': ..., 'I + m d^2': ...}`` (wheels in).

    From MuJoCo's own joint-space mass matrix ``M`` at the rest pose: with ``S`` the map
    from ``(v, w)`` to the generalized velocities of rolling wheels (the free joint's forward
    speed and yaw rate, the wheel hinges ``(v +- R w) / r``), ``S^T M S`` is eq. 12's
    ``Mbar`` of the model as MuJoCo simulates it: every body's mass and inertia, the wheels'
    spin inertia ``J`` with them (``m + 2 J / r^2`` and ``I + m d^2 + 2 J R^2 / r^2``).
    Its off-diagonal is zero (checked). The plant is put back as it was.
    """
    import mujoco

    model, data = plant.model, plant.data
    snap = plant.snapshot()
    plant.reset()
    rob = plant.config.robot
    r, big_r = rob.wheel_radius, rob.half_axle_length
    free = next(j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE)
    dof = model.jnt_dofadr[free]
    quat = data.qpos[model.jnt_qposadr[free] + 3:model.jnt_qposadr[free] + 7]
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat)
    s = np.zeros((model.nv, 2))
    s[dof, 0] = 1.0                                   # v along x (the rest pose: yaw 0)
    s[dof + 3:dof + 6, 1] = rot.reshape(3, 3).T @ np.array([0.0, 0.0, 1.0])  # body frame
    for name, sign in zip(plant.config.wheel_joints, (1.0, -1.0)):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        s[model.jnt_dofadr[j]] = (1.0 / r, sign * big_r / r)
    mbar = np.zeros((2, 2))
    for k in range(2):
        column = np.zeros(model.nv)
        mujoco.mj_mulM(model, data, column, s[:, k].copy())
        mbar[:, k] = s.T @ column
    plant.restore(snap)
    assert abs(mbar[0, 1]) < 1e-9 * mbar[0, 0], mbar
    return {'m': float(mbar[0, 0]), 'I + m d^2': float(mbar[1, 1])}


def scenario_for(path, reference=None, **plant):
    """Load a scenario, with other ``reference_cart`` values and plant values if given."""
    scenario = load_scenario(path)
    if reference:
        scenario = scenario.with_values('reference_cart', **reference)
    if plant:
        scenario = scenario.with_values('plant_simulator', **plant)
    return scenario


LOOP_TOPICS = ('/joint_states', '/odom', '/reference', '/cmd_vel', '/cmd_wrench')


def record_run(scenario, duration_s, path, odom_noise=(0.0, 0.0), seed=0, topics=LOOP_TOPICS,
               description=True, plant=None, plant_factory=None):
    """
    Run ``scenario`` for ``duration_s`` offline and write its topics to the MCAP ``path``.

    Stamps (header and ``log_time``) are the lockstep times ``k / control_rate_hz``.
    ``odom_noise``: std of white noise on the odometry's ``(v, w)`` [m/s, rad/s], seen by
    the controller and recorded (``joint_states`` velocities follow from the same noisy
    twist). ``topics``: those of :data:`LOOP_TOPICS` to write; ``description``: the plant's
    description first, as the plant node latches it (``nodes/description.py``: the robot of
    the plant as made, a MuJoCo model file's measured). ``plant_factory``: what makes the
    plant (``physics.make_plant`` for ``engine: mujoco``); ``plant``: another plant than
    eq. 12's (``odometry()``, ``step(command, duration)``, ``applied``: the wrench that acted
    over the last step), with the scenario's wheel geometry. Without odometry noise,
    ``joint_states`` is the plant's own (``joint_state()``: a MuJoCo robot's wheel speeds
    are its wheels', skidding or not), as the plant node publishes it. Returns the number of
    control periods written.
    """
    if plant_factory is None:
        cart, gains, ctrl_cfg, own = build_loop(scenario)
    else:
        cart, gains, ctrl_cfg, own = build_loop(scenario, plant_factory=plant_factory)
    plant = own if plant is None else plant
    noisy = NoisyOdometry(plant, np.asarray(odom_noise, dtype=float), seed)
    values = scenario.values['plant_simulator']
    r, half = values['wheel_radius'], 0.5 * values['wheel_separation']
    own_joints = not any(odom_noise) and hasattr(plant, 'joint_state')
    if hasattr(plant, 'config'):   # the robot as made (a model file's: measured from it)
        rob = plant.config.robot
        values = dict(values, mass=rob.mass, inertia=rob.inertia, com_offset=rob.com_offset,
                      wheel_radius=rob.wheel_radius, half_axle_length=rob.half_axle_length)
        r, half = rob.wheel_radius, rob.half_axle_length
    dt_ns = period_ns(scenario.control_rate_hz)
    steps = int(round(duration_s * 1e9 / dt_ns))
    ctrl = DynamicController(ctrl_cfg)
    qos = [LOOP_QOS]
    wheel_angle = [0.0, 0.0]
    odom_cdr = OdometryWriter('odom', 'base_link')
    ref_cdr = OdometryWriter('odom', 'reference')
    vectors_cdr = VectorsWriter('base_link')
    with BagWriter(path, overwrite=True) as bag:
        # the bytes of the nodes' own writers (bag.cdr; test_cdr.py checks them against
        # rclpy's serialization), as the nodes publish them; joint_states through rclpy
        channels = {topic: bag.add_channel(topic, msgtype, qos) for topic, msgtype in (
            ('/joint_states', 'sensor_msgs/msg/JointState'), ('/odom', 'nav_msgs/msg/Odometry'),
            ('/reference', 'nav_msgs/msg/Odometry'),
            ('/cmd_vel', 'geometry_msgs/msg/TwistStamped'),
            ('/cmd_wrench', 'geometry_msgs/msg/WrenchStamped')) if topic in topics}
        if description:
            text = describe(values, values.get('engine', 'eq12'))
            latched = bag.add_channel(f'/{TOPIC}', 'std_msgs/msg/String', [DESCRIPTION_QOS])
            bag.write(latched, serialize_message(String(data=text)), 0, 0)

        def pose7(pose):
            return (float(pose[0]), float(pose[1]), 0.0) + yaw_to_quaternion(pose[2])

        def sink(k, row):
            t_ns = k * dt_ns
            v, w = row['twist']
            joint = JointState()
            joint.header.stamp = ns_to_stamp(t_ns)
            joint.name = [*values['right_wheel_names'], *values['left_wheel_names']]
            if own_joints:
                angles, speeds, efforts = plant.joint_state()
            else:
                speeds = wheel_speeds(v, w, r, half)
                wheel_angle[0] += speeds[0] * dt_ns * 1e-9
                wheel_angle[1] += speeds[1] * dt_ns * 1e-9
                angles = wheel_angle
                efforts = wheel_torques(*noisy.applied_before, r, half)
            joint.position = [float(a) for a in angles]
            joint.velocity = [float(s) for s in speeds]
            joint.effort = [float(e) for e in efforts]
            (vr, wr), (vc, wc) = row['ref_twist'], row['v_c']
            force, torque = row['wrench']
            for topic, data in (
                    ('/joint_states', serialize_message(joint)),
                    ('/odom', odom_cdr.pack(t_ns, pose7(row['pose']),
                                            (float(v), 0.0, 0.0, 0.0, 0.0, float(w)))),
                    ('/reference', ref_cdr.pack(t_ns, pose7(row['ref_pose']),
                                                (float(vr), 0.0, 0.0, 0.0, 0.0, float(wr)))),
                    ('/cmd_vel', vectors_cdr.pack(t_ns, (float(vc), 0.0, 0.0, 0.0, 0.0,
                                                         float(wc)))),
                    ('/cmd_wrench', vectors_cdr.pack(t_ns, (float(force), 0.0, 0.0, 0.0, 0.0,
                                                            float(torque))))):
                if topic in channels:
                    bag.write(channels[topic], data, t_ns, t_ns)

        closed_loop(cart, gains, ctrl, noisy, steps, dt_ns, sink, r, half,
                    ctrl_cfg.kind == 'kinematic')
    return steps + 1
