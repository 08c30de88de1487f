"""Hostile captures (issue 18, point 6): a generator of damaged and hostile files — every
header field and every event field given values of the wrong type or range, an event nested
100 000 deep, record times no clock reaches, random bytes flipped — played through every
reader: ``decode --file`` (text and JSON), ``export`` to each format, ``monitor replay://``
and the window's replay.  Each gives one line naming the damage (with its byte offset), no
traceback, and the frames recorded after the bad record are still decoded."""
from __future__ import annotations

import csv
import json
import random
import struct
import threading

import pytest
from wire import MANUAL_UPLINK, uplink

import assistant.link
from assistant.capture import Capture, Player
from cli_run import run_cli

RX, TX, EVENT = 1, 2, 3
RECORD = struct.Struct("<BQI")
MONO0 = 10**12
WALL0 = 1.7e9
BEFORE = [MANUAL_UPLINK, MANUAL_UPLINK]
AFTER = [uplink(vx=100), uplink(vx=200), uplink(vx=300)]
AFTER_OFFSETS = [48, 72, 96]  # where the frames after the bad record sit in the RX stream


@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


def record(kind: int, mono: int, data: bytes) -> bytes:
    return RECORD.pack(kind, mono, len(data)) + data


def header_line(**fields) -> bytes:
    """A header line; a field given as ``Raw`` goes in as its JSON text (NaN, Infinity, deep
    nesting: what json.dumps will not write)."""
    body = {"format": "wheeltec-capture", "version": "1.0", "tool": "wheeltec-assistant",
            "port": "sim://diff", "device": "sim://diff", "line": {"baud": 115200},
            "dtr": True, "rts": False, "wall_time": WALL0, "mono_ns": MONO0, "notes": "",
            "source": "test"}
    raw = {}
    for key, value in fields.items():
        if isinstance(value, Raw):
            raw[key] = value.text
            body.pop(key, None)
        else:
            body[key] = value
    text = json.dumps(body)[:-1]
    for key, value in raw.items():
        text += f', "{key}": {value}'
    return text.encode() + b"}\n"


class Raw:
    def __init__(self, text: str) -> None:
        self.text = text


def capture(bad: bytes = b"", header: bytes | None = None) -> bytes:
    """Two frames, the bad record(s), three more frames (one read each, 10 ms apart)."""
    out = header if header is not None else header_line()
    t = MONO0 + 1000
    for frame in BEFORE:
        out += record(RX, t, frame)
        t += 10_000_000
    out += bad
    for frame in AFTER:
        t += 10_000_000
        out += record(RX, t, frame)
    return out


def event_record(payload: bytes) -> bytes:
    return record(EVENT, MONO0 + 15_000_000, payload)


# -- the generator ---------------------------------------------------------------------------------

# (name, file bytes): the records after the bad one still play
RECORD_CASES = [
    ("event of 100 000 nested [", event_record(b"[" * 100_000)),
    ("event of 30 000 nested [", event_record(b"[" * 30_000)),
    ("event of nested objects", event_record(b'{"event":' * 2000 + b'1' + b'}' * 2000)),
    ("event nests inside a string's brackets", event_record(
        b'{"event": "marker", "text": "' + b"[" * 100 + b'", "x": ' + b"[" * 40
        + b"]" * 40 + b"}")),
    ("event with NaN", event_record(b'{"event": "marker", "text": NaN}')),
    ("event with Infinity", event_record(b'{"event": "x", "v": -Infinity}')),
    ("event with 1e999", event_record(b'{"event": "x", "v": 1e999}')),
    ("event with a 5000-digit number", event_record(b'{"event": "x", "v": ' + b"9" * 5000
                                                    + b"}")),
    ("event gap_s as text", event_record(b'{"event": "reconnected", "gap_s": "soon"}')),
    ("event gap_s of 1e300", event_record(b'{"event": "reconnected", "gap_s": 1e300}')),
    ("event gap_s negative", event_record(b'{"event": "reconnected", "gap_s": -3}')),
    ("event modem on as text", event_record(b'{"event": "modem", "line": "dtr", "on": "yes"}')),
    ("event modem line as number", event_record(b'{"event": "modem", "line": 7, "on": true}')),
    ("event marker text as object", event_record(b'{"event": "marker", "text": {"a": 1}}')),
    ("event name as number", event_record(b'{"event": 5}')),
    ("event without a name", event_record(b'{"text": "x"}')),
    ("event that is a list", event_record(b"[1, 2, 3]")),
    ("event that is a string", event_record(b'"lost"')),
    ("event that is not JSON", event_record(b"\xff\xfe\x00garbage")),
    ("event that is not UTF-8", event_record(b'{"event": "\xff\xff"}')),
    ("event that is empty", event_record(b"")),
    ("event of 70 000 bytes", event_record(b'{"event": "marker", "text": "' + b"x" * 70_000
                                           + b'"}')),
    ("record at mono 2^64-1", record(RX, (1 << 64) - 1, b"\x7b\x7d")),
    ("record at mono 2^63", record(RX, 1 << 63, b"\x7b\x7d")),
    ("event at mono 2^64-1", record(EVENT, (1 << 64) - 1, b'{"event": "marker"}')),
    ("record 300 years on", record(RX, MONO0 + 300 * 365 * 86400 * 10**9, b"\x7b")),
    ("record before 1970", record(TX, 0, b"\x7b")),
]

HOSTILE_VALUES = {
    "Infinity": Raw("Infinity"), "-Infinity": Raw("-Infinity"), "NaN": Raw("NaN"),
    "1e308": 1e308, "-1e18": -1e18, "1e18": 1e18, "2^64": 1 << 64, "-1": -1,
    "text": "soon", "true": True, "null": None, "list": [1, 2], "object": {"a": [1]},
    "deep": Raw("[" * 20 + "]" * 20),
}
HEADER_FIELDS = ["wall_time", "mono_ns", "port", "device", "usb", "line", "dtr", "rts", "os",
                 "tool", "tool_version", "wall_time_iso", "model", "notes", "source",
                 "black_box_seconds", "a_field_of_a_newer_writer"]
# the issue's cases by name first
HEADER_CASES = [
    ("header mono_ns Infinity", header_line(mono_ns=Raw("Infinity"))),
    ("header mono_ns 1e308", header_line(mono_ns=1e308)),
    ("header wall_time 1e18", header_line(wall_time=1e18)),
    ("header wall_time -1e18", header_line(wall_time=-1e18)),
    ("header wall_time 1e308", header_line(wall_time=1e308)),
    ("header wall_time NaN", header_line(wall_time=Raw("NaN"))),
    ("header line baud as text", header_line(line={"baud": "fast"})),
    ("header line nested", header_line(line={"baud": 115200, "x": {"y": 1}})),
    ("header without a clock pair", header_line(wall_time=Raw('"gone"'), mono_ns=Raw('"x"'))),
]
for key in HEADER_FIELDS:
    for label, value in HOSTILE_VALUES.items():
        HEADER_CASES.append((f"header {key} {label}", header_line(**{key: value})))

CASES = [(name, capture(bad=bad)) for name, bad in RECORD_CASES] + \
        [(name, capture(header=h)) for name, h in HEADER_CASES]
# the 16 of 280 runs the issue found, through every reader, the window's replay included
ISSUE_CASES = ["event of 100 000 nested [", "header mono_ns Infinity", "header mono_ns 1e308",
               "header wall_time 1e18", "header wall_time -1e18", "header wall_time 1e308",
               "header wall_time NaN"]


def hostile_file(tmp_path, name: str) -> str:
    path = tmp_path / "hostile.wtcap"
    path.write_bytes(dict(CASES)[name])
    return str(path)


# -- the readers -----------------------------------------------------------------------------------


def one_line_or_none(err: str, *, notices: bool = False) -> str:
    lines = [line for line in err.splitlines()
             if not notices or not line.startswith(("wheeltec-assistant: open:",
                                                    "wheeltec-assistant: closed:"))]
    assert len(lines) <= 1, err
    assert "Traceback" not in err
    return lines[0] if lines else ""


def uplink_offsets(objs: list[dict]) -> list[int]:
    return [o["offset"] for o in objs if o.get("kind") == "uplink"]


@pytest.mark.parametrize("name", [n for n, _ in CASES])
def test_decode_of_a_hostile_capture_says_one_line_and_decodes_what_follows(tmp_path, name):
    path = hostile_file(tmp_path, name)
    code, out, err = run_cli("decode", "--json", "--file", path)
    line = one_line_or_none(err)
    assert code in (0, 2), err
    if code == 2:
        assert line.startswith(f"wheeltec-assistant: error: '{path}'") and "byte" in line, line
    objs = [json.loads(x) for x in out.splitlines()]
    assert uplink_offsets(objs)[-3:] == AFTER_OFFSETS, name
    assert all(isinstance(o.get("t", 0.0), float) for o in objs)
    code, out, err = run_cli("decode", "--file", path)  # the text, with clock times
    one_line_or_none(err)
    assert code in (0, 2) and out.count(" uplink status frame (24 bytes)") == len(BEFORE) + len(AFTER)


@pytest.mark.parametrize("name", [n for n, _ in CASES])
def test_export_of_a_hostile_capture_says_one_line_and_exports_what_follows(tmp_path, name):
    path = hostile_file(tmp_path, name)
    code, out, err = run_cli("export", path, "--to", "csv", "-o", str(tmp_path / "out"))
    one_line_or_none(err)
    assert code in (0, 2) and f"wrote {tmp_path / 'out'}.uplink.csv" in out, err
    with open(tmp_path / "out.uplink.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["offset"]) for r in rows][-3:] == AFTER_OFFSETS
    assert [float(r["vx_m_s"]) for r in rows][-3:] == [0.1, 0.2, 0.3]
    code, out, err = run_cli("export", path, "--to", "pcap", "-o", str(tmp_path / "out.pcap"))
    one_line_or_none(err)
    assert code in (0, 2)
    blob = (tmp_path / "out.pcap").read_bytes()
    packets, pos = [], 24
    while pos < len(blob):
        sec, usec, incl, _ = struct.unpack_from("<IIII", blob, pos)
        packets.append(blob[pos + 16 + 12:pos + 16 + incl])
        pos += 16 + incl
    assert packets[-3:] == AFTER


@pytest.mark.parametrize("name", ISSUE_CASES + ["event with NaN", "record at mono 2^64-1",
                                                "event gap_s as text", "header notes deep"])
def test_mcap_export_of_a_hostile_capture_writes_valid_json(tmp_path, name):
    pytest.importorskip("mcap")
    from mcap.reader import make_reader
    path = hostile_file(tmp_path, name)
    out = tmp_path / "out.mcap"
    code, _, err = run_cli("export", path, "--to", "mcap", "-o", str(out))
    one_line_or_none(err)
    assert code in (0, 2)
    with open(out, "rb") as f:
        reader = make_reader(f)
        odom = [json.loads(m.data) for _, c, m in reader.iter_messages()
                if c.topic == "/wheeltec/odom"]
        for _, _channel, m in reader.iter_messages():
            json.loads(m.data)  # every message is JSON (NaN would not be)
    assert [o["vx_m_s"] for o in odom][-3:] == [0.1, 0.2, 0.3]


@pytest.mark.parametrize("name", ISSUE_CASES + ["event gap_s as text", "record at mono 2^63",
                                                "header line baud as text"])
def test_monitor_replay_of_a_hostile_capture_says_one_line_and_plays_on(tmp_path, name):
    path = hostile_file(tmp_path, name)
    code, out, err = run_cli("monitor", f"replay://{path}?speed=0", "--json")
    line = one_line_or_none(err, notices=True)
    assert code == 0, err
    assert line.startswith(f"wheeltec-assistant: '{path}'") and "byte" in line
    assert uplink_offsets([json.loads(x) for x in out.splitlines()])[-3:] == AFTER_OFFSETS


@pytest.mark.parametrize("name", ["header wall_time 1e18", "event of 100 000 nested ["])
def test_a_player_of_a_hostile_capture_lists_the_damage_and_plays_all(tmp_path, name):
    path = hostile_file(tmp_path, name)
    player = Player(path, speed=0)
    try:
        assert player.rx_records == len(BEFORE) + len(AFTER)
        assert len(player.problems) == 1 and "byte" in player.damage
        data = b""
        while len(data) < 5 * 24:
            data += player.read(1000, 1)
        assert data.endswith(b"".join(AFTER))
        for _, wall, _ in player.stamps(data):
            assert 0 <= wall < 2**32
    finally:
        player.close()


def test_a_bad_record_kind_ends_the_reading_there_in_one_line(tmp_path):
    """Where no record starts (a kind that is none of RX, TX, EVENT), the length that follows
    is no length either: the reading stops there, what came before is read, and says so."""
    path = tmp_path / "hostile.wtcap"
    path.write_bytes(capture(bad=record(9, MONO0, b"xx")))
    code, out, err = run_cli("decode", "--json", "--file", str(path))
    line = one_line_or_none(err)
    assert code == 2 and "no record starts there (kind 9" in line and "byte" in line
    assert uplink_offsets([json.loads(x) for x in out.splitlines()]) == [0, 24]
    with Capture(path) as cap:
        assert len([r for r in cap.records()]) == 2 and "not read" in cap.damage


def test_a_header_too_deep_to_read_is_refused_in_one_line(tmp_path):
    path = tmp_path / "hostile.wtcap"
    path.write_bytes(capture(header=header_line(notes=Raw("[" * 5000 + "]" * 5000))))
    for argv in (("decode", "--file", str(path)), ("export", str(path), "--to", "pcap"),
                 ("monitor", f"replay://{path}")):
        code, _, err = run_cli(*argv)
        line = one_line_or_none(err)
        assert code in (1, 2) and "nests deeper than" in line, argv


@pytest.mark.parametrize("seed", range(60))
def test_random_damage_never_gives_a_traceback(tmp_path, seed):
    """Random bytes of a capture flipped, cut out or repeated: every reader ends with a line
    or a result, never an exception."""
    rng = random.Random(seed)
    blob = bytearray(capture(bad=event_record(b'{"event": "marker", "text": "m"}')))
    for _ in range(rng.randint(1, 6)):
        at = rng.randrange(len(blob))
        what = rng.random()
        if what < 0.6:
            blob[at] = rng.randrange(256)
        elif what < 0.8:
            del blob[at:at + rng.randint(1, 16)]
        else:
            blob[at:at] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 16)))
    path = tmp_path / "random.wtcap"
    path.write_bytes(bytes(blob))
    for argv in (("decode", "--json", "--file", str(path)),
                 ("export", str(path), "--to", "csv", "-o", str(tmp_path / "o")),
                 ("export", str(path), "--to", "pcap", "-o", str(tmp_path / "o.pcap")),
                 ("monitor", f"replay://{path}?speed=0", "--duration", "5")):
        code, _, err = run_cli(*argv)
        assert code in (0, 1, 2) and "Traceback" not in err, (argv, err)


# -- the window's replay ---------------------------------------------------------------------------

@pytest.fixture
def thread_errors(monkeypatch):
    """Exceptions that ended a thread (the link's): the window's replay of the nested event
    killed its link thread."""
    errors = []
    monkeypatch.setattr(threading, "excepthook", lambda args: errors.append(args.exc_value))
    return errors


@pytest.mark.parametrize("name", ISSUE_CASES + ["record at mono 2^64-1", "event gap_s as text"])
def test_the_window_replays_a_hostile_capture_to_its_end(qtbot, window, tmp_path, name,
                                                        thread_errors):
    path = hostile_file(tmp_path, name)
    window.capture.set_speed(0)  # as fast as it is read
    assert window.capture.open_capture(path)
    message = window.statusBar().currentMessage()
    assert "the file is damaged:" in message and "byte" in message and "\n" not in message

    def frames():
        return [e for e in window.session.log.entries_since(0) if e.kind == "frame"]
    qtbot.waitUntil(lambda: len(frames()) == len(BEFORE) + len(AFTER), timeout=10000)
    qtbot.waitUntil(lambda: window.capture.player is not None and window.capture.player.finished,
                    timeout=10000)
    for _ in range(5):  # the panes drain and draw what arrived, with its recorded clock
        qtbot.wait(50)
    assert [e.offset for e in frames()][-3:] == AFTER_OFFSETS
    assert window.controller.active and not thread_errors
    window.capture.close_capture()
