# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""The demo's pipeline over ROS 2 and the report from an MCAP."""

import json
import os
import subprocess

import pytest

from conftest import CONFIG, REPO
from entry_points import command
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate

pytestmark = [pytest.mark.ros, pytest.mark.slow]

FIGURES = ['fig2_reference_path.png', 'fig3_paths.png', 'fig4_x_error.png',
           'fig5_y_error.png', 'fig6_linear_velocity.png', 'fig7_angular_velocity.png',
           'overview.png']
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'


@pytest.fixture(scope='module')
def demo_run(tmp_path_factory):
    out = tmp_path_factory.mktemp('demo')
    proc = subprocess.run(command('demo') + ['--scenario', os.path.join(CONFIG, 'uncertain.yaml'),
                                             '--duration', '4', '--out', str(out)],
                          capture_output=True, text=True, timeout=300, cwd=REPO)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return out, proc


def test_demo_writes_mcap_figures_metrics_and_says_where(demo_run):
    """The demo leaves a bag, the figures as real PNGs and the metrics, and prints paths."""
    out, proc = demo_run
    assert (out / 'run.mcap').stat().st_size > 10_000
    for name in FIGURES:
        data = (out / name).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 5_000, name
    assert (out / 'report.md').read_text().count('![') == len(FIGURES)
    for word in ('MCAP:', 'figures:', 'metrics:', 'report:'):
        assert word in proc.stdout
    assert 'sim time' in proc.stderr, 'progress is shown'


def test_metrics_from_the_mcap_equal_the_offline_simulation(demo_run):
    """The report's metrics, rebuilt from the recorded messages, equal simulate()'s."""
    out, _ = demo_run
    from_bag = json.loads((out / 'metrics.json').read_text())
    offline = metrics_of(simulate(load_scenario(os.path.join(CONFIG, 'uncertain.yaml')), 4.0))
    assert from_bag.keys() == offline.keys()
    for key, value in offline.items():
        assert from_bag[key] == pytest.approx(value, rel=1e-9, abs=1e-12), key


def test_report_cli_regenerates_the_report(demo_run, tmp_path):
    """``report`` on the demo's bag writes the same metrics."""
    out, _ = demo_run
    proc = subprocess.run(command('report') + [str(out / 'run.mcap'), '--out', str(tmp_path),
                                               '--scenario',
                                               os.path.join(CONFIG, 'uncertain.yaml')],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / 'metrics.json').read_text()) == \
        json.loads((out / 'metrics.json').read_text())
    assert all((tmp_path / name).exists() for name in FIGURES)


def test_report_overview_only_writes_the_overview_and_the_same_metrics(demo_run, tmp_path):
    """``report --overview-only``: overview.png, metrics.json and report.md; no Figs. 2-7."""
    from mobile_robot_control.cli import report_main
    out, _ = demo_run
    assert report_main([str(out / 'run.mcap'), '--out', str(tmp_path), '--scenario',
                        os.path.join(CONFIG, 'uncertain.yaml'), '--overview-only']) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ['metrics.json', 'overview.png',
                                                          'report.md']
    assert json.loads((tmp_path / 'metrics.json').read_text()) == \
        json.loads((out / 'metrics.json').read_text())
    assert '![overview.png](overview.png)' in (tmp_path / 'report.md').read_text()


@pytest.mark.parametrize('content', [b'', b'not an mcap file at all', b'\x89MCAP0\r\n\x01'])
def test_report_on_a_bad_file_is_one_line_and_exit_2(tmp_path, content):
    """Empty, non-MCAP or truncated input: one line on stderr, exit code 2, no traceback."""
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(content)
    proc = subprocess.run(command('report') + [str(bad), '--out', str(tmp_path / 'out')],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert 'Traceback' not in proc.stderr


def test_report_on_a_missing_file(tmp_path):
    """A missing file: one line, exit code 2."""
    proc = subprocess.run(command('report') + [str(tmp_path / 'nope.mcap'),
                                               '--out', str(tmp_path / 'o')],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
