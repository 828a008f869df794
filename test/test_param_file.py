# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Several parameter files read as ``--params-file a --params-file b``; one written back."""

import glob
import os

from conftest import CONFIG
from mobile_robot_control.analysis.identify import _by_stamp
from mobile_robot_control.core.param_file import format_value, load_scenarios, scenario_text
from mobile_robot_control.core.scenario import load_scenario, read_param_file, ScenarioError
import pytest


def _write(path, text):
    path.write_text(text)
    return str(path)


def test_a_later_file_overrides_an_earlier_one_whatever_its_sections(tmp_path):
    first = _write(tmp_path / 'a.yaml', '/**:\n  ros__parameters:\n    control_rate_hz: 50.0\n'
                   'dynamic_controller:\n  ros__parameters:\n    sigma: 0.5\n'
                   '    nominal:\n      mass: 40.0\n')
    # a later wildcard section beats the earlier node section (rcl applies file by file)
    second = _write(tmp_path / 'b.yaml', '/**:\n  ros__parameters:\n    sigma: 0.25\n'
                    'dynamic_controller:\n  ros__parameters:\n    nominal:\n      mass: 65.0\n')
    merged = load_scenarios([first, second])
    ctrl = merged.values['dynamic_controller']
    assert ctrl['sigma'] == 0.25
    assert ctrl['nominal.mass'] == 65.0
    assert ctrl['control_rate_hz'] == 50.0
    assert merged.values['plant_simulator']['control_rate_hz'] == 50.0
    assert load_scenarios([first]).values == load_scenario(first).values


def test_every_file_is_checked(tmp_path):
    good = os.path.join(CONFIG, 'paper.yaml')
    bad = _write(tmp_path / 'bad.yaml', 'dynamic_controller:\n  ros__parameters:\n'
                 '    nominal:\n      mass: 65\n')
    with pytest.raises(ValueError, match='write 65.0'):
        load_scenarios([good, bad])
    unknown = _write(tmp_path / 'unknown.yaml', 'dynamic_controler:\n  ros__parameters:\n'
                     '    sigma: 0.1\n')
    with pytest.raises(ScenarioError, match='did you mean dynamic_controller'):
        load_scenarios([good, unknown])


@pytest.mark.parametrize('path', sorted(glob.glob(os.path.join(CONFIG, '*.yaml'))),
                         ids=os.path.basename)
def test_a_scenario_written_back_reads_the_same(tmp_path, path):
    scenario = load_scenario(path)
    out = _write(tmp_path / 'out.yaml', scenario_text(scenario, ['a header']))
    again = load_scenario(out)
    assert again.values == scenario.values
    assert set(read_param_file(out)) == set(scenario.values)


def test_values_are_written_with_their_ros_types():
    assert format_value(65.0) == '65.0'
    assert format_value(1e-6) == '1e-06'
    assert format_value(2) == '2'
    assert format_value(False) == 'false'
    assert format_value("it's") == "'it''s'"
    assert format_value([1.0, -2.5]) == '[1.0, -2.5]'


def test_header_stamps_first_receive_times_when_a_topic_has_none():
    stamped, unstamped = _by_stamp([(0, 50, 'a'), (10, 60, 'b'), (10, 70, 'b again')])
    assert stamped == {0: 'a', 10: 'b'} and not unstamped
    by_receipt, unstamped = _by_stamp([(0, 50, 'a'), (0, 60, 'b')])
    assert by_receipt == {50: 'a', 60: 'b'} and unstamped
