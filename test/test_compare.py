# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
The comparison and Monte Carlo studies produce their tables and figures.

Short runs (20 s, a few plants): the content, not the published numbers, is checked, plus
the headline claim on the uncertain scenario: the robust adaptive controller's steady
velocity-error RMS is at most 1/5 of computed torque's.
"""

import json
import os
import re

import pytest

from mobile_robot_control.analysis import compare, montecarlo
from mobile_robot_control.core.scenario import load_scenario

pytestmark = pytest.mark.slow

PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


def _png_ok(path):
    with open(path, 'rb') as f:
        head = f.read(8)
    return head == PNG_MAGIC and 5_000 < os.path.getsize(path) < 300_000


def test_compare_writes_tables_and_figures_and_meets_the_ratio_on_uncertain(tmp_path):
    """A 20 s run on two scenarios: a table per scenario, a PNG each, the 1/5 claim."""
    out = tmp_path / 'results'
    rc = compare.main(['--out', str(out), '--duration', '20', '--scenarios', 'paper',
                       'uncertain', '--no-tuning', '--no-rates'])
    assert rc == 0
    md = (out / 'compare.md').read_text()
    for name in ('paper', 'uncertain'):
        assert f'## {name}' in md
        assert f'![{name}: errors and torques over time](compare_{name}.png)' in md
        assert _png_ok(out / f'compare_{name}.png')
    header = '| metric | unit | robust_adaptive | computed_torque | oracle | kinematic |'
    assert md.count(header) == 2
    for row in ('position error RMS (steady)', 'velocity error RMS (steady)', 'IAE', 'ISE',
                'control effort', 'peak wheel torque'):
        assert md.count(f'| {row} |') == 2, row
    summary = json.loads((out / 'compare.json').read_text())
    ra = summary['uncertain']['robust_adaptive']['vel_err_rms_steady']
    ct = summary['uncertain']['computed_torque']['vel_err_rms_steady']
    assert ra <= ct / 5.0, f'robust adaptive {ra:.4g} against computed torque {ct:.4g}'
    m = re.search(r'`uncertain`: robust adaptive / computed torque steady velocity-error '
                  r'RMS = ([0-9.]+) \(meets', md)
    assert m and abs(float(m.group(1)) - ra / ct) < 1e-3
    # the paper's controller knows the plant: the robust adaptive error sits at the numerical
    # floor, and a ratio with such a number is not printed as one
    paper = md[md.index('## paper'):md.index('## uncertain')]
    assert 'at the numerical floor' in paper and 'robust adaptive / computed' not in paper
    assert 'peak commanded wheel torque' in md


def test_compare_rates_and_reverse_driving(tmp_path, monkeypatch):
    """The control-rate table (with peak torques) and the reverse-driving table."""
    monkeypatch.setattr(compare, 'RATES', (50.0, 100.0))
    out = tmp_path / 'results'
    rc = compare.main(['--out', str(out), '--duration', '10', '--scenarios', 'uncertain',
                       'reverse', '--no-tuning', '--controllers', 'robust_adaptive',
                       'computed_torque'])
    assert rc == 0
    md = (out / 'compare.md').read_text()
    rates = md[md.index('## Control rate'):]
    m = re.search(r'^\| 50 \| [0-9.e-]+ \| [0-9.e-]+ \| [0-9.]+ \| ([0-9.]+) \| ([0-9.]+) \|$',
                  rates, re.M)
    assert m, rates
    assert 0.0 < float(m.group(1)) <= 20.0 and 0.0 < float(m.group(2)) <= 20.0   # the motors
    back = md[md.index('## Driving backwards'):]
    m = re.search(r'^\| `reverse` \| ([0-9.e-]+) \| ([0-9.e-]+) \| ([0-9.]+) \(met\) \| '
                  r'([0-9.e+-]+|inf) \|$', back, re.M)
    assert m, back
    assert float(m.group(4)) > 10 * float(m.group(1))     # the printed eq. 9 fails
    assert '`uncertain at 50 Hz`' in md


def test_every_scenario_of_config_is_compared():
    """Every scenario file, in the stated order (the paper's first), each described."""
    files = compare.scenario_files(compare.config_dir())
    assert list(files)[:len(compare.ORDER)] == list(compare.ORDER)
    for path in files.values():
        assert compare.description(path)


def test_montecarlo_writes_distribution_worst_case_and_seed(tmp_path):
    """A tiny Monte Carlo: the seed, every controller, the worst case re-run, the PNG."""
    out = tmp_path / 'mc'
    rc = montecarlo.main(['--n', '6', '--seed', '7', '--duration', '3', '--out', str(out),
                          '--controllers', 'robust_adaptive', 'computed_torque',
                          '--extra-scenarios', 'indoor', '--rates', '50', '--no-dask'])
    assert rc == 0
    md = (out / 'montecarlo.md').read_text()
    assert 'seed **7**' in md and '--seed 7' in md
    assert '| robust_adaptive | velocity error RMS (steady) [-] |' in md
    assert '## Worst cases' in md and 'scalar `simulate()` re-run' in md
    assert re.search(r'^\| `indoor`, 100 Hz \| .* \(0\.3\) \|', md, re.M)
    assert re.search(r'^\| `uncertain`, 50 Hz \| ', md, re.M)
    assert _png_ok(out / 'montecarlo.png')
    summary = json.loads((out / 'montecarlo.json').read_text())
    assert summary['seed'] == 7 and summary['n'] == 6
    worst = summary['controllers']['robust_adaptive']['worst_plant']
    assert 0 <= worst['index'] < 6
    # the same seed draws the same plants
    a = montecarlo.draw_plants(load_scenario(
        os.path.join(compare.config_dir(), 'uncertain.yaml')).values['plant_simulator'], 6, 7)
    assert a.values(worst['index'])['mass'] == worst['values']['mass']
