"""Frames built for the tests straight from protocol.md, with struct and XOR only.

Deliberately independent of ``assistant.protocol``: a test that builds its expected bytes with
the code under test proves nothing.
"""
from __future__ import annotations

import struct
from functools import reduce
from operator import xor

MANUAL_UPLINK = bytes.fromhex("7B 00 00 9B 00 00 FF DF 00 60 00 0C 40 A8 FF FD 00 06 00 1E 5B 87 82 7D")
MANUAL_COMMAND = bytes.fromhex("7B 00 00 00 64 00 00 00 00 1F 7D")  # vx 100 mm/s
VX02_VZ05_COMMAND = bytes.fromhex("7B 00 00 00 C8 00 00 01 F4 46 7D")
STOP_COMMAND = bytes.fromhex("7B 00 00 00 00 00 00 00 00 7B 7D")


def xor_all(data: bytes) -> int:
    return reduce(xor, data, 0)


def uplink(flag_stop: int = 0, vx: int = 0, vy: int = 0, vz: int = 0,
           accel: tuple[int, int, int] = (0, 0, 16384), gyro: tuple[int, int, int] = (0, 0, 0),
           battery_mv: int = 24000, *, bcc_delta: int = 0) -> bytes:
    """An uplink frame from raw wire integers (mm/s, mrad/s, LSB, mV)."""
    body = struct.pack(">BBhhhhhhhhhH", 0x7B, flag_stop, vx, vy, vz, *accel, *gyro, battery_mv)
    return body + bytes([xor_all(body) ^ bcc_delta, 0x7D])


def recharge(current_ma: int = 0, ir: int = 0, charging: int = 0, mode: int = 0,
             *, bcc_delta: int = 0) -> bytes:
    body = struct.pack(">BhBBB", 0x7C, current_ma, ir, charging, mode)
    return body + bytes([xor_all(body) ^ bcc_delta, 0x7F])


def ultrasonic(distances_mm: tuple[int, ...] = (0,) * 6, faults: int = 0,
               *, bcc_delta: int = 0) -> bytes:
    body = struct.pack(">B6hI", 0xFA, *distances_mm, faults)
    return body + bytes([xor_all(body) ^ bcc_delta, 0xFC])


def command(vx: int = 0, vy: int = 0, vz: int = 0, mode: int = 0, flag: int = 0,
            *, bcc_delta: int = 0) -> bytes:
    body = struct.pack(">BBBhhh", 0x7B, mode, flag, vx, vy, vz)
    return body + bytes([xor_all(body) ^ bcc_delta, 0x7D])


# (name, length, header, tail) of every chassis -> PC frame type, for the reference scanner
UPLINK_TYPES = (("uplink", 24, 0x7B, 0x7D), ("recharge", 8, 0x7C, 0x7F),
                ("ultrasonic", 19, 0xFA, 0xFC))
COMMAND_TYPES = (("command", 11, 0x7B, 0x7D),)


def reference_scan(data: bytes, types=UPLINK_TYPES, max_stray_run: int = 4096) -> list[tuple]:
    """The obvious, slow reader protocol.md describes: at each position try every frame
    type; accept a full match and jump over it, else note a failed candidate and move ONE
    byte on.  A failed candidate counts as a bad frame only when all its bytes are stray (it
    does not run into a good frame, nor start inside a bad frame counted before it); stray
    runs are cut every ``max_stray_run`` bytes, but never inside a bad frame (the piece ends
    before it, or after it when it starts the piece).
    Returns ('stray', offset, bytes) / ('bad', name, offset, expected, actual) /
    ('frame', name, offset, bytes) tuples in stream order."""
    frames: list[tuple] = []
    candidates: list[tuple] = []
    p = 0
    n = len(data)
    while p < n:
        for name, length, header, tail in types:
            if data[p] == header and p + length <= n and data[p + length - 1] == tail:
                expected = xor_all(data[p:p + length - 2])
                if expected == data[p + length - 2]:
                    frames.append(("frame", name, p, data[p:p + length]))
                    p += length
                    break
                candidates.append((name, p, length, expected, data[p + length - 2]))
        else:
            p += 1
    owner = bytearray(n)  # 1 where a good frame's byte sits
    for _, _, at, frame in frames:
        owner[at:at + len(frame)] = b"\x01" * len(frame)
    bad: list[tuple] = []
    last_end = 0
    for name, at, length, expected, actual in candidates:
        if at < last_end or any(owner[at:at + length]):
            continue
        bad.append(("bad", name, at, expected, actual, length))
        last_end = at + length
    events: list[tuple] = [f for f in frames]
    # the stray runs between frames, cut into pieces
    run_start = None
    for at in range(n + 1):
        stray = at < n and not owner[at]
        if stray and run_start is None:
            run_start = at
        elif not stray and run_start is not None:
            s = run_start
            while s < at:
                cut = min(at, s + max_stray_run)
                for b in bad:
                    if b[2] < cut < b[2] + b[5]:
                        cut = b[2] if b[2] > s else b[2] + b[5]
                        break
                events.append(("stray", s, data[s:cut]))
                s = cut
            run_start = None
    events += [b[:5] for b in bad]
    rank = {"stray": 0, "bad": 1, "frame": 2}
    events.sort(key=lambda e: (e[1] if e[0] == "stray" else e[2], rank[e[0]]))
    return events
