"""The line summary and the clock stamp the hex pane writes on every line: their fast forms
against the slow, obvious ones."""
from __future__ import annotations

import time

from hypothesis import given
from hypothesis import strategies as st

from assistant.protocol.annotate import clock_text, format_si, line_summary
from assistant.protocol.codec import raw_values
from assistant.protocol.fields import COMMAND, RECHARGE, ULTRASONIC, UPLINK
from wire import MANUAL_COMMAND, MANUAL_UPLINK, recharge, ultrasonic


def slow_summary(spec, data: bytes) -> str:
    raws = raw_values(spec, data)
    return "  ".join(f"{f.name} {format_si(f, f.si(raws[f.name]))}" for f in spec.value_fields
                     if f.group not in ("accel", "gyro"))


def test_the_manual_frame_summary_reads_as_protocol_md_decodes_it():
    assert line_summary(UPLINK, MANUAL_UPLINK) == (
        "flag_stop 0  vx 0.155 m/s  vy 0.000 m/s  vz -0.033 rad/s  battery 23.431 V")
    assert line_summary(COMMAND, MANUAL_COMMAND) == (
        "mode 0  flag 0  vx 0.100 m/s  vy 0.000 m/s  vz 0.000 rad/s")


def test_the_other_frame_types_and_a_short_frame():
    assert line_summary(RECHARGE, recharge(1500, 1, 1, 0)) == (
        "charge_current 1.500 A  ir_receivers 1  charging 1  recharge_mode 0")
    assert line_summary(ULTRASONIC, ultrasonic((100, 200, 300, 400, 500, -1), 3)).endswith(
        "distance6 -0.001 m  faults 3")
    assert line_summary(UPLINK, MANUAL_UPLINK[:-1]) == ""
    assert line_summary(UPLINK, MANUAL_UPLINK + b"\x00") == ""


@given(st.sampled_from([UPLINK, RECHARGE, ULTRASONIC, COMMAND]), st.data())
def test_the_compiled_summary_equals_the_field_by_field_one(spec, data):
    frame = data.draw(st.binary(min_size=spec.length, max_size=spec.length))
    assert line_summary(spec, frame) == slow_summary(spec, frame)


@given(st.floats(min_value=0, max_value=4e9, allow_nan=False))
def test_the_cached_clock_equals_strftime(t):
    expected = time.strftime("%H:%M:%S", time.localtime(t)) + f".{int(t % 1 * 1000):03d}"
    assert clock_text(t) == expected


def test_the_clock_across_a_second_boundary():
    t = 1_797_000_000.0
    assert clock_text(t + 0.999)[-4:] == ".999"
    assert clock_text(t + 1.0) == time.strftime("%H:%M:%S", time.localtime(t + 1)) + ".000"
    assert clock_text(t + 0.5) == time.strftime("%H:%M:%S", time.localtime(t)) + ".500"
