# Copyright 2026 mobile_robot_control contributors
# SPDX-License-Identifier: Apache-2.0
"""Shapes of the reference cart (DESIGN section 4) and the integration of its pose."""

import math

from mobile_robot_control.core.errors import ParameterError
from mobile_robot_control.core.reference import load_waypoints, ReferenceCart, \
    ReferenceConfig
import numpy as np
import pytest

RATE_HZ = 100.0


def _track(cfg, duration_s, rate_hz=RATE_HZ, cart=None):
    """Advance a cart at ``rate_hz`` like the node does; return times and poses (K, 3)."""
    cart = cart or ReferenceCart(cfg)
    n = int(round(duration_s * rate_hz))
    t = np.arange(n + 1) / rate_hz
    poses = np.array([cart.advance(tk)[0] for tk in t])
    return t, poses


def _angle_diff(a, b):
    return math.atan2(math.sin(a - b), math.cos(a - b))


def test_circle_has_radius_v_over_w_and_closes():
    cfg = ReferenceConfig(shape='circle', v_r=0.5, w_r=0.125, initial_pose_r=(1.0, 2.0, 0.3))
    period = 2.0 * math.pi / 0.125
    _, poses = _track(cfg, period)
    radius = 0.5 / 0.125
    assert radius == 4.0
    # The centre is at radius on the left of the start heading.
    centre = np.array([1.0 - radius * math.sin(0.3), 2.0 + radius * math.cos(0.3)])
    dist = np.hypot(poses[:, 0] - centre[0], poses[:, 1] - centre[1])
    assert np.max(np.abs(dist - radius)) < 1e-9
    end = ReferenceCart(cfg).advance(period)[0]
    assert end[:2] == pytest.approx((1.0, 2.0), abs=1e-9)
    assert _angle_diff(end[2], 0.3) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize('period_s', [20.0, 60.0])
def test_figure_eight_returns_to_the_start_after_one_period(period_s):
    cfg = ReferenceConfig(shape='figure_eight', v_r=0.5, period_s=period_s,
                          initial_pose_r=(-1.0, 0.5, 0.2))
    _, poses = _track(cfg, period_s)
    assert poses[-1] == pytest.approx((-1.0, 0.5, 0.2), abs=1e-6)
    # Not a trivial path: it goes far from the start in between. Half-way (th back at th0)
    # the along-heading displacement is v (P / 2) J0(A) = 0: all of it is sideways.
    far = np.max(np.hypot(poses[:, 0] + 1.0, poses[:, 1] - 0.5))
    assert far > 0.1 * 0.5 * period_s
    half = ReferenceCart(cfg).advance(0.5 * period_s)[0]
    dx, dy = half[0] + 1.0, half[1] - 0.5
    assert dx * math.cos(0.2) + dy * math.sin(0.2) == pytest.approx(0.0, abs=1e-6)
    assert abs(-dx * math.sin(0.2) + dy * math.cos(0.2)) > 0.05 * 0.5 * period_s
    assert _angle_diff(half[2], 0.2) == pytest.approx(0.0, abs=1e-9)


def test_spiral_yaw_rate_grows_linearly():
    cfg = ReferenceConfig(shape='spiral', v_r=0.5, w_r=0.125)
    cart = ReferenceCart(cfg)
    for t in (1.0, 3.0, 7.5, 12.0):
        pose, (v, w), (dv, dw) = cart.advance(t)
        assert (v, w, dv, dw) == pytest.approx((0.5, 0.125 * t, 0.0, 0.125))
        # th' = w_r t integrates to th = w_r t^2 / 2.
        assert _angle_diff(pose[2], 0.5 * 0.125 * t * t) == pytest.approx(0.0, abs=1e-12)


def test_line_is_straight():
    cfg = ReferenceConfig(shape='line', v_r=0.7, w_r=0.3, initial_pose_r=(1.0, -2.0, 2.5))
    t, poses = _track(cfg, 20.0)
    expected_x = 1.0 + 0.7 * t * math.cos(2.5)
    expected_y = -2.0 + 0.7 * t * math.sin(2.5)
    assert np.max(np.abs(poses[:, 0] - expected_x)) < 1e-9
    assert np.max(np.abs(poses[:, 1] - expected_y)) < 1e-9
    assert np.all(poses[:, 2] == pytest.approx(2.5))


def test_waypoints_visits_each_point_in_order():
    square = (0.0, 0.0, 2.0, 0.0, 2.0, 2.0, 0.0, 2.0, 0.0, 0.0)
    cfg = ReferenceConfig(shape='waypoints', waypoints=square, v_r=0.5, turn_rate=0.5)
    cart = ReferenceCart(cfg)
    assert cart.pose == (0.0, 0.0, 0.0)  # starts at the first point, facing the second
    t, poses = _track(cfg, 30.0, cart=cart)
    last = 0
    for i in range(0, len(square), 2):
        d = np.hypot(poses[:, 0] - square[i], poses[:, 1] - square[i + 1])
        k = last + int(np.argmin(d[last:]))
        assert d[k] < 1e-9, (i, d[k])
        last = k
    # The path is 8 m long with three quarter turns: done by 16 + 3 pi s, then it stops.
    assert cart.state()[1] == (0.0, 0.0)
    assert poses[-1][:2] == pytest.approx((0.0, 0.0), abs=1e-9)
    assert _angle_diff(poses[-1][2], -math.pi / 2) == pytest.approx(0.0, abs=1e-9)


def test_waypoints_from_file(tmp_path):
    path = tmp_path / 'path.txt'
    path.write_text('# x y\n0 0\n1.5, 0  # a comment\n\n1.5 1\n', encoding='utf-8')
    assert load_waypoints(str(path)) == (0.0, 0.0, 1.5, 0.0, 1.5, 1.0)
    (tmp_path / 'bad.txt').write_text('0 0\n1 2 3\n', encoding='utf-8')
    with pytest.raises(ParameterError) as err:
        load_waypoints(str(tmp_path / 'bad.txt'))
    assert err.value.name == 'waypoints_file' and 'bad.txt:2' in str(err.value)


def test_teleop_integrates_the_commanded_twist():
    cart = ReferenceCart(ReferenceConfig(shape='teleop'))
    assert cart.advance(1.0)[0] == (0.0, 0.0, 0.0)  # no command: it stands still
    cart.set_command(0.4, 0.0)
    pose, twist, _ = cart.advance(3.0)
    assert pose == pytest.approx((0.8, 0.0, 0.0), abs=1e-12) and twist == (0.4, 0.0)
    cart.set_command(0.4, 0.2)
    pose, _, _ = cart.advance(5.0)
    # An arc of radius 2 m from (0.8, 0) heading 0, for 2 s at 0.2 rad/s.
    assert pose == pytest.approx((0.8 + 2.0 * math.sin(0.4), 2.0 * (1 - math.cos(0.4)), 0.4),
                                 abs=1e-9)
    cart.set_command(0.0, -0.5)
    pose, _, _ = cart.advance(6.0)
    assert pose[2] == pytest.approx(-0.1, abs=1e-12)


@pytest.mark.parametrize('shape', ['circle', 'spiral', 'figure_eight', 'waypoints'])
def test_many_small_steps_equal_one_big_step(shape):
    """advance() subdivides: the pose does not depend on how often it is asked for."""
    cfg = ReferenceConfig(shape=shape, period_s=20.0, waypoints=(0, 0, 2, 0, 2, 1, -1, 3))
    _, poses = _track(cfg, 20.0)
    big = ReferenceCart(cfg).advance(20.0)[0]
    assert np.allclose(poses[-1][:2], big[:2], rtol=0.0, atol=1e-9)
    assert _angle_diff(poses[-1][2], big[2]) == pytest.approx(0.0, abs=1e-9)


def test_rate_independence_of_the_pose():
    # Other rates subdivide differently: equal to RK4 accuracy, not only to rounding.
    cfg = ReferenceConfig(shape='figure_eight', period_s=20.0)
    fine = ReferenceCart(cfg)
    for k in range(1, 2701):
        fine.advance(k / 270.0)
    coarse = ReferenceCart(cfg).advance(10.0)[0]
    assert fine.pose == pytest.approx(coarse, abs=1e-7)


def test_time_does_not_go_back():
    cart = ReferenceCart(ReferenceConfig())
    pose = cart.advance(2.0)[0]
    assert cart.advance(1.0)[0] == pose and cart.t == 2.0


@pytest.mark.parametrize('kwargs, name', [
    ({'shape': 'triangle'}, 'shape'),
    ({'v_r': float('nan')}, 'v_r'),
    ({'w_r': float('inf')}, 'w_r'),
    ({'initial_pose_r': (0.0, 0.0)}, 'initial_pose_r'),
    ({'period_s': 0.0}, 'period_s'),
    ({'turn_rate': -1.0}, 'turn_rate'),
    ({'shape': 'waypoints', 'waypoints': (0.0, 0.0, 1.0)}, 'waypoints'),
    ({'shape': 'waypoints', 'waypoints': (0.0, 0.0)}, 'waypoints'),
    ({'shape': 'waypoints', 'waypoints': (0.0, 0.0, 1.0, 1.0), 'v_r': 0.0}, 'v_r'),
])
def test_invalid_reference_settings_name_themselves(kwargs, name):
    with pytest.raises(ParameterError) as err:
        ReferenceConfig(**kwargs)
    assert err.value.name == name and f"'{name}'" in str(err.value)
