"""Exports other tools understand (issue 24, points 2 and 3): the MCAP as Foxglove reads it —
/events as foxglove.Log, the odometry path as foxglove.PoseInFrame and a FrameTransform, every
message valid against its channel's JSON Schema, no empty channel — and the CSV's events.csv
and command BCC column.

The capture is built here record by record with every frame type and fault at known offsets
and times; what the exports must say is worked out from those (tests/wire.py's frames and
reference scanner), not with the exporter's own code."""
from __future__ import annotations

import csv
import json
import math
import pathlib

import numpy as np
import pytest
from wire import (COMMAND_TYPES, MANUAL_COMMAND, command, recharge, reference_scan, ultrasonic,
                  uplink, xor_all)

from assistant.capture import EVENT, RX, TX, CaptureWriter, export, make_header
from assistant.capture.export_mcap import _decimal_cells
from assistant.capture.format import event_payload
from assistant.session.odometry import Odometry

jsonschema = pytest.importorskip("jsonschema")

MONO0 = 10**9
WALL0 = 5000.0
RGB = bytes.fromhex("7B 04 01 FF 00 00 00 00 00 81 7D")
DOCKING = bytes.fromhex("7B 03 00 00 64 00 00 00 C8 D4 7D")
BUZZER = bytes.fromhex("7B 0F F0 00 00 00 00 00 00 84 7D")
UNKNOWN = bytes.fromhex("7B 09 01 02 03 04 05 06 07 72 7D")
STRAY = b"\x01\x02\x03"
MARKER_TEXT = 'turn, "left" 左转'
REPO = pathlib.Path(__file__).resolve().parent.parent


def ms(t: float) -> int:
    return MONO0 + round(t * 1_000_000)


def drive(k: int) -> tuple[int, int, int]:
    """The raw vx, vy, vz (mm/s, mm/s, mrad/s) of the frames of read ``k``: a curve."""
    return 300 + 10 * k, 40, 500 - 20 * k


def build(path) -> list[tuple[int, int, bytes | dict]]:
    """Writes the capture; returns its records as (kind, mono_ns, bytes or event)."""
    records: list[tuple[int, int, bytes | dict]] = []

    def ev(t: float, name: str, **fields) -> None:
        records.append((EVENT, ms(t), {"event": name, **fields}))

    ev(0, "open", url="sim://diff", device="/dev/ttyX", baud=115200, dtr=True, rts=False)
    for k in range(30):
        t = 10 * (k + 1) + (500 if k >= 20 else 0)  # a gap before read 20
        if k == 20:
            ev(t - 15, "reconnected", device="/dev/ttyX", gap_s=0.49)
        vx, vy, vz = drive(k)
        frames = [uplink(vx=vx, vy=vy, vz=vz) for _ in range(3)]
        if k == 5:
            frames.insert(1, uplink(vx=999, bcc_delta=1))  # a bad checksum
        if k == 8:
            frames.insert(2, STRAY)
        if k == 10:
            frames += [recharge(current_ma=1500, ir=1, charging=1),
                       ultrasonic((100, 200, 0, 0, 0, 0))]
        records.append((RX, ms(t), b"".join(frames)))
        tx = {1: MANUAL_COMMAND, 4: command(vx=200, mode=1), 5: RGB, 6: DOCKING, 7: BUZZER,
              9: UNKNOWN, 11: command(vx=50, bcc_delta=1), 12: command()}.get(k)
        if tx is not None:
            records.append((TX, ms(t + 2), tx))
        if k == 10:
            ev(t + 5, "marker", text=MARKER_TEXT)
            ev(t + 6, "modem", line="dtr", on=False)
        if k == 19:
            ev(t + 5, "lost", reason="unplugged")
    ev(900, "close", reason="closed by the user")
    with CaptureWriter(path, make_header(port="sim://diff", mono_ns=MONO0, wall_time=WALL0)) as w:
        for kind, mono, data in records:
            if kind == EVENT:
                data = event_payload(data["event"], **{k: v for k, v in data.items()
                                                       if k != "event"})
            w.write(kind, mono, data)
    return records


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tools")
    path = str(folder / "run.wtcap")
    records = build(path)
    return folder, path, records


@pytest.fixture(scope="module")
def mcap_file(built):
    pytest.importorskip("mcap")
    folder, path, _ = built
    out = str(folder / "run.mcap")
    export(path, "mcap", out)
    return out


@pytest.fixture(scope="module")
def csv_files(built):
    folder, path, _ = built
    result = export(path, "csv", str(folder / "run"))
    return folder, result


def read_mcap(path: str):
    from mcap.reader import make_reader
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        messages = [(json.loads(s.data), c.topic, s.name, json.loads(m.data), m)
                    for s, c, m in reader.iter_messages(log_time_order=True)]
        f.seek(0)
        summary = make_reader(f).get_summary()
    return messages, summary


def rows(path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def wall_text(mono: int) -> str:
    micro = round(WALL0 * 1e6) + (mono - MONO0) // 1000
    return f"{micro // 10**6}.{micro % 10**6:06d}"


# -- what the capture holds, worked out independently ---------------------------------------------

def expected_faults(records, kind: int, types=None) -> list[tuple]:
    """(time_s, kind, dir, offset, bytes) of every bad frame and stray run of one direction,
    from the reference scanner, each at the read that brought its last byte."""
    reads = [(mono, data) for k, mono, data in records if k == kind]
    stream = b"".join(d for _, d in reads)
    ends, pos = [], 0
    for mono, data in reads:
        pos += len(data)
        ends.append((pos, mono))

    def when(last_byte: int) -> str:
        return wall_text(next(mono for end, mono in ends if last_byte < end))

    d = "rx" if kind == RX else "tx"
    out = []
    for item in reference_scan(stream, **({"types": types} if types else {})):
        if item[0] == "stray":
            _, offset, data = item
            out.append((when(offset + len(data) - 1), "stray", d, offset, len(data)))
        elif item[0] == "bad":
            _, name, offset, _, _ = item
            length = {"uplink": 24, "recharge": 8, "ultrasonic": 19, "command": 11}[name]
            out.append((when(offset + length - 1), "bad_checksum", d, offset, length))
    return out


def expected_link_events(records) -> list[tuple]:
    """(time_s, kind, dir, offset, bytes) of the link's events: at the RX bytes read before."""
    out, rx = [], 0
    for kind, mono, data in records:
        if kind == RX:
            rx += len(data)
        elif kind == EVENT:
            name = {"reconnected": "gap"}.get(data["event"], data["event"])
            out.append((wall_text(mono), name, "rx", rx, 0))
    return out


# -- events.csv -------------------------------------------------------------------------------

def test_every_gap_fault_and_marker_is_in_events_csv_at_its_time_and_offset(built, csv_files):
    _, _, records = built
    folder, result = csv_files
    assert str(folder / "run.events.csv") in result.paths
    got = rows(folder / "run.events.csv")
    assert list(got[0]) == ["time_s", "t_rel_s", "kind", "dir", "offset", "bytes", "text"]
    table = [(r["time_s"], r["kind"], r["dir"], int(r["offset"]), int(r["bytes"])) for r in got]
    want = expected_faults(records, RX) + expected_faults(records, TX, COMMAND_TYPES) \
        + expected_link_events(records)
    kinds = {w[1] for w in want}
    assert {"gap", "lost", "bad_checksum", "stray", "marker", "open", "close", "modem"} <= kinds
    assert ("tx" in {w[2] for w in want if w[1] == "bad_checksum"})  # the bad command too
    assert sorted(table) == sorted(want)
    assert [r["time_s"] for r in got] == sorted(r["time_s"] for r in got)  # merge_asof needs it
    for r in got:
        assert float(r["t_rel_s"]) == pytest.approx(float(r["time_s"]) - WALL0, abs=1e-6)
    marker = next(r for r in got if r["kind"] == "marker")
    assert marker["text"] == MARKER_TEXT  # the comma, quotes and Chinese survive
    gap = next(r for r in got if r["kind"] == "gap")
    assert "0.490 s" in gap["text"]


def test_command_csv_has_the_bcc_of_each_frame_as_the_uplink_csv_has(built, csv_files):
    _, _, records = built
    folder, _ = csv_files
    sent = [data for kind, _, data in records if kind == TX]
    by_offset = {11 * i: frame for i, frame in enumerate(sent)}
    files = ["run.command.csv", "run.command_lights.csv", "run.command_docking.csv",
             "run.command_buzzer.csv", "run.command_raw.csv"]
    seen = 0
    for name in files:
        table = rows(folder / name)
        assert list(table[0])[-1] == "bcc", name
        for r in table:
            frame = by_offset[int(r["offset"])]
            assert int(r["bcc"]) == frame[9] == xor_all(frame[:9])
            seen += 1
    assert seen == len(sent) - 1  # every command frame but the one with a bad BCC
    assert list(rows(folder / "run.uplink.csv")[0])[-1] == "bcc"


def test_the_readme_pandas_line_joins_each_event_with_the_frame_before_it(csv_files):
    pd = pytest.importorskip("pandas")
    folder, _ = csv_files
    line = 'pd.merge_asof(pd.read_csv("run.events.csv"), pd.read_csv("run.uplink.csv"), ' \
        'on="time_s", suffixes=("", "_frame"))'
    gaps_line = 'pd.read_csv("run.events.csv").query("kind == \'gap\'")'
    for readme in ("README.md", "README.zh-CN.md"):
        text = (REPO / readme).read_text(encoding="utf-8")
        assert line in text and gaps_line in text, readme
    here = {"pd": pd}
    joined = eval(line.replace('"run.', f'"{folder}/run.'), here)
    gap_rows = eval(gaps_line.replace('"run.', f'"{folder}/run.'), here)
    # the RX bytes before it: 20 reads of 3 status frames, a bad one, 3 stray, 0x7C and 0xFA
    assert len(gap_rows) == 1 and gap_rows.iloc[0]["offset"] == 20 * 3 * 24 + 24 + 3 + 8 + 19
    frames = rows(folder / "run.uplink.csv")
    for _, event in joined.iterrows():
        before = [f for f in frames if float(f["time_s"]) <= event["time_s"]]
        if before:
            assert event["offset_frame"] == int(before[-1]["offset"])
        else:
            assert math.isnan(event["offset_frame"])
    gaps = joined[joined.kind == "gap"]
    assert len(gaps) == 1 and gaps.iloc[0]["vx_m_s"] == drive(19)[0] / 1000


# -- the MCAP -------------------------------------------------------------------------------------

def objects(schema: dict):
    yield schema
    for sub in schema.get("properties", {}).values():
        yield from objects(sub)


def test_every_message_is_valid_against_its_channel_schema(mcap_file):
    messages, summary = read_mcap(mcap_file)
    validators = {}
    for schema, topic, name, obj, _ in messages:
        if topic not in validators:
            cls = jsonschema.validators.validator_for(schema)
            cls.check_schema(schema)
            assert schema["title"] == name
            for node in objects(schema):  # every object says what it requires: everything
                if node.get("type") == "object":
                    assert node["required"] == list(node["properties"]), (topic, node["title"])
            validators[topic] = cls(schema)
        validators[topic].validate(obj)
    assert len(messages) > 300
    counts = summary.statistics.channel_message_counts
    topics = {c.topic for c in summary.channels.values()}
    assert all(counts.get(cid, 0) > 0 for cid in summary.channels), "an empty channel"
    assert topics == {"/wheeltec/status", "/wheeltec/imu", "/wheeltec/odom", "/wheeltec/cmd",
                      "/wheeltec/cmd/lights", "/wheeltec/cmd/docking", "/wheeltec/cmd/buzzer",
                      "/wheeltec/cmd/raw", "/wheeltec/charge", "/wheeltec/ultrasonic",
                      "/wheeltec/pose", "/tf", "/serial/raw", "/events"}


def test_a_capture_without_ultrasonic_frames_has_no_ultrasonic_channel(tmp_path):
    pytest.importorskip("mcap")
    path = str(tmp_path / "plain.wtcap")
    with CaptureWriter(path, make_header(port="x", mono_ns=MONO0, wall_time=WALL0)) as w:
        w.write(RX, ms(10), uplink(vx=100) * 2)
    export(path, "mcap", str(tmp_path / "plain.mcap"))
    _, summary = read_mcap(str(tmp_path / "plain.mcap"))
    assert {c.topic for c in summary.channels.values()} == {
        "/wheeltec/status", "/wheeltec/imu", "/wheeltec/odom", "/wheeltec/pose", "/tf",
        "/serial/raw"}


def test_events_are_foxglove_log_messages_saying_what_events_csv_says(mcap_file, csv_files):
    messages, _ = read_mcap(mcap_file)
    logs = [(obj, m) for _, topic, name, obj, m in messages if topic == "/events"]
    assert {name for _, topic, name, _, _ in messages if topic == "/events"} == {"foxglove.Log"}
    folder, _ = csv_files
    table = rows(folder / "run.events.csv")
    assert len(logs) == len(table)
    got = sorted((o["kind"], o["file"], o["line"], o["bytes"], o["message"],
                  o["timestamp"]["sec"] * 10**9 + o["timestamp"]["nsec"]) for o, _ in logs)
    want = sorted((r["kind"], r["dir"], int(r["offset"]), int(r["bytes"]), r["text"],
                   round(float(r["time_s"]) * 1e6) * 1000) for r in table)
    assert [g[:5] for g in got] == [w[:5] for w in want]
    for g, w in zip(got, want):
        assert abs(g[5] - w[5]) < 1000  # the same time, the CSV's to the microsecond
    for obj, m in logs:
        assert obj["timestamp"]["sec"] * 10**9 + obj["timestamp"]["nsec"] == m.log_time
    levels = {o["kind"]: o["level"] for o, _ in logs}
    assert levels["marker"] == 2 and levels["bad_checksum"] == 3 and levels["gap"] == 3
    assert levels["lost"] == 4
    assert {o["name"] for o, _ in logs} == {"link", "parser", "marker"}


def test_the_pose_and_transform_are_the_odometry_modules_path(built, mcap_file):
    _, _, records = built
    messages, _ = read_mcap(mcap_file)
    poses = [(obj, m) for _, topic, _, obj, m in messages if topic == "/wheeltec/pose"]
    tfs = [obj for _, topic, _, obj, _ in messages if topic == "/tf"]
    # the same integration, fed from the frames written above: each read's frames at its
    # time, the integration restarted where the link came back
    odometry = Odometry()
    want = []
    k = 0
    for kind, mono, data in records:
        if kind == EVENT and data["event"] == "reconnected":
            odometry.mark_gap()
        if kind != RX:
            continue
        vx, vy, vz = drive(k)
        k += 1
        t = (mono - MONO0) / 1e9
        odometry.integrate([t] * 3, [vx / 1000] * 3, [vy / 1000] * 3, [vz / 1000] * 3)
        pose = odometry.pose  # the window's odometry view after this read
        want.append((mono, pose.x, pose.y, pose.theta))
    assert len(poses) == len(tfs) == len(want) == 30
    for (obj, m), tf, (mono, x, y, theta) in zip(poses, tfs, want):
        assert m.log_time == round(WALL0 * 1e9) + mono - MONO0
        assert obj["timestamp"]["sec"] * 10**9 + obj["timestamp"]["nsec"] == m.log_time
        assert obj["frame_id"] == "odom"
        p, q = obj["pose"]["position"], obj["pose"]["orientation"]
        assert p["x"] == pytest.approx(x, abs=1e-6) and p["y"] == pytest.approx(y, abs=1e-6)
        assert p["z"] == 0 and q["x"] == q["y"] == 0
        assert q["z"] ** 2 + q["w"] ** 2 == pytest.approx(1, abs=1e-8)
        heading = math.remainder(2 * math.atan2(q["z"], q["w"]), math.tau)
        assert heading == pytest.approx(theta, abs=1e-8)
        assert (tf["parent_frame_id"], tf["child_frame_id"]) == ("odom", "base_link")
        assert tf["translation"] == p and tf["rotation"] == q and tf["timestamp"] == obj["timestamp"]
    assert want[-1][1] > 0.05 and want[-1][3] > 0.05  # it drove somewhere, and turned


def test_frame_channels_are_flat_si_numbers_named_as_the_csv_columns(mcap_file, csv_files):
    messages, _ = read_mcap(mcap_file)
    folder, _ = csv_files
    uplink_rows = rows(folder / "run.uplink.csv")
    split = {}
    for _, topic, _, obj, _ in messages:
        if topic in ("/wheeltec/status", "/wheeltec/imu", "/wheeltec/odom"):
            split.setdefault(topic, []).append(obj)
    assert set(split["/wheeltec/odom"][0]) == {"vx_m_s", "vy_m_s", "vz_rad_s"}
    assert set(split["/wheeltec/status"][0]) == {"flag_stop", "battery_v"}
    for topic, objs in split.items():
        assert len(objs) == len(uplink_rows)
        for obj, row in zip(objs, uplink_rows):
            assert "t" not in obj and "offset" not in obj
            for key, value in obj.items():
                assert isinstance(value, (int, float)) and value == float(row[key]), (topic, key)
    lights = [obj for _, topic, _, obj, _ in messages if topic == "/wheeltec/cmd/lights"]
    assert lights == [{"mode": 4, "flag": 1, "r": 255, "g": 0, "b": 0}]


def test_serial_raw_messages_carry_the_offset_their_schema_declares(built, mcap_file):
    _, _, records = built
    messages, _ = read_mcap(mcap_file)
    import base64
    raw = [(obj, m) for _, topic, _, obj, m in messages if topic == "/serial/raw"]
    reads = [(k, mono, data) for k, mono, data in records if k in (RX, TX)]
    assert len(raw) == len(reads)
    at = {"rx": 0, "tx": 0}
    for (obj, m), (kind, mono, data) in zip(raw, reads):
        d = "rx" if kind == RX else "tx"
        assert set(obj) == {"dir", "offset", "data"}
        assert (obj["dir"], obj["offset"], base64.b64decode(obj["data"])) == (d, at[d], data)
        assert m.log_time == round(WALL0 * 1e9) + mono - MONO0
        at[d] += len(data)


def test_the_pose_numbers_are_written_as_format_writes_them():
    """The pose's text is made with numpy (no float formatting per message): it must read as
    the value, sign and all (a path left or behind the start is negative)."""
    rng = np.random.default_rng(24)
    micro = rng.integers(-5_000_000_000, 5_000_000_000, 2000)
    values = (micro + rng.choice([0.25, -0.25], micro.size)) / 1e6  # never half-way
    values = values[np.abs(values) >= 1e-6]
    for decimals in (6, 9):
        matrix, lengths = _decimal_cells(values, decimals)
        texts = [row.tobytes().replace(b"\0", b"").decode() for row in matrix]
        assert texts == [f"{v:.{decimals}f}" for v in values.tolist()]
        assert lengths.tolist() == [len(t) for t in texts]


@pytest.mark.parametrize("fmt", ["csv", "mcap"])
def test_the_frame_count_counts_each_frame_once_however_many_channels_it_feeds(tmp_path, fmt):
    """What the window says after an export ("Exported N frames"): an uplink frame is three
    MCAP channels (/wheeltec/status, /imu, /odom) but one frame, as in the CSV."""
    if fmt == "mcap":
        pytest.importorskip("mcap")
    path = str(tmp_path / "plain.wtcap")
    with CaptureWriter(path, make_header(port="x", mono_ns=MONO0, wall_time=WALL0)) as w:
        w.write(RX, ms(10), uplink(vx=100) * 4)
        w.write(RX, ms(20), recharge() * 2)
        w.write(TX, ms(30), command(0, 0, 0))
    result = export(path, fmt, str(tmp_path / ("run" if fmt == "csv" else "run.mcap")))
    assert result.frame_count == 7
    if fmt == "mcap":  # what the command line lists: the messages of each channel
        assert result.frames["/wheeltec/imu"] == result.frames["/wheeltec/odom"] == 4
