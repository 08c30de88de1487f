"""Adding a frame type is one entry in the field tables (README, "How to add a frame type"):
a copy of the package with a made-up uplink frame added to ``protocol/fields.py`` — and
nothing else changed — decodes it, annotates it in both languages, prints it as JSON, keeps
it as the session's newest of its kind and exports it to CSV and MCAP."""
from __future__ import annotations

import importlib.util
import json
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

import assistant

# The walk-through's example, as a developer would write it into protocol/fields.py.
ODOMETER = '''
ODOMETER = FrameSpec(
    "odometer", "up", 8,
    Text("odometer frame", "里程帧"),
    Text("Distance driven since power-on.", "上电以来行驶的距离。"),
    (
        _header(0xA5),
        Field("travelled", 1, "u32", Text("travelled", "行驶距离"),
              Text("Distance driven since power-on.", "上电以来行驶的距离。"),
              divisor=1000, unit="m", raw_unit="mm", group="distance"),
        Field("laps", 5, "u8", Text("laps", "圈数"), Text("Whole laps.", "整圈数。"),
              group="flag"),
        _bcc(6),
        _tail(7, 0x5A),
    ),
)

'''
TABLES = "UPLINK_SPECS: tuple[FrameSpec, ...] = (UPLINK, RECHARGE, ULTRASONIC)"


def odometer_frame(mm: int, laps: int) -> bytes:
    """Built by hand, not by the code under test: header, u32 big-endian, u8, BCC, tail."""
    body = bytes([0xA5]) + mm.to_bytes(4, "big") + bytes([laps])
    bcc = 0
    for b in body:
        bcc ^= b
    return body + bytes([bcc, 0x5A])


@pytest.fixture(scope="module")
def house(tmp_path_factory) -> pathlib.Path:
    """A copy of the package with the odometer frame added to the tables, and only that."""
    root = tmp_path_factory.mktemp("house")
    shutil.copytree(pathlib.Path(assistant.__file__).parent, root / "assistant",
                    ignore=shutil.ignore_patterns("__pycache__"))
    fields = root / "assistant" / "protocol" / "fields.py"
    text = fields.read_text(encoding="utf-8")
    assert text.count(TABLES) == 1, "the uplink table moved: update the README's walk-through"
    text = text.replace(TABLES, ODOMETER + TABLES.replace("ULTRASONIC)", "ULTRASONIC, ODOMETER)"))
    fields.write_text(text, encoding="utf-8")
    return root


def run(house: pathlib.Path, *args: str, code: str | None = None) -> str:
    env = dict(os.environ, PYTHONPATH=str(house))
    argv = [sys.executable, "-c", code] if code else [sys.executable, "-m", "assistant", *args]
    # encoding: the program writes UTF-8 into a pipe everywhere; Windows would read it as cp1252
    result = subprocess.run(argv, cwd=house, env=env, capture_output=True, text=True,
                            encoding="utf-8", timeout=120)
    assert result.returncode == 0, result.stderr
    return result.stdout


def test_the_new_frame_is_decoded_and_printed_as_json(house):
    frame = odometer_frame(12345, 3)
    first = json.loads(run(house, "decode", "--json", frame.hex()).splitlines()[0])
    assert first == {"kind": "odometer", "offset": 0, "travelled": 12.345, "laps": 3,
                     "bcc": frame[6]}


def test_the_new_frame_is_annotated_in_both_languages(house):
    frame = odometer_frame(12345, 3).hex()
    english = run(house, "decode", frame)
    assert "odometer frame (8 bytes)" in english and "12.345 m" in english
    assert "Distance driven since power-on." in english
    chinese = run(house, "decode", "--lang", "zh", frame)
    assert "里程帧" in chinese and "行驶距离" in chinese


def test_the_session_keeps_the_newest_frame_of_the_new_kind(house):
    frame = odometer_frame(500, 1)
    out = run(house, code=f"""
import time
from assistant.protocol import StreamParser
from assistant.session import Session
from assistant.traffic import Received
data = bytes.fromhex({frame.hex()!r})
session = Session()
session.ingest([Received(time.time(), time.monotonic(), 0, data, StreamParser().feed(data))])
print(session.newest("odometer").data.hex())
""")
    assert out.strip() == frame.hex()


def test_the_new_frame_is_exported_to_csv_and_mcap(house):
    frames = odometer_frame(1000, 0) + odometer_frame(2000, 1)
    path = house / "run.wtcap"
    run(house, code=f"""
import time
from assistant.capture import RX, CaptureWriter, make_header
w = CaptureWriter({str(path)!r}, make_header(port="/dev/ttyUSB0"))
w.write(RX, time.monotonic_ns(), bytes.fromhex({frames.hex()!r}))
w.close()
""")
    assert "2 odometer" in run(house, "export", str(path), "--to", "csv")
    rows = (house / "run.odometer.csv").read_text(encoding="utf-8").splitlines()
    assert rows[0].split(",")[3:] == ["travelled_m", "laps", "bcc"]
    assert [r.split(",")[3:5] for r in rows[1:]] == [["1.0", "0"], ["2.0", "1"]]
    if importlib.util.find_spec("mcap") is None:
        pytest.skip("the mcap extra is not installed")
    assert "2 /wheeltec/odometer" in run(house, "export", str(path), "--to", "mcap")
