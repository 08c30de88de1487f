"""The Wireshark dissector (assistant/wireshark/wheeltec.lua) and the pcap it reads: a capture
with every frame type, every command mode and every fault, exported to pcap and read by
tshark, shows the frames, bad frames and stray bytes our own decoder finds, field for field.

The tshark tests are skipped, saying so, where tshark is not installed (apt-get install tshark).
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import random
import re
import shutil
import struct
import subprocess
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from assistant.capture import EVENT, RX, TX, Capture, CaptureWriter, make_header
from assistant.capture.export import decoded_reads, export
from assistant.protocol import COMMAND, RECHARGE, ULTRASONIC, UPLINK, bcc, decoding_spec, encode
from assistant.protocol.codec import raw_values
from assistant.protocol.fields import (COMMAND_BUZZER, COMMAND_DOCKING, COMMAND_LIGHTS,
                                       COMMAND_RECHARGE)
from assistant.wireshark import generate, plugin_file, plugin_text
from assistant.wireshark.cli import personal_plugin_dir
from cli_run import run_cli

TSHARK = shutil.which("tshark")
needs_tshark = pytest.mark.skipif(TSHARK is None, reason="tshark is not installed (apt-get "
                                  "install tshark): the dissector was not run")
MS = 1_000_000  # ns
T0 = 10**9
MANUAL_UP = bytes.fromhex("7B 00 00 9B 00 00 FF DF 00 60 00 0C 40 A8 FF FD 00 06 00 1E 5B 87 82 7D")


def _bad(frame: bytes) -> bytes:
    """The frame with a wrong BCC."""
    return frame[:-2] + bytes([frame[-2] ^ 0x55]) + frame[-1:]


def _command(mode: int, body: bytes) -> bytes:
    """A command frame of any mode, bytes 2-8 as given."""
    head = bytes([0x7B, mode]) + body
    return head + bytes([bcc(head), 0x7D])


def every_frame_and_fault(path: str) -> None:
    """A capture with each uplink frame type and command mode, frames split across two and
    three reads, several in one read, bad BCCs, stray bytes, a marker, the link lost half-way
    through a frame and back after a gap, a DTR change, a quiet line holding a lone header."""
    w = CaptureWriter(path, make_header(port="/dev/ttyUSB0", mono_ns=T0, wall_time=1_700_000_000.0,
                                        dtr=True, rts=False))

    def at(ms: float) -> int:
        return T0 + int(ms * MS)

    up = MANUAL_UP
    up123 = encode(UPLINK, {"vx": 0.123, "vy": -0.5, "vz": 1.0, "ax": 0.1, "az": 9.8, "gz": -0.2,
                            "battery": 24.5, "flag_stop": 1})  # 0x7B inside (vx = 00 7B)
    charge = encode(RECHARGE, {"charge_current": 1.5, "ir_receivers": 3, "charging": 1,
                               "recharge_mode": 1})
    sonic = encode(ULTRASONIC, {"distance1": 0.25, "distance3": 1.2, "distance6": 3.0,
                                "faults": 0x80000001})
    stop = encode(COMMAND, {})
    w.event(at(0), "open", url="/dev/ttyUSB0", device="/dev/ttyUSB0", settings="115200 8N1",
            baud=115200, dtr=True, rts=False)
    w.write(RX, at(10), b"WHEELTEC boot\r\n")
    w.write(RX, at(20), up[:10])
    w.write(RX, at(22), up[10:])
    w.write(TX, at(30), encode(COMMAND, {"vx": 0.1}))
    w.write(RX, at(50), up123 + charge + sonic)
    w.write(TX, at(60), encode(COMMAND_RECHARGE, {"mode": 1, "vx": -0.1}))
    w.write(TX, at(70), encode(COMMAND_RECHARGE, {"mode": 2}))
    w.write(TX, at(80), encode(COMMAND_DOCKING, {"mode": 3, "dock_vx": -0.1, "dock_vz": 0.2}))
    lights = encode(COMMAND_LIGHTS, {"mode": 4, "flag": 1, "r": 255, "g": 128, "b": 0})
    w.write(TX, at(90), lights[:4])
    w.write(TX, at(91), lights[4:])
    w.write(RX, at(100), up[:5])
    w.write(RX, at(101), up[5:17])
    w.write(RX, at(102), up[17:] + charge[:3])
    w.write(RX, at(103), charge[3:])
    w.write(TX, at(120), encode(COMMAND_BUZZER, {"mode": 0x0F, "buzzer": 0xF0}))
    w.write(TX, at(130), _command(7, bytes([1, 2, 3, 4, 5, 6, 7])))  # a mode nobody knows
    w.write(TX, at(140), _bad(stop) + b"\x55\xaa" + stop)
    w.write(RX, at(150), _bad(up))
    # a bad status frame with a bad recharge candidate inside it: one bad frame, not two
    nested = bytearray(up)
    nested[2:10] = bytes([0x7C, 1, 2, 3, 4, 5, 0x00, 0x7F])
    nested[22] = bcc(nested[:22])
    w.write(RX, at(160), _bad(bytes(nested)))
    w.write(RX, at(200), b"\x00\x7c" + _bad(charge) + b"\xfa\xfc" + up)
    w.event(at(210), "marker", text="wheel slipped 打滑")
    w.write(RX, at(250), up[:12])  # half a frame, then the link is lost: it is stray
    w.event(at(260), "lost", reason="device unplugged")
    w.event(at(1260), "reconnected", device="/dev/ttyUSB0", gap_s=1.0)
    w.write(RX, at(1270), up + charge)
    w.event(at(1280), "modem", line="dtr", on=False)
    w.write(TX, at(1290), encode(COMMAND, {"vx": 0.2, "vz": 0.5}))
    w.write(RX, at(1300), b"\x7b")  # a lone header, then 0.5 s of quiet: flushed as stray
    w.write(RX, at(1800), sonic + _bad(sonic) + up123)
    w.event(at(2000), "close", reason="closed by the user")
    w.close()


def random_stream(path: str, seed: int, reads: int = 1500) -> None:
    """Frames of every type, corrupted bytes, noise and cut frames in random reads, quiet
    stretches and lost links: the parser's every path, many times."""
    rng = random.Random(seed)
    w = CaptureWriter(path, make_header(port="x", mono_ns=T0, wall_time=1_700_000_000.0))
    pieces = {RX: bytearray(), TX: bytearray()}

    def frame(kind: int) -> bytes:
        if kind == TX:
            spec, mode = rng.choice([(COMMAND, 0), (COMMAND_RECHARGE, 1), (COMMAND_RECHARGE, 2),
                                     (COMMAND_DOCKING, 3), (COMMAND_LIGHTS, 4),
                                     (COMMAND_BUZZER, 0x0F)])
            values = {f.name: rng.randint(*f.raw_range) / f.divisor if f.scaled
                      else rng.randint(*f.raw_range) for f in spec.value_fields}
            values["mode"] = mode
            data = encode(spec, values)
        else:
            spec = rng.choice([UPLINK, UPLINK, RECHARGE, ULTRASONIC])
            values = {f.name: rng.randint(*f.raw_range) / f.divisor if f.scaled
                      else rng.randint(*f.raw_range) for f in spec.value_fields}
            data = encode(spec, values)
        roll = rng.random()
        if roll < 0.08:
            return _bad(data)
        if roll < 0.12:
            return data[:rng.randint(1, len(data) - 1)]  # cut short
        if roll < 0.16:
            return bytes(rng.choice([0x7B, 0x7C, 0x7D, 0xFA, 0xFC, 0x00, 0x41])
                         for _ in range(rng.randint(1, 30)))  # noise full of frame bytes
        return data

    t = T0
    for _ in range(reads):
        kind = RX if rng.random() < 0.7 else TX
        while len(pieces[kind]) < 64:
            pieces[kind] += frame(kind)
        n = rng.choice([1, 2, 3, 7, 11, 24, 40])
        data, pieces[kind][:n] = bytes(pieces[kind][:n]), b""
        roll = rng.random()
        t += rng.choice([1, 2, 5]) * MS
        if roll < 0.01:
            t += 400 * MS  # the line goes quiet
        elif roll < 0.015:
            w.event(t, "lost", reason="unplugged")
            t += 300 * MS
            w.event(t, "reconnected", device="x", gap_s=0.3)
        elif roll < 0.02:
            w.event(t, "marker", text=f"marker at {t}")
        w.write(kind, t, data)
    w.event(t + MS, "close", reason="done")
    w.close()


# -- what our own decoder makes of a capture --------------------------------------------------

@dataclass
class Decoded:
    """Per direction ("rx", "tx"): frames and bad frames by stream offset, each with the
    packet it is shown in and its fields by display-filter name; stray runs (merged)."""

    frames: dict = field(default_factory=lambda: {"rx": {}, "tx": {}})
    bad: dict = field(default_factory=lambda: {"rx": {}, "tx": {}})
    stray: dict = field(default_factory=lambda: {"rx": [], "tx": []})


def _fields(spec, data: bytes) -> dict:
    table = decoding_spec(spec, data)
    raw = raw_values(table, data)
    return table.name, {generate.abbrev(table, f): f.si(raw[f.name]) for f in table.fields}


def _merged(runs: list[tuple[int, bytes]]) -> list[tuple[int, bytes]]:
    out: list[tuple[int, bytes]] = []
    for off, data in sorted(runs):
        if out and out[-1][0] + len(out[-1][1]) == off:
            out[-1] = (out[-1][0], out[-1][1] + data)
        else:
            out.append((off, data))
    return out


def ours(path: str) -> Decoded:
    """The capture as ``decode --file`` reads it (capture.export.decoded_reads, read by read,
    flushed where the link flushes), each event at the packet of the record it came with: a
    packet per record (export_pcap writes one per read, write and event)."""
    got = Decoded()
    with Capture(path) as cap:
        records = list(cap.records())
        for side, commands in (("rx", False), ("tx", True)):
            i = 0  # the next real record
            strays = []
            for rec, _, batch in decoded_reads(cap, commands=commands):
                real = i < len(records) and rec == records[i]
                packet = i + 1  # a flush is shown in the packet of the record that caused it
                if real:
                    i += 1
                if batch is None:
                    continue
                for ev in batch.events():
                    if ev.kind == "frame":
                        got.frames[side][ev.offset] = (packet, *_fields(ev.spec, ev.data))
                    elif ev.kind == "bad_checksum":
                        name, values = _fields(ev.spec, ev.data)
                        got.bad[side][ev.offset] = (name, values, ev.expected)
                    else:
                        strays.append((ev.offset, ev.data))
            got.stray[side] = _merged(strays)
    return got


# -- what tshark shows -----------------------------------------------------------------------

def run_tshark(pcap: str, home: Path, *args: str, plugin: str | None = None) -> str:
    """tshark with the dissector loaded (and none from the user's folders: HOME is a
    temporary one), its output; a Lua error in any packet fails."""
    env = dict(os.environ, HOME=str(home), XDG_CONFIG_HOME=str(home / ".config"),
               APPDATA=str(home))
    load = ["-X", f"lua_script:{plugin or plugin_file()}"] if plugin != "" else []
    r = subprocess.run([TSHARK, "-n", *load, "-r", pcap, *args], capture_output=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr.decode(errors="replace")
    out = r.stdout.decode("utf-8")
    assert "Lua Error" not in out and "Lua Error" not in r.stderr.decode(errors="replace")
    return out


def _value(show: str, scaled: bool):
    return float(show) if scaled else int(show, 0)


def dissected(pdml: str, kinds: list[int]) -> Decoded:
    """What the dissector showed, in the shape of ``ours``."""
    got = Decoded()
    strays = {"rx": [], "tx": []}
    scaled = {g: kind == "double" for g, kind in
              ((a, k) for a, _, k in ((generate.abbrev(s, f), f, generate._field_kind(f))
                                      for s in generate.tables() for f in s.fields))}
    for number, packet in enumerate(ET.fromstring(pdml).iter("packet"), start=1):
        proto = next((p for p in packet.iter("proto") if p.get("name") == "wheeltec"), None)
        assert proto is not None, f"packet {number} was not dissected"
        for node in proto.findall("field"):
            name = node.get("name")
            kids = {k.get("name"): k for k in node.iter("field") if k is not node}
            side = kids["wheeltec.direction"].get("show") if "wheeltec.direction" in kids else None
            if side and kinds[number - 1] != EVENT:  # in a read's or write's packet: its own
                assert side == {RX: "rx", TX: "tx"}[kinds[number - 1]]
            if name == "wheeltec.frame":
                offset = int(kids["wheeltec.offset"].get("show"))
                values = {k: _value(v.get("show"), scaled[k]) for k, v in kids.items() if k in scaled}
                if kids["wheeltec.bcc_ok"].get("show") == "1":
                    got.frames[side][offset] = (number, node.get("show"), values)
                else:
                    expected = int(kids["wheeltec.bcc_expected"].get("show"), 0)
                    got.bad[side][offset] = (node.get("show"), values, expected, number)
            elif name == "wheeltec.stray":
                offset = int(kids["wheeltec.offset"].get("show"))
                data = bytes.fromhex(node.get("value"))
                assert int(kids["wheeltec.stray_len"].get("show")) == len(data)
                strays[side].append((offset, data))
    got.stray = {side: _merged(runs) for side, runs in strays.items()}
    return got


def _close(a: dict, b: dict) -> bool:
    if a.keys() != b.keys():
        return False
    return all(math.isclose(a[k], b[k], rel_tol=1e-13, abs_tol=1e-15) if isinstance(a[k], float)
               else a[k] == b[k] for k in a)


def assert_same(tshark_saw: Decoded, decoder_saw: Decoded) -> None:
    for side in ("rx", "tx"):
        got, want = tshark_saw.frames[side], decoder_saw.frames[side]
        assert sorted(got) == sorted(want), side
        for off, (packet, name, values) in want.items():
            g_packet, g_name, g_values = got[off]
            assert (g_packet, g_name) == (packet, name), (side, off)
            assert _close(g_values, values), (side, off, g_values, values)
        got, want = tshark_saw.bad[side], decoder_saw.bad[side]
        assert sorted(got) == sorted(want), side
        for off, (name, values, expected) in want.items():
            g_name, g_values, g_expected, _ = got[off]
            assert (g_name, g_expected) == (name, expected) and _close(g_values, values)
        assert tshark_saw.stray[side] == decoder_saw.stray[side], side


def _kinds(path: str) -> list[int]:
    with Capture(path) as cap:
        return [r.kind for r in cap.records()]


@pytest.fixture(scope="module")
def every(tmp_path_factory):
    """The capture with every frame and fault, its pcap and tshark's PDML of it."""
    d = tmp_path_factory.mktemp("wireshark")
    path = str(d / "every.wtcap")
    every_frame_and_fault(path)
    pcap = str(d / "every.pcap")
    export(path, "pcap", pcap)
    pdml = run_tshark(pcap, d, "-T", "pdml") if TSHARK else ""
    return path, pcap, pdml, d


# -- the shipped file ------------------------------------------------------------------------

def test_the_shipped_dissector_holds_the_tables_fields_py_makes():
    text = plugin_text()
    assert generate.spliced(text) == text, \
        "wheeltec.lua is stale: run python -m assistant.wireshark.generate"
    assert generate.main(["--check"]) == 0


def test_a_changed_field_table_makes_the_shipped_file_stale(monkeypatch, capsys):
    battery = UPLINK.field("battery")
    changed = dataclasses.replace(UPLINK, fields=tuple(
        dataclasses.replace(f, divisor=100) if f is battery else f for f in UPLINK.fields))
    real = generate.tables()
    monkeypatch.setattr(generate, "tables", lambda: [changed if s is UPLINK else s for s in real])
    assert generate.spliced(plugin_text()) != plugin_text()
    assert generate.main(["--check"]) == 1
    assert "stale" in capsys.readouterr().err


def test_the_package_data_ships_the_dissector():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    root = Path(__file__).resolve().parent.parent
    config = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))
    assert generate.PLUGIN.name in config["tool"]["setuptools"]["package-data"]["assistant.wireshark"]
    assert "wireshark/*.lua" in (root / "packaging" / "wheeltec-assistant.spec").read_text("utf-8")


# -- wireshark-plugin --------------------------------------------------------------------------

def test_wireshark_plugin_prints_the_dissector():
    code, out, err = run_cli("wireshark-plugin")
    assert code == 0, err
    assert out == plugin_text()


def test_wireshark_plugin_install_writes_it_into_the_folder_given(tmp_path):
    folder = tmp_path / "a" / "plugins"
    code, out, err = run_cli("wireshark-plugin", "--install", "--dir", str(folder))
    assert code == 0, err
    assert (folder / "wheeltec.lua").read_text(encoding="utf-8") == plugin_text()
    assert f"wrote {folder / 'wheeltec.lua'}" in out
    code, _, err = run_cli("wireshark-plugin", "--install", "--dir", str(folder))  # again
    assert code == 0, err
    assert sorted(os.listdir(folder)) == ["wheeltec.lua"]


def test_the_personal_plugin_folder_of_each_platform():
    assert personal_plugin_dir("linux", {"HOME": "/home/ann"}) == \
        os.path.join("/home/ann", ".local", "lib", "wireshark", "plugins")
    assert personal_plugin_dir("darwin", {"HOME": "/Users/ann"}) == \
        os.path.join("/Users/ann", ".local", "lib", "wireshark", "plugins")
    assert personal_plugin_dir("win32", {"APPDATA": r"C:\Users\ann\AppData\Roaming"}) == \
        os.path.join(r"C:\Users\ann\AppData\Roaming", "Wireshark", "plugins")


def test_wireshark_plugin_refuses_what_it_cannot_do_in_one_line(tmp_path):
    code, _, err = run_cli("wireshark-plugin", "--dir", str(tmp_path))
    assert code == 2 and err.count("\n") == 1 and "--dir goes with --install" in err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code, _, err = run_cli("wireshark-plugin", "--install", "--dir", str(blocker / "plugins"))
    assert code == 4 and err.count("\n") == 1 and "cannot write" in err, err


# -- the pcap's packets --------------------------------------------------------------------------

def _packets(data: bytes) -> list[tuple[int, int, bytes]]:
    """(event type, control lines, payload) of each packet, read with struct alone."""
    pos, out = 24, []
    while pos < len(data):
        incl = struct.unpack_from("<I", data, pos + 8)[0]
        _, _, ev, lines, _ = struct.unpack_from(">IIBBH", data, pos + 16)
        out.append((ev, lines, data[pos + 28:pos + 16 + incl]))
        pos += 16 + incl
    assert pos == len(data)
    return out


def test_every_event_is_a_packet_whose_payload_is_its_json(every):
    path, pcap, _, _ = every
    packets = _packets(Path(pcap).read_bytes())
    with Capture(path) as cap:
        records = list(cap.records())
    assert len(packets) == len(records)
    for (ev, _, payload), rec in zip(packets, records):
        if rec.kind == EVENT:
            assert json.loads(payload.decode("utf-8")) == rec.event
            assert ev == (0x05 if rec.event["event"] == "lost" else 0x00)
        else:
            assert (ev, payload) == ((0x02 if rec.kind == RX else 0x01), rec.data)
    marker = next(p for p, r in zip(packets, records) if r.kind == EVENT
                  and r.event["event"] == "marker")
    assert "打滑".encode() in marker[2]  # readable in the byte pane, not \\u escapes
    dtr = [lines & 0x10 for _, lines, _ in packets]
    at = next(i for i, r in enumerate(records) if r.kind == EVENT and r.event["event"] == "modem")
    assert all(dtr[:at]) and not any(dtr[at:])  # the DTR change, from its packet on


def test_the_pcap_export_says_how_many_packets_of_each_kind_it_wrote(every, tmp_path):
    path, _, _, _ = every
    code, out, err = run_cli("export", path, "--to", "pcap", "-o", str(tmp_path / "x.pcap"))
    assert code == 0, err
    kinds = _kinds(path)
    rx, tx, ev = kinds.count(RX), kinds.count(TX), kinds.count(EVENT)
    assert out.splitlines()[-1] == f"{rx + tx + ev} packets: {rx} reads, {tx} writes, {ev} events"
    assert len(_packets((tmp_path / "x.pcap").read_bytes())) == rx + tx + ev


# -- tshark ----------------------------------------------------------------------------------------

@needs_tshark
def test_tshark_shows_every_frame_bad_frame_and_stray_byte_our_decoder_finds(every):
    path, _, pdml, _ = every
    want = ours(path)
    # the capture has what it is for: every table, bad frames and strays both ways
    assert {name for _, name, _ in want.frames["rx"].values()} == {"uplink", "recharge",
                                                                     "ultrasonic"}
    assert {name for _, name, _ in want.frames["tx"].values()} == {
        "command", "command_recharge", "command_docking", "command_lights", "command_buzzer",
        "command_raw"}
    assert {name for name, _, _ in want.bad["rx"].values()} == {"uplink", "recharge",
                                                                  "ultrasonic"}
    assert want.bad["tx"] and want.stray["rx"] and want.stray["tx"]
    nested = [off for off, (name, _, _) in want.bad["rx"].items() if name == "uplink"
              and any(o == off + 2 for o in want.bad["rx"])]
    assert not nested  # the recharge candidate inside the bad frame is part of it
    assert_same(dissected(pdml, _kinds(path)), want)


@needs_tshark
def test_frames_split_across_reads_are_shown_reassembled_where_their_last_byte_came(every):
    path, _, pdml, _ = every
    kinds = _kinds(path)
    saw = dissected(pdml, kinds)
    # the manual's frame at offset 15 came in two reads (packets 3 and 4), the one after the
    # first recharge frame in three (packets 12, 13, 14): shown in the last, from them all
    packets = list(ET.fromstring(pdml).iter("packet"))
    split = {}
    for number, packet in enumerate(packets, start=1):
        for node in packet.iter("field"):
            if node.get("name") == "wheeltec.frame":
                froms = [int(k.get("show")) for k in node.iter("field")
                         if k.get("name") == "wheeltec.from_packet"]
                if froms:
                    split[int(next(k.get("show") for k in node.iter("field")
                                   if k.get("name") == "wheeltec.offset"))] = (number, froms)
    assert split[15] == (4, [3, 4])
    assert saw.frames["rx"][15][2]["wheeltec.vx"] == 0.155
    three = [v for v in split.values() if len(v[1]) == 3]
    assert three == [(14, [12, 13, 14])]


@needs_tshark
def test_the_filter_bcc_ok_0_selects_exactly_the_packets_with_bad_frames(every):
    path, pcap, pdml, home = every
    saw = dissected(pdml, _kinds(path))
    bad_packets = sorted({v[3] for side in ("rx", "tx") for v in saw.bad[side].values()})
    out = run_tshark(pcap, home, "-Y", "wheeltec.bcc_ok == 0", "-T", "fields",
                     "-e", "frame.number", "-e", "wheeltec.bcc_ok")
    rows = [line.split("\t") for line in out.splitlines()]
    assert [int(n) for n, _ in rows] == bad_packets
    want = ours(path)
    assert sum(oks.split(",").count("0") for _, oks in rows) == \
        len(want.bad["rx"]) + len(want.bad["tx"])
    good = run_tshark(pcap, home, "-Y", "wheeltec.bcc_ok == 1 && !(wheeltec.bcc_ok == 0)",
                      "-T", "fields", "-e", "frame.number")
    assert not set(map(int, good.split())) & set(bad_packets)


@needs_tshark
def test_fields_filter_by_name_in_si_units(every):
    _, pcap, _, home = every
    out = run_tshark(pcap, home, "-Y", "wheeltec.vx == 0.155", "-T", "fields",
                     "-e", "wheeltec.vx", "-e", "wheeltec.battery", "-e", "wheeltec.az")
    first = out.splitlines()[0].split("\t")
    assert first[0].split(",")[0] == "0.155" and first[1].split(",")[0] == "23.431"
    assert math.isclose(float(first[2].split(",")[0]), 16552 / 1672, rel_tol=1e-13)
    cmd = run_tshark(pcap, home, "-Y", "wheeltec.command.vz == 0.5", "-T", "fields",
                     "-e", "wheeltec.command.vx", "-e", "wheeltec.command.mode")
    assert cmd.split() == ["0.2", "0"]


@needs_tshark
def test_markers_gaps_and_port_events_are_shown(every):
    path, pcap, _, home = every
    out = run_tshark(pcap, home, "-Y", "wheeltec.event", "-T", "fields", "-E", "occurrence=f",
                     "-e", "wheeltec.event", "-e", "wheeltec.event.text", "-e",
                     "wheeltec.event.reason", "-e", "wheeltec.event.gap", "-e",
                     "wheeltec.event.line", "-e", "wheeltec.event.on")
    rows = [line.split("\t") for line in out.splitlines()]
    assert [r[0] for r in rows] == ["open", "marker", "lost", "reconnected", "modem", "close"]
    assert rows[1][1] == "wheel slipped 打滑"
    assert rows[2][2] == "device unplugged"
    assert float(rows[3][3]) == 1.0
    assert rows[4][4:] == ["dtr", "0"]
    assert rows[5][2] == "closed by the user"
    # the lost link flushed the half frame held before it; the quiet line the lone header
    flushes = run_tshark(pcap, home, "-Y", "wheeltec.flush", "-T", "fields", "-E", "occurrence=f", "-e",
                         "frame.number", "-e", "wheeltec.flush", "-e", "wheeltec.stray_len")
    kinds = _kinds(path)
    with Capture(path) as cap:
        recs = list(cap.records())
    lost = next(i for i, r in enumerate(recs, 1) if r.kind == EVENT and r.event["event"] == "lost")
    quiet = next(i for i, r in enumerate(recs, 1) if r.kind == RX and r.data[:1] == b"\xfa"
                 and r.mono_ns > T0 + 1500 * MS)
    assert flushes.splitlines() == [f"{lost}\tevent\t12", f"{quiet}\tquiet\t1"]
    assert kinds[quiet - 1] == RX
    experts = run_tshark(pcap, home, "-q", "-z", "expert,comment")
    assert "wheel slipped 打滑" in experts


@needs_tshark
def test_two_passes_point_the_first_reads_of_a_split_frame_to_where_it_is_shown(every):
    _, pcap, _, home = every
    out = run_tshark(pcap, home, "-2", "-Y", "wheeltec.shown_in", "-T", "fields",
                     "-e", "frame.number", "-e", "wheeltec.shown_in")
    rows = dict(line.split("\t") for line in out.splitlines())
    assert rows["3"] == "4" and rows["12"] == "14" and rows["13"] == "14"


@needs_tshark
def test_the_trees_words_in_chinese_with_the_preference(every):
    _, pcap, _, home = every
    out = run_tshark(pcap, home, "-o", "wheeltec.lang:2", "-V", "-Y", "frame.number == 4")
    assert "上行状态帧" in out and "X 轴速度: 0.155 m/s" in out
    # the tree shows as many decimals as the pane (one step of the field), not %.10g
    assert re.search(r"Z 轴加速度: -?\d+\.\d{4} m/s² \(原始值 -?\d+ LSB\)", out), out
    # every word of every packet, the second pass's pointers to split frames included: no
    # Lua error (run_tshark fails on one), and no English word left where Chinese is said
    out = run_tshark(pcap, home, "-o", "wheeltec.lang:2", "-2", "-V")
    assert "属于上行状态帧（偏移 15），见第 4 个分组" in out
    assert "uplink status frame" not in out and "stray bytes at" not in out
    # the dissector's own fields too (a ProtoField's name is registered in English once)
    for english in ("Direction:", "Stream offset:", "Stray byte count:", "BCC expected:",
                    "Bytes from packet:", "Event JSON:", "Marker text:", "Reason:"):
        assert english not in out, english
    assert "方向：rx（主机接收）" in out and "数据流偏移：" in out and "事件 JSON：" in out


@needs_tshark
def test_a_random_stream_of_every_fault_is_read_as_our_decoder_reads_it(tmp_path):
    path = str(tmp_path / "random.wtcap")
    random_stream(path, seed=24)
    pcap = str(tmp_path / "random.pcap")
    export(path, "pcap", pcap)
    want = ours(path)
    assert len(want.bad["rx"]) > 20 and len(want.bad["tx"]) > 5 and len(want.frames["rx"]) > 300
    assert_same(dissected(run_tshark(pcap, tmp_path, "-T", "pdml"), _kinds(path)), want)


@needs_tshark
def test_the_installed_plugin_is_loaded_from_the_personal_folder(every, tmp_path):
    _, pcap, _, _ = every
    env_home = tmp_path
    code, _, err = run_cli("wireshark-plugin", "--install", "--dir",
                           personal_plugin_dir("linux", {"HOME": str(env_home)}))
    assert code == 0, err
    out = run_tshark(pcap, env_home, "-Y", "wheeltec.vx", "-T", "fields", "-e", "frame.number",
                     plugin="")
    assert out.split()[:1] == ["4"]
