"""Captures: record a session, replay it through the same link and parser, export it, and
refuse bad input in one line (issue 13)."""
from __future__ import annotations

import csv
import errno
import hashlib
import json
import os
import signal
import struct
import subprocess
import sys
import threading
import time

import pytest
import serial

from assistant.capture import (EVENT, RX, TX, BlackBox, Capture, CaptureWriter,
                               NewerCapture, NotACapture, Player, Recorder, ReplayWriteRefused,
                               make_header)
from assistant.capture.format import RECORD, encode_header
from assistant.link import LineSettings, Link, LinkListener
from assistant.traffic import Received
from cli_run import run_cli

FAULTY_SIM = "sim://diff?rate=200&noise=0.05&bad_bcc=0.05&seed=7"


# How far a replayed or decoded event's time may be from the live one: the times are the
# recorded reads' own, up to the wall-clock/monotonic pair they are turned into wall time with.
# On Windows the wall clock ticks in coarse steps (1 ms under Wine, 15.6 ms by default on
# Windows itself), and the pair is read on one of those steps.
SAME_TIME_S = 1e-3 + (time.get_clock_info("time").resolution if os.name == "nt" else 0.0)


def jsonl(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def without_t(objs: list[dict]) -> list[dict]:
    return [{k: v for k, v in o.items() if k != "t"} for o in objs]


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """A simulated session with noise and bad BCCs, monitored live and recorded."""
    path = str(tmp_path_factory.mktemp("cap") / "session.wtcap")
    # --duration counts the open too: on a loaded machine (seen under Wine at load 8) 1.2 s
    # went by before the first byte, and the session held nothing to compare; then once more,
    # longer (the tests compare what was seen live with its replay, whatever its length)
    for duration in ("1.2", "6"):
        code, out, err = run_cli("monitor", FAULTY_SIM, "--json", "--duration", duration,
                                 "--record", path)
        assert code == 0, err
        live = jsonl(out)
        assert live[-1]["kind"] == "summary"
        if {"uplink", "bad_checksum", "stray"} <= {o["kind"] for o in live[:-1]}:
            break
    return path, live[:-1], live[-1]


# -- the round trip -------------------------------------------------------------------------------

def test_a_replayed_session_gives_the_frames_offsets_and_faults_seen_live(session):
    path, live, _ = session
    kinds = {o["kind"] for o in live}
    assert {"uplink", "bad_checksum", "stray"} <= kinds  # the faults are there to compare
    code, out, err = run_cli("monitor", f"replay://{path}?speed=0", "--json")
    assert code == 0, err
    fast = jsonl(out)[:-1]
    assert without_t(fast) == without_t(live)
    # each event carries the recorded time of its read: the live time, to the clock pair
    assert max(abs(a["t"] - b["t"]) for a, b in zip(live, fast)) < SAME_TIME_S


def test_at_speed_one_the_same_events_come_with_the_same_times_and_never_early(session):
    path, live, _ = session
    got: list[tuple[float, dict]] = []

    from assistant.traffic import event_end, event_json
    from assistant.traffic import ArrivalTimes
    arrivals = ArrivalTimes()

    class Listener(LinkListener):
        def on_traffic(self, item):
            if isinstance(item, Received):  # as monitor stamps them: when the bytes came
                for e in item.batch.events():
                    t = arrivals.wall(event_end(e), item)
                    got.append((time.monotonic(), dict(event_json(e), t=round(t, 6))))
                arrivals.add(item)

    code, out, _ = run_cli("monitor", f"replay://{path}?speed=0", "--json")
    fast = jsonl(out)[:-1]
    with Capture(path) as cap:
        wall0 = cap.wall0  # the recorded time the replay starts from
    link = Link(LineSettings(f"replay://{path}?speed=1"), Listener(), zero_on_close=False)
    started = time.monotonic()  # no later than the player's start
    link.run(10)
    assert [o for _, o in got] == fast  # identical, times included
    for arrived, obj in got:  # bytes are never delivered before their recorded moment
        assert arrived - started >= obj["t"] - wall0 - SAME_TIME_S
    assert max(abs(a["t"] - b["t"]) for a, b in zip(live, fast)) < SAME_TIME_S


def test_decode_of_a_capture_prints_the_objects_monitor_printed(session):
    path, live, _ = session
    code, out, err = run_cli("decode", "--json", "--file", path)
    assert code == 0, err
    decoded = jsonl(out)
    assert without_t(decoded[:-1]) == without_t(live)
    assert max(abs(a["t"] - b["t"]) for a, b in zip(live, decoded)) < SAME_TIME_S
    # and the text form decodes too, with the read's clock
    code, out, _ = run_cli("decode", "--brief", "--file", path)
    assert code == 0 and "uplink" in out


def test_the_capture_holds_every_read_and_write_and_the_link_events(session):
    path, live, summary = session
    with Capture(path) as cap:
        records = list(cap.records())
        assert not cap.truncated
        assert cap.header["format"] == "wheeltec-capture" and cap.header["port"] == FAULTY_SIM
        assert cap.header["model"] == "sim diff" and cap.header["line"]["baud"] == 115200
        assert cap.header["dtr"] is True and cap.header["rts"] is False
    rx = b"".join(r.data for r in records if r.kind == RX)
    assert len(rx) == summary["bytes"]
    tx = [r.data for r in records if r.kind == TX]
    assert tx and tx[-1] == bytes.fromhex("7B 00 00 00 00 00 00 00 00 7B 7D")  # the stop frame
    events = [r.event["event"] for r in records if r.kind == EVENT]
    assert events[0] == "open" and events[-1] == "close"
    monos = [r.mono_ns for r in records]
    assert monos == sorted(monos)


# -- exports ----------------------------------------------------------------------------------

def test_the_csv_read_back_equals_the_decoded_values(session, tmp_path):
    path, _, _ = session
    code, out, err = run_cli("export", path, "--to", "csv", "-o", str(tmp_path / "s"))
    assert code == 0, err
    _, dec, _ = run_cli("decode", "--json", "--file", path)
    frames = [o for o in jsonl(dec) if o["kind"] == "uplink"]
    with open(tmp_path / "s.uplink.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(frames) > 100
    assert list(rows[0])[:5] == ["time_s", "t_rel_s", "offset", "flag_stop", "vx_m_s"]
    assert "battery_v" in rows[0] and "az_m_s2" in rows[0] and "gz_rad_s" in rows[0]
    for row, frame in zip(rows, frames):
        assert int(row["offset"]) == frame["offset"]
        assert float(row["vx_m_s"]) == frame["vx"] and float(row["battery_v"]) == frame["battery"]
        assert float(row["az_m_s2"]) == frame["az"] and float(row["gy_rad_s"]) == frame["gy"]
        assert int(row["flag_stop"]) == frame["flag_stop"]
        assert abs(float(row["time_s"]) - frame["t"]) < 1e-5  # the read that completed it
    assert (tmp_path / "s.command.csv").exists()
    assert not (tmp_path / "s.recharge.csv").exists()  # only the types that occur


def test_the_mcap_read_back_has_every_channel_and_message(session, tmp_path):
    pytest.importorskip("mcap")
    from mcap.reader import make_reader
    path, live, summary = session
    out_path = str(tmp_path / "s.mcap")
    code, _, err = run_cli("export", path, "--to", "mcap", "-o", out_path)
    assert code == 0, err
    counts: dict[str, int] = {}
    last_log = {}
    with open(out_path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert message.publish_time == message.log_time
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            obj = json.loads(message.data)
            last_log[channel.topic] = obj
        f.seek(0)
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
        f.seek(0)
        stats = make_reader(f).get_summary().statistics
    n_up = summary["frames"]["uplink"]
    for topic in ("/wheeltec/status", "/wheeltec/imu", "/wheeltec/odom"):
        assert counts[topic] == n_up
    with Capture(path) as cap:
        records = list(cap.records())
    assert counts["/serial/raw"] == sum(r.kind in (RX, TX) for r in records)
    assert counts["/wheeltec/cmd"] == sum(1 for r in records if r.kind == TX)
    faults = sum(o["kind"] in ("bad_checksum", "stray") for o in live)
    assert counts["/events"] == sum(r.kind == EVENT for r in records) + faults
    assert stats.message_count == sum(counts.values())
    assert json.loads(meta["capture"]["line"])["baud"] == 115200
    assert set(last_log["/wheeltec/odom"]) == {"vx_m_s", "vy_m_s", "vz_rad_s"}


def test_the_pcap_headers_parse_with_struct_alone(session, tmp_path):
    path, _, _ = session
    out_path = tmp_path / "s.pcap"
    code, _, err = run_cli("export", path, "--to", "pcap", "-o", str(out_path))
    assert code == 0, err
    data = out_path.read_bytes()
    magic, major, minor, _, _, snaplen, linktype = struct.unpack_from("<IHHiIII", data, 0)
    assert (magic, major, minor, linktype) == (0xA1B2C3D4, 2, 4, 250)
    with Capture(path) as cap:
        reads = [r for r in cap.records() if r.kind in (RX, TX)]
        wall = cap.wall
    pos, packets = 24, []
    while pos < len(data):
        ts_sec, ts_usec, incl, orig = struct.unpack_from("<IIII", data, pos)
        sec, usec, ev, lines, footer = struct.unpack_from(">IIBBH", data, pos + 16)
        assert (sec, usec) == (ts_sec, ts_usec) and incl == orig >= 12
        packets.append((ts_sec + ts_usec / 1e6, ev, lines, data[pos + 28:pos + 16 + incl]))
        pos += 16 + incl
    assert pos == len(data)
    data_packets = [p for p in packets if p[1] in (1, 2)]
    assert len(data_packets) == len(reads)
    for (t, ev, lines, payload), rec in zip(data_packets, reads):
        assert ev == (2 if rec.kind == RX else 1) and payload == rec.data
        assert lines & 0x10 and not lines & 0x08  # DTR on, RTS off, as opened
        assert abs(t - wall(rec.mono_ns)) < 2e-6


# -- recording never costs the link -----------------------------------------------------------

def test_a_5_mb_pty_flood_is_in_the_capture_byte_for_byte(peer, tmp_path):
    path = str(tmp_path / "flood.wtcap")
    opened = threading.Event()

    class Listener(LinkListener):
        def on_status(self, status):
            if status.state.value == "open":
                opened.set()  # pyserial empties the input when it opens: write after

    link = Link(LineSettings(peer.path), Listener(), reconnect=False, zero_on_close=False)
    recorder = Recorder(path, link=link)
    total = 5 << 20
    blob = os.urandom(total)
    runner = threading.Thread(target=link.run)
    runner.start()
    try:
        assert opened.wait(10)
        deadline = time.monotonic() + 30
        sent = 0
        while sent < total and time.monotonic() < deadline:
            sent += os.write(peer.master, blob[sent:sent + 65536])
        while link.parser.bytes_in < total and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        link.close()
        runner.join(10)
        recorder.close()
    assert link.parser.bytes_in == total
    h = hashlib.sha256()
    with Capture(path) as cap:
        for r in cap.records():
            if r.kind == RX:
                h.update(r.data)
    assert h.digest() == hashlib.sha256(blob).digest()
    assert recorder.error is None


def _full_disk(monkeypatch, path) -> None:
    """Writes to the file at ``path`` fail as on a full disk (ENOSPC); every other write goes
    through.  (A device such as /dev/full is refused as a recording's file.)"""
    real = os.write

    def write(fd, data):
        try:
            st, target = os.fstat(fd), os.stat(path)
        except OSError:
            return real(fd, data)
        if (st.st_dev, st.st_ino) == (target.st_dev, target.st_ino):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)

    monkeypatch.setattr(os, "write", write)


def test_a_full_disk_stops_the_recording_not_the_link(tmp_path, monkeypatch):
    path = str(tmp_path / "full.wtcap")
    _full_disk(monkeypatch, path)
    errors = []
    link = Link(LineSettings("sim://diff?rate=100"), LinkListener())
    recorder = Recorder(path, link=link, on_error=errors.append)
    link.run(0.4)
    recorder.close()
    assert len(errors) == 1 and "No space left" in errors[0] and "kept" in errors[0]
    assert link.parser.frames["uplink"] > 10  # the link went on reading
    code, out, err = run_cli("monitor", "sim://diff?rate=100", "--duration", "0.3", "--json",
                             "--record", path)
    assert code == 4  # an output failed part-way: not bad input (issue 18, point 10)
    assert err.count("\n") <= 3 and f"cannot write '{path}'" in err and "Traceback" not in err
    assert sum(o["kind"] == "uplink" for o in jsonl(out)) > 5


def test_a_killed_recorder_leaves_a_capture_that_replays_to_its_last_read(tmp_path):
    path = str(tmp_path / "killed.wtcap")
    proc = subprocess.Popen([sys.executable, "-m", "assistant", "monitor", FAULTY_SIM, "--json",
                             "--record", path], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL)
    printed = []
    try:
        while len(printed) < 150:
            line = proc.stdout.readline()
            assert line, "monitor ended early"
            printed.append(json.loads(line))
    finally:
        proc.kill()  # SIGKILL; TerminateProcess on Windows, as abrupt
        proc.wait(10)
        proc.stdout.close()
    code, out, err = run_cli("decode", "--json", "--file", path)
    assert code in (0, 2), err  # 2: the last record was cut off mid-write, and it says so
    decoded = jsonl(out)[:-1]
    # every event the killed process printed was recorded before it was printed
    assert without_t(decoded[:len(printed)]) == without_t(printed)
    code, out, err = run_cli("monitor", f"replay://{path}?speed=0", "--json")
    assert code == 0, err
    assert without_t(jsonl(out)[:len(printed)]) == without_t(printed)


# -- the reader's refusals -----------------------------------------------------------------------

def _capture_bytes(records=((RX, 1_000, b"\x7b" * 5),)) -> bytes:
    body = encode_header(make_header(port="x", mono_ns=0, wall_time=1000.0))
    return body + b"".join(RECORD.pack(k, m, len(d)) + d for k, m, d in records)


def test_a_cut_off_last_record_is_tolerated_and_said(tmp_path):
    p = tmp_path / "cut.wtcap"
    full = _capture_bytes(((RX, 1, b"abc"), (RX, 2, b"defgh")))
    p.write_bytes(full[:-2])
    with Capture(p) as cap:
        got = [r.data for r in cap.records()]
        assert got == [b"abc"] and cap.truncated and "cut off" in cap.truncation
    code, out, err = run_cli("decode", "--json", "--file", str(p))
    assert code == 2 and err.count("\n") == 1 and "cut off" in err
    assert jsonl(out)[-1]["bytes"] == 3


@pytest.mark.parametrize("content, words", [
    (b"\x7b\x00\x00 just bytes", "is not a wheeltec capture"),
    (b"", "is empty"),
    (b'{"format": "wheeltec-capture", "version": "3.0"}\n', "newer than this program reads"),
    # 2.0 is several ports (capture/format.py): its header must list them
    (b'{"format": "wheeltec-capture", "version": "2.0"}\n', "streams are not a list"),
    (b'{"format": "wheeltec-capture", "version": "1.0"', "header line never ends"),
    (b'{"format": "wheeltec-capture", "version": "1.0", oops}\n', "not valid JSON"),
])
def test_what_is_not_a_readable_capture_is_refused_in_one_line(tmp_path, content, words):
    p = tmp_path / "bad.wtcap"
    p.write_bytes(content)
    with pytest.raises((NotACapture, NewerCapture)) as e:
        Capture(p)
    assert words in str(e.value) and "\n" not in str(e.value)
    for argv in (("export", str(p), "--to", "csv"), ("monitor", f"replay://{p}")):
        code, _, err = run_cli(*argv)
        assert code == 2 and err.count("\n") == 1 and words in err, (argv, err)


def test_export_refuses_missing_files_directories_and_unwritable_output(tmp_path):
    code, _, err = run_cli("export", str(tmp_path / "none.wtcap"), "--to", "pcap")
    assert code == 2 and "No such file" in err and err.count("\n") == 1
    code, _, err = run_cli("export", str(tmp_path), "--to", "pcap")
    assert code == 2 and "directory" in err and err.count("\n") == 1
    p = tmp_path / "ok.wtcap"
    p.write_bytes(_capture_bytes())
    if os.path.exists("/dev/full"):
        # a device is not a file to export into: refused before anything is written
        code, _, err = run_cli("export", str(p), "--to", "pcap", "-o", "/dev/full")
        assert code == 2 and "cannot write '/dev/full'" in err and err.count("\n") == 1
    code, _, err = run_cli("export", str(p), "--to", "mcap", "-o", str(tmp_path / "no" / "x.mcap"))
    assert code == 2 and "cannot write" in err and err.count("\n") == 1
    code, _, err = run_cli("monitor", "sim://diff", "--duration", "0.1",
                           "--record", str(tmp_path / "no" / "x.wtcap"))
    assert code == 2 and "cannot write the capture" in err and err.count("\n") == 1


@pytest.mark.skipif(os.name != "posix",
                    reason="chmod cannot take the write permission of a folder away on Windows")
@pytest.mark.skipif(os.name == "posix" and os.geteuid() == 0,
                    reason="root may write anywhere; the permission cannot be refused")
def test_a_folder_without_write_permission_is_refused_before_the_port_opens(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        code, _, err = run_cli("monitor", "sim://diff", "--duration", "0.1",
                               "--record", str(folder / "x.wtcap"))
    finally:
        folder.chmod(0o700)
    assert code == 2 and "Permission denied" in err


def test_a_missing_mcap_package_is_one_clear_line(tmp_path, monkeypatch):
    p = tmp_path / "ok.wtcap"
    p.write_bytes(_capture_bytes())
    monkeypatch.setitem(sys.modules, "mcap.writer", None)  # import fails
    code, _, err = run_cli("export", str(p), "--to", "mcap")
    assert code == 2 and "pip install 'wheeltec-assistant[mcap]'" in err


# -- replay --------------------------------------------------------------------------------------

def _synthetic(path, events=()):
    """Reads of b'%d' every 100 ms for 2 s, a marker at 0.55 s, a gap from 1.0 to 1.3 s."""
    w = CaptureWriter(path, make_header(port="x", mono_ns=10**9, wall_time=5000.0))
    base = 10**9
    for i in range(20):
        t = base + i * 100_000_000
        w.write(RX, t, b"%02d" % i)
        if i == 5:
            w.event(t + 50_000_000, "marker", text="here")
        if i == 10:
            w.event(t, "lost", reason="unplugged")
            w.event(t + 300_000_000, "reconnected", device="x", gap_s=0.3)
    w.close()


def test_a_player_seeks_pauses_and_lists_markers_and_gaps(tmp_path):
    path = str(tmp_path / "s.wtcap")
    _synthetic(path)
    player = Player(path, speed=0)
    try:
        assert player.duration_s == pytest.approx(1.9)
        assert [(m.t_s, m.text) for m in player.markers] == [(pytest.approx(0.55), "here")]
        assert [(g.lost_s, g.back_s) for g in player.gaps] == [(pytest.approx(1.0), pytest.approx(1.3))]
        assert player.read(1000, 0) == b"".join(b"%02d" % i for i in range(20))
        assert player.finished
        player.seek(0.55)
        assert player.generation == 2 and not player.finished
        assert player.read(4, 0) == b"0607"
        stamps = player.stamps(b"0607")
        assert [(p, round(t, 3)) for p, t, _ in stamps] == [(b"06", 5000.6), (b"07", 5000.7)]
        player.pause()
        assert player.read(4, 0) == b""
        assert player.position_s == pytest.approx(0.7)
        player.play()
        assert player.read(2, 0) == b"08"
    finally:
        player.close()


def test_a_replay_takes_no_writes_and_says_so(tmp_path):
    path = str(tmp_path / "s.wtcap")
    _synthetic(path)
    port = serial.serial_for_url(f"replay://{path}?speed=0")
    try:
        with pytest.raises(ReplayWriteRefused) as e:
            port.write(b"\x7b")
        assert "replayed capture" in str(e.value) and "refused" in str(e.value)
    finally:
        port.close()
    notices = []

    class Listener(LinkListener):
        def on_notice(self, text):
            notices.append(str(text))

    link = Link(LineSettings(f"replay://{path}?speed=1"), Listener(), zero_on_close=False)
    link.send(b"\x7b\x00")
    link.run(0.3)
    assert any("not sent" in n and "replayed capture" in n for n in notices)


def test_replay_url_errors_are_plain(tmp_path):
    code, _, err = run_cli("monitor", f"replay://{tmp_path}/missing.wtcap", "--duration", "0.2")
    assert code == 2 and "cannot replay" in err and "No such file" in err
    assert err.count("\n") == 1
    code, _, err = run_cli("monitor", "replay://x.wtcap?loop=maybe", "--duration", "0.2")
    assert "loop must be 0 or 1" in err


def test_a_looping_replay_keeps_its_clock_going_forward(tmp_path):
    path = str(tmp_path / "s.wtcap")
    _synthetic(path)
    port = serial.serial_for_url(f"replay://{path}?speed=0&loop=1")
    try:
        port.timeout = 0
        data = b""
        while len(data) < 80:
            data += port.read(100)
        assert data[:80] == (b"".join(b"%02d" % i for i in range(20))) * 2
        monos = [m for _, _, m in port.recorded_reads(port.read(10))]
        assert monos == sorted(monos)
    finally:
        port.close()


# -- the black box -------------------------------------------------------------------------------

def _clock_at(seconds: float):
    """A monotonic clock standing at ``seconds`` (the box's "now"): stamps built back from the
    real clock went negative on a machine up for less than their span."""
    return lambda: round(seconds * 1e9)


def test_the_black_box_keeps_the_last_ten_minutes_within_its_bytes(tmp_path):
    now = 1200.5  # a machine up for 20 minutes
    box = BlackBox(max_bytes=1 << 20, clock_ns=_clock_at(now))
    link = Link(LineSettings("sim://diff"))
    frame = bytes(range(24))
    for i in range(1200 * 20):  # 20 minutes at 20 reads/s
        box.rx(link, now - 1200 + i / 20, frame)
    assert box.memory_bytes <= 1 << 20
    assert box.span_s <= 600 + 11  # a chunk's span of slack
    box.marker("kept")
    n = box.save(tmp_path / "box.wtcap", notes="after the fact")
    with Capture(tmp_path / "box.wtcap") as cap:
        records = list(cap.records())
        assert cap.header["source"] == "black box" and cap.header["notes"] == "after the fact"
        first = cap.wall(records[0].mono_ns)
        assert time.time() - first <= 600 + 1
    assert len(records) == n and records[-1].event == {"event": "marker", "text": "kept"}
    assert 11000 < sum(r.kind == RX for r in records) <= 12001
    assert all(r.data == frame for r in records if r.kind == RX)


def test_a_black_box_on_a_machine_booted_seconds_ago_keeps_all_it_heard(tmp_path):
    # its ten minutes reach back before the boot: nothing is cut, a stamp of 0 included
    box = BlackBox(clock_ns=_clock_at(3.0))
    link = Link(LineSettings("sim://diff"))
    for i in range(60):
        box.rx(link, i / 20, bytes([i]))
    assert box.save(tmp_path / "boot.wtcap") == 60
    with Capture(tmp_path / "boot.wtcap") as cap:
        assert [r.data for r in cap.records()] == [bytes([i]) for i in range(60)]


def test_a_black_box_bounded_in_bytes_drops_the_oldest(tmp_path):
    now = 100.5
    box = BlackBox(max_bytes=256 << 10, clock_ns=_clock_at(now))
    link = Link(LineSettings("sim://diff"))
    for i in range(2000):
        box.rx(link, now - 100 + i * 0.05, os.urandom(1024))  # incompressible
    assert box.memory_bytes <= 256 << 10
    box.save(tmp_path / "b.wtcap")
    with Capture(tmp_path / "b.wtcap") as cap:
        kept = [r for r in cap.records() if r.kind == RX]
    assert 100 < len(kept) < 400


def test_sim_record_captures_what_the_chassis_served(tmp_path):
    if os.name != "posix":
        pytest.skip("--pty needs POSIX")
    path = str(tmp_path / "sim.wtcap")
    proc = subprocess.Popen([sys.executable, "-m", "assistant", "sim", "--pty", "--rate", "100",
                             "--record", path], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                            text=True)
    try:
        pty = proc.stdout.readline().strip()
        code, out, err = run_cli("monitor", pty, "--duration", "0.5", "--json")
        assert code == 0, err
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)
        proc.stdout.close()
    live = jsonl(out)[-1]
    with Capture(path) as cap:
        records = list(cap.records())
        assert cap.header["source"] == "sim" and cap.header["model"] == "sim diff"
    sent = sum(len(r.data) for r in records if r.kind == RX)
    assert sent >= live["bytes"] > 0
    assert any(r.kind == TX for r in records)  # the monitor's stop frame, as the chassis got it
