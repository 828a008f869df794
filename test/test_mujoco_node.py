# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``plant_simulator`` with ``engine: mujoco`` over DDS.

The loop of ``config/uncertain.yaml`` in lockstep around the MuJoCo plant equals the
offline MuJoCo run (``simulate`` with ``physics.make_plant``) to rounding, on either command
interface; the plant's ``joint_states`` carry the torque its motors applied (the limited
one) and ``/diagnostics`` its slip; in real time it steps on its wall timer. An impossible
robot or a bad model file stops the node at start-up with one line and exit status 2.
"""

import os
import subprocess
import sys

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
import numpy as np
import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from conftest import CONFIG
from ros_helpers import spin_until
from mobile_robot_control.core.model import wheel_torques
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.nodes.conversions import odom_to_tuple, stamp_ns
from mobile_robot_control.nodes.executor import make_executor
from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
from mobile_robot_control.nodes.qos import LOOP_QOS
from mobile_robot_control.physics import make_plant
from mobile_robot_control.physics.mujoco_plant import MujocoPlant
from ros_loop import Collector

pytestmark = pytest.mark.ros

UNCERTAIN = os.path.join(CONFIG, 'uncertain.yaml')
DURATION = 3.0
TOL = 1e-9
LIMIT = 20.0  # the uncertain scenario's wheel torque limit [N m]


class Wheels(Node):
    """Keeps the plant's joint_states by stamp and its /diagnostics values."""

    def __init__(self, **kwargs):
        super().__init__('wheels', **kwargs)
        self.joints = {}
        self.status = []
        self.create_subscription(JointState, 'joint_states', self._joint, LOOP_QOS)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._diag, 10)

    def _joint(self, m):
        self.joints[stamp_ns(m.header.stamp)] = (list(m.name), tuple(m.position),
                                                 tuple(m.velocity), tuple(m.effort))

    def _diag(self, m):
        for st in m.status:
            if st.name.endswith('plant_simulator'):
                self.status.append({kv.key: kv.value for kv in st.values})


def _lockstep(extra_args=()):
    """Run the in-process loop on MuJoCo; return (collector, wheels, start-up line)."""
    from mobile_robot_control.nodes.bringup import Loop
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', UNCERTAIN, '-p',
                     'plant_simulator:engine:=mujoco', *extra_args], context=ctx)
    # the nodes' own default executor: the loop equals the offline one on either
    # (test_nodes_equivalence.py), and runs faster on this one
    executor = make_executor('events', context=ctx)
    try:
        collector, wheels = Collector(context=ctx), Wheels(context=ctx)
        executor.add_node(collector)
        executor.add_node(wheels)
        loop = Loop(executor, duration_s=DURATION, context=ctx)
        plant = loop.plant
        assert isinstance(plant.plant, MujocoPlant)
        said = plant._describe(plant.params.values)
        assert spin_until(executor, plant.done.done, 120.0), 'the lockstep run finished'
        # positive evidence of the slip report: a /diagnostics of the plant after the end
        n = len(wheels.status)
        assert spin_until(executor, lambda: len(wheels.status) > n, 10.0)
        spin_until(executor, lambda: False, 0.3)  # the last messages
        loop.destroy()
        collector.destroy_node()
        wheels.destroy_node()
        return collector, wheels, said
    finally:
        executor.shutdown()
        rclpy.try_shutdown(context=ctx)


@pytest.mark.slow
@pytest.mark.parametrize('interface', ['wrench', 'effort'])
def test_lockstep_on_mujoco_equals_the_offline_mujoco_run(interface):
    """odom, wrench, controller state: the offline run's to 1e-9; efforts the applied ones."""
    collector, wheels, said = _lockstep(['-p', f'command_interface:={interface}'])
    scenario = load_scenario(UNCERTAIN).with_values('plant_simulator', engine='mujoco')
    result = simulate(scenario, DURATION, plant_factory=make_plant)
    assert 'engine mujoco' in said
    t_ns = np.round(result.t * 1e9).astype(np.int64)
    stamps, odom = collector.series('odom')
    assert np.array_equal(stamps, t_ns), 'one odometry per control period, t = 0 .. duration'
    np.testing.assert_allclose(odom[:, :3], result.pose, atol=TOL, rtol=0)
    np.testing.assert_allclose(odom[:, 3:], result.twist, atol=TOL, rtol=0)
    ss, state = collector.series('state')
    np.testing.assert_allclose(state[:, 6], result.rho_hat[:len(ss)], atol=TOL, rtol=0)
    assert np.max(np.abs(result.slip)) > 0.0, 'the MuJoCo robot slips a little'
    # joint_states: the plant's wheels, with the torques its motors applied as efforts
    index = {t: k for k, t in enumerate(t_ns)}
    assert len(wheels.joints) > 0.9 * len(t_ns)
    rob = scenario.plant().robot
    saturated = 0
    for stamp, (names, pos, vel, eff) in wheels.joints.items():
        k = index[stamp]
        assert names == ['right_wheel_joint', 'left_wheel_joint']
        np.testing.assert_allclose(eff, result.applied_torque[k], atol=TOL, rtol=0)
        assert max(abs(e) for e in eff) <= LIMIT
        if k > 0 and interface == 'wrench':
            # the command held over the step before, limited by the motors
            asked = wheel_torques(*result.wrench[k - 1], rob.wheel_radius,
                                  rob.half_axle_length)
            np.testing.assert_allclose(eff, np.clip(asked, -LIMIT, LIMIT), atol=1e-9)
            saturated += max(abs(e) for e in eff) == pytest.approx(LIMIT)
    assert interface != 'wrench' or saturated > 10, 'the start-up transient saturates'
    # /diagnostics: the slip now and at its peak, the wheels' slip ratios
    last = wheels.status[-1]
    for key in ('lateral_slip_m_s', 'lateral_slip_peak_m_s', 'wheel_slip_ratio',
                'wheel_slip_ratio_peak'):
        assert key in last, key
    assert float(last['lateral_slip_peak_m_s']) == pytest.approx(
        np.max(np.abs(result.slip)), abs=1e-4)
    assert float(last['lateral_slip_peak_m_s']) > 0.0


@pytest.mark.slow
def test_realtime_mujoco_plant_steps_on_its_timer(ros_context):
    """Real time: a constant forward wrench on cmd_wrench drives the MuJoCo robot forward."""
    plant = PlantSimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('engine', value='mujoco'), Parameter('time_mode', value='realtime'),
        Parameter('cmd_timeout_s', value=0.0), Parameter('initial_pose', value=[0.0, 0.0, 0.0])])
    probe = Node('probe', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(plant)
    ex.add_node(probe)
    pub = probe.create_publisher(WrenchStamped, 'cmd_wrench', LOOP_QOS)
    odoms = []
    probe.create_subscription(Odometry, 'odom', lambda m: odoms.append(odom_to_tuple(m)),
                              LOOP_QOS)

    def push():
        w = WrenchStamped()
        w.header.stamp = plant.get_clock().now().to_msg()
        w.header.frame_id = 'base_link'
        w.wrench.force.x = 50.0
        pub.publish(w)
    probe.create_timer(0.01, push)
    try:
        assert spin_until(ex, lambda: odoms and odoms[-1][0][0] > 0.05, 30.0)
        pose, twist = odoms[-1]
        assert twist[0] > 0.0 and abs(pose[1]) < 1e-3
    finally:
        plant.destroy_node()
        probe.destroy_node()
        ex.shutdown()


@pytest.mark.parametrize('args, name, says', [
    (['-p', 'inertia:=0.1'], 'inertia', 'impossible robot: '),
    (['-p', 'wheel_mass:=40.0'], 'wheel_mass', 'impossible robot: '),
    (['-p', 'caster_positions:=[-0.3, 0.0]'], 'caster_positions', 'impossible robot: '),
    (['-p', 'model_file:={bad}'], 'model_file', 'XML'),
    (['-p', 'model_file:={missing}'], 'model_file', "no joint 'right_wheel_joint'"),
    (['-p', 'mode:=kinematic'], 'mode', 'needs mode dynamic'),
])
def test_a_robot_mujoco_cannot_have_stops_the_node_with_one_line(tmp_path, args, name, says):
    """Exit status 2, one line on stderr naming the parameter, no traceback."""
    bad, missing = tmp_path / 'bad.xml', tmp_path / 'missing.xml'
    bad.write_text('<mujoco><worldbody>')
    missing.write_text('<mujoco><worldbody><body name="base_link"><freejoint/>'
                       '<geom size="0.1"/></body></worldbody></mujoco>')
    args = [a.format(bad=bad, missing=missing) for a in args]
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.nodes.plant_simulator',
                           '--ros-args', '-p', 'engine:=mujoco', *args],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert f"invalid parameter '{name}'" in lines[0] and says in lines[0]
    assert 'Traceback' not in proc.stderr
