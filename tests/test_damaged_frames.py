"""Damaged frames, wherever they fall: the parser's bad-checksum events and the bytes the
traffic log keeps for them agree, so a bad line always holds its whole frame (a short one
once crashed the window from inside its paint override)."""
from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st
from wire import MANUAL_UPLINK, recharge, ultrasonic, uplink, xor_all

from assistant.traffic import Received
from assistant.protocol import UPLINK, StreamParser
from assistant.session.log import BAD, FRAME, STRAY, LogEntry, TrafficLog

CORRUPT_BCC = MANUAL_UPLINK[:22] + bytes([MANUAL_UPLINK[22] ^ 0x01]) + MANUAL_UPLINK[23:]


def log_of(stream: bytes, cuts=(), max_stray_run: int = 4096,
           capacity: int = 1_000_000) -> tuple[TrafficLog, StreamParser]:
    parser = StreamParser(max_stray_run=max_stray_run)
    log = TrafficLog(capacity)
    prev = 0
    for cut in sorted(set(cuts)) + [len(stream)]:
        chunk = stream[prev:cut]
        items = [Received(100.0 + prev / 1e4, 10.0 + prev / 1e4, prev, chunk, parser.feed(chunk))]
        log.ingest(items)
        prev = cut
    log.ingest([Received(200.0, 110.0, len(stream), b"", parser.flush())])
    return log, parser


def assert_log_is_the_stream(log: TrafficLog, parser: StreamParser, stream: bytes) -> None:
    """Every entry's bytes are the stream's bytes at its offset, the entries tile the stream
    without a hole or an overlap, and every bad entry holds its whole frame."""
    at = 0
    bad = 0
    for entry in log.entries_since(0):
        assert entry.offset == at, (entry.kind, entry.offset, at)
        assert entry.data == stream[entry.offset:entry.offset + len(entry.data)]
        assert entry.data, entry
        if entry.kind == BAD:
            bad += 1
            assert len(entry.data) == entry.spec.length
            assert entry.data[0] == entry.spec.header and entry.data[-1] == entry.spec.tail
            assert entry.expected == xor_all(entry.data[:-2]) != entry.actual
            assert entry.actual == entry.data[-2]
        elif entry.kind == FRAME:
            assert len(entry.data) == entry.spec.length
            assert xor_all(entry.data[:-2]) == entry.data[-2]
        else:
            assert entry.kind == STRAY
        at += len(entry.data)
    assert at == len(stream)
    assert bad == sum(parser.bad_checksum.values())  # what the status bar counts is shown


def test_a_bad_frame_across_the_stray_cut_is_one_whole_line():
    # the reproduction of the crash: the candidate starts 6 bytes before the 4096-byte cut
    stream = bytes(4090) + CORRUPT_BCC + bytes(100)
    log, parser = log_of(stream)
    bad = [e for e in log.entries_since(0) if e.kind == BAD]
    assert len(bad) == 1
    assert bad[0].offset == 4090 and bad[0].data == CORRUPT_BCC
    assert bad[0].actual == CORRUPT_BCC[22] and bad[0].expected == MANUAL_UPLINK[22]
    assert_log_is_the_stream(log, parser, stream)


def test_a_bad_frame_on_the_cut_is_whole_however_the_reads_fall():
    stream = bytes(4090) + CORRUPT_BCC + bytes(100)
    for cut in range(4080, 4120):
        log, parser = log_of(stream, [cut])
        assert_log_is_the_stream(log, parser, stream)
        assert [len(e.data) for e in log.entries_since(0) if e.kind == BAD] == [24]


def test_a_frame_cut_off_before_a_good_frame_with_a_tail_byte_in_its_payload_is_stray():
    # The first 11 bytes of a frame, then a good frame whose accel-Z high byte is 0x7D: the
    # broken frame's header and that byte 23 bytes on look like a candidate that fails its
    # BCC and runs into the good frame.  It is stray bytes, and the good frame is whole.
    good = uplink(vx=5, accel=(0, 0, 0x7D00))
    assert good[12] == 0x7D
    stream = uplink(vx=1)[:11] + good + uplink(vx=2)
    for prefix in (b"", bytes(4096 - 11), bytes(4096 - 5), bytes(4090)):
        data = prefix + stream
        for cuts in ([], [len(prefix) + 11], [len(prefix) + 20], [len(prefix) + 30]):
            log, parser = log_of(data, cuts)
            assert_log_is_the_stream(log, parser, data)
            frames = [e for e in log.entries_since(0) if e.kind == FRAME]
            assert [e.data for e in frames] == [good, uplink(vx=2)]
            assert sum(parser.bad_checksum.values()) == 0


def test_a_log_entry_shorter_than_its_frame_has_no_bcc_instead_of_raising():
    entry = LogEntry(0, BAD, 0.0, 0, CORRUPT_BCC[:6], UPLINK, expected=0x82)
    assert entry.actual == -1


def test_random_bytes_the_wrong_baud_rate_are_logged_whole():
    rng = random.Random(11)
    stream = bytes(rng.getrandbits(8) for _ in range(300_000))
    cuts = sorted(rng.sample(range(len(stream)), 300))
    log, parser = log_of(stream, cuts)
    assert_log_is_the_stream(log, parser, stream)


# -- against random streams and chunkings ------------------------------------------------------

SPECIAL = st.sampled_from([0x7B, 0x7C, 0x7D, 0x7F, 0xFA, 0xFC, 0x00])
noise = st.lists(st.one_of(SPECIAL, st.integers(0, 255)), min_size=1, max_size=60).map(bytes)
i16 = st.integers(-32768, 32767)


@st.composite
def piece(draw):
    kind = draw(st.sampled_from(["up", "up", "bad", "bad", "cut", "rc", "us", "noise", "zeros"]))
    if kind in ("up", "bad", "cut"):
        frame = uplink(draw(st.integers(0, 255)), draw(i16), draw(i16), draw(i16),
                       (draw(i16), draw(i16), draw(st.sampled_from([0x7D00, 0x7D7D, 16384]))),
                       (draw(i16), draw(i16), draw(i16)), draw(st.integers(0, 65535)),
                       bcc_delta=draw(st.integers(1, 255)) if kind == "bad" else 0)
        return frame[: draw(st.integers(1, 23))] if kind == "cut" else frame
    if kind == "rc":
        return recharge(draw(i16), draw(st.integers(0, 255)), draw(st.integers(0, 255)),
                        draw(st.integers(0, 255)), bcc_delta=draw(st.sampled_from([0, 0, 3])))
    if kind == "us":
        return ultrasonic(tuple(draw(i16) for _ in range(6)), draw(st.integers(0, 2**32 - 1)))
    if kind == "zeros":
        return bytes(draw(st.integers(1, 120)))
    return draw(noise)


streams = st.lists(piece(), max_size=30).map(b"".join)


@settings(max_examples=400, deadline=None)
@given(data=streams, cuts=st.lists(st.integers(0, 900), max_size=15),
       max_stray_run=st.sampled_from([1, 7, 24, 40, 64, 4096]))
def test_the_log_is_the_stream_whatever_the_stream_and_the_reads(data, cuts, max_stray_run):
    log, parser = log_of(data, [c for c in cuts if c <= len(data)], max_stray_run)
    assert_log_is_the_stream(log, parser, data)
