"""The command line: decode and encode, their output, and every way to get the input wrong."""
from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import sys

import pytest

from assistant.cli import main
from wire import MANUAL_COMMAND, MANUAL_UPLINK, STOP_COMMAND, recharge, uplink

MANUAL_HEX = MANUAL_UPLINK.hex(" ").upper()


def _reasons_for_missing(path: str) -> tuple[str, ...]:
    """The system's own words for why ``path`` cannot be read, from open() and from stat():
    "No such file or directory" for both on POSIX; on Windows the C library's words for the
    one and Windows' ("The system cannot find the path specified") for the other."""
    reasons = []
    for attempt in (lambda: open(path, "rb").close(), lambda: os.stat(path)):
        try:
            attempt()
        except OSError as e:
            reasons.append(e.strerror)
    assert reasons, f"{path} exists"
    return tuple(reasons)


def run(argv, stdin_text=""):
    out = io.StringIO()
    code = main(argv, out=out, stdin=io.StringIO(stdin_text))
    return code, out.getvalue()


def json_lines(text):
    return [json.loads(line) for line in text.splitlines()]


def test_decode_json_of_the_manual_frame(capsys):
    code, out = run(["decode", "--json", *MANUAL_HEX.split()])
    assert code == 0
    frame, summary = json_lines(out)
    assert frame["kind"] == "uplink" and frame["offset"] == 0
    assert {k: frame[k] for k in ("flag_stop", "vx", "vy", "vz", "battery", "bcc")} == {
        "flag_stop": 0, "vx": 0.155, "vy": 0.0, "vz": -0.033, "battery": 23.431, "bcc": 130}
    assert frame["ax"] == pytest.approx(0.0574, abs=1e-4)
    assert frame["gx"] == pytest.approx(-0.0008, abs=1e-5)
    assert summary == {"kind": "summary", "bytes": 24,
                       "frames": {"uplink": 1, "recharge": 0, "ultrasonic": 0},
                       "bad_checksum": 0, "stray_bytes": 0}
    assert capsys.readouterr().err == ""


def test_decode_json_reports_bad_checksums_and_stray_bytes_in_stream_order():
    data = b"hi" + uplink(vx=1, bcc_delta=0x10) + MANUAL_UPLINK + recharge(ir=2)
    code, out = run(["decode", "--json", data.hex()])
    lines = json_lines(out)
    assert code == 0
    assert [(o["kind"], o.get("offset")) for o in lines] == [
        ("stray", 0), ("bad_checksum", 2), ("uplink", 26), ("recharge", 50), ("summary", None)]
    assert lines[0] == {"kind": "stray", "offset": 0, "length": 26}
    bad = uplink(vx=1)
    assert lines[1] == {"kind": "bad_checksum", "offset": 2, "frame": "uplink",
                        "expected": bad[22], "actual": bad[22] ^ 0x10}
    assert lines[2]["kind"] == "uplink" and lines[2]["offset"] == 26
    assert lines[3]["kind"] == "recharge" and lines[3]["ir_receivers"] == 2
    assert lines[4]["frames"] == {"uplink": 1, "recharge": 1, "ultrasonic": 0}
    assert lines[4]["bad_checksum"] == 1 and lines[4]["stray_bytes"] == 26


def test_decode_reads_hex_on_standard_input_with_commas_and_prefixes():
    text = ", ".join(f"0x{b:02X}" for b in MANUAL_UPLINK) + "\n" + MANUAL_UPLINK.hex() + "\n"
    code, out = run(["decode", "--json"], stdin_text=text)
    assert code == 0 and [o["offset"] for o in json_lines(out)[:2]] == [0, 24]


def test_decode_reads_a_binary_capture(tmp_path):
    path = tmp_path / "capture.bin"
    path.write_bytes(b"\x00" * 5 + MANUAL_UPLINK * 3)
    code, out = run(["decode", "--json", "--file", str(path)])
    assert code == 0
    assert [o["offset"] for o in json_lines(out) if o["kind"] == "uplink"] == [5, 29, 53]


def test_decode_commands():
    data = MANUAL_COMMAND + STOP_COMMAND
    code, out = run(["decode", "--commands", "--json", data.hex()])
    lines = json_lines(out)
    assert lines[0] == {"kind": "command", "offset": 0, "mode": 0, "flag": 0,
                        "vx": 0.1, "vy": 0.0, "vz": 0.0}
    assert lines[1]["offset"] == 11 and lines[1]["vx"] == 0.0
    assert lines[2] == {"kind": "summary", "bytes": 22, "frames": {"command": 2},
                        "bad_checksum": 0, "stray_bytes": 0}


def test_readable_decode_walks_every_field_correctly():
    code, out = run(["decode", MANUAL_HEX])
    assert code == 0
    rows = {line.split()[0]: line for line in out.splitlines()
            if line.startswith("  ") and line.split()[0][0].isdigit()}
    assert "155 mm/s" in rows["2-3"] and "0.155 m/s" in rows["2-3"]
    assert "-33 mrad/s" in rows["6-7"] and "-0.033 rad/s" in rows["6-7"]
    assert "-3 LSB" in rows["14-15"]  # the manual reads FF FD as 2; it is -3
    assert "23431 mV" in rows["20-21"] and "23.431 V" in rows["20-21"] and "battery" in rows["20-21"]
    assert "0x82" in rows["22"] and "ok" in rows["22"]
    assert "counter-clockwise" in out
    assert out.rstrip().splitlines()[-1].startswith("summary: 24 bytes")


def test_readable_decode_in_chinese_uses_the_tables_words():
    code, out = run(["decode", "--lang", "zh", MANUAL_HEX])
    assert code == 0 and "电池电压" in out and "逆时针" in out and "正确" in out


def test_brief_decode_is_one_line_per_event():
    code, out = run(["decode", "--brief", (MANUAL_UPLINK * 2).hex()])
    lines = out.splitlines()
    assert len(lines) == 3 and lines[0].startswith("@0 uplink flag_stop=0, vx=0.155 m/s")


def test_encode_prints_spaced_upper_case_hex():
    assert run(["encode", "--vx", "0.1"]) == (0, "7B 00 00 00 64 00 00 00 00 1F 7D\n")
    assert run(["encode", "--vx", "0.2", "--vz", "0.5"])[1] == "7B 00 00 00 C8 00 00 01 F4 46 7D\n"
    assert run(["encode"])[1] == "7B 00 00 00 00 00 00 00 00 7B 7D\n"
    assert run(["encode", "--mode", "0x04", "--flag", "1"])[1].startswith("7B 04 01")


def test_encode_warns_when_the_firmware_will_clamp(capsys):
    code, out = run(["encode", "--vx", "5"])
    assert code == 0 and out.startswith("7B 00 00 13 88")
    assert "clamps |vx| to 3.5 m/s" in capsys.readouterr().err


@pytest.mark.parametrize("argv, words", [
    (["decode", "7B", "0"], "odd number of hex digits"),
    (["decode", "7B", "0G"], "'G' at column 5 is not a hex digit"),
    (["decode", "--file", "/nonexistent/capture.bin"],
     _reasons_for_missing("/nonexistent/capture.bin")),
    (["decode", "--file", "/"], "cannot read '/'"),
    (["decode", "--file", "x.bin", "7B"], "not both"),
    (["encode", "--vx", "40"], "outside the int16 range"),
    (["encode", "--vx", "abc"], "'abc' is not a number"),
    (["encode", "--vz", "nan"], "not a finite number"),
    (["encode", "--mode", "300"], "does not fit one byte"),
    (["encode", "--flag", "x"], "not a whole number"),
    (["frobnicate"], "invalid choice"),
    (["decode", "--lang", "fr", "7B"], "invalid choice"),
])
def test_bad_input_is_one_clear_line_and_status_2(capsys, argv, words):
    code, out = run(argv)
    err = capsys.readouterr().err
    assert code == 2 and out == ""
    words = (words,) if isinstance(words, str) else words  # (any of them)
    assert err.count("\n") == 1 and any(w in err for w in words)
    assert err.startswith("wheeltec-assistant: error:")


def test_bad_hex_on_standard_input_names_the_line(capsys):
    code, _ = run(["decode"], stdin_text="7B 00\n00 ZZ\n")
    assert code == 2 and "line 2, column 4" in capsys.readouterr().err


def test_a_hex_text_file_given_as_a_capture_gets_a_hint(tmp_path, capsys):
    path = tmp_path / "frame.txt"
    path.write_text(MANUAL_HEX + "\n")
    code, out = run(["decode", "--file", str(path)])
    assert code == 0 and "looks like hex text" in capsys.readouterr().err


def test_help_lists_the_commands(capsys):
    with pytest.raises(SystemExit) as exit_:
        run(["--help"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    for command in ("decode", "encode", "monitor", "send", "ports", "sim"):
        assert command in out


def test_no_subcommand_opens_the_window_on_the_port_given(monkeypatch):
    import assistant.app
    calls = []
    monkeypatch.setattr(assistant.app, "run_window", lambda port, lang: calls.append((port, lang)) or 0)
    assert run([])[0] == 0
    assert run(["--port", "sim://mec", "--lang", "zh"])[0] == 0
    assert calls == [(None, None), ("sim://mec", "zh")]


def test_the_window_opens_on_the_simulator_and_shows_frames(tmp_path):
    script = """
import os, sys, time
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication
app = QApplication([])
found = {}
deadline = time.monotonic() + 30  # a loaded machine builds the window slowly: poll, not wait
def check():
    w = next((w for w in app.topLevelWidgets() if w.objectName() == "mainWindow"), None)
    if w is None or w.session.stats.frames < 20 and time.monotonic() < deadline:
        return
    found["title"] = w.windowTitle()
    found["frames"] = w.session.stats.frames
    w.close()
    app.quit()
poll = QTimer(interval=50)
poll.timeout.connect(check)
poll.start()
from assistant.app import run_window
code = run_window("sim://diff")
print(found["title"], found["frames"], code)
"""
    # PYTHONIOENCODING: the title could be Chinese, and Windows prints into a pipe in cp1252
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", HOME=str(tmp_path),
               XDG_CONFIG_HOME=str(tmp_path), PYTHONIOENCODING="utf-8")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            encoding="utf-8", timeout=90, env=env)
    assert result.returncode == 0, result.stderr
    title, frames, code = result.stdout.split("\n")[-2].rsplit(" ", 2)
    assert "WHEELTEC" in title and int(frames) >= 20 and code == "0"


def _entry_point() -> list[str]:
    exe = shutil.which("wheeltec-assistant", path=os.path.dirname(sys.executable))
    return [exe] if exe else [sys.executable, "-m", "assistant"]


def test_the_installed_command_runs_and_never_shows_a_traceback():
    ok = subprocess.run(_entry_point() + ["decode", "--json", MANUAL_HEX],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0 and json.loads(ok.stdout.splitlines()[0])["vx"] == 0.155
    bad = subprocess.run(_entry_point() + ["decode"], input="7B 0", capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "odd number" in bad.stderr
    binary = subprocess.run(_entry_point() + ["encode", "--vx", "0.1", "--binary"],
                            capture_output=True, timeout=60)
    assert binary.returncode == 0 and binary.stdout == MANUAL_COMMAND


def test_binary_bytes_on_standard_input_get_a_pointer_to_file():
    result = subprocess.run(_entry_point() + ["decode"], input=b"\xff\xfe\x7b\x80\x81",
                            capture_output=True, timeout=60)
    err = result.stderr.decode()
    assert result.returncode == 2 and "Traceback" not in err
    assert "--file" in err and err.count("\n") == 1


def test_a_boot_banner_reads_as_text_in_the_stray_dump():
    banner = b"WHEELTEC C50X boot v2.1\r\n"
    code, out = run(["decode", (banner + MANUAL_UPLINK).hex()])
    assert code == 0 and "|WHEELTEC C50X bo|" in out and "@0 stray bytes (25)" in out


def test_file_dash_reads_binary_bytes_from_standard_input():
    result = subprocess.run(_entry_point() + ["decode", "--json", "--file", "-"],
                            input=b"\x00" + MANUAL_UPLINK * 2, capture_output=True, timeout=60)
    lines = [json.loads(x) for x in result.stdout.decode().splitlines()]
    assert result.returncode == 0
    assert [(o["kind"], o.get("offset")) for o in lines] == [
        ("stray", 0), ("uplink", 1), ("uplink", 25), ("summary", None)]
