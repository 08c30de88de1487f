"""Link statistics for the status bar and the link-quality view: counts since the port
opened, rates over the last second, and how long ago the last good frame arrived.  Qt-free.
"""
from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..traffic import Gap, Received, Sent, Traffic
from .telemetry import BITS_PER_BYTE, line_times

RATE_WINDOW_S = 1.0
FIT_READS = 256  # reads kept for the rate/jitter fit
FIT_MIN_SPAN_S = 1.0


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
    # From a straight line through (frame count, arrival time) over the last reads: the rate
    # the chassis keeps, and how far arrivals stray from it (host side: a frame waits in the
    # OS buffer until it is read, so the read interval bounds the resolution).
    fitted_rate_hz: float | None = None
    jitter_ms: float | None = None


class LinkStats:
    def __init__(self, clock=time.monotonic, baud: int = 115200) -> None:
        self._clock = clock
        self.byte_rate = baud / BITS_PER_BYTE
        self.reset()

    def set_baud(self, baud: int) -> None:
        self.byte_rate = baud / BITS_PER_BYTE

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
        self._arrivals: deque[tuple[int, float]] = deque(maxlen=FIT_READS)  # (count, time)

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
                    # when the newest frame of the read ended on the line
                    newest = max((b for b in batch.blocks.values() if len(b)),
                                 key=lambda b: int(b.offsets[-1]) + b.spec.length)
                    arrived = float(line_times(item, newest, self.byte_rate)[-1])
                    self._arrivals.append((self.frames, arrived))
                self._recent.append((item.mono, n, len(item.data)))
            elif isinstance(item, Sent):
                self.bytes_out += len(item.data)
                self.writes += 1
            elif isinstance(item, Gap):
                self.gaps += 1
                self._arrivals.clear()  # a new run: the old clock says nothing about it

    def _rates(self, now: float) -> tuple[float, float]:
        """(frames/s, bytes/s) over the reads of the last second.  Reads may be 0.3 s apart,
        so counting what falls in the window would swing by a read's worth: what the reads
        after the first brought is divided by the time they took (or by the time since the
        newest, once the line has gone quiet for longer than that)."""
        recent = self._recent
        while recent and recent[0][0] < now - RATE_WINDOW_S:
            recent.popleft()
        if len(recent) < 2:
            return (recent[0][1] / RATE_WINDOW_S, recent[0][2] / RATE_WINDOW_S) if recent \
                else (0.0, 0.0)
        first, last = recent[0][0], recent[-1][0]
        span = max(last - first, now - last)
        frames = sum(r[1] for r in recent) - recent[0][1]
        nbytes = sum(r[2] for r in recent) - recent[0][2]
        return frames / span, nbytes / span

    def snapshot(self) -> StatsSnapshot:
        now = self._clock()
        frames_per_s, bytes_per_s = self._rates(now)
        fitted, jitter = self._fit()
        return StatsSnapshot(
            self.frames, dict(self.frames_by_type), self.bad_checksum, self.stray_bytes,
            self.bytes_in, self.bytes_out, self.writes, self.gaps, frames_per_s, bytes_per_s,
            None if self.last_frame_mono is None else max(0.0, now - self.last_frame_mono),
            fitted, jitter)

    def _fit(self) -> tuple[float | None, float | None]:
        if len(self._arrivals) < 5:
            return None, None
        a = np.array(self._arrivals, dtype=np.float64)
        n, t = a[:, 0], a[:, 1]
        if t[-1] - t[0] < FIT_MIN_SPAN_S or n[-1] == n[0]:
            return None, None
        # The least-squares line, in closed form about the means (polyfit's general solver
        # costs ten times as much, twice a second).
        dn, dt = n - n.mean(), t - t.mean()
        period = float(dn @ dt) / float(dn @ dn)
        if period <= 0:
            return None, None
        residual = dt - period * dn
        return 1.0 / period, float(np.sqrt(np.mean(residual * residual)) * 1000.0)
