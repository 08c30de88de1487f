"""``decode --file CAPTURE`` in bulk (issue 18, point 11): the reads between two places where
the link would have acted are fed to the parser as one chunk, each event takes the time of the
read its last byte came in, and a frame's line is joined from pieces kept per field value.
The output is what feeding the parser read by read, as the link does, prints: checked here
against that reference on random captures (one-byte and empty reads, quiet lines, lost links,
commands, damage), and on a recorded sim session byte for byte."""
from __future__ import annotations

import io
import json
import random
import sys
from collections import deque

import pytest
from wire import MANUAL_UPLINK, uplink

import assistant.link
from assistant.capture import CaptureWriter, make_header
from assistant.capture.format import EVENT, RECORD, RX, TX, Capture, Record, event_payload
from assistant.cli import main
from assistant.traffic import event_end, event_json
from assistant.traffic import ArrivalTimes, Received
from assistant.protocol import DOWNLINK_SPECS, UPLINK_SPECS, StreamParser
from assistant.protocol.annotate import clock_text, render_event, render_summary
from assistant.protocol.parser import StreamParser as Parser

IDLE_FLUSH_NS = 250_000_000


@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


# -- the reference: record by record, as decode did before (and as the link feeds) -------------

def reference_decode(path: str, *, as_json=False, brief=False, commands=False, lang="en",
                     keep: int | None = None) -> str:
    """``decode --file`` read by read: a parser feed and an ArrivalTimes look-up per record.
    ``keep``: how many reads ArrivalTimes remembers (the link's keeps 64; None: all, so that
    every event has the time of the read its last byte came in)."""
    out = []
    arrivals = ArrivalTimes()
    if keep is None:
        arrivals._recent = deque()
    parser = StreamParser(DOWNLINK_SPECS if commands else UPLINK_SPECS)
    kind = TX if commands else RX

    def emit(obj, text):
        out.append((json.dumps(obj) if as_json else text) + "\n")

    def show(rec, t, batch):
        item = Received(t, t, parser.offset - len(rec.data), rec.data, batch)
        for event in batch.events():
            te = arrivals.wall(event_end(event), item)
            emit(dict(event_json(event), t=round(te, 6)),
                 f"{clock_text(te)} {render_event(event, lang, explain=not brief)}"
                 + ("" if brief else "\n"))
        arrivals.add(item)

    with Capture(path) as cap:
        last_ns = None
        for rec in cap.records():
            if rec.kind == kind:
                if last_ns is not None and parser.holding \
                        and rec.mono_ns - last_ns > IDLE_FLUSH_NS:
                    t_ns = last_ns + IDLE_FLUSH_NS
                    show(Record(kind, t_ns, b""), cap.wall(t_ns), parser.flush())
                show(rec, cap.wall(rec.mono_ns), parser.feed(rec.data))
                last_ns = rec.mono_ns
            elif rec.kind == EVENT:
                name = rec.event.get("event")
                if name in ("lost", "close") and parser.holding:
                    show(Record(kind, rec.mono_ns, b""), cap.wall(rec.mono_ns), parser.flush())
                if name == "reconnected":
                    gap = float(rec.event.get("gap_s", 0.0))
                    t = cap.wall(rec.mono_ns)
                    emit({"kind": "gap", "t": round(t, 6), "offset": parser.offset,
                          "duration": round(gap, 3)},
                         f"--- gap of {gap:.2f} s: the link was lost ---")
        if parser.holding:
            t_ns = last_ns if last_ns is not None else cap.mono0
            show(Record(kind, t_ns, b""), cap.wall(t_ns), parser.flush())
    summary = parser.summary()
    out.append((json.dumps(summary) if as_json else render_summary(summary, lang)) + "\n")
    return "".join(out)


def decoded(path: str, *flags: str) -> str:
    out = io.StringIO()
    old, sys.stderr = sys.stderr, io.StringIO()
    try:
        main(["decode", *flags, "--file", path], out=out)
    finally:
        sys.stderr = old
    return out.getvalue()


MODES = [((), {}), (("--brief",), {"brief": True}), (("--json",), {"as_json": True}),
         (("--lang", "zh"), {"lang": "zh"}), (("--commands",), {"commands": True}),
         (("--commands", "--json"), {"commands": True, "as_json": True}),
         (("--commands", "--brief", "--lang", "zh"), {"commands": True, "brief": True,
                                                      "lang": "zh"})]


# -- random captures -------------------------------------------------------------------------------

def random_stream(rng: random.Random, frames: int) -> bytes:
    out = bytearray()
    for i in range(frames):
        r = rng.random()
        if r < 0.1:  # noise, 0x7B/0x7D-rich
            out += bytes(rng.choice([0x7B, 0x7D, 0x00, 0x41, 0x7C, 0xFA, rng.randrange(256)])
                         for _ in range(rng.randint(1, 80)))
        elif r < 0.15:  # a bad BCC, now and then with a long stray run after it
            out += uplink(vx=rng.randint(-500, 500), bcc_delta=rng.randint(1, 255))
            if rng.random() < 0.5:
                out += bytes(rng.choice([0x00, 0x41, 0x7D, rng.randrange(256)])
                             for _ in range(rng.randint(40, 200)))
        elif r < 0.18:
            out += uplink(vx=rng.randint(-500, 500))[:rng.randint(1, 23)]  # cut short
        elif r < 0.2:
            out += bytes(rng.randrange(256) for _ in range(rng.randint(100, 600)))  # a long run
        out += uplink(vx=rng.randint(-300, 300), vz=rng.randint(-5, 5),
                      accel=(rng.randint(-3, 3), 0, 16384 + rng.randint(-3, 3)),
                      battery_mv=24000 - i // 7)
    return bytes(out)


def random_capture(path: str, seed: int) -> None:
    rng = random.Random(seed)
    data = random_stream(rng, 150)
    commands = [bytes.fromhex("7B 00 00 00 C8 00 00 01 F4 46 7D"),
                bytes.fromhex("7B 04 01 FF 00 00 00 00 00 85 7D"),  # lights: its own table
                bytes.fromhex("7B 00 00 00 00 00 00 00 00 7B 7D")]
    sizes = rng.choice([[0, 1, 1, 1, 2], [1], [0, 0, 1, 24, 48], [5, 7, 30, 100], [0, 300]])
    t = 10**12
    with CaptureWriter(path, make_header(port="x", mono_ns=t, wall_time=1.8e9)) as w:
        pos = 0
        while pos < len(data):
            n = rng.choice(sizes)
            t += rng.choice([1000, 20_000, 1_000_000, 10_000_000]) if rng.random() < 0.97 \
                else rng.choice([260_000_000, 3_000_000_000])
            w.write(RX, t, data[pos:pos + n])
            pos += n
            r = rng.random()
            if r < 0.05:
                cmd = rng.choice(commands)
                cut = rng.randint(1, len(cmd))
                w.write(TX, t + 1, cmd[:cut])
                w.write(TX, t + 2, cmd[cut:])
            elif r < 0.055:
                w.write(EVENT, t + 3, event_payload("lost", reason="unplugged"))
                w.write(EVENT, t + 4, event_payload("reconnected", device="x", gap_s=0.25))
            elif r < 0.057:
                w.write(EVENT, t + 3, event_payload("close", reason="x"))
            elif r < 0.06:
                w.write(EVENT, t + 3, event_payload("marker", text="m"))
            elif r < 0.061:
                w.write(EVENT, t + 3, b'{"event": "marker", "text": NaN}')  # damaged: skipped


@pytest.mark.parametrize("seed", range(12))
def test_bulk_decode_prints_what_read_by_read_decode_prints(tmp_path, seed):
    path = str(tmp_path / "random.wtcap")
    random_capture(path, seed)
    for flags, kw in (MODES[2], MODES[seed % len(MODES)]):  # JSON, and the seed's other
        assert decoded(path, *flags) == reference_decode(path, **kw), (seed, flags)


def test_a_recorded_sim_session_decodes_byte_for_byte_as_before(tmp_path):
    """A faulty simulated chassis recorded by monitor: the output of the code before (its
    ArrivalTimes remembering 64 reads, as the link's), every mode, byte for byte."""
    path = str(tmp_path / "session.wtcap")
    code = main(["monitor", "sim://diff?rate=200&noise=0.1&bad_bcc=0.1&seed=3&recharge=1",
                 "--duration", "1.5", "--record", path], out=io.StringIO())
    assert code == 0
    for flags, kw in MODES:
        assert decoded(path, *flags) == reference_decode(path, keep=64, **kw), flags


# -- in bulk, not read by read -------------------------------------------------------------------

def _one_byte_reads(path: str, frames: int) -> int:
    data = b"".join(uplink(vx=i % 7, battery_mv=24000 - i % 5) for i in range(frames))
    with CaptureWriter(path, make_header(port="x", mono_ns=10**12, wall_time=1.8e9)) as w:
        w.write_raw(b"".join(RECORD.pack(RX, 10**12 + 10_000 * i, 1) + data[i:i + 1]
                             for i in range(len(data))))
    return len(data)


def test_one_byte_reads_are_fed_to_the_parser_in_bulk(tmp_path, monkeypatch):
    """100 000 one-byte reads: a handful of parser feeds (one per stretch of the file), not
    one per read, and a frame rendered in full only when one of its fields has a value not
    seen before (the field lines are reused)."""
    path = str(tmp_path / "bytes.wtcap")
    n = _one_byte_reads(path, 100_000 // 24)
    feeds, renders = [], []
    real_feed = Parser.feed

    def feed(self, chunk):
        feeds.append(len(chunk))
        return real_feed(self, chunk)
    monkeypatch.setattr(Parser, "feed", feed)
    import assistant.capture.decode as decode_module
    real_render = decode_module.render_event

    def render(*args, **kwargs):
        renders.append(1)
        return real_render(*args, **kwargs)
    monkeypatch.setattr(decode_module, "render_event", render)
    out = decoded(path)
    assert out.count(" uplink status frame") == n // 24
    assert sum(feeds) == n and len(feeds) <= 4, len(feeds)  # it was one feed per read
    assert len(renders) <= 40, len(renders)  # 7 x 5 values of two fields: not 4166 frames


def test_empty_reads_cost_no_feeds(tmp_path, monkeypatch):
    path = str(tmp_path / "empty.wtcap")
    with CaptureWriter(path, make_header(port="x", mono_ns=10**12, wall_time=1.8e9)) as w:
        w.write_raw(b"".join(RECORD.pack(RX, 10**12 + i, 0) for i in range(200_000)))
        w.write(RX, 10**12 + 200_000, MANUAL_UPLINK)
    feeds = []
    real_feed = Parser.feed
    monkeypatch.setattr(Parser, "feed", lambda self, c: feeds.append(len(c)) or real_feed(self, c))
    objs = [json.loads(x) for x in decoded(path, "--json").splitlines()]
    assert [o["kind"] for o in objs] == ["uplink", "summary"]
    assert objs[0]["t"] == round(1.8e9 + 200_000 / 1e9, 6)
    assert feeds == [24]


def test_an_event_decided_long_after_its_last_byte_has_that_bytes_time(tmp_path):
    """A bad-checksum candidate is reported with the stray run around it, once the run ends
    (100 one-byte reads later here).  Read by read, the link's ArrivalTimes remembers 64
    reads, so decode gave it the time of a read 36 after its last byte; it has that byte's."""
    bad = uplink(vx=5, bcc_delta=1)
    data = bad + bytes([0x41]) * 100 + MANUAL_UPLINK
    path = str(tmp_path / "late.wtcap")
    with CaptureWriter(path, make_header(port="x", mono_ns=10**12, wall_time=1.8e9)) as w:
        for i in range(len(data)):
            w.write(RX, 10**12 + (i + 1) * 1_000_000, data[i:i + 1])  # a byte every ms
    objs = [json.loads(x) for x in decoded(path, "--json").splitlines()]
    first = {o["kind"]: o for o in reversed(objs)}
    assert first["bad_checksum"]["t"] == round(1.8e9 + len(bad) * 1e-3, 6)  # its 24th byte
    assert first["stray"]["t"] == round(1.8e9 + (len(bad) + 100) * 1e-3, 6)
    assert first["uplink"]["t"] == round(1.8e9 + len(data) * 1e-3, 6)
    assert [o for o in objs if o["kind"] != "summary"] == \
        [json.loads(x) for x in reference_decode(path, as_json=True).splitlines()][:-1]
