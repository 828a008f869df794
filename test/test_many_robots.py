# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""
Five robots, each with its four nodes in its own namespace, in one domain and one process.

Each robot tracks its own reference (a different start, speed and disturbance seed); there
is no cross-talk: each finishes with the metrics it has when run alone (the offline run of
its own parameters, which a lockstep run alone equals, test_nodes_equivalence.py). All five
are recorded to one MCAP with namespaced topics, and the report handles the namespaces.
"""

import json
import os
import time

import pytest
import rclpy
from rclpy.context import Context
import yaml

from conftest import CONFIG
from mobile_robot_control.analysis.report import write_report
from mobile_robot_control.core.metrics import metrics_of
from mobile_robot_control.core.scenario import load_scenario
from mobile_robot_control.core.simulate import simulate
from mobile_robot_control.nodes.bringup import Loop
from mobile_robot_control.nodes.executor import make_executor
from mobile_robot_control.nodes.recorder import RecorderNode

pytestmark = [pytest.mark.ros, pytest.mark.slow]

ROBOTS = 5
DURATION = 3.0


def _overrides(i):
    return {
        'reference_cart': {'initial_pose_r': [10.0 * i, 0.0, 0.0], 'v_r': 0.3 + 0.1 * i},
        'plant_simulator': {'initial_pose': [10.0 * i - 0.5, -0.5, 0.2 * i],
                            'disturbance.seed': 100 + i},
    }


@pytest.fixture(scope='module')
def namespaced_file(tmp_path_factory):
    """Return the uncertain scenario with its sections keyed for any namespace."""
    doc = yaml.safe_load(open(os.path.join(CONFIG, 'uncertain.yaml'), encoding='utf-8'))
    doc = {(k if k.startswith('/') else f'/**/{k}'): v for k, v in doc.items()}
    path = tmp_path_factory.mktemp('robots') / 'robots.yaml'
    path.write_text(yaml.safe_dump(doc))
    return str(path)


@pytest.fixture(scope='module')
def five_robot_run(namespaced_file, tmp_path_factory):
    bag = tmp_path_factory.mktemp('robots_bag') / 'five.mcap'
    ctx = Context()
    rclpy.init(args=['--ros-args', '--params-file', namespaced_file], context=ctx)
    # the EventsExecutor: SingleThreadedExecutor's wait set of 21 nodes made this 4x slower
    ex = make_executor('events', context=ctx)
    loops = []
    recorder = None
    try:
        for i in range(ROBOTS):
            loop = Loop(ex, duration_s=DURATION, context=ctx, namespace=f'/robot_{i}',
                        overrides=_overrides(i))
            loop.plant.hold = True
            loops.append(loop)
        recorder = RecorderNode(output=str(bag), context=ctx)
        ex.add_node(recorder)
        for loop in loops:
            assert loop.wait_for_listeners(ex, timeout_s=30.0)
        for loop in loops:
            loop.plant.hold = False
        deadline = time.monotonic() + 300.0
        while not all(lp.plant.done.done() for lp in loops) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.1)
        assert all(lp.plant.done.done() for lp in loops)
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        recorder.close()
        clocks = [lp.plant.t_ns for lp in loops]
    finally:
        if recorder is not None:
            recorder.destroy_node()
        for loop in loops:
            loop.destroy()
        ex.shutdown()
        rclpy.try_shutdown(context=ctx)
    return bag, clocks


def _alone(namespaced_file, i):
    sc = load_scenario(namespaced_file, namespace=f'/robot_{i}')
    for node, values in _overrides(i).items():
        sc = sc.with_values(node, **values)
    return metrics_of(simulate(sc, DURATION))


@pytest.mark.timeout(300)  # five robots in one process, and their offline runs
def test_each_robot_has_its_own_metrics_as_when_alone(five_robot_run, namespaced_file,
                                                      tmp_path):
    """No cross-talk: per-namespace metrics from the shared bag equal each robot alone."""
    bag, clocks = five_robot_run
    assert clocks == [int(DURATION * 1e9)] * ROBOTS, 'each robot ran on its own clock'
    out = tmp_path / 'report'
    # overview.png alone: Figs. 2-7 of five robots took 20 s here (test_report_demo draws them)
    metrics = write_report(str(bag), str(out), paper_figures=False)
    assert sorted(metrics) == [f'/robot_{i}' for i in range(ROBOTS)]
    finals = set()
    for i in range(ROBOTS):
        got = metrics[f'/robot_{i}']
        want = _alone(namespaced_file, i)
        for key in ('pos_err_rms_steady', 'pos_err_final', 'vel_err_rms_steady', 'iae',
                    'effort'):
            assert got[key] == pytest.approx(want[key], rel=1e-9, abs=1e-12), (i, key)
        finals.add(round(got['pos_err_final'], 9))
        sub = out / f'robot_{i}'
        assert json.loads((sub / 'metrics.json').read_text())['iae'] == got['iae']
        assert (sub / 'overview.png').stat().st_size > 5_000
        assert sorted(p.name for p in sub.glob('*.png')) == ['overview.png']
    assert len(finals) == ROBOTS, 'the robots really differ'
    assert '## Robot `/robot_4`' in (out / 'report.md').read_text()


def test_the_bag_holds_namespaced_topics(five_robot_run):
    """One MCAP, every robot's loop topics under its namespace, its own clock topic."""
    from mobile_robot_control.bag.reader import channels
    bag, _ = five_robot_run
    topics = {ch.topic for ch in channels(str(bag))}
    for i in range(ROBOTS):
        for name in ('odom', 'reference', 'cmd_vel', 'cmd_wrench', 'clock'):
            assert f'/robot_{i}/{name}' in topics
    assert '/odom' not in topics and '/clock' not in topics
