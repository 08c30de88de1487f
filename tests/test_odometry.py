"""Odometry: the path dead-reckoned from the reported velocities, REP-103, without a display."""
from __future__ import annotations

import math

import numpy as np
import pytest
from wire import uplink

from assistant.traffic import Gap, Received
from assistant.protocol import StreamParser
from assistant.session.odometry import Odometry


def drive(odo: Odometry, seconds: float, vx=0.0, vy=0.0, vz=0.0, rate=100.0, t0=0.0) -> float:
    """Frames at ``rate`` from t0 to t0 + seconds (both ends); returns the end time."""
    n = int(round(seconds * rate))
    t = t0 + np.arange(n + 1) / rate
    odo.integrate(t, np.full(n + 1, vx), np.full(n + 1, vy), np.full(n + 1, vz))
    return float(t[-1])


def test_straight_ahead_at_half_a_metre_per_second_for_two_seconds_is_one_metre():
    odo = Odometry()
    drive(odo, 2.0, vx=0.5)
    assert odo.pose.x == pytest.approx(1.0, abs=1e-9) and odo.pose.y == pytest.approx(0.0)
    assert odo.distance == pytest.approx(1.0)
    x, y = odo.path()
    assert x[0] == 0 and x[-1] == pytest.approx(1.0)
    assert 150 <= x.size <= 202  # a point every 5 mm, not every frame


def test_a_full_circle_comes_back_to_the_start():
    odo = Odometry()
    drive(odo, 2 * math.pi / 0.5, vx=0.5, vz=0.5)
    p = odo.pose
    assert math.hypot(p.x, p.y) < 0.01 and abs(p.theta) < 0.01
    assert odo.distance == pytest.approx(2 * math.pi, rel=1e-3)  # radius 1 m
    x, y = odo.path()
    assert y.max() == pytest.approx(2.0, abs=0.01)  # +vz turns left: the circle is at y > 0


def test_positive_yaw_rate_turns_left_counter_clockwise():
    odo = Odometry()
    drive(odo, 1.0, vx=0.5, vz=0.5)
    assert odo.pose.y > 0.1 and odo.pose.theta == pytest.approx(0.5)
    right = Odometry()
    drive(right, 1.0, vx=0.5, vz=-0.5)
    assert right.pose.y == pytest.approx(-odo.pose.y)


def test_sideways_velocity_on_a_mecanum_chassis_moves_left_and_turns_with_the_body():
    odo = Odometry()
    drive(odo, 2.0, vy=0.25)
    assert odo.pose.x == pytest.approx(0.0, abs=1e-9) and odo.pose.y == pytest.approx(0.5)
    odo.reset()
    odo.integrate(np.array([0.0, 0.1]), np.zeros(2), np.zeros(2), np.array([0.0, math.pi / 2 / 0.1]))
    assert odo.pose.heading_deg == pytest.approx(90.0)
    drive(odo, 1.0, vy=0.5, t0=0.1)  # facing +y, "left" is -x
    assert odo.pose.x == pytest.approx(-0.5, abs=1e-6) and odo.pose.y == pytest.approx(0.0, abs=1e-6)


def test_a_gap_or_a_long_silence_does_not_stretch_the_last_velocity():
    odo = Odometry()
    end = drive(odo, 1.0, vx=1.0)
    odo.integrate(np.array([end + 5.0]), np.array([1.0]), np.zeros(1), np.zeros(1))
    assert odo.pose.x == pytest.approx(1.0 + odo.max_dt)  # capped, not 5 m
    gap = Odometry()
    p = StreamParser()
    frame = uplink(vx=1000)
    gap.ingest([Received(0, 1.0, 0, frame, p.feed(frame))])
    gap.ingest([Gap(1.0, 6.0, p.offset), Received(0, 6.0, p.offset, frame, p.feed(frame))])
    assert gap.pose.x == 0.0 and gap.distance == 0.0


def test_frames_from_the_link_are_integrated_at_their_spread_times():
    odo = Odometry()
    p = StreamParser()
    items = []
    for i in range(21):  # 20 Hz, two frames per read, 1 m/s forward
        data = uplink(vx=1000) * 2
        items.append(Received(0, 10.0 + i * 0.1, p.offset, data, p.feed(data)))
    assert odo.ingest(items) == 42
    # from the first frame (24 bytes before the first read's time) to the last
    assert odo.pose.x == pytest.approx(2.0 + 24 * 10 / 115200, abs=1e-9)


def test_the_path_is_a_bounded_ring_and_reset_starts_again_at_the_origin():
    odo = Odometry(path_capacity=100)
    arrays = (odo._px, odo._py)
    drive(odo, 10.0, vx=1.0)  # 10 m: 2000 steps of 5 mm
    x, y = odo.path()
    assert x.size == 100 and odo._px is arrays[0] and odo._py is arrays[1]
    assert x[-1] == pytest.approx(10.0) and np.all(np.diff(x) > 0)
    v = odo.version
    odo.reset()
    assert odo.pose == (odo.pose.__class__(0.0, 0.0, 0.0)) and odo.distance == 0.0
    assert odo.path()[0].tolist() == [0.0] and odo.version != v


def test_turning_on_the_spot_adds_path_points_but_no_distance():
    odo = Odometry()
    drive(odo, math.pi / 1.0, vz=1.0)
    assert odo.distance == 0.0 and odo.pose.heading_deg == pytest.approx(180.0, abs=0.1)
    assert odo.path()[0].size >= 170  # a point per degree: the marker turns on screen


def test_the_view_draws_the_path_and_pose_and_its_reset_button_starts_again(qtbot):
    from assistant.ui.odometry_view import OdometryView

    odo = Odometry()
    view = OdometryView(odo)
    qtbot.addWidget(view)
    view.show()
    view.timer.stop()
    drive(odo, 2.0, vx=0.5, vz=0.5)
    assert view.refresh() and not view.refresh()  # redraws only when the pose moved
    x, y = view.path_curve.getData()
    assert x[-1] == pytest.approx(odo.pose.x) and y[-1] == pytest.approx(odo.pose.y) and y[-1] > 0
    apex = view.robot.polygon()[0]  # the triangle points along θ
    heading = math.atan2(apex.y() - odo.pose.y, apex.x() - odo.pose.x)
    assert heading == pytest.approx(odo.pose.theta, abs=1e-6)
    assert f"{odo.pose.x:+.3f}" in view.readout.text() and "57.3°" in view.readout.text()
    view.hide()
    drive(odo, 1.0, vx=0.5, t0=2.01)
    assert not view.refresh()  # hidden: no redraw
    view.show()
    view.reset_button.click()
    assert odo.pose.x == 0.0 and view.path_curve.getData()[0].tolist() == [0.0]
    assert "+0.000" in view.readout.text()
