# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The command envelope on a physics engine's robot (MuJoCo): what skids, and the fix.

On eq. 12 (wheels that cannot slip) the paper's loop looks fine; on a MuJoCo robot its
``V_max = 10 m/s``, ``W_max = 5 rad/s`` and unlimited command rate let the start-up transient
ask more than tyres and motors give. Each test runs the paper's loop
(``Scenario.without_envelope()``) and the shipped one (with the envelope) side by side.
"""

import os

from conftest import CONFIG
from mobile_robot_control.analysis.physics import lost, row, run
from mobile_robot_control.core.scenario import load_scenario
import numpy as np
import pytest

pytestmark = pytest.mark.slow


def _scenario(name='uncertain', **plant):
    sc = load_scenario(os.path.join(CONFIG, f'{name}.yaml'))
    return sc.with_values('plant_simulator', **plant) if plant else sc


def _both_limits(sc, limit):
    return sc.with_values('plant_simulator', wheel_torque_limit=limit).with_values(
        'dynamic_controller', wheel_torque_limit=limit)


def test_without_a_torque_limit_the_papers_loop_loses_the_robot_and_the_envelope_does_not():
    """The uncertain robot, motors unlimited: the paper's loop blows up, the envelope tracks."""
    sc = _both_limits(_scenario(), 0.0)
    paper = run(sc.without_envelope(), 'mujoco', 'robust_adaptive', 10.0)
    assert paper is None or lost(paper), 'the paper\'s loop keeps the robot on MuJoCo'
    shipped = run(sc, 'mujoco', 'robust_adaptive', 10.0)
    assert shipped is not None and not lost(shipped)
    assert np.max(np.abs(shipped.slip)) <= 0.05
    # and eq. 12 hides the finding: there the paper's loop keeps the robot
    flat = run(sc.without_envelope(), 'eq12', 'robust_adaptive', 10.0)
    assert flat is not None and not lost(flat)


def test_the_start_up_transient_no_longer_saturates_the_motors_nor_winds_up_rho_hat():
    """
    The uncertain robot (20 N m motors) on MuJoCo: no seconds of saturation with the envelope.

    The paper's loop asks 6 m/s of a robot 0.7 m off its path and saturates its motors for
    seconds, rho_hat in the thousands; the envelope ramps the command at what traction and
    half the motors give.
    """
    sc = _scenario()
    paper = run(sc.without_envelope(), 'mujoco', 'robust_adaptive', 10.0)
    shipped = run(sc, 'mujoco', 'robust_adaptive', 10.0)
    dt = shipped.t[1] - shipped.t[0]
    saturated = [np.count_nonzero(r.torque_demand > 1.0) * dt for r in (paper, shipped)]
    assert saturated[0] > 1.0 and saturated[1] < 0.25 * saturated[0], saturated
    assert np.max(paper.rho_hat) > 1000.0
    assert np.max(shipped.rho_hat) < 0.05 * np.max(paper.rho_hat)
    assert np.max(np.abs(paper.v_cmd[:, 0])) > 5.0 and np.max(np.abs(shipped.v_cmd[:, 0])) <= 1.0
    for r in (paper, shipped):
        assert not lost(r)


def test_the_papers_spiral_skids_on_mujoco_and_the_envelope_does_not():
    """The literal spiral turns ever faster: unlimited, the base skids sideways."""
    sc = _scenario('spiral')
    paper = row(run(sc.without_envelope(), 'mujoco', 'robust_adaptive', 60.0))
    shipped = row(run(sc, 'mujoco', 'robust_adaptive', 60.0))
    assert paper is None or paper['slip_peak'] > 0.3
    assert shipped['slip_peak'] <= 0.05


UNSEEN = {   # robots this project has not seen, built from their numbers as a user would
    'a 20 kg indoor cart': dict(mass=20.0, inertia=1.2, com_offset=0.05, wheel_radius=0.08,
                                wheel_separation=0.4, wheel_mass=0.4, com_height=0.12),
    'a 120 kg yard robot': dict(mass=120.0, inertia=18.0, com_offset=0.2, wheel_radius=0.25,
                                wheel_separation=0.8, wheel_mass=2.5, com_height=0.35),
}


@pytest.mark.parametrize('robot', sorted(UNSEEN))
def test_robots_it_has_not_seen_keep_their_tyres_on_the_road(robot):
    """
    The uncertain scenario's loop around an unseen robot, nominal model 25 % light.

    The envelope derives its rate limits from the nominal model and the motors: the robot is
    kept, does not skid, and robust adaptive beats computed torque 5x in velocity error.
    """
    plant = UNSEEN[robot]
    nominal = {'nominal.mass': 0.75 * plant['mass'], 'nominal.inertia': 0.75 * plant['inertia'],
               'nominal.com_offset': plant['com_offset'],
               'nominal.wheel_radius': plant['wheel_radius'],
               'nominal.wheel_separation': plant['wheel_separation']}
    limit = 0.25 * plant['mass'] * 9.81 * plant['wheel_radius']  # motors of mu g / 4 each
    sc = _both_limits(_scenario(**plant), limit).with_values('dynamic_controller', **nominal)
    rows = {c: row(run(sc, 'mujoco', c, 40.0)) for c in ('robust_adaptive', 'computed_torque')}
    ra, ct = rows['robust_adaptive'], rows['computed_torque']
    assert ra is not None and not ra['lost']
    assert ra['slip_peak'] <= 0.05
    assert ra['vel_err_rms_steady'] <= 0.2 * ct['vel_err_rms_steady'], rows
