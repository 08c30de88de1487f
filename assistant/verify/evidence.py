"""What a verification run saw: every status frame with its time, the link's checksum and
stray counts, and every command sent.  Fed with the link's traffic (the frames the link's one
StreamParser decoded; nothing is parsed twice), read by the checks.  Thread-safe: fed from the
link's thread (or the window's drain), read from the runner's.

Times are *chassis seconds*: the host's monotonic time times ``scale`` (1 on real hardware; a
``sim://`` URL with ``timescale=K`` runs its chassis K times faster, and so does this clock).
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from ..protocol.fields import UPLINK
from ..session.telemetry import command_values
from ..traffic import ArrivalTimes, Gap, Received, Sent, Traffic

# The status frame's value fields, in table order: flag_stop, vx, vy, vz, ax .. gz, battery.
CHANNELS: tuple[str, ...] = tuple(f.name for f in UPLINK.value_fields)
_COLUMN = {name: i for i, name in enumerate(CHANNELS)}


@dataclass(frozen=True)
class Window:
    """The status frames between two times: ``t`` and one array per channel."""

    t: np.ndarray
    values: np.ndarray  # a row per frame, a column per channel

    def __len__(self) -> int:
        return int(self.t.size)

    def __getitem__(self, channel: str) -> np.ndarray:
        return self.values[:, _COLUMN[channel]]

    def speed(self) -> np.ndarray:
        """The largest of |vx|, |vy|, |vz| per frame: how much the chassis says it moves."""
        return np.max(np.abs(self.values[:, 1:4]), axis=1) if len(self) else np.empty(0)


class Evidence:
    """The run's record.  ``feed`` from any one thread; everything else from any thread."""

    def __init__(self, scale: float = 1.0) -> None:
        if not scale > 0:
            raise ValueError("the clock scale must be positive")
        self.scale = scale
        self._lock = threading.Condition()
        self._arrivals = ArrivalTimes()  # each frame's time: when its last byte was read
        self._t: list[np.ndarray] = []
        self._v: list[np.ndarray] = []
        self._joined: tuple[np.ndarray, np.ndarray] | None = None
        self.frames = 0
        self.bad_checksum = 0
        # after the first good frame (a boot banner before it is normal), less the bytes of
        # bad-BCC candidates
        self.stray_bytes = 0
        self.stray_before = 0
        self.bytes = 0
        self.gaps = 0
        self._first_offset: int | None = None
        self.commands: list[tuple[float, tuple[float, float, float]]] = []  # (t, (vx, vy, vz))
        self.first_frame_t: float | None = None
        self.last_frame_t: float | None = None

    # -- feeding -------------------------------------------------------------------------------

    def feed(self, items: Iterable[Traffic]) -> None:
        for item in items:
            self.add(item)

    def add(self, item: Traffic) -> None:
        """One traffic item: a read's frames, bad candidates and strays; a command; a gap."""
        if isinstance(item, Received):
            self._add_read(item)
        elif isinstance(item, Sent):
            values = command_values(item.data)
            if values is not None:
                with self._lock:
                    self.commands.append((item.mono * self.scale, values))
        elif isinstance(item, Gap):
            with self._lock:
                self.gaps += 1
                self._arrivals.reset()

    def _add_read(self, item: Received) -> None:
        batch = item.batch
        block = batch.blocks.get(UPLINK.name)
        with self._lock:
            self.bytes += len(item.data)
            if block is not None and len(block):
                if self._first_offset is None:
                    self._first_offset = int(block.offsets[0])
                t = self._arrivals.monos(block.offsets + block.spec.length, item) * self.scale
                self._t.append(t)
                self._v.append(block.si_rows(CHANNELS).T.copy())
                self._joined = None
                self.frames += len(block)
                if self.first_frame_t is None:
                    self.first_frame_t = float(t[0])
                self.last_frame_t = float(t[-1])
            self._arrivals.add(item)
            self.bad_checksum += len(batch.bad)
            # The bytes of a bad-BCC candidate are stray to the parser; they are link.bcc's
            # to count, so link.stray counts only the bytes that look like no frame at all.
            first = self._first_offset
            covered = sum(b.spec.length for b in batch.bad if first is not None and b.offset > first)
            for stray in batch.stray:
                if first is not None and stray.offset > first:
                    self.stray_bytes += stray.length
                else:
                    self.stray_before += stray.length
            self.stray_bytes = max(0, self.stray_bytes - covered)
            self._lock.notify_all()

    # -- reading -------------------------------------------------------------------------------

    def now(self, mono: float) -> float:
        """A host monotonic time in chassis seconds."""
        return mono * self.scale

    def _all(self) -> tuple[np.ndarray, np.ndarray]:
        if self._joined is None:
            if self._t:
                self._joined = (np.concatenate(self._t), np.concatenate(self._v))
                self._t, self._v = [self._joined[0]], [self._joined[1]]
            else:
                self._joined = (np.empty(0), np.empty((0, len(CHANNELS))))
        return self._joined

    def window(self, t0: float = -np.inf, t1: float = np.inf) -> Window:
        """The frames with t0 <= t < t1."""
        with self._lock:
            t, v = self._all()
        lo, hi = np.searchsorted(t, t0, "left"), np.searchsorted(t, t1, "left")
        return Window(t[lo:hi], v[lo:hi])

    def newest(self) -> dict[str, float] | None:
        with self._lock:
            t, v = self._all()
        if not t.size:
            return None
        return dict(zip(CHANNELS, v[-1].tolist()), t=float(t[-1]))

    def wait_for_frames(self, count: int, timeout_s: float) -> bool:
        """Block until ``count`` frames in all have arrived, or ``timeout_s`` real seconds."""
        with self._lock:
            return self._lock.wait_for(lambda: self.frames >= count, timeout_s)

    def counts(self) -> dict[str, int]:
        with self._lock:
            return {"frames": self.frames, "bad_checksum": self.bad_checksum,
                    "stray_bytes": self.stray_bytes, "stray_before_first_frame": self.stray_before,
                    "bytes": self.bytes, "gaps": self.gaps}
