# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``identify`` on the MuJoCo robot: what the wheels applied, the body's truth.

Two runs along the excitation (``config/excitation.yaml`` with a 30 s period: twice the
shipped period's accelerations) on ``engine: mujoco``, each identified with the defaults
(``joint_states``: the wheels' speeds and the torques their motors applied; the geometry
from the plant's description in the bag):

* the shipped floor (``floor_friction`` 1), 60 s, the lockstep loop offline with the plant
  of ``physics.make_plant`` (``ident_runs.record_run``: the nodes' message types, the
  plant's own ``joint_states``, ``odom`` the body's motion, the description latched; a
  lockstep run over DDS equals it to rounding: ``test_mujoco_node.py``,
  ``test_identify_dds.py``);
* a robot of the user's own MJCF file (``model_file``: another mass, inertia, ``d``, wheel
  radius and axle than the parameters say) on a slippery floor (0.5, in the file), on which
  the wheels skid, 30 s recorded over DDS as a user records it: ``bringup --record ...
  -p plant_simulator:engine:=mujoco -p plant_simulator:model_file:=robot.xml``. The plant
  node describes the robot it measured in the file; ``identify`` takes the geometry from
  that.

The truth is the MJCF model's as MuJoCo simulates it: eq. 12's ``Mbar`` of its mass matrix
(``ident_runs.mujoco_totals``), the forward mass ``m + 2 J / r^2`` and the yaw inertia about
the axle midpoint ``I + m d^2 + 2 J R^2 / r^2``, the wheels' spin inertia ``J`` in both.
"""

from dataclasses import replace
import os
import subprocess

from conftest import CONFIG, REPO
from entry_points import command, source_env
from ident_runs import mujoco_totals, record_run, scenario_for, truth
from mobile_robot_control.analysis.identify import bag_geometry, identify_bag
from mobile_robot_control.core import identify as ID
from mobile_robot_control.core.description import geometry_of, read_description, TOPIC
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.model import RobotParams
from mobile_robot_control.core.param_file import load_scenarios
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import build_loop, simulate
from mobile_robot_control.physics import make_plant
from mobile_robot_control.physics.mjcf import robot_mjcf
from ros_helpers import spin_until
import pytest

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

SCENARIO = os.path.join(CONFIG, 'excitation.yaml')
PERIOD_S = 30.0
TOLERANCE = 0.05   # the issue's: mass and I + m d^2 within 5 % of the model's
# the robot of the model file: not the parameters' (65 kg, 7.8 kg m^2, 0.1, 0.165, 0.28)
OWN_ROBOT = RobotParams(mass=72.0, inertia=8.5, com_offset=0.08, wheel_radius=0.18,
                        half_axle_length=0.3)
SLIPPERY = 0.5


def _model_file(path, floor=SLIPPERY, limit=None):
    """Write the MJCF of :data:`OWN_ROBOT` on a floor of friction ``floor``; return it."""
    config = replace(_scenario().plant(), robot=OWN_ROBOT, floor_friction=floor)
    if limit is not None:
        config = replace(config, wheel_torque_limit=limit)
    path.write_text(robot_mjcf(config))
    return str(path)


def _scenario(**plant):
    return scenario_for(SCENARIO, dict(period_s=PERIOD_S), engine='mujoco', **plant)


def _totals(scenario):
    return mujoco_totals(build_loop(scenario, plant_factory=make_plant)[3])


def _within(ident, totals):
    for param in ('m', 'I + m d^2'):
        assert ident[param].identified, (param, ident[param])
        assert ident.value(param) == pytest.approx(totals[param], rel=TOLERANCE), param


@pytest.fixture(scope='module')
def shipped(tmp_path_factory):
    """Identify the shipped floor, 60 s offline: ``(identification, run, totals, scenario)``."""
    scenario = _scenario()
    path = str(tmp_path_factory.mktemp('mujoco') / 'shipped.mcap')
    record_run(scenario, 2 * PERIOD_S, path, plant_factory=make_plant)
    ident, run = identify_bag(path)
    return ident, run, _totals(scenario), scenario


@pytest.fixture(scope='module')
def slippery(tmp_path_factory):
    """Record the model file's robot, 30 s over DDS (``bringup --record``): ``(bag, totals)``."""
    d = tmp_path_factory.mktemp('mujoco_dds')
    robot, bag = _model_file(d / 'robot.xml'), d / 'slippery.mcap'
    proc = subprocess.run(
        command('bringup') + ['--duration', str(PERIOD_S), '--record', str(bag), '--quiet',
                              '--ros-args', '--params-file', SCENARIO, '-p',
                              f'period_s:={PERIOD_S}', '-p', 'plant_simulator:engine:=mujoco',
                              '-p', f'plant_simulator:model_file:={robot}',
                              '--log-level', 'warn'],
        capture_output=True, text=True, timeout=280, cwd=REPO, env=source_env())
    assert proc.returncode == 0, proc.stderr
    return str(bag), _totals(_scenario(model_file=robot))


def test_mass_and_yaw_inertia_within_5_percent_of_the_mjcf_totals_wheels_spin_in(shipped):
    """
    The forward mass and the yaw inertia identified are the model's, its wheels' spin in.

    Eq. 12's own parameters lack the spin (``m`` 65 kg, ``I + m d^2`` 8.45 kg m^2, against
    the model's 66 and 8.53): the estimates are nearer the model's totals.
    """
    ident, run, totals, scenario = shipped
    assert run['hold'] == 'backward' and '/plant_description in the bag' in run['source']
    _within(ident, totals)
    params = truth(scenario)
    for param in ('m', 'I + m d^2'):
        assert abs(ident.value(param) - totals[param]) < abs(ident.value(param) -
                                                             params[param]), param
    # the yaw inertia about C goes to the file: a loose m d (the wide wheels' scrub) only
    # widens its interval; d is left to the scenario
    assert set(ident.nominal()) == {'nominal.mass', 'nominal.inertia'}, ident.warnings


def test_the_identified_file_tracks_the_mujoco_robot_better_than_the_nominal(
        shipped, tmp_path):
    """Robust adaptive on the MuJoCo robot: the shipped nominal model, then the identified."""
    ident = shipped[0]
    path = tmp_path / 'identified.yaml'
    path.write_text(ID.parameter_file(ident))
    shipped_path = os.path.join(CONFIG, 'uncertain.yaml')
    nominal = load_scenario(shipped_path).with_values('plant_simulator', engine='mujoco')
    merged = load_scenarios([shipped_path, str(path)]).with_values('plant_simulator',
                                                                   engine='mujoco')
    assert merged.plant() == nominal.plant()
    before = metrics_of(simulate(nominal, PERIOD_S, controller='robust_adaptive',
                                 plant_factory=make_plant))
    after = metrics_of(simulate(merged, PERIOD_S, controller='robust_adaptive',
                                plant_factory=make_plant))
    for key in ('pos_err_rms_steady', 'vel_err_rms_steady'):
        assert after[key] < before[key], (key, before[key], after[key])


@pytest.mark.ros
def test_a_model_files_slipping_robot_recorded_over_dds(slippery):
    """
    The geometry the plant measured in the file; the skidding wheels checked, left out.

    Taken for rolling (``--max-slip inf``: before the check), the same bag gives a yaw
    inertia 9 % low, flagged "ok" (and on the generated robot on this floor, a mass of
    37.7 kg for 66).
    """
    bag, totals = slippery
    ident, run = identify_bag(bag)
    assert run['hold'] == 'backward' and '/plant_description in the bag' in run['source']
    geometry = bag_geometry(bag)   # what the plant measured in the file, not the parameters
    assert geometry.wheel_radius == pytest.approx(OWN_ROBOT.wheel_radius, rel=1e-3)
    assert geometry.half_axle_length == pytest.approx(OWN_ROBOT.half_axle_length, rel=1e-9)
    assert 'slip: /joint_states wheels against /odom' in run['source']
    assert ident.left_out['slipping'] > 0
    assert 'slipping' in ident.table().split('left out:')[1].splitlines()[0]
    _within(ident, totals)
    taken, _ = identify_bag(bag, max_slip=float('inf'))
    assert abs(taken.value('I + m d^2') / totals['I + m d^2'] - 1.0) > TOLERANCE, \
        'the slip taken for rolling'


def _described(ros_context, robot):
    """Start the plant node on ``robot`` (a model file); return its latched description."""
    from mobile_robot_control.nodes.description import DESCRIPTION_QOS
    from mobile_robot_control.nodes.plant_simulator import PlantSimulatorNode
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from std_msgs.msg import String

    plant = PlantSimulatorNode(context=ros_context, parameter_overrides=[
        Parameter('engine', value='mujoco'), Parameter('model_file', value=robot),
        Parameter('wheel_torque_limit', value=20.0)])
    texts = []
    plant.create_subscription(String, TOPIC, lambda m: texts.append(m.data), DESCRIPTION_QOS)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(plant)
    try:
        assert spin_until(ex, lambda: texts, 10.0), 'the latched description'
    finally:
        plant.destroy_node()
        ex.shutdown()
    return read_description(texts[0])


@pytest.mark.ros
def test_the_plant_describes_the_model_files_robot(ros_context, tmp_path):
    """What the plant node latches for a model file: the robot it measured in the file."""
    values = _described(ros_context, _model_file(tmp_path / 'robot.xml', floor=1.0))
    geometry = geometry_of(values, '')
    assert geometry.wheel_radius == pytest.approx(OWN_ROBOT.wheel_radius, rel=1e-3)
    assert geometry.half_axle_length == pytest.approx(OWN_ROBOT.half_axle_length, rel=1e-9)
    for name in ('mass', 'inertia', 'com_offset'):
        assert values[name] == pytest.approx(getattr(OWN_ROBOT, name), rel=1e-6), name


@pytest.mark.ros
def test_the_plant_describes_the_model_files_motors(ros_context, tmp_path):
    """A file's motors limited to 15 N m, the parameter 20: identify must know the 15."""
    values = _described(ros_context, _model_file(tmp_path / 'robot.xml', floor=1.0,
                                                 limit=15.0))
    assert geometry_of(values, '').wheel_torque_limit == 15.0
