"""Benchmark of the stream parser.  Prints one JSON object.

    python bench/parse.py [--frames N] [--chunk BYTES]

``clean_frames_per_s`` and ``faulty_frames_per_s`` are good uplink frames decoded per second
of parser time, fed in chunks of ``--chunk`` bytes (64 KiB: what replaying a capture does).
``recovered`` is the share of the good frames (uplink and recharge) of both streams that came
back at their exact offset with their exact bytes; ``small_reads_*`` feed the clean stream as a
serial port delivers it (480-byte reads: one read per second of 115200-baud traffic would be
larger).  ``baseline_python_frames_per_s`` is a plain find-and-validate loop in pure Python on
the same clean stream, measured in the same run, so the ratio means something on a noisy
machine.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from functools import reduce
from operator import xor

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from assistant.protocol import FrameBlock, StreamParser  # noqa: E402
from streams import Stream, clean_uplink, faulty_uplink  # noqa: E402


def run_parser(stream: Stream, chunk: int) -> tuple[float, StreamParser, dict]:
    parser = StreamParser()
    data = stream.data
    blocks = {"uplink": [], "recharge": []}
    t0 = time.perf_counter()
    for i in range(0, len(data), chunk):
        batch = parser.feed(data[i:i + chunk])
        for name in blocks:
            blocks[name].append(batch.blocks[name])
    batch = parser.flush()
    elapsed = time.perf_counter() - t0
    for name in blocks:
        blocks[name].append(batch.blocks[name])
    got = {}
    for name, parts in blocks.items():
        joined = FrameBlock.concat(parts[0].spec, parts)
        got[name] = (joined.offsets, joined.raw)
    return elapsed, parser, got


def recovered_share(stream: Stream, got: dict) -> tuple[int, int]:
    """(frames found at the right offset with the right bytes, frames expected)."""
    a = np.frombuffer(stream.data, dtype=np.uint8)
    ok = total = 0
    for name, expected, length in (("uplink", stream.uplink_offsets, 24),
                                   ("recharge", stream.recharge_offsets, 8)):
        offs, raw = got[name]
        total += expected.size
        found = np.isin(expected, offs)
        pos = np.searchsorted(offs, expected[found])
        wire = a[expected[found][:, None] + np.arange(length)]
        same = (raw[pos].view(np.uint8).reshape(-1, length) == wire).all(axis=1)
        ok += int(same.sum())
    return ok, total


def baseline_python(data: bytes) -> tuple[float, int]:
    """A straightforward pure-Python reader: find a header, validate, slide by one."""
    frames = 0
    find = data.find
    n = len(data)
    t0 = time.perf_counter()
    p = find(b"\x7b")
    while 0 <= p <= n - 24:
        if data[p + 23] == 0x7D and reduce(xor, data[p:p + 22], 0) == data[p + 22]:
            frames += 1
            p = find(b"\x7b", p + 24)
        else:
            p = find(b"\x7b", p + 1)
    return time.perf_counter() - t0, frames


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1_000_000)
    ap.add_argument("--chunk", type=int, default=65536)
    args = ap.parse_args()

    clean = clean_uplink(args.frames)
    faulty = faulty_uplink(args.frames)

    t_clean, p_clean, got_clean = run_parser(clean, args.chunk)
    t_faulty, p_faulty, got_faulty = run_parser(faulty, args.chunk)
    ok_c, n_c = recovered_share(clean, got_clean)
    ok_f, n_f = recovered_share(faulty, got_faulty)

    small = clean_uplink(min(args.frames, 200_000), seed=3)
    t_small, p_small, _ = run_parser(small, 480)
    base_frames = min(args.frames, 200_000)
    t_base, n_base = baseline_python(clean.data[: base_frames * 24])

    print(json.dumps({
        "clean_frames_per_s": round(p_clean.frames["uplink"] / t_clean),
        "faulty_frames_per_s": round(p_faulty.frames["uplink"] / t_faulty),
        "recovered": (ok_c + ok_f) / (n_c + n_f),
        "frames": {"clean": p_clean.frames["uplink"], "faulty": p_faulty.frames["uplink"],
                   "faulty_recharge": p_faulty.frames["recharge"]},
        "faulty_stream": {"bytes": len(faulty.data), "corrupted_frames": faulty.corrupted,
                          "bad_checksum_seen": sum(p_faulty.bad_checksum.values()),
                          "stray_bytes": p_faulty.stray_bytes},
        "chunk_bytes": args.chunk,
        "small_reads_frames_per_s": round(p_small.frames["uplink"] / t_small),
        "small_reads_us_per_feed": round(t_small / (len(small.data) / 480) * 1e6, 1),
        "baseline_python_frames_per_s": round(n_base / t_base),
    }))


if __name__ == "__main__":
    main()
