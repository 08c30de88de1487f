"""Captures of several ports (format 2.0, issue 23.3): a stream id per record, the header's
streams, one stream read alone, replay of each stream, every export per stream; and the old
one-port captures (tests/data/single-stream-v1.wtcap, written by the recorder before 2.0)
read, replay and export exactly as before."""
from __future__ import annotations

import csv
import hashlib
import json
import os
import pathlib
import shutil
import struct

import pytest

from wire import command, uplink

from assistant.capture import (EVENT, RX, TX, Capture, CaptureError, CaptureWriter, Player,
                               ReplayEnded, ReplayError, export, open_capture, streams)
from assistant.capture.export import EXPORTERS
from assistant.capture.format import (RECORD, encode_record, make_streams_header, port_name,
                                      stream_names)

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")
OLD = os.path.join(DATA, "single-stream-v1.wtcap")
PORTS = ["/dev/ttyUSB0", "/dev/ttyUSB1"]
LINE = {"baud": 115200, "data_bits": 8, "parity": "none", "stop_bits": 1, "flow": "none"}
MONO0 = 5_000_000_000
N = 40  # uplink frames per port


def _frames(port: int) -> list[bytes]:
    """Port 0's frames have vx 1..N mm/s, port 1's vx 1001..1000+N: each says whose it is."""
    return [uplink(vx=1000 * port + k + 1) for k in range(N)]


@pytest.fixture(autouse=True)
def no_exit_guards(monkeypatch):
    import assistant.link
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


@pytest.fixture
def two(tmp_path):
    """A two-stream capture: each port N uplink frames at 100 Hz, two reads per frame, one
    command written to each, the ports interleaved in time as two live links make them."""
    path = tmp_path / "two.wtcap"
    header = make_streams_header([{"port": p, "device": p, "line": LINE, "dtr": True,
                                   "rts": False, "model": m} for p, m in zip(PORTS, ("diff", "mec"))],
                                 wall_time=1_700_000_000.0, mono_ns=MONO0)
    with CaptureWriter(path, header) as w:
        for s in (0, 1):
            w.write_raw(encode_record(EVENT, MONO0 + s, b'{"event":"open"}', s))
        for k in range(N):
            for s in (0, 1):
                frame = _frames(s)[k]
                t = MONO0 + 10_000_000 * (k + 1) + 3_000_000 * s
                w.write_raw(encode_record(RX, t, frame[:10], s))
                w.write_raw(encode_record(RX, t + 500_000, frame[10:], s))
            if k == 5:
                for s in (0, 1):
                    w.write_raw(encode_record(TX, MONO0 + 10_000_000 * k + 7, command(vx=100 * (s + 1)), s))
        for s in (0, 1):
            w.write_raw(encode_record(EVENT, MONO0 + 10_000_000 * (N + 2) + s, b'{"event":"close"}', s))
    return str(path)


def test_the_header_lists_the_streams_and_each_record_says_whose(two):
    with open_capture(two) as cap:
        assert cap.header["version"] == "2.0" and cap.multi
        assert [(s["id"], s["name"], s["port"], s["model"], s["line"]["baud"]) for s in cap.streams] \
            == [(0, "ttyUSB0", PORTS[0], "diff", 115200), (1, "ttyUSB1", PORTS[1], "mec", 115200)]
        records = list(cap.records())
    assert {r.kind for r in records} == {RX, TX, EVENT}  # the kind without the stream's bits
    for s in (0, 1):
        rx = b"".join(r.data for r in records if r.stream == s and r.kind == RX)
        assert rx == b"".join(_frames(s))
    assert not cap.damage


def test_one_stream_reads_as_a_capture_of_its_own(two):
    for s in (0, 1):
        with open_capture(two, s) as one:
            assert one.header["port"] == PORTS[s] and one.header["stream"] == s
            assert "streams" not in one.header
            records = list(one.records())
        assert {r.stream for r in records} == {s}
        assert b"".join(r.data for r in records if r.kind == RX) == b"".join(_frames(s))
        assert [r.data for r in records if r.kind == TX] == [command(vx=100 * (s + 1))]
    with pytest.raises(CaptureError, match="has no stream 2: it holds 2"):
        open_capture(two, 2)


def test_a_record_of_a_stream_the_header_does_not_list_is_damage(two, tmp_path):
    bad = tmp_path / "bad.wtcap"
    data = bytearray(pathlib.Path(two).read_bytes())
    at = data.index(b"\n") + 1
    data[at] = EVENT | 5 << 2  # stream 5 of 2
    bad.write_bytes(bytes(data))
    with open_capture(bad) as cap:
        assert list(cap.records()) == []
        assert "no record starts there" in cap.damage


def _replayed(path: str, stream: int | None) -> bytes:
    player = Player(path, speed=0, stream=stream)
    got = bytearray()
    try:
        while True:
            got += player.read(4096, timeout=1.0)
    except ReplayEnded:
        pass
    finally:
        player.close()
    return bytes(got)


def test_replay_yields_each_stream(two):
    listed = streams(two)
    assert [(s.id, s.name, s.port, s.model) for s in listed] == \
        [(0, "ttyUSB0", PORTS[0], "diff"), (1, "ttyUSB1", PORTS[1], "mec")]
    assert listed[1].url.endswith("?stream=1")
    for s in listed:
        assert _replayed(two, s.id) == b"".join(_frames(s.id))
    with pytest.raises(ReplayError, match=r"holds 2 ports; replay one at a time: \?stream=0"):
        Player(two)


def test_monitor_of_each_stream_counts_every_frame(two):
    from cli_run import run_cli
    urls = [s.url + "&speed=0" for s in streams(two)]
    code, out, err = run_cli("monitor", *urls, "--json")
    assert code == 0, err
    objs = [json.loads(line) for line in out.splitlines()]
    for s, url in enumerate(urls):
        vx = [round(o["vx"] * 1000) for o in objs if o["port"] == url and o["kind"] == "uplink"]
        assert vx == [1000 * s + k + 1 for k in range(N)]


def test_csv_export_writes_each_port_under_its_name(two, tmp_path):
    result = export(two, "csv", str(tmp_path / "out"))
    for s, name in enumerate(("ttyUSB0", "ttyUSB1")):
        path = tmp_path / f"out.{name}.uplink.csv"
        assert str(path) in result.paths
        with open(path, encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        assert [round(float(r["vx_m_s"]) * 1000) for r in rows] == [1000 * s + k + 1 for k in range(N)]
        assert (tmp_path / f"out.{name}.command.csv").exists()
    assert result.frames == {"ttyUSB0 uplink": N, "ttyUSB0 command": 1,
                             "ttyUSB1 uplink": N, "ttyUSB1 command": 1}


def test_pcap_export_writes_a_file_per_port(two, tmp_path):
    result = export(two, "pcap", str(tmp_path / "out.pcap"))
    assert result.paths == [str(tmp_path / "out.ttyUSB0.pcap"), str(tmp_path / "out.ttyUSB1.pcap")]
    for s, path in enumerate(result.paths):
        data = pathlib.Path(path).read_bytes()
        pos, rx = 24, bytearray()
        while pos < len(data):
            _, _, incl, _ = struct.unpack_from("<IIII", data, pos)
            packet = data[pos + 16:pos + 16 + incl]
            if packet[8] == 0x02:  # RTAC RX
                rx += packet[12:]
            pos += 16 + incl
        assert bytes(rx) == b"".join(_frames(s))


def test_mcap_export_puts_each_port_under_its_topic(two, tmp_path):
    pytest.importorskip("mcap")
    from mcap.reader import make_reader
    result = export(two, "mcap", str(tmp_path / "out.mcap"))
    assert result.paths == [str(tmp_path / "out.mcap")]
    with open(tmp_path / "out.mcap", "rb") as f:
        reader = make_reader(f)
        odom: dict[str, list[int]] = {}
        times = []
        for _, channel, message in reader.iter_messages(log_time_order=False):
            times.append(message.log_time)
            if channel.topic.endswith("/wheeltec/odom"):
                odom.setdefault(channel.topic, []).append(round(json.loads(message.data)["vx_m_s"] * 1000))
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert odom == {f"/{name}/wheeltec/odom": [1000 * s + k + 1 for k in range(N)]
                    for s, name in enumerate(("ttyUSB0", "ttyUSB1"))}
    assert times == sorted(times)  # the ports merged in time order
    assert json.loads(meta["capture"]["streams"])[1]["port"] == PORTS[1]
    assert meta["capture/ttyUSB1"]["port"] == PORTS[1]
    assert result.frames["/ttyUSB0/wheeltec/odom"] == N


# -- the old, one-port captures -----------------------------------------------------------------

def test_an_old_capture_still_reads():
    with open_capture(OLD) as cap:
        assert cap.header["version"] == "1.0" and not cap.multi
        assert [s["port"] for s in cap.streams] == ["sim://diff?rate=50"]
        kinds = [r.kind for r in cap.records()]
        assert {r.stream for r in cap.records()} == {0}
    assert (kinds.count(RX), kinds.count(TX), kinds.count(EVENT)) == (60, 25, 2)
    assert not cap.damage and not cap.truncated
    (only,) = streams(OLD)
    # the plain URL (no stream), which opens this very file on every system (a Windows path's
    # drive colon and backslashes are quoted in it)
    from assistant.capture.replay import parse_replay_url
    assert only.url.startswith("replay://") and "stream=" not in only.url
    assert parse_replay_url(only.url).path == OLD
    assert len(_replayed(OLD, None)) == len(_replayed(OLD, 0)) == 60 * 24


@pytest.mark.parametrize("to", ["csv", "pcap", "mcap"])
def test_a_one_port_capture_exports_byte_for_byte_as_the_writers_do(to, tmp_path):
    """The split layer leaves a 1.0 capture to the writer as it was: export() and the writer
    called directly (as export() did before 2.0) give the same bytes."""
    if to == "mcap":
        pytest.importorskip("mcap")
    capture = tmp_path / "old.wtcap"
    shutil.copy(OLD, capture)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    ext = {"csv": "", "pcap": ".pcap", "mcap": ".mcap"}[to]
    through = export(str(capture), to, str(tmp_path / "a" / f"x{ext}"))
    with Capture(capture) as cap:
        direct = EXPORTERS[to](cap, str(tmp_path / "b" / f"x{ext}"))
    assert [os.path.basename(p) for p in through.paths] == \
        [os.path.basename(p) for p in direct.paths] and through.paths

    def digest(paths):
        return [hashlib.sha256(pathlib.Path(p).read_bytes()).hexdigest() for p in paths]
    assert digest(through.paths) == digest(direct.paths)
    assert through.frames == direct.frames and through.reads == direct.reads


def test_one_port_is_still_written_as_format_1(tmp_path):
    """``monitor --record`` of one port keeps writing 1.0, which every reader of 1.x reads."""
    from cli_run import run_cli
    path = tmp_path / "one.wtcap"
    code, _, err = run_cli("monitor", "sim://diff?rate=50", "--duration", "0.3",
                           "--record", str(path))
    assert code == 0, err
    head = path.read_bytes().split(b"\n", 1)[0]
    assert json.loads(head)["version"] == "1.0" and b"streams" not in head
    with open(path, "rb") as f:
        f.readline()
        kind = RECORD.unpack(f.read(RECORD.size))[0]
    assert kind in (RX, TX, EVENT)


def test_port_names_are_short_unique_and_safe():
    assert port_name("/dev/ttyUSB0") == "ttyUSB0"
    assert port_name("/dev/pts/5") == "pts5"
    assert port_name("COM7") == "COM7"
    assert port_name("sim://diff?rate=50") == "sim_diff"
    assert port_name("replay:///tmp/run.wtcap?stream=1") == "run_1"
    assert stream_names(["sim://diff", "sim://diff?rate=5", "/dev/ttyS0"]) == \
        ["sim_diff", "sim_diff_2", "ttyS0"]


def test_decode_of_a_capture_of_several_ports_takes_one(two):
    from cli_run import run_cli
    code, _, err = run_cli("decode", "--file", two, "--json")
    assert code == 2 and "holds 2 ports; decode one at a time: --stream 0" in err
    code, out, err = run_cli("decode", "--file", two, "--json", "--stream", "1")
    assert code == 0, err
    vx = [round(json.loads(line)["vx"] * 1000) for line in out.splitlines()
          if json.loads(line).get("kind") == "uplink"]
    assert vx == [1000 + k + 1 for k in range(N)]
