"""Telemetry: the decoded channels and the commands, in time, bounded, without a display."""
from __future__ import annotations

import math

import numpy as np
import pytest
from wire import command, uplink

from assistant.link.core import PREAMBLE
from assistant.traffic import Gap, Received, Sent
from assistant.protocol import StreamParser
from assistant.session.telemetry import BIN_S, CHANNELS, Telemetry

BYTE_S = 10 / 115200  # one byte on a 115200-baud 8N1 line


def received(parser: StreamParser, data: bytes, mono: float) -> Received:
    offset = parser.offset
    return Received(mono + 1e6, mono, offset, data, parser.feed(data))


def test_every_status_field_is_a_channel_and_comes_back_exactly_as_decoded():
    assert CHANNELS == ("flag_stop", "vx", "vy", "vz", "ax", "ay", "az", "gx", "gy", "gz",
                        "battery")
    tel = Telemetry()
    frame = uplink(flag_stop=1, vx=155, vy=-20, vz=-33, accel=(96, 12, 16552),
                   gyro=(-3, 6, 30), battery_mv=23431)
    tel.ingest([received(StreamParser(), frame, mono=5.0)])
    expected = {"flag_stop": 1, "vx": 0.155, "vy": -0.020, "vz": -0.033, "ax": 96 / 1672,
                "ay": 12 / 1672, "az": 16552 / 1672, "gx": -3 / 3753, "gy": 6 / 3753,
                "gz": 30 / 3753, "battery": 23.431}
    for name, value in expected.items():
        t, v = tel.window(name, 10)
        assert t.tolist() == [5.0] and v.tolist() == [value], name
        assert tel.last(name) == value
    assert isinstance(tel.last("flag_stop"), int)
    assert tel.latest().t == 5.0 and tel.latest().values["battery"] == 23.431


def test_frames_of_one_read_are_spread_back_by_the_bytes_after_them():
    tel = Telemetry()
    data = uplink(vx=1) + b"boot!" + uplink(vx=2) + uplink(vx=3)
    tel.ingest([received(StreamParser(), data, mono=10.0)])
    t, v = tel.window("vx", 10)
    assert v.tolist() == [0.001, 0.002, 0.003]
    np.testing.assert_allclose(t, [10.0 - 53 * BYTE_S, 10.0 - 24 * BYTE_S, 10.0], rtol=0,
                               atol=1e-12)
    slow = Telemetry(baud=9600)
    slow.ingest([received(StreamParser(), data, mono=10.0)])
    np.testing.assert_allclose(slow.window("vx", 10)[0][0], 10.0 - 53 * 10 / 9600, atol=1e-12)


def test_frames_of_a_line_that_is_not_full_are_spread_at_the_chassis_period():
    tel = Telemetry()
    p = StreamParser()
    for i in range(10):  # 100 frames/s read every 0.3 s: 30 frames a read
        tel.ingest([received(p, uplink(vx=i) * 30, mono=10.0 + 0.3 * i)])
    t = tel.series(60.0).t
    first, later = np.diff(t[:30]), np.diff(t[60:])
    assert np.allclose(first, 24 * BYTE_S)  # the first read: nothing known but the line
    assert np.allclose(later, 0.01, rtol=0.05)  # then the period, learnt from the reads
    assert t[-1] == pytest.approx(12.7) and np.all(np.diff(t) >= 0)
    flood = Telemetry()  # a full line: back to back, whatever the reads
    q = StreamParser()
    for i in range(5):
        flood.ingest([received(q, uplink() * 48, mono=1.0 + i * 48 * 24 * BYTE_S)])
    assert np.allclose(np.diff(flood.series(60.0).t), 24 * BYTE_S)


def test_a_late_read_timestamp_never_puts_a_frame_before_the_one_before_it():
    tel = Telemetry()
    p = StreamParser()
    tel.ingest([received(p, uplink(vx=1), mono=10.0),
                received(p, uplink(vx=2) + bytes(200), mono=10.001)])  # 200 bytes after it
    t, _ = tel.window("vx", 10)
    assert t.tolist() == [10.0, 10.0]


def test_commands_are_the_valid_velocity_frames_sent_and_raw_text_is_not_one():
    tel = Telemetry()
    tel.ingest([Sent(0, 1.0, command(vx=100), "command"),
                Sent(0, 1.5, b"AT\r\n", "raw"),
                Sent(0, 1.6, command(vx=900, bcc_delta=1), "raw"),  # bad BCC: the robot drops it
                Sent(0, 1.7, command(mode=4, vx=255), "raw"),  # RGB light, not a velocity
                Sent(0, 2.0, PREAMBLE + command(vx=-50, vz=500), "command"),
                Sent(0, 2.05, PREAMBLE + command(vx=-50, vz=500), "command"),
                Sent(0, 3.0, command(), "zero")])
    assert tel.commands == 4
    x, y = tel.command_steps(10, now=4.0)
    assert x.tolist() == [1.0, 2.0, 2.0, 3.0, 3.0, 4.0]
    assert y["vx"].tolist() == [0.1, 0.1, -0.05, -0.05, 0.0, 0.0]
    assert y["vz"].tolist() == [0.0, 0.0, 0.5, 0.5, 0.0, 0.0]
    assert tel.last_command() == {"vx": 0.0, "vy": 0.0, "vz": 0.0}
    # a window that starts after a command begins with the command then in force
    x, y = tel.command_window("vx", 1.5, now=3.5)
    assert x.tolist() == [2.0, 3.0, 3.0, 3.5] and y.tolist() == [-0.05, -0.05, 0.0, 0.0]


def test_far_more_frames_than_capacity_keep_the_newest_in_buffers_that_never_grow():
    tel = Telemetry(recent_frames=500, long_bins=300, command_capacity=10)
    size = tel.nbytes
    arrays = [tel._recent.t, tel._recent.v, tel._long.t, tel._long.v]
    shapes = [a.shape for a in arrays]
    p = StreamParser()
    for i in range(100):  # 10 000 frames, 100 per read, 200 frames/s
        data = b"".join(uplink(vx=(i * 100 + k) % 30000) for k in range(100))
        tel.ingest([received(p, data, mono=i * 0.5)])
        tel.ingest([Sent(0, i * 0.5, command(vx=i), "command")])
    assert tel.nbytes == size and [a.shape for a in arrays] == shapes
    assert all(a is b for a, b in zip(arrays, [tel._recent.t, tel._recent.v, tel._long.t,
                                               tel._long.v]))
    s = tel.series(1e9)
    assert s.binned and len(s) <= 300 + 1  # the long store, and its open bin
    t, v = tel.window("vx", 1.9)  # the recent store covers 1.9 s: every frame, 5 ms apart
    assert v.size == 381 and v[-1] == 9999 / 1000 and np.all(np.diff(t) >= 0)
    x, _ = tel.command_steps(1e9)
    assert x.size <= 2 * 10 + 1


def test_ten_minutes_at_the_line_rate_fit_in_the_default_buffers():
    tel = Telemetry()
    assert tel.nbytes < 8 * 2**20
    p = StreamParser()
    second = b"".join(uplink(vx=k) for k in range(480))  # 480 frames/s, one read a second
    for i in range(600):
        tel.ingest([received(p, second, mono=100.0 + i)])
    assert tel.frames == 288_000
    s = tel.series(600)
    assert s.binned and s.t[-1] - s.t[0] > 598 and len(s) <= 60_100
    ten = tel.series(10)
    assert not ten.binned and len(ten) == 4800 + 1  # every frame (10 s end-inclusive)


def test_a_gap_and_a_long_silence_break_the_curves_but_host_batching_does_not():
    tel = Telemetry()
    p = StreamParser()
    for i in range(50):  # 20 Hz, read two frames at a time
        tel.ingest([received(p, uplink(vx=i) * 2, mono=10.0 + i * 0.1)])
    assert not np.isnan(tel.window("vx", 60)[1]).any()
    tel.ingest([Gap(0.0, 1.0, p.offset), received(p, uplink(vx=7), mono=16.0)])
    tel.ingest([received(p, uplink(vx=8), mono=16.05)])
    t, v = tel.window("vx", 60)
    nan = np.flatnonzero(np.isnan(v))
    assert nan.size == 1 and v[nan[0] + 1] == 0.007 and v[nan[0] - 1] == 0.049
    tel.ingest([received(p, uplink(vx=9), mono=21.0)])  # 5 s of nothing, no Gap reported
    t, v = tel.window("vx", 60)
    assert np.isnan(v[-2]) and v[-1] == 0.009 and np.isnan(v).sum() == 2
    assert np.isnan(tel.series(60, channels=["battery"]).values["battery"]).sum() == 2


def test_a_slow_stream_is_drawn_as_a_line_not_broken_at_every_frame():
    tel = Telemetry()
    p = StreamParser()
    for i in range(10):  # 1 frame/s, the firmware's slowest rate
        tel.ingest([received(p, uplink(vx=i), mono=float(i))])
    assert not np.isnan(tel.window("vx", 60)[1]).any()


def test_above_100_frames_per_second_the_long_store_keeps_the_mean_of_each_10_ms_bin():
    tel = Telemetry(recent_frames=500)  # small, so a long view comes from the bins
    p = StreamParser()
    rng = np.random.default_rng(3)
    for i in range(20):  # 480 frames/s in reads of 48 frames
        data = b"".join(uplink(vx=int(x)) for x in rng.integers(-500, 500, 48))
        tel.ingest([received(p, data, mono=50.0 + i * 0.1)])
    frames_t, frames_v = tel.window("vx", 0.5)  # per frame (the recent store)
    long = tel.series(10, channels=["vx"])
    assert long.binned
    assert np.all(np.diff(long.t) > 0)
    k = np.floor(frames_t / BIN_S)
    checked = 0
    for bt, bv in zip(long.t, long.values["vx"]):
        members = frames_v[k == math.floor(bt / BIN_S)]
        if members.size > 1 and frames_t[0] < bt < frames_t[-1] - BIN_S:
            assert bv == pytest.approx(members.mean(), abs=1e-6)  # float32 bins
            checked += 1
    assert checked > 30


def test_reset_forgets_everything_and_changes_the_version():
    tel = Telemetry()
    tel.ingest([received(StreamParser(), uplink(vx=5), 1.0), Sent(0, 1.0, command(vx=1), "command")])
    v = tel.version
    tel.reset()
    assert tel.version != v and tel.latest() is None and tel.last("vx") is None
    assert tel.window("vx", 60)[0].size == 0 and tel.command_steps(60)[0].size == 0
    assert math.isnan(tel.end)


def test_the_version_changes_only_when_something_arrives():
    tel = Telemetry()
    v0 = tel.version
    tel.ingest([Sent(0, 1.0, b"hello", "raw")])
    assert tel.version == v0
    tel.ingest([received(StreamParser(), uplink(), 1.0)])
    assert tel.version != v0


def test_telemetry_and_odometry_work_where_qt_cannot_be_imported():

    from test_qt_free import run_with_qt_blocked
    result = run_with_qt_blocked("""
from assistant.session.telemetry import Telemetry
from assistant.session.odometry import Odometry
Telemetry(recent_frames=10, long_bins=10); Odometry()
assert not any(m.split('.')[0] in ('PySide6', 'pyqtgraph') for m in sys.modules)
print('qt-free')
""")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().endswith("qt-free")
