# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The fast plant's traction limit against MuJoCo: who skids, and where.

Open loop, the grip the model computes (friction circles on the static loads, moved by the
braking, accelerating and turning forces) is MuJoCo's: a straight stop from 2 m/s locks the
wheels of both between the same torques, and a turn beyond ``mu g`` skids on both. Closed
loop, every shipped scenario, with its envelope and with the paper's loop (which drives
harder): both agree on "skids" (peak lateral slip above 0.05 m/s) or "does not" over the
start-up, where the paper's loop asks most of the tyres. The one known disagreement is
marked (xfail, strict): MuJoCo's robot lifts its wheels off the floor on a full torque
reversal, which a quasi-static load model cannot (docs/theory.md, "Traction"). The same
table over 60 s: ``benchmarks/traction_agreement.py``.
"""

from dataclasses import replace
import glob
import os

from conftest import CONFIG
from mobile_robot_control.core.model import Disturbance, Friction, GRAVITY, PlantConfig
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.physics import make_plant
import numpy as np
import pytest

pytest.importorskip('mujoco')

SKID = 0.05          # m/s: peak lateral slip of the axle midpoint that counts as a skid
START_UP_S = 2.0     # the closed loops' start-up, where the paper's loop asks most
DT = 0.01
# MuJoCo's generated robot of indoor.yaml needs wheels lighter than the default 1 kg, and a
# centre of mass below the default 0.2 m: at 0.2 m the 1.3 kg robot, d = 2 cm, wheelies
# beyond g d / h = 1 m/s^2 and tips over on MuJoCo (the eq. 12 plants cannot tip)
ROBOT_FIXES = {'indoor': {'wheel_mass': 0.026, 'com_height': 0.06}}
KNOWN = {
    ('paper', 'paper loop'): 'a full torque reversal (+-20 N m within a period) makes '
    "MuJoCo's robot pitch onto its caster and lift both wheels off the floor: they land "
    'locked and slide (0.10 m/s); the fast plant\'s loads are quasi-static',
}


def _engines(config):
    """Return the same robot on MuJoCo and on eq. 12 with the traction limit."""
    return (replace(config, engine='mujoco'),
            replace(config, engine='eq12', traction_limit=True))


def _lateral_peak(config, twist, command, seconds):
    plant = make_plant(config, twist=twist)
    peak = 0.0
    for _ in range(int(round(seconds / DT))):
        plant.step(command, DT)
        peak = max(peak, abs(plant.slip()[0]))
    return peak, plant


@pytest.mark.parametrize('mu', [1.0, 0.3])
def test_a_turn_beyond_mu_g_skids_on_both_and_one_inside_on_neither(mu):
    """At 2 m/s, |v w| = 1.2 mu g: both skid (> 0.1 m/s); 0.3 mu g on mu 0.3: neither."""
    for config in _engines(PlantConfig(floor_friction=mu)):
        beyond, _ = _lateral_peak(config, (2.0, 1.2 * mu * GRAVITY / 2.0), (0.0, 0.0), 0.5)
        assert beyond > 0.1, config.engine
        if mu < 1.0:   # (MuJoCo's soft contacts creep 0.01-0.015 s times the side force)
            inside, _ = _lateral_peak(config, (2.0, 0.3 * mu * GRAVITY / 2.0), (0.0, 0.0),
                                      0.5)
            assert inside < SKID, config.engine


def test_a_straight_stop_locks_the_wheels_of_both_between_the_same_torques():
    """
    paper.yaml's robot braking from 2 m/s: 18 N m a wheel holds on both, 21 N m slides.

    The load the deceleration moves onto the front caster (com_height 0.2 m) leaves each
    wheel a grip of 19.5 N m (mu N_w r at 118 N); MuJoCo locks between 19.5 and 20 N m.
    """
    paper = load_scenario(os.path.join(CONFIG, 'paper.yaml')).plant()
    paper = replace(paper, friction=Friction(), disturbance=Disturbance(),
                    wheel_torque_limit=0.0)
    force = 2.0 / paper.robot.wheel_radius
    for config in _engines(paper):
        worst = {}
        for torque in (18.0, 21.0):
            plant = make_plant(config, twist=(2.0, 0.0))
            worst[torque] = 0.0
            for _ in range(30):
                plant.step((-torque * force, 0.0), DT)
                worst[torque] = max(worst[torque], abs(plant.slip()[1][0]))
        # MuJoCo's slip ratio is kinematic ((omega r - u) / u: a locked wheel, -1 and
        # beyond as it turns backwards), the model's the share of force not given
        assert worst[18.0] < 0.02, (config.engine, worst)
        assert worst[21.0] > (0.5 if config.engine == 'mujoco' else 0.02), \
            (config.engine, worst)


def _scenarios():
    cases = []
    for path in sorted(glob.glob(os.path.join(CONFIG, '*.yaml'))):
        name = os.path.basename(path)[:-5]
        for loop in ('shipped envelope', 'paper loop'):
            reason = KNOWN.get((name, loop))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            cases.append(pytest.param(name, loop, marks=marks, id=f'{name}-{loop}'))
    return cases


@pytest.mark.slow
@pytest.mark.parametrize('name, loop', _scenarios())
def test_mujoco_and_the_traction_plant_agree_on_which_shipped_manoeuvres_skid(name, loop):
    """Peak lateral slip over the start-up on both engines: both above 0.05 m/s, or neither."""
    scenario = load_scenario(os.path.join(CONFIG, name + '.yaml'))
    if name in ROBOT_FIXES:
        scenario = scenario.with_values('plant_simulator', **ROBOT_FIXES[name])
    if loop == 'paper loop':
        scenario = scenario.without_envelope()
    peaks = {}
    for engine, extra in (('mujoco', {}), ('eq12', {'traction_limit': True})):
        run = simulate(scenario.with_values('plant_simulator', engine=engine, **extra),
                       START_UP_S, plant_factory=make_plant)
        peaks[engine] = float(np.max(np.abs(run.slip)))
    assert (peaks['mujoco'] > SKID) == (peaks['eq12'] > SKID), peaks
