# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""``identify`` on a bag recorded over DDS: ``bringup --record`` along the excitation."""

import os
import subprocess
import sys

from conftest import CONFIG, REPO
from ident_runs import record_run, scenario_for, truth
from mobile_robot_control.analysis.identify import bag_geometry, identify_bag
from mobile_robot_control.bag.reader import channels
import pytest
from rclpy.qos import DurabilityPolicy

pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.timeout(600)]

SCENARIO = os.path.join(CONFIG, 'excitation.yaml')
DURATION_S = 60.0   # one period of the excitation


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    bag = tmp_path_factory.mktemp('dds') / 'run.mcap'
    proc = subprocess.run([sys.executable, '-m', 'mobile_robot_control.nodes.bringup',
                           '--duration', str(DURATION_S), '--record', str(bag), '--quiet',
                           '--ros-args', '--params-file', SCENARIO, '--log-level', 'warn'],
                          capture_output=True, text=True, timeout=540, cwd=REPO)
    assert proc.returncode == 0, proc.stderr
    return str(bag)


def test_the_plant_nodes_description_is_recorded(recorded):
    """The plant latches its own parameters; the recorder records them, with their QoS."""
    (channel,) = [c for c in channels(recorded) if c.topic == '/plant_description']
    assert channel.message_count == 1 and channel.msgtype == 'std_msgs/msg/String'
    (qos,) = channel.qos_profiles
    assert qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert bag_geometry(recorded) == (0.165, 0.28, 20.0, '/plant_description in the bag')


def test_identify_from_a_bag_recorded_over_dds(recorded, tmp_path):
    ident, run = identify_bag(recorded, source='odom')
    assert len(run['t']) == int(DURATION_S * 100) + 1, 'one odometry per control period'
    true = truth(scenario_for(SCENARIO))
    for param, tol in (('m', 0.03), ('I + m d^2', 0.05), ('f_v1', 0.15), ('f_c1', 0.15),
                       ('f_v2', 0.15), ('f_c2', 0.15)):
        assert ident.value(param) == pytest.approx(true[param], rel=tol), param
        assert ident[param].covers(true[param]), param
    # the lockstep run over DDS is the offline loop: the same bag, the same estimates
    offline = tmp_path / 'offline.mcap'
    record_run(scenario_for(SCENARIO), DURATION_S, str(offline))
    again, _ = identify_bag(str(offline), source='odom')
    for param in true:
        assert again.value(param) == pytest.approx(ident.value(param), rel=1e-6, abs=1e-9)


def test_the_plant_nodes_joint_states_give_the_same_model(recorded):
    """The node's wheel efforts are what acted over the period before their stamp."""
    by_odom, _ = identify_bag(recorded, source='odom')
    by_joints, run = identify_bag(recorded)
    assert run['hold'] == 'backward', 'the default source: the wheels\' efforts'

    for param in ('m', 'I + m d^2', 'f_v1', 'f_c1', 'f_v2', 'f_c2'):
        assert by_joints.value(param) == pytest.approx(by_odom.value(param), rel=1e-3), param
