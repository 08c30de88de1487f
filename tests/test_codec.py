"""BCC, the command encoder and single-frame decoding, against protocol.md's examples."""
from __future__ import annotations

import math

import pytest
from hypothesis import given, strategies as st

from assistant.protocol import (COMMAND, RECHARGE, STOP_FRAME, ULTRASONIC, UPLINK,
                                ProtocolError, battery_percent, bcc, check_frame, decode,
                                encode, encode_command)
from wire import (MANUAL_COMMAND, MANUAL_UPLINK, STOP_COMMAND, VX02_VZ05_COMMAND, recharge,
                  ultrasonic, uplink)


def test_bcc_is_the_xor_of_everything_before_it_header_included():
    assert bcc(MANUAL_UPLINK[:22]) == 0x82
    assert bcc(MANUAL_COMMAND[:9]) == 0x1F
    assert bcc(STOP_COMMAND[:9]) == 0x7B  # equals the header byte: a mis-sync trap


def test_the_manuals_command_frames():
    assert encode_command(vx=0.1) == MANUAL_COMMAND
    assert encode_command(vx=0.2, vz=0.5) == VX02_VZ05_COMMAND
    assert encode_command() == STOP_COMMAND == STOP_FRAME


def test_values_round_to_the_nearest_integer_symmetrically():
    assert encode_command(vx=0.1234) == encode_command(vx=0.123)
    assert encode_command(vx=0.0006)[3:5] == b"\x00\x01"
    assert encode_command(vx=0.0004)[3:5] == b"\x00\x00"
    assert encode_command(vx=-0.0006)[3:5] == b"\xff\xff"
    assert encode_command(vz=-0.5)[7:9] == (-500).to_bytes(2, "big", signed=True)


@pytest.mark.parametrize("kwargs", [
    {"vx": 32.768}, {"vx": -32.769}, {"vy": 100.0}, {"vz": -40.0},
    {"vx": math.nan}, {"vz": math.inf}, {"mode": 256}, {"mode": -1}, {"flag": 1.5},
])
def test_a_value_that_does_not_fit_is_an_error_never_a_wrap_around(kwargs):
    with pytest.raises(ProtocolError) as err:
        encode_command(**kwargs)
    assert list(kwargs)[0] in str(err.value)


def test_the_int16_limits_themselves_fit():
    assert encode_command(vx=32.767)[3:5] == b"\x7f\xff"
    assert encode_command(vx=-32.768)[3:5] == b"\x80\x00"


def test_decoding_the_manuals_uplink_frame():
    v = decode(UPLINK, MANUAL_UPLINK)
    assert (v["vx"], v["vy"], v["vz"], v["battery"]) == (0.155, 0.0, -0.033, 23.431)
    assert v["ax"] == 96 / 1672 and v["gx"] == -3 / 3753
    assert "header" not in v and "tail" not in v


def test_battery_is_unsigned():
    assert decode(UPLINK, uplink(battery_mv=0x9C40))["battery"] == 40.0
    assert decode(UPLINK, uplink(battery_mv=0xFFFF))["battery"] == 65.535


def test_recharge_and_ultrasonic_frames_decode_with_their_own_fields():
    r = decode(RECHARGE, recharge(current_ma=1500, ir=3, charging=1, mode=1))
    assert r == {"charge_current": 1.5, "ir_receivers": 3, "charging": 1,
                 "recharge_mode": 1, "bcc": recharge(1500, 3, 1, 1)[6]}
    u = decode(ULTRASONIC, ultrasonic((100, 250, 1000, 0, -1, 4000), faults=5))
    assert [u[f"distance{i}"] for i in range(1, 7)] == [0.1, 0.25, 1.0, 0.0, -0.001, 4.0]
    assert u["faults"] == 5


@pytest.mark.parametrize("data, problem", [
    (MANUAL_UPLINK[:23], "24 bytes"),
    (b"\x7c" + MANUAL_UPLINK[1:], "starts with"),
    (MANUAL_UPLINK[:23] + b"\x7e", "ends with"),
    (MANUAL_UPLINK[:22] + b"\x83\x7d", "BCC"),
])
def test_check_frame_names_what_is_wrong(data, problem):
    with pytest.raises(ProtocolError, match=problem):
        check_frame(UPLINK, data)


i16 = st.integers(-32768, 32767)


@given(vx=i16, vy=i16, vz=i16, mode=st.integers(0, 255), flag=st.integers(0, 255))
def test_command_round_trip_of_every_wire_value(vx, vy, vz, mode, flag):
    frame = encode_command(vx / 1000, vy / 1000, vz / 1000, mode, flag)
    assert len(frame) == 11 and frame[0] == 0x7B and frame[10] == 0x7D
    assert frame[9] == bcc(frame[:9])
    assert decode(COMMAND, frame) == {"mode": mode, "flag": flag, "vx": vx / 1000,
                                      "vy": vy / 1000, "vz": vz / 1000}


@given(v=st.floats(-32.768, 32.767, allow_nan=False))
def test_encoding_loses_at_most_half_a_step(v):
    got = decode(COMMAND, encode_command(vx=v))["vx"]
    assert abs(got - v) <= 0.0005 + 1e-12


@given(flag=st.integers(0, 255), v=st.lists(i16, min_size=9, max_size=9),
       battery=st.integers(0, 65535))
def test_uplink_round_trip_through_the_generic_encoder(flag, v, battery):
    wire = uplink(flag, v[0], v[1], v[2], tuple(v[3:6]), tuple(v[6:9]), battery)
    values = decode(UPLINK, wire)
    values.pop("bcc")
    assert encode(UPLINK, values) == wire


def test_the_generic_encoder_rejects_unknown_fields():
    with pytest.raises(ProtocolError, match="no field speed"):
        encode(COMMAND, {"speed": 1.0})


def test_battery_percent_follows_the_vendor_formula():
    assert battery_percent(20.0) == (0.0, "6S")
    assert battery_percent(25.2) == (100.0, "6S")
    assert battery_percent(22.6)[0] == pytest.approx(50.0)
    assert battery_percent(11.25) == (pytest.approx(50.0), "3S")
    assert battery_percent(5.0) is None
