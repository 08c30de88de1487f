"""The stream parser: every good frame at its exact offset, every bad BCC counted, every
stray byte kept, whatever the chunking."""
from __future__ import annotations

import random

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from assistant.protocol import COMMAND, DOWNLINK_SPECS, StreamParser, UPLINK
from assistant.protocol.parser import BadChecksum, Frame, Stray
from wire import (COMMAND_TYPES, MANUAL_COMMAND, MANUAL_UPLINK, STOP_COMMAND, recharge,
                  reference_scan, ultrasonic, uplink, command)


def as_tuples(events) -> list[tuple]:
    out = []
    for e in events:
        if isinstance(e, Frame):
            out.append(("frame", e.spec.name, e.offset, e.data))
        elif isinstance(e, BadChecksum):
            out.append(("bad", e.spec.name, e.offset, e.expected, e.actual))
        else:
            assert isinstance(e, Stray)
            out.append(("stray", e.offset, e.data))
    return out


def parse_in_chunks(data: bytes, cuts, parser: StreamParser | None = None) -> list[tuple]:
    parser = parser or StreamParser()
    events = []
    prev = 0
    for cut in list(cuts) + [len(data)]:
        events += parser.feed(data[prev:cut]).events()
        prev = cut
    events += parser.flush().events()
    return as_tuples(events)


def test_the_manual_frame_decodes_to_the_values_in_protocol_md():
    batch = StreamParser().parse(MANUAL_UPLINK)
    (frame,) = batch.events()
    assert isinstance(frame, Frame) and frame.offset == 0 and frame.spec is UPLINK
    v = frame.values()
    assert v["flag_stop"] == 0
    assert v["vx"] == 0.155 and v["vy"] == 0.0 and v["vz"] == -0.033
    assert v["ax"] == pytest.approx(0.0574, abs=5e-5)
    assert v["ay"] == pytest.approx(0.0072, abs=5e-5)
    assert v["az"] == pytest.approx(9.8995, abs=5e-5)
    assert v["gx"] == pytest.approx(-0.00080, abs=5e-6)
    assert v["gy"] == pytest.approx(0.00160, abs=5e-6)
    assert v["gz"] == pytest.approx(0.00799, abs=5e-6)
    assert v["battery"] == 23.431 and v["bcc"] == 0x82


def test_frame_blocks_give_whole_columns_in_si_units():
    data = uplink(vx=155) + uplink(vx=-200, battery_mv=40000) + uplink(vx=123)
    block = StreamParser().parse(data).blocks["uplink"]
    assert block.offsets.tolist() == [0, 24, 48]
    assert block.si("vx").tolist() == [0.155, -0.2, 0.123]
    # the battery is unsigned: 40000 mV is 40 V, not a negative number
    assert block.si("battery").tolist() == [24.0, 40.0, 24.0]
    assert block.si("flag_stop").dtype == np.int64


def test_a_corrupted_bcc_is_counted_and_the_next_frame_still_decodes():
    good = uplink(vx=100)
    bad = uplink(vx=100, bcc_delta=0x01)
    p = StreamParser()
    events = p.parse(bad + good).events()
    kinds = [(e.kind, e.offset) for e in events]
    assert kinds == [("stray", 0), ("bad_checksum", 0), ("frame", 24)]
    assert events[1].expected == good[22] and events[1].actual == good[22] ^ 1
    assert p.summary() == {"kind": "summary", "bytes": 48,
                           "frames": {"uplink": 1, "recharge": 0, "ultrasonic": 0},
                           "bad_checksum": 1, "stray_bytes": 24}


def test_header_and_tail_values_inside_payloads_cost_no_frame():
    # vx = 123 mm/s is 00 7B; 0x7D, 0x7C, 0xFA and 0xFC sit in every other field
    tricky = [
        uplink(vx=123, vy=0x7D7B, vz=0x7C7D, accel=(0x7B7D, 0x7BFA, 0x7DFC),
               gyro=(0x7C7F, 0x7B7B, 0x7D7D), battery_mv=0x7B7D),
        recharge(current_ma=0x7B7D, ir=0x7C, charging=0x7F, mode=0x7D),
        uplink(flag_stop=0x7B, vx=0x7D00),
        ultrasonic((0x7B7D, 0xFAFC - 0x10000, 0x7C7F, 0xFC00 - 0x10000, 0x00FA, 0x7D7B),
                   faults=0x7B7D7CFA),
        uplink(vx=-0x7B),
    ]
    data = b"".join(tricky)
    events = StreamParser().parse(data).events()
    assert [e.kind for e in events] == ["frame"] * len(tricky)
    assert [e.data for e in events] == tricky


def test_after_a_failed_candidate_the_scan_moves_one_byte():
    # a broken uplink's header, then a recharge frame that starts one byte later: the 0x7B
    # candidate's tail position happens to hold 0x7D, so it fails only on its BCC
    rc = recharge(current_ma=1500, ir=2, charging=1, mode=1)
    filler = bytes(24 - 1 - len(rc) - 1)
    data = b"\x7b" + rc + filler + b"\x7d" + uplink(vx=1)
    events = as_tuples(StreamParser().parse(data).events())
    assert ("frame", "recharge", 1, rc) in events
    assert events[-1] == ("frame", "uplink", 24, uplink(vx=1))
    # The failed candidate runs into the recharge frame: it is what is left of a broken
    # frame, so its header byte is stray, not a bad frame that would overlap a good one.
    assert [e for e in events if e[0] == "bad"] == []
    assert events[0] == ("stray", 0, b"\x7b")


def test_a_fault_laden_stream_gives_back_every_good_frame_with_its_offset_and_values():
    rng = random.Random(7)
    data = bytearray(b"WHEELTEC C50X boot v2.1\r\n")
    expect_up, expect_rc, corrupted = [], [], 0
    for _ in range(400):
        raw = dict(flag_stop=rng.choice([0, 0, 1]), vx=rng.randint(-3500, 3500),
                   vy=rng.choice([0, 123, -123, 0x7D]), vz=rng.randint(-3500, 3500),
                   accel=(rng.randint(-32768, 32767), 0x7B7D, 16384),
                   gyro=(rng.randint(-32768, 32767), 0x7D7B, 0x007B),
                   battery_mv=rng.randint(19000, 25200))
        roll = rng.random()
        if roll < 0.1:
            data += bytes(rng.choice([0x7B, 0x7D, 0x7C, 0x00, 0x41]) for _ in range(rng.randint(1, 30)))
        elif roll < 0.2:
            data += uplink(**raw, bcc_delta=rng.randint(1, 255))
            corrupted += 1
        elif roll < 0.25:
            data += uplink(**raw)[: rng.randint(1, 23)]  # a frame cut short
        expect_up.append((len(data), raw))
        data += uplink(**raw)
        if rng.random() < 0.4:
            expect_rc.append(len(data))
            data += recharge(current_ma=rng.randint(0, 3000), ir=rng.randint(0, 4))
    data = bytes(data)
    reference_bad = sum(1 for e in reference_scan(data) if e[0] == "bad" and e[1] == "uplink")
    assert reference_bad >= corrupted  # filler makes failing candidates of its own too
    for chunking in ([], range(0, len(data), 1), range(0, len(data), 7), range(0, len(data), 1000)):
        p = StreamParser()
        events = parse_in_chunks(data, chunking, p)
        frames = [e for e in events if e[0] == "frame"]
        up = [(e[2], e[3]) for e in frames if e[1] == "uplink"]
        assert [off for off, _ in up] == [off for off, _ in expect_up]
        for (_, blob), (_, raw) in zip(up, expect_up):
            assert blob == uplink(**raw)
        assert [e[2] for e in frames if e[1] == "recharge"] == expect_rc
        assert p.bad_checksum["uplink"] == reference_bad
        assert p.summary()["bytes"] == len(data)
        frame_bytes = 24 * len(expect_up) + 8 * len(expect_rc)
        assert p.stray_bytes == len(data) - frame_bytes
    # the boot banner comes out as readable stray text
    first = StreamParser().parse(data).events()[0]
    assert isinstance(first, Stray) and first.data.startswith(b"WHEELTEC C50X boot")


def test_every_split_point_gives_the_same_events():
    data = (b"ok\n" + MANUAL_UPLINK + recharge(ir=3) + uplink(vx=123, bcc_delta=4)
            + ultrasonic((100, 200, 300, 400, 500, 600)) + MANUAL_UPLINK[:10])
    whole = parse_in_chunks(data, [])
    assert whole == reference_scan(data)
    for k in range(len(data) + 1):
        assert parse_in_chunks(data, [k]) == whole, f"split at {k}"
    assert parse_in_chunks(data, range(1, len(data))) == whole  # one byte at a time


def test_nothing_undecided_is_reported_before_flush():
    p = StreamParser()
    batch = p.feed(MANUAL_UPLINK + MANUAL_UPLINK[:20])
    assert [e.offset for e in batch.events()] == [0]
    tail = p.flush().events()
    assert [(e.kind, e.offset, len(e.data)) for e in tail] == [("stray", 24, 20)]


def test_a_stray_run_is_one_event_across_chunks_and_is_cut_at_a_fixed_size():
    data = bytes(range(256)) * 40 + MANUAL_UPLINK  # 10240 stray bytes, then a frame
    for chunk in (1, 100, 4096, len(data)):
        events = parse_in_chunks(data, range(chunk, len(data), chunk),
                                 StreamParser(max_stray_run=4096))
        stray = [(e[1], len(e[2])) for e in events if e[0] == "stray"]
        assert stray == [(0, 4096), (4096, 4096), (8192, 2048)]
        assert events[-1][:3] == ("frame", "uplink", 10240)


def test_an_endless_stray_stream_is_shown_while_it_lasts():
    p = StreamParser(max_stray_run=1000)
    got = []
    for _ in range(10):
        got += p.feed(b"\x55" * 500).events()
    assert sum(e.length for e in got) >= 4000  # not held back until a frame arrives


def test_commands_are_parsed_with_the_downlink_table():
    data = MANUAL_COMMAND + STOP_COMMAND + command(vx=123) + command(vx=5, bcc_delta=2)
    p = StreamParser(DOWNLINK_SPECS)
    events = p.parse(data).events()
    assert [(e.kind, e.offset) for e in events] == [
        ("frame", 0), ("frame", 11), ("frame", 22), ("stray", 33), ("bad_checksum", 33)]
    assert events[0].spec is COMMAND and events[0].values() == {
        "mode": 0, "flag": 0, "vx": 0.1, "vy": 0.0, "vz": 0.0}
    assert p.frames == {"command": 3}


# -- against the reference reader, on generated streams --------------------------------------

SPECIAL = st.sampled_from([0x7B, 0x7C, 0x7D, 0x7F, 0xFA, 0xFC, 0x00])
noise = st.lists(st.one_of(SPECIAL, st.integers(0, 255)), min_size=1, max_size=40).map(bytes)


@st.composite
def piece(draw):
    kind = draw(st.sampled_from(["up", "up", "up", "rc", "us", "bad", "cut", "noise"]))
    i16 = st.integers(-32768, 32767)
    if kind in ("up", "bad", "cut"):
        frame = uplink(draw(st.integers(0, 255)), draw(i16), draw(i16), draw(i16),
                       (draw(i16), draw(i16), draw(i16)), (draw(i16), draw(i16), draw(i16)),
                       draw(st.integers(0, 65535)),
                       bcc_delta=draw(st.integers(1, 255)) if kind == "bad" else 0)
        return frame[: draw(st.integers(1, 23))] if kind == "cut" else frame
    if kind == "rc":
        return recharge(draw(i16), draw(st.integers(0, 255)), draw(st.integers(0, 255)),
                        draw(st.integers(0, 255)))
    if kind == "us":
        return ultrasonic(tuple(draw(i16) for _ in range(6)), draw(st.integers(0, 2**32 - 1)))
    return draw(noise)


streams = st.lists(piece(), max_size=25).map(b"".join)


@settings(max_examples=300, deadline=None)
@given(data=streams, cuts=st.lists(st.integers(0, 700), max_size=12))
def test_events_match_the_reference_reader_whatever_the_chunks(data, cuts):
    expected = reference_scan(data, max_stray_run=64)
    got = parse_in_chunks(data, sorted(c for c in cuts if c <= len(data)),
                          StreamParser(max_stray_run=64))
    assert got == expected


@settings(max_examples=200, deadline=None)
@given(data=st.lists(st.one_of(st.sampled_from([MANUAL_COMMAND, STOP_COMMAND]), noise),
                     max_size=20).map(b"".join),
       cuts=st.lists(st.integers(0, 300), max_size=8))
def test_command_streams_match_the_reference_reader(data, cuts):
    expected = reference_scan(data, COMMAND_TYPES)
    got = parse_in_chunks(data, sorted(c for c in cuts if c <= len(data)),
                          StreamParser(DOWNLINK_SPECS))
    assert got == expected


@settings(max_examples=100, deadline=None)
@given(data=streams, cuts=st.lists(st.integers(0, 700), max_size=12))
def test_batches_come_in_stream_order_and_account_for_every_byte(data, cuts):
    p = StreamParser(max_stray_run=50)
    offsets = []
    prev = 0
    for cut in sorted(c for c in cuts if c <= len(data)) + [len(data)]:
        offsets += [e.offset for e in p.feed(data[prev:cut]).events()]
        prev = cut
    offsets += [e.offset for e in p.flush().events()]
    assert offsets == sorted(offsets)
    lengths = {"uplink": 24, "recharge": 8, "ultrasonic": 19}
    assert sum(lengths[k] * n for k, n in p.frames.items()) + p.stray_bytes == len(data)


def test_a_megabyte_chunk_and_numpy_input_are_accepted():
    data = MANUAL_UPLINK * 50_000
    p = StreamParser()
    batch = p.feed(np.frombuffer(data, dtype=np.uint8))
    assert batch.frame_count == 50_000 and p.frames["uplink"] == 50_000
    assert not p.flush()


def test_a_good_frame_inside_a_good_frame_is_part_of_it_not_a_second_frame():
    import struct
    rc = recharge(current_ma=0x0102, ir=3, charging=1, mode=0)
    vx, vy, vz, ax = struct.unpack(">hhhh", rc)
    outer = uplink(vx=vx, vy=vy, vz=vz, accel=(ax, 0, 16384))
    assert outer[2:10] == rc
    data = outer + rc
    events = as_tuples(StreamParser().parse(data).events())
    assert events == [("frame", "uplink", 0, outer), ("frame", "recharge", 24, rc)]
    assert events == reference_scan(data)


def test_parse_keeps_the_wire_bytes_of_frames_decided_only_at_the_end():
    # the 0x7B after the first frame may start a frame until the stream ends, so the
    # recharge frame after it is decided only by flush(); parse() joins both halves
    data = uplink(vx=0x0102) + b"\x7b" + recharge(current_ma=0x0304) + uplink(vx=0x0506)[:5]
    batch = StreamParser().parse(data)
    frames = [e for e in batch.events() if isinstance(e, Frame)]
    assert [f.data for f in frames] == [uplink(vx=0x0102), recharge(current_ma=0x0304)]
    for block in batch.blocks.values():
        assert block.raw.dtype == block.spec.dtype
    whole = uplink(vx=7) + b"\x7b"
    both = StreamParser().parse(whole + uplink(vx=8)[:3] + recharge(1))
    assert [f.data for f in both.blocks["uplink"].frames()] == [uplink(vx=7)]
    assert both.blocks["recharge"].si("charge_current").tolist() == [0.001]
