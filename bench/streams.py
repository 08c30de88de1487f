"""Synthetic chassis streams for the benchmarks, built straight from ``protocol.md``.

Frames are built with numpy here, not with the project's encoder, so a benchmark that reports
``recovered = 1.0`` checks the parser against an independent construction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UPLINK_LEN, RECHARGE_LEN, ULTRASONIC_LEN = 24, 8, 19


@dataclass
class Stream:
    data: bytes
    uplink_offsets: np.ndarray  # where every good uplink frame starts
    recharge_offsets: np.ndarray
    corrupted: int  # candidates whose BCC was broken on purpose


def _frames(rng: np.random.Generator, n: int, length: int, header: int, tail: int) -> np.ndarray:
    f = rng.integers(0, 256, size=(n, length), dtype=np.uint8)
    f[:, 0] = header
    f[:, -1] = tail
    f[:, -2] = np.bitwise_xor.reduce(f[:, :-2], axis=1)
    return f


def clean_uplink(n: int, seed: int = 1) -> Stream:
    """n back-to-back uplink frames with random payloads (0x7B/0x7D appear inside them)."""
    rng = np.random.default_rng(seed)
    frames = _frames(rng, n, UPLINK_LEN, 0x7B, 0x7D)
    return Stream(frames.tobytes(), np.arange(n, dtype=np.int64) * UPLINK_LEN,
                  np.empty(0, dtype=np.int64), 0)


def faulty_uplink(n: int, seed: int = 2, p_corrupt: float = 0.05, p_noise: float = 0.05,
                  p_recharge: float = 0.3, p_truncated: float = 0.02) -> Stream:
    """n good uplink frames mixed with: corrupted frames (one payload byte changed, so the
    BCC fails), bursts of random bytes rich in 0x7B/0x7C/0x7D, truncated frames and
    interleaved 0x7C recharge frames."""
    rng = np.random.default_rng(seed)
    good = _frames(rng, n, UPLINK_LEN, 0x7B, 0x7D)
    # recharge frames whose payload cannot look like anything else keep the count exact
    pieces: list[bytes] = []
    up_offsets, rc_offsets = [], []
    pos = 0
    corrupted = 0
    specials = np.array([0x7B, 0x7C, 0x7D, 0xFA, 0xFC], dtype=np.uint8)
    kinds = rng.random((n, 4))
    for i in range(n):
        if kinds[i, 0] < p_noise:
            burst = rng.integers(0, 256, size=int(rng.integers(1, 40)), dtype=np.uint8)
            burst[rng.random(burst.size) < 0.3] = rng.choice(specials)
            pieces.append(burst.tobytes())
            pos += burst.size
        if kinds[i, 1] < p_corrupt:
            bad = good[i].copy()
            bad[int(rng.integers(1, UPLINK_LEN - 2))] ^= np.uint8(int(rng.integers(1, 256)))
            pieces.append(bad.tobytes())
            pos += UPLINK_LEN
            corrupted += 1
        if kinds[i, 2] < p_truncated:
            cut = int(rng.integers(1, UPLINK_LEN - 1))
            pieces.append(good[i, :cut].tobytes())
            pos += cut
        up_offsets.append(pos)
        pieces.append(good[i].tobytes())
        pos += UPLINK_LEN
        if kinds[i, 3] < p_recharge:
            rc = _frames(rng, 1, RECHARGE_LEN, 0x7C, 0x7F)[0]
            rc_offsets.append(pos)
            pieces.append(rc.tobytes())
            pos += RECHARGE_LEN
    data = np.frombuffer(b"".join(pieces), dtype=np.uint8).copy()
    up = np.array(up_offsets, dtype=np.int64)
    rc = np.array(rc_offsets, dtype=np.int64)
    _remove_impostors(data, up, rc)
    return Stream(data.tobytes(), up, rc, corrupted)


def _valid_starts(a: np.ndarray, length: int, header: int, tail: int) -> np.ndarray:
    m = a.size - length + 1
    cand = np.flatnonzero((a[:m] == header) & (a[length - 1:] == tail))
    window = a[cand[:, None] + np.arange(length - 1)]
    return cand[np.bitwise_xor.reduce(window, axis=1) == 0]  # XOR incl. the BCC byte is 0


def _remove_impostors(a: np.ndarray, up: np.ndarray, rc: np.ndarray) -> None:
    """Random filler can, rarely, contain a valid frame by chance, which would rightly be
    accepted and could swallow the real frame after it.  Break every such impostor that
    starts outside the intended frames, so that the right answer is known exactly."""
    inside = np.zeros(a.size + 1, dtype=np.int32)
    for offs, ln in ((up, UPLINK_LEN), (rc, RECHARGE_LEN)):
        np.add.at(inside, offs, 1)
        np.add.at(inside, offs + ln, -1)
    inside = np.cumsum(inside)[:-1] > 0
    intended = set(up.tolist()) | set(rc.tolist())
    while True:
        found = np.concatenate((_valid_starts(a, UPLINK_LEN, 0x7B, 0x7D),
                                _valid_starts(a, RECHARGE_LEN, 0x7C, 0x7F),
                                _valid_starts(a, ULTRASONIC_LEN, 0xFA, 0xFC)))
        impostors = [int(p) for p in found if int(p) not in intended and not inside[p]]
        if not impostors:
            return
        a[impostors] = 0x00
