"""Command frames decode by their mode (issue 15, point 5): what bytes 2-8 mean in mode 4 (RGB),
3 (docking speeds), 0x0F (buzzer) and an unknown mode, everywhere a command is shown: decode
--commands (text and JSON), the send box, the hex pane's TX lines, and the CSV/MCAP exports.
Expected bytes are written out by hand or built with struct and XOR (tests/wire.py)."""
from __future__ import annotations

import csv
import io
import json
import sys
import time

import pytest
from wire import MANUAL_COMMAND, command, xor_all

from assistant.cli import main
from assistant.protocol import COMMAND, COMMAND_VARIANTS, command_spec
from assistant.protocol.fields import SUMMARY_GROUPS

RGB = bytes.fromhex("7B 04 01 FF 00 00 00 00 00 81 7D")  # red, as a real client writes it
DOCKING = bytes.fromhex("7B 03 00 00 64 00 00 00 C8 D4 7D")  # X 100 mm/s, Z 200 mrad/s
BUZZER = bytes.fromhex("7B 0F F0 00 00 00 00 00 00 84 7D")
UNKNOWN = bytes.fromhex("7B 09 01 02 03 04 05 06 07 72 7D")
DEFAULT_LIGHTS = bytes.fromhex("7B 04 00 00 00 00 00 00 00 7F 7D")


def test_the_frames_here_are_valid():
    for frame in (RGB, DOCKING, BUZZER, UNKNOWN, DEFAULT_LIGHTS):
        assert frame[9] == xor_all(frame[:9]) and frame[10] == 0x7D


def run(*argv: str) -> str:
    out = io.StringIO()
    assert main(list(argv), out=out, stdin=io.StringIO("")) == 0
    return out.getvalue()


def decode_json(frame: bytes) -> dict:
    first, summary = [json.loads(line) for line in run(
        "decode", "--commands", "--json", frame.hex()).splitlines()]
    assert summary["frames"] == {"command": 1}
    return first


def field_rows(text: str) -> dict[str, str]:
    """The annotation's field lines by their byte span ('3', '3-4')."""
    return {line.split()[0]: line for line in text.splitlines()
            if line[:2] == "  " and line[2:3].isdigit()}  # not the explanations below them


# -- decode --commands ------------------------------------------------------------------------

def test_the_rgb_frame_decodes_as_mode_4_red_and_not_as_velocities():
    assert decode_json(RGB) == {"kind": "command", "offset": 0, "mode": 4, "flag": 1,
                                "r": 255, "g": 0, "b": 0}
    text = run("decode", "--commands", RGB.hex(" "))
    rows = field_rows(text)
    assert "lights" in text.splitlines()[0]
    assert "4" in rows["1"] and "RGB" in rows["1"]
    assert "set colour" in rows["2"]
    assert "FF" in rows["3"] and "red" in rows["3"] and "255" in rows["3"]
    assert "green" in rows["4"] and rows["4"].split()[1] == "00"
    assert "blue" in rows["5"] and rows["5"].split()[1] == "00"
    assert "velocity" not in text and "mm/s" not in text and "-256" not in text
    brief = run("decode", "--commands", "--brief", RGB.hex())
    assert "mode=4, flag=1, r=255, g=0, b=0" in brief and "vx" not in brief
    zh = run("decode", "--commands", "--lang", "zh", RGB.hex())
    assert "红" in field_rows(zh)["3"] and "速度" not in zh


def test_back_to_the_default_lighting_says_so():
    assert decode_json(DEFAULT_LIGHTS)["flag"] == 0
    assert "back to default" in field_rows(run("decode", "--commands", DEFAULT_LIGHTS.hex()))["2"]


def test_a_mode_3_frame_shows_docking_speeds():
    assert decode_json(DOCKING) == {"kind": "command", "offset": 0, "mode": 3, "flag": 0,
                                    "dock_vx": 0.1, "dock_vy": 0.0, "dock_vz": 0.2}
    rows = field_rows(run("decode", "--commands", DOCKING.hex()))
    assert "docking X speed" in rows["3-4"] and "100 mm/s" in rows["3-4"]
    assert "docking Z speed" in rows["7-8"] and "0.200 rad/s" in rows["7-8"]


def test_mode_0x0f_shows_the_buzzer():
    assert decode_json(BUZZER) == {"kind": "command", "offset": 0, "mode": 15, "buzzer": 240}
    text = run("decode", "--commands", BUZZER.hex())
    rows = field_rows(text)
    assert "buzzer" in rows["1"] and "toggle the buzzer" in rows["2"]
    assert "velocity" not in text


def test_an_unknown_mode_shows_raw_bytes_never_velocities():
    assert decode_json(UNKNOWN) == {"kind": "command", "offset": 0, "mode": 9, "byte2": 1,
                                    "byte3": 2, "byte4": 3, "byte5": 4, "byte6": 5,
                                    "byte7": 6, "byte8": 7}
    text = run("decode", "--commands", UNKNOWN.hex())
    rows = field_rows(text)
    assert "unknown mode" in rows["1"]
    assert [rows[str(i)].split()[1] for i in range(2, 9)] == ["01", "02", "03", "04", "05",
                                                              "06", "07"]
    assert "m/s" not in text and not any("velocity" in rows[str(i)] for i in range(2, 9))


def test_recharge_modes_keep_the_velocities_and_say_auto_recharge():
    frame = command(vx=100, mode=1)
    assert decode_json(frame) == {"kind": "command", "offset": 0, "mode": 1, "flag": 0,
                                  "vx": 0.1, "vy": 0.0, "vz": 0.0}
    text = run("decode", "--commands", frame.hex())
    assert "auto-recharge" in text.splitlines()[0] and "0.100 m/s" in field_rows(text)["3-4"]


def test_every_mode_gets_a_table_framed_like_the_command_frame():
    for mode in range(256):
        frame = bytes([0x7B, mode]) + bytes(9)
        spec = command_spec(frame)
        assert (spec.length, spec.header, spec.tail) == (11, 0x7B, 0x7D)
        assert spec.fields[1].name == "mode"
        if mode not in (0, 1, 2, 3):
            assert all(f.group != "velocity" for f in spec.fields), mode
    assert command_spec(MANUAL_COMMAND) is COMMAND


@pytest.mark.parametrize("spec", COMMAND_VARIANTS, ids=lambda s: s.name)
def test_each_mode_table_is_complete_bilingual_and_in_the_line_summary_groups(spec):
    assert [i for f in spec.fields for i in f.span] == list(range(11))
    for text in [spec.label, spec.explain] + [t for f in spec.fields for t in (f.label, f.explain)]:
        assert text.en.strip() and text.zh.strip()
    for f in spec.value_fields:
        assert len([g for g in SUMMARY_GROUPS if f.group in g.groups]) == 1, f.name


# -- the window: the send box and the hex pane ---------------------------------------------------

def test_the_send_box_previews_the_rgb_frame_by_its_mode(qtbot, tmp_path):
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QLabel, QLineEdit
    from assistant.ui.send_pane import SendPane
    pane = SendPane(QSettings(str(tmp_path / "a.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(pane)
    pane.set_link_open(True)
    qtbot.keyClicks(pane.findChild(QLineEdit, "hexInput"), "7B 04 01 FF 00 00 00 00 00")
    assert pane.findChild(QLabel, "preview").text().startswith("7B 04 01 FF 00 00 00 00 00 ")
    meaning = pane.findChild(QLabel, "meaning").text()
    assert meaning.startswith("mode 4 (RGB light")
    assert "flag 1 (set colour), r 255, g 0, b 0" in meaning and "vx" not in meaning
    pane.findChild(QLineEdit, "hexInput").clear()
    qtbot.keyClicks(pane.findChild(QLineEdit, "hexInput"), "7B 00 00 00 64 00 00 00 00")
    assert pane.findChild(QLabel, "meaning").text().startswith("vx 0.100 m/s")  # mode 0 as ever


def test_the_hex_panes_tx_line_of_the_rgb_frame_reads_its_colour(qtbot):
    from assistant.traffic import Sent
    from assistant.session import Session
    from assistant.ui import palette
    from assistant.ui.receive_pane import ReceivePane, row_text
    pane = ReceivePane()
    pane.resize(1100, 500)
    qtbot.addWidget(pane)
    pane.show()
    session = Session()
    session.ingest([Sent(time.time(), 0.0, RGB, "raw"), Sent(time.time(), 0.0, DOCKING, "raw")])
    pane.pull(session)
    lines = [row_text(r) for r in pane.view.rows]
    assert "TX 7B 04 01 FF 00 00 00 00 00 81 7D  mode 4  flag 1  r 255  g 0  b 0" in lines[0]
    assert "vx" not in lines[0]
    assert "dock_vx 0.100 m/s" in lines[1] and " vx" not in lines[1]
    # the bytes are coloured by the mode's fields: R, G, B in the colour's, not a velocity's
    spec = pane.view.rows[0].entry.spec
    assert spec is command_spec(RGB) and spec.field("r").offset == 3
    assert palette.field_color_name(spec.field("r")) != palette.field_color_name(
        COMMAND.field("vx"))
    rect = pane.view.row_rect(0)
    from PySide6.QtCore import QPoint
    x = rect.x() + pane.delegate.hex_x() + pane.delegate.cw * (3 * 3 + 0.5)
    assert "red" in pane.hover_text(QPoint(int(x), rect.center().y()))


# -- exports ---------------------------------------------------------------------------------------

def _capture(path, frames):
    from assistant.capture import TX, CaptureWriter, make_header
    w = CaptureWriter(path, make_header(port="x", mono_ns=10**9, wall_time=5000.0))
    for i, frame in enumerate(frames):
        w.write(TX, 10**9 + i * 100_000_000, frame)
    w.close()


MIXED = [MANUAL_COMMAND, command(vx=200, mode=1), RGB, DOCKING, BUZZER, UNKNOWN,
         DEFAULT_LIGHTS, command()]


def _export(*argv):
    out, err = io.StringIO(), io.StringIO()
    old, sys.stderr = sys.stderr, err
    try:
        assert main(["export", *argv], out=out) == 0, err.getvalue()
    finally:
        sys.stderr = old


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_the_csv_export_has_a_file_per_command_layout_and_no_filled_cells(tmp_path):
    cap = str(tmp_path / "c.wtcap")
    _capture(cap, MIXED)
    _export(cap, "--to", "csv", "-o", str(tmp_path / "c"))
    velocity = _rows(tmp_path / "c.command.csv")  # modes 0-2: one series of commanded speeds
    assert [(r["offset"], r["mode"], r["vx_m_s"]) for r in velocity] == [
        ("0", "0", "0.1"), ("11", "1", "0.2"), ("77", "0", "0.0")]
    lights = _rows(tmp_path / "c.command_lights.csv")
    assert list(lights[0]) == ["time_s", "t_rel_s", "offset", "mode", "flag", "r", "g", "b",
                               "bcc"]
    assert [(r["offset"], r["flag"], r["r"], r["g"], r["b"]) for r in lights] == [
        ("22", "1", "255", "0", "0"), ("66", "0", "0", "0", "0")]
    assert lights[0]["time_s"] == "5000.200000"
    docking = _rows(tmp_path / "c.command_docking.csv")
    assert [(r["dock_vx_m_s"], r["dock_vz_rad_s"]) for r in docking] == [("0.1", "0.2")]
    assert [(r["mode"], r["buzzer"]) for r in _rows(tmp_path / "c.command_buzzer.csv")] == [
        ("15", "240")]
    raw = _rows(tmp_path / "c.command_raw.csv")
    assert [raw[0][f"byte{i}"] for i in range(2, 9)] == [str(i) for i in range(1, 8)]
    for name in ("lights", "docking", "buzzer", "raw"):
        for row in _rows(tmp_path / f"c.command_{name}.csv"):
            assert all(v != "" for v in row.values()) and "vx_m_s" not in row


def test_a_plain_session_exports_as_before_with_the_bcc_beside(tmp_path):
    cap = str(tmp_path / "p.wtcap")
    _capture(cap, [MANUAL_COMMAND, command()])
    _export(cap, "--to", "csv", "-o", str(tmp_path / "p"))
    assert sorted(p.name for p in tmp_path.glob("p.*.csv")) == ["p.command.csv"]
    assert (tmp_path / "p.command.csv").read_text() == (
        "time_s,t_rel_s,offset,mode,flag,vx_m_s,vy_m_s,vz_rad_s,bcc\n"  # bcc: issue 24
        "5000.000000,0.000000,0,0,0,0.1,0.0,0.0,31\n"
        "5000.100000,0.100000,11,0,0,0.0,0.0,0.0,123\n")


def test_the_mcap_export_puts_each_mode_on_its_channel(tmp_path):
    pytest.importorskip("mcap")
    from mcap.reader import make_reader
    cap = str(tmp_path / "c.wtcap")
    _capture(cap, MIXED)
    out = str(tmp_path / "c.mcap")
    _export(cap, "--to", "mcap", "-o", out)
    got: dict[str, list[dict]] = {}
    schemas = {}
    with open(out, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            got.setdefault(channel.topic, []).append(json.loads(message.data))
            schemas[channel.topic] = json.loads(schema.data)
    velocity = {"vx_m_s": 0.0, "vy_m_s": 0.0, "vz_rad_s": 0.0}
    assert got["/wheeltec/cmd"] == [{"mode": 0, "flag": 0, **velocity, "vx_m_s": 0.1},
                                    {"mode": 1, "flag": 0, **velocity, "vx_m_s": 0.2},
                                    {"mode": 0, "flag": 0, **velocity}]
    lights = got["/wheeltec/cmd/lights"]
    assert [(o["flag"], o["r"], o["g"], o["b"]) for o in lights] == [(1, 255, 0, 0), (0, 0, 0, 0)]
    assert set(lights[0]) == set(schemas["/wheeltec/cmd/lights"]["properties"])
    assert [(o["dock_vx_m_s"], o["dock_vz_rad_s"]) for o in got["/wheeltec/cmd/docking"]] == [
        (0.1, 0.2)]
    assert got["/wheeltec/cmd/buzzer"][0]["buzzer"] == 240
    assert got["/wheeltec/cmd/raw"][0]["byte8"] == 7 and "vx_m_s" not in got["/wheeltec/cmd/raw"][0]


def test_a_plain_session_has_no_channels_for_the_other_modes(tmp_path):
    pytest.importorskip("mcap")
    from mcap.reader import make_reader
    cap = str(tmp_path / "p.wtcap")
    _capture(cap, [MANUAL_COMMAND, command()])
    out = str(tmp_path / "p.mcap")
    _export(cap, "--to", "mcap", "-o", out)
    with open(out, "rb") as f:
        topics = {c.topic for c in make_reader(f).get_summary().channels.values()}
    assert not any(t.startswith("/wheeltec/cmd/") for t in topics) and "/wheeltec/cmd" in topics

