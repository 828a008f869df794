# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
``identify`` on the MuJoCo robot (issue 23, item 4): what the wheels applied, the body's truth.

The bags are the lockstep loop on ``engine: mujoco`` (``physics.make_plant``) along the
excitation (``config/excitation.yaml``, a 30 s period: twice the shipped one's
accelerations), written in the nodes' message types (``ident_runs.record_run``:
``joint_states`` the plant's own, its wheels' speeds and the torques their motors applied;
``odom`` the body's motion; the plant's description latched), on the shipped floor
(``floor_friction`` 1) and a slippery one (0.5) on which the wheels skid. The truth is the
MJCF model's as MuJoCo simulates it: eq. 12's ``Mbar`` of its mass matrix
(``ident_runs.mujoco_totals``): the forward mass ``m + 2 J / r^2`` and the yaw inertia about
the axle midpoint ``I + m d^2 + 2 J R^2 / r^2``, the wheels' spin inertia ``J`` in both.
"""

import os

from conftest import CONFIG
from ident_runs import mujoco_totals, record_run, scenario_for
from mobile_robot_control.analysis.identify import identify_bag
from mobile_robot_control.core import identify as ID
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.param_file import load_scenarios
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import build_loop, simulate
from mobile_robot_control.physics import make_plant
import pytest

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

SCENARIO = os.path.join(CONFIG, 'excitation.yaml')
REFERENCE = dict(period_s=30.0)
DURATION_S = 30.0
FLOORS = {'shipped floor': 1.0, 'slippery floor': 0.5}
TOLERANCE = 0.05   # the issue's: mass and I + m d^2 within 5 % of the model's


def _scenario(floor):
    return scenario_for(SCENARIO, REFERENCE, engine='mujoco', floor_friction=floor)


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    """Record a run on each floor: ``{name: (path, totals)}``."""
    d = tmp_path_factory.mktemp('mujoco')
    out = {}
    for name, floor in FLOORS.items():
        scenario = _scenario(floor)
        path = str(d / f'{name.replace(" ", "_")}.mcap')
        record_run(scenario, DURATION_S, path, plant_factory=make_plant)
        out[name] = (path, mujoco_totals(build_loop(scenario, plant_factory=make_plant)[3]))
    return out


@pytest.fixture(scope='module')
def identified(bags):
    """Identify each bag once with the defaults: ``{name: (identification, run)}``."""
    return {name: identify_bag(path) for name, (path, _) in bags.items()}


@pytest.mark.parametrize('name', list(FLOORS))
def test_mass_and_yaw_inertia_within_5_percent_of_the_mjcf_totals(bags, identified, name):
    """The default source (the wheels' efforts); the geometry from the bag's description."""
    _, totals = bags[name]
    ident, run = identified[name]
    assert run['hold'] == 'backward' and '/plant_description in the bag' in run['source']
    for param in ('m', 'I + m d^2'):
        assert ident[param].identified, (param, ident[param])
        assert ident.value(param) == pytest.approx(totals[param], rel=TOLERANCE), param
    assert set(ident.nominal()) == {'nominal.mass', 'nominal.inertia', 'nominal.com_offset'}


def test_the_identified_file_tracks_the_mujoco_robot_better_than_the_nominal(
        identified, tmp_path):
    """Robust adaptive on the MuJoCo robot: the shipped nominal model, then the identified."""
    ident, _ = identified['shipped floor']
    path = tmp_path / 'identified.yaml'
    path.write_text(ID.parameter_file(ident))
    shipped_path = os.path.join(CONFIG, 'uncertain.yaml')
    shipped = load_scenario(shipped_path).with_values('plant_simulator', engine='mujoco')
    merged = load_scenarios([shipped_path, str(path)]).with_values('plant_simulator',
                                                                   engine='mujoco')
    assert merged.plant() == shipped.plant()
    before = metrics_of(simulate(shipped, DURATION_S, controller='robust_adaptive',
                                 plant_factory=make_plant))
    after = metrics_of(simulate(merged, DURATION_S, controller='robust_adaptive',
                                plant_factory=make_plant))
    for key in ('pos_err_rms_steady', 'vel_err_rms_steady'):
        assert after[key] < before[key], (key, before[key], after[key])
