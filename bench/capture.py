"""Benchmark of captures.  Prints one JSON object.

    python bench/capture.py [--seconds S] [--hours H]

``recording``: a link reading a simulated chassis served on a pty at 480 frames/s by a
separate process (``sim --pty --rate 480``), in alternating stretches without and with a
Recorder, in the same run: this process's CPU share of one core in each, their difference, and
the time spent inside the recorder's own calls (the part of the difference that is not noise).
``replay_speed0``: a one-minute capture at 480 frames/s replayed through the link at speed 0
(reads split back into the recorded ones and parsed one by one, as the window gets them).
``export``: a capture of ``--hours`` hours at 480 frames/s (1.73 M frames an hour; a read
every 10 ms, a command at 20 Hz) exported to each format: seconds, frames/s, reads/s.
``small_reads``: the records a capture's reader gets through when they are many and small —
500 000 one-byte reads (7 MB: 20 833 frames, a byte a read, as a port read byte by byte
records them) and 2 000 000 empty reads (26 MB) — through ``decode --file`` (text and
``--json``, to a null stream: the lines are made, not written) and ``export`` to each format:
seconds of wall clock and of this process's CPU (the machine may be shared), records/s.

    python bench/capture.py --only small_reads      # just this part
"""
from __future__ import annotations

import argparse
import io
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from assistant.capture import RX, TX, CaptureWriter, Recorder, export, make_header  # noqa: E402
from assistant.capture.format import RECORD  # noqa: E402
from assistant.link import LineSettings, Link, LinkListener  # noqa: E402
from assistant.traffic import Received  # noqa: E402
from assistant.protocol import UPLINK, encode_command  # noqa: E402


class Counter(LinkListener):
    def __init__(self) -> None:
        self.frames = 0

    def on_traffic(self, item) -> None:
        if isinstance(item, Received):
            self.frames += item.batch.frame_count


class TimedRecorder(Recorder):
    """A Recorder that adds up the time spent in its calls from the link."""

    spent = 0.0

    def rx(self, link, mono_s, data):
        t = time.perf_counter()
        super().rx(link, mono_s, data)
        self.spent += time.perf_counter() - t

    def rx_reads(self, link, reads):
        t = time.perf_counter()
        super().rx_reads(link, reads)
        self.spent += time.perf_counter() - t

    def tx(self, link, mono_s, data):
        t = time.perf_counter()
        super().tx(link, mono_s, data)
        self.spent += time.perf_counter() - t


def bench_recording(seconds: float, rounds: int, folder: str) -> dict:
    sim = subprocess.Popen([sys.executable, "-m", "assistant", "sim", "--pty", "--rate", "480"],
                           stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        pty = sim.stdout.readline().strip()
        shares = {"without": [], "with": []}
        spent = wall_with = 0.0
        frames = {"without": 0, "with": 0}
        for r in range(rounds):
            for mode in ("without", "with"):
                counter = Counter()
                link = Link(LineSettings(pty), counter, reconnect=False)
                rec = TimedRecorder(os.path.join(folder, f"rec{r}.wtcap"), link=link) \
                    if mode == "with" else None
                c0, w0 = time.process_time(), time.perf_counter()
                link.run(seconds)
                cpu, wall = time.process_time() - c0, time.perf_counter() - w0
                if rec is not None:
                    rec.close()
                    spent += rec.spent
                    wall_with += wall
                shares[mode].append(100 * cpu / wall)
                frames[mode] += counter.frames
        without = float(np.median(shares["without"]))
        with_rec = float(np.median(shares["with"]))
        return {
            "frames_per_s": round(frames["with"] / (seconds * rounds), 1),
            "cpu_pct_of_a_core_without": round(without, 3),
            "cpu_pct_of_a_core_with": round(with_rec, 3),
            "overhead_pct_of_a_core": round(with_rec - without, 3),
            "recorder_calls_pct_of_a_core": round(100 * spent / wall_with, 4),
            "stretch_s": seconds, "rounds": rounds,
        }
    finally:
        sim.terminate()
        sim.wait(10)


def make_capture(path: str, seconds: float, rate: int = 480, read_every: float = 0.01) -> tuple[int, int]:
    """A capture of ``seconds`` at ``rate`` uplink frames/s, read every ``read_every`` s, with
    a command at 20 Hz; returns (frames, reads)."""
    n = int(seconds * rate)
    raw = np.zeros(n, dtype=UPLINK.dtype)
    raw["header"], raw["tail"] = 0x7B, 0x7D
    i = np.arange(n)
    raw["vx"] = (np.sin(i / 500) * 300).astype(np.int16)
    raw["vz"] = (np.cos(i / 700) * 200).astype(np.int16)
    raw["az"] = 16384 + (i % 7) - 3
    raw["gz"] = (i % 11) - 5
    raw["battery"] = 24000 - i // 10000
    rows = raw.view(np.uint8).reshape(n, 24)
    rows[:, 22] = np.bitwise_xor.reduce(rows[:, :22], axis=1)
    data = rows.tobytes()
    mono0 = 10**12
    per_read = rate * read_every
    bounds = np.round(np.arange(0, n + per_read, per_read)).astype(np.int64) * 24
    bounds = np.unique(np.minimum(bounds, len(data)))
    cmd = encode_command(0.2, 0, 0.1)
    cmd_every = round(0.05 / read_every)
    with CaptureWriter(path, make_header(port="sim://diff?rate=480", mono_ns=mono0,
                                         wall_time=1.8e9, source="bench")) as w:
        out = []
        size = 0
        for k in range(bounds.size - 1):
            t = mono0 + int((k + 1) * read_every * 1e9)
            piece = data[bounds[k]:bounds[k + 1]]
            out.append(RECORD.pack(RX, t, len(piece)) + piece)
            if k % cmd_every == 0:
                out.append(RECORD.pack(TX, t + 1000, len(cmd)) + cmd)
            size += len(piece)
            if size > (4 << 20):
                w.write_raw(b"".join(out))
                out, size = [], 0
        w.write_raw(b"".join(out))
    return n, bounds.size - 1


def bench_replay(folder: str) -> dict:
    path = os.path.join(folder, "minute.wtcap")
    frames, reads = make_capture(path, 60)
    counter = Counter()
    link = Link(LineSettings(f"replay://{path}?speed=0"), counter, zero_on_close=False)
    t0 = time.perf_counter()
    link.run(600)
    dt = time.perf_counter() - t0
    assert counter.frames == frames, (counter.frames, frames)
    return {"frames": frames, "reads": reads, "seconds": round(dt, 3),
            "frames_per_s": round(frames / dt), "reads_per_s": round(reads / dt)}


def bench_export(folder: str, hours: float) -> dict:
    path = os.path.join(folder, "hour.wtcap")
    t0 = time.perf_counter()
    frames, reads = make_capture(path, hours * 3600)
    made = time.perf_counter() - t0
    out = {"frames": frames, "reads": reads, "capture_mb": round(os.path.getsize(path) / 1e6, 1),
           "make_s": round(made, 2)}
    for fmt in ("csv", "mcap", "pcap"):
        t0 = time.perf_counter()
        result = export(path, fmt, os.path.join(folder, f"out.{fmt}" if fmt != "csv" else "out"))
        dt = time.perf_counter() - t0
        assert result.frames.get("uplink", frames) == frames or fmt != "csv"
        size = sum(os.path.getsize(p) for p in result.paths)
        out[fmt] = {"seconds": round(dt, 3), "frames_per_s": round(frames / dt),
                    "reads_per_s": round(result.reads / dt), "mb": round(size / 1e6, 1)}
        for p in result.paths:
            os.remove(p)
    return out


def small_reads_capture(path: str, kind: str) -> tuple[int, int]:
    """500 000 one-byte reads of an uplink stream (10 us apart), or 2 000 000 empty reads
    (1 us apart); returns (records, frames in it)."""
    mono0 = 10**12
    header = make_header(port="bench", mono_ns=mono0, wall_time=1.8e9, source="bench")
    with CaptureWriter(path, header) as w:
        if kind == "one_byte":
            n = 500_000
            frames = n // 24
            raw = np.zeros(frames + 1, dtype=UPLINK.dtype)
            raw["header"], raw["tail"] = 0x7B, 0x7D
            i = np.arange(frames + 1)
            raw["vx"] = (np.sin(i / 50) * 300).astype(np.int16)
            raw["az"] = 16384 + (i % 7) - 3
            raw["battery"] = 24000 - i // 100
            rows = raw.view(np.uint8).reshape(frames + 1, 24)
            rows[:, 22] = np.bitwise_xor.reduce(rows[:, :22], axis=1)
            data = rows.tobytes()[:n]
            recs = np.zeros(n, dtype=[("kind", "u1"), ("mono", "<u8"), ("len", "<u4"),
                                      ("byte", "u1")])
            recs["kind"], recs["len"], recs["byte"] = RX, 1, np.frombuffer(data, np.uint8)
            recs["mono"] = mono0 + 10_000 * np.arange(n, dtype=np.uint64)
        else:
            n, frames = 2_000_000, 0
            recs = np.zeros(n, dtype=[("kind", "u1"), ("mono", "<u8"), ("len", "<u4")])
            recs["kind"] = RX
            recs["mono"] = mono0 + 1_000 * np.arange(n, dtype=np.uint64)
        w.write_raw(recs.tobytes())
    return n, frames


class _Null(io.TextIOBase):
    def write(self, text: str) -> int:
        return len(text)


def _timed(work) -> tuple[float, float]:
    c0, w0 = time.process_time(), time.perf_counter()
    work()
    return time.perf_counter() - w0, time.process_time() - c0


def bench_small_reads(folder: str) -> dict:
    from assistant.cli import main as cli_main
    out = {}
    for kind, name in (("one_byte", "one_byte_reads_500k"), ("empty", "empty_records_2m")):
        path = os.path.join(folder, f"{kind}.wtcap")
        records, frames = small_reads_capture(path, kind)
        entry = {"records": records, "frames": frames,
                 "capture_mb": round(os.path.getsize(path) / 1e6, 1)}
        for label, flags in (("decode", []), ("decode_json", ["--json"])):
            wall, cpu = _timed(lambda: cli_main(["decode", *flags, "--file", path], out=_Null()))
            entry[label] = {"seconds": round(wall, 3), "cpu_s": round(cpu, 3),
                            "records_per_s": round(records / wall),
                            "records_per_cpu_s": round(records / cpu)}
        for fmt in ("csv", "pcap", "mcap"):
            target = os.path.join(folder, "small" if fmt == "csv" else f"small.{fmt}")
            result = {}
            try:
                wall, cpu = _timed(lambda: result.setdefault("r", export(path, fmt, target)))
            except Exception as e:  # noqa: BLE001 - the mcap package may be missing
                entry[f"export_{fmt}"] = {"error": str(e)}
                continue
            entry[f"export_{fmt}"] = {"seconds": round(wall, 3), "cpu_s": round(cpu, 3),
                                      "records_per_s": round(records / wall),
                                      "records_per_cpu_s": round(records / cpu)}
            for p in result["r"].paths:
                os.remove(p)
        os.remove(path)
        out[name] = entry
    out["target_decode_records_per_s_min"] = 1_000_000
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=4.0, help="each recording stretch")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--hours", type=float, default=1.0)
    ap.add_argument("--only", choices=("recording", "replay", "export", "small_reads"),
                    help="run one part only")
    args = ap.parse_args()
    parts = {
        "recording_480_frames_per_s": ("recording",
                                       lambda f: bench_recording(args.seconds, args.rounds, f)),
        "replay_speed0": ("replay", bench_replay),
        "export_480_frames_per_s": ("export", lambda f: bench_export(f, args.hours)),
        "small_reads": ("small_reads", bench_small_reads),
    }
    result = {}
    with tempfile.TemporaryDirectory() as folder:
        for key, (name, run) in parts.items():
            if args.only in (None, name):
                result[key] = run(folder)
    if args.only in (None, "export", "recording"):
        result["targets"] = {"recording_overhead_pct_max": 0.5, "csv_frames_per_s_min": 500_000,
                             "mcap_frames_per_s_min": 150_000, "pcap_reads_per_s_min": 1_000_000}
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
