"""Link statistics for the status bar and the link-quality view: counts since the port
opened, rates over the last second, and how long ago the last good frame arrived.  Qt-free.
"""
from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

from ..link.core import Gap, Received, Sent, Traffic

RATE_WINDOW_S = 1.0


@dataclass(frozen=True)
class StatsSnapshot:
    frames: int  # good frames of every type
    frames_by_type: dict[str, int]
    bad_checksum: int
    stray_bytes: int
    bytes_in: int
    bytes_out: int
    writes: int
    gaps: int
    frames_per_s: float
    bytes_per_s: float
    last_frame_age_s: float | None  # None: no good frame yet


class LinkStats:
    def __init__(self, clock=time.monotonic) -> None:
        self._clock = clock
        self.reset()

    def reset(self) -> None:
        self.frames_by_type: dict[str, int] = {}
        self.bad_checksum = 0
        self.stray_bytes = 0
        self.bytes_in = 0
        self.bytes_out = 0
        self.writes = 0
        self.gaps = 0
        self.last_frame_mono: float | None = None
        self._recent: deque[tuple[float, int, int]] = deque()  # (mono, frames, bytes)

    @property
    def frames(self) -> int:
        return sum(self.frames_by_type.values())

    def ingest(self, items: Iterable[Traffic]) -> None:
        for item in items:
            if isinstance(item, Received):
                batch = item.batch
                n = 0
                for name, block in batch.blocks.items():
                    if len(block):
                        self.frames_by_type[name] = self.frames_by_type.get(name, 0) + len(block)
                        n += len(block)
                self.bad_checksum += len(batch.bad)
                self.stray_bytes += sum(s.length for s in batch.stray)
                self.bytes_in += len(item.data)
                if n:
                    self.last_frame_mono = item.mono
                self._recent.append((item.mono, n, len(item.data)))
            elif isinstance(item, Sent):
                self.bytes_out += len(item.data)
                self.writes += 1
            elif isinstance(item, Gap):
                self.gaps += 1

    def snapshot(self) -> StatsSnapshot:
        now = self._clock()
        recent = self._recent
        while recent and recent[0][0] < now - RATE_WINDOW_S:
            recent.popleft()
        frames = sum(r[1] for r in recent)
        nbytes = sum(r[2] for r in recent)
        return StatsSnapshot(
            self.frames, dict(self.frames_by_type), self.bad_checksum, self.stray_bytes,
            self.bytes_in, self.bytes_out, self.writes, self.gaps,
            frames / RATE_WINDOW_S, nbytes / RATE_WINDOW_S,
            None if self.last_frame_mono is None else max(0.0, now - self.last_frame_mono))
