"""Bounded time series of what the chassis reports and what the host commanded: the data behind
the plots and the read-outs (flag_stop on the drive panel).  Qt-free; the window feeds it the
traffic it drains from the link and views sample it on their own tick.

Storage, fixed at construction (allocated and written once, so memory does not grow as it
fills, about 7 MB in all):

* **recent**: every uplink frame, float64, for the last ``RECENT_FRAMES`` frames (27 min at the
  firmware's 20 Hz, 68 s at the 480 frames/s a 115200-baud line carries).  Exact values.
* **long**: 10 ms bins (the mean of the frames in each bin, float32), ``LONG_BINS`` of them:
  10 minutes at 100 bins/s, hours at 20 Hz.  Below 100 frames/s a bin holds one frame.
* **commanded**: vx, vy, vz of every valid velocity command sent, as a step series (a sample is
  kept only when the command changes: the robot latches the last one).

A view of ``seconds`` reads the recent store when it covers the span and the long store
otherwise, so the 10 s and 60 s windows show every frame and the 10 minute window shows at most
100 samples per second.

Frame times: all frames of one read share the read's timestamp; each frame is put back in time
by the bytes that followed it in the read, at the line's byte rate (10 bits per byte), so a plot
shows no vertical stacks.  A ``Gap`` or a silence much longer than the frame period breaks the
curves: a NaN row is stored, which the plots draw as a break instead of a line across.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from ..protocol.codec import ProtocolError, check_frame, decode
from ..protocol.fields import COMMAND, UPLINK, FrameSpec
from ..protocol.parser import FrameBlock
from ..traffic import Gap, Received, Sent, Traffic

# Every value field of the status frame is a channel, in table order (flag_stop, vx, ... battery).
CHANNELS: tuple[str, ...] = tuple(f.name for f in UPLINK.value_fields)
# What a velocity command sets; mode and flag are not series anyone plots.
COMMAND_CHANNELS: tuple[str, ...] = tuple(f.name for f in COMMAND.value_fields
                                          if f.group == "velocity")

DEFAULT_BAUD = 115200
BITS_PER_BYTE = 10  # 8N1: start bit, 8 data bits, stop bit

RECENT_FRAMES = 32768
BIN_S = 0.01
LONG_SPAN_S = 600.0
# 10 minutes of bins at 100/s, plus room for the NaN rows that mark breaks.
LONG_BINS = int(LONG_SPAN_S / BIN_S * 1.024)
COMMAND_CAPACITY = 16384

# A silence breaks the curves when it is longer than BREAK_PERIODS frame periods (the mean
# period of the current unbroken run), and never for less than BREAK_MIN_S: host reads batch up
# and a USB bridge can hold bytes for tens of ms.  Before a run has a period, BREAK_FIRST_S.
BREAK_PERIODS = 5.0
BREAK_MIN_S = 0.3
BREAK_FIRST_S = 2.0
# Reads further apart than this say nothing about the frame period (a silence, a stall).
PERIOD_SPAN_MAX_S = 1.0


def line_times(item: Received, block: FrameBlock, byte_rate: float) -> np.ndarray:
    """When each frame of ``block`` finished arriving: the read's time less the time the
    bytes after the frame took on the line."""
    after = item.offset + len(item.data) - (block.offsets + block.spec.length)
    return item.mono - np.maximum(after, 0) / byte_rate


def uplink_runs(items: Iterable[Traffic], clock: "FrameClock"
                ) -> Iterator[tuple[np.ndarray, FrameBlock] | Gap]:
    """The status frames of all the reads between two gaps as one block, with each frame's
    time from ``clock``, and the gaps, in order; other traffic is left out.  The series take
    many reads in one pass: their arrays are small and most of their cost is per call."""
    times: list[np.ndarray] = []
    blocks: list[FrameBlock] = []
    for item in items:
        if isinstance(item, Received):
            block = item.batch.blocks.get(UPLINK.name)
            if block is not None and len(block):
                times.append(clock.times(item, block))
                blocks.append(block)
        elif isinstance(item, Gap):
            if blocks:
                yield _joined(times, blocks)
                times, blocks = [], []
            yield item
    if blocks:
        yield _joined(times, blocks)


def _joined(times: list[np.ndarray], blocks: list[FrameBlock]) -> tuple[np.ndarray, FrameBlock]:
    if len(blocks) == 1:
        return times[0], blocks[0]
    return np.concatenate(times), FrameBlock.concat(UPLINK, blocks)


class FrameClock:
    """Per-frame times for the frames of one read (monotonic seconds, non-decreasing).

    A frame ended no later than the read's time minus the time the bytes after it took on the
    line.  A line that is not full carries frames at the chassis's period, not back to back,
    so once that period is known (from how far apart the newest frames of successive reads
    are), the frames of a read are also put at least a period apart: a read every 0.3 s of
    a 100 Hz stream gives 30 evenly spaced frames, not a clump of 30 in 62 ms.  Read
    timestamps jitter, so a frame is never put before the one before it."""

    def __init__(self, baud: int = DEFAULT_BAUD) -> None:
        self.set_baud(baud)
        self.reset()

    def set_baud(self, baud: int) -> None:
        if not baud > 0:
            raise ValueError(f"the baud rate must be positive, got {baud!r}")
        self.byte_rate = baud / BITS_PER_BYTE

    def reset(self) -> None:
        self.last = -math.inf
        self.period = math.nan  # the chassis's frame period, once measured
        self._newest = math.nan  # the newest frame's time, at the last read

    def times(self, item: Received, block: FrameBlock) -> np.ndarray:
        t = line_times(item, block, self.byte_rate)
        newest = float(t[-1])
        if t.size > 1 and self.period > 0:
            t = np.minimum(t, newest - self.period * np.arange(t.size - 1, -1, -1))
        self._learn_period(newest, t.size)
        t = np.maximum.accumulate(np.maximum(t, self.last))
        self.last = float(t[-1])
        return t

    def _learn_period(self, newest: float, frames: int) -> None:
        since = newest - self._newest
        self._newest = newest
        if not 0 < since < PERIOD_SPAN_MAX_S:
            return  # the first read, or after a silence: nothing to learn from
        period = since / frames
        self.period = period if not self.period > 0 else 0.8 * self.period + 0.2 * period


@dataclass(frozen=True)
class Series:
    """Samples of several channels over one span: ``t`` (monotonic s) and one array per channel,
    all float64 copies (a paused plot keeps them while the buffers move on).  NaN marks a break."""

    t: np.ndarray
    values: Mapping[str, np.ndarray]
    binned: bool  # True when read from the 10 ms bins (means), False for every frame

    def __len__(self) -> int:
        return int(self.t.size)


@dataclass(frozen=True)
class Reading:
    """The newest frame: its time and every channel's value (integers stay integers)."""

    t: float
    values: Mapping[str, int | float]


class _Ring:
    """Fixed-capacity, chronological samples: one time column and one row per channel."""

    def __init__(self, capacity: int, channels: int, dtype: type) -> None:
        self.capacity = capacity
        # np.full writes every page now, so the resident size is reached at construction.
        self.t = np.full(capacity, np.nan)
        self.v = np.full((channels, capacity), np.nan, dtype=dtype)
        self.clear()

    def clear(self) -> None:
        self.head = 0  # next index written
        self.size = 0

    @property
    def nbytes(self) -> int:
        return self.t.nbytes + self.v.nbytes

    @property
    def wrapped(self) -> bool:
        return self.size == self.capacity

    def append(self, t: np.ndarray, v: np.ndarray) -> None:
        """``t``: (n,), ``v``: (channels, n)."""
        n = t.size
        if n == 0:
            return
        cap = self.capacity
        if n > cap:
            t, v, n = t[-cap:], v[:, -cap:], cap
        i = self.head
        first = min(n, cap - i)
        self.t[i:i + first] = t[:first]
        self.v[:, i:i + first] = v[:, :first]
        if n > first:
            self.t[:n - first] = t[first:]
            self.v[:, :n - first] = v[:, first:]
        self.head = (i + n) % cap
        self.size = min(cap, self.size + n)

    def oldest(self) -> float:
        if not self.size:
            return math.nan
        return float(self.t[self.head if self.wrapped else 0])

    def newest(self) -> float:
        return float(self.t[self.head - 1]) if self.size else math.nan

    def _segments(self) -> list[slice]:
        if not self.wrapped:
            return [slice(0, self.size)]
        return [slice(self.head, self.capacity), slice(0, self.head)]

    def between(self, t0: float, t1: float, rows: Iterable[int] | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
        """Copies (float64) of the samples with t0 <= t <= t1, in time order."""
        parts = []
        for seg in self._segments():
            ts = self.t[seg]
            lo = int(np.searchsorted(ts, t0, side="left"))
            hi = int(np.searchsorted(ts, t1, side="right"))
            if hi > lo:
                parts.append(slice(seg.start + lo, seg.start + hi))
        rows = list(range(self.v.shape[0])) if rows is None else list(rows)
        if not parts:
            return np.empty(0), np.empty((len(rows), 0))
        if len(parts) == 1:
            t = self.t[parts[0]].copy()
            v = self.v[rows, parts[0]].astype(np.float64, copy=False)  # fancy index: a copy
        else:
            t = np.concatenate([self.t[p] for p in parts])
            v = np.concatenate([self.v[rows, p] for p in parts], axis=1).astype(np.float64)
        return t, v


class Telemetry:
    """The decoded uplink channels and the commanded velocities, bounded; see the module text.

    Runs in the thread that calls it (the GUI thread, fed by the window's drain).  ``version``
    changes whenever data arrives, so a view redraws only when there is something new."""

    def __init__(self, baud: int = DEFAULT_BAUD, *, recent_frames: int = RECENT_FRAMES,
                 long_bins: int = LONG_BINS, command_capacity: int = COMMAND_CAPACITY) -> None:
        self.channels = CHANNELS
        self.command_channels = COMMAND_CHANNELS
        self._index = {name: i for i, name in enumerate(CHANNELS)}
        self._integer = {f.name for f in UPLINK.value_fields if not f.scaled}
        self.clock = FrameClock(baud)
        self._recent = _Ring(recent_frames, len(CHANNELS), np.float64)
        self._long = _Ring(long_bins, len(CHANNELS), np.float32)
        self._commands = _Ring(command_capacity, len(COMMAND_CHANNELS), np.float64)
        self._nan_row = np.full((len(CHANNELS), 1), np.nan)
        self.version = 0
        self.reset()

    # -- state -----------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget everything (a new port): the buffers stay allocated."""
        self._recent.clear()
        self._long.clear()
        self._commands.clear()
        self.clock.reset()
        self.frames = 0  # uplink frames ingested since the reset
        self.commands = 0  # valid velocity commands seen since the reset
        self._last_t = -math.inf
        self._break_pending = False
        self._run_t0 = math.nan  # first frame of the current unbroken run
        self._run_n = 0
        self._bin_k: int | None = None  # the open 10 ms bin: index, sums, count
        self._bin_sum_t = 0.0
        self._bin_sum = np.zeros(len(CHANNELS))
        self._bin_n = 0
        self._latest: Reading | None = None
        self._last_command: tuple[float, ...] | None = None
        self.version += 1

    def set_baud(self, baud: int) -> None:
        """The line's baud rate, for spreading the frames of one read in time."""
        self.clock.set_baud(baud)

    @property
    def nbytes(self) -> int:
        """Bytes held by the buffers: fixed at construction."""
        return self._recent.nbytes + self._long.nbytes + self._commands.nbytes

    @property
    def start(self) -> float:
        """Monotonic time of the oldest sample still held (NaN when empty): the plots' origin."""
        firsts = [r.oldest() for r in (self._recent, self._long, self._commands) if r.size]
        return min(firsts) if firsts else math.nan

    @property
    def end(self) -> float:
        """Monotonic time of the newest frame or command (NaN when empty)."""
        lasts = [r.newest() for r in (self._recent, self._commands) if r.size]
        return max(lasts) if lasts else math.nan

    # -- feeding ---------------------------------------------------------------------------

    def ingest(self, items: Iterable[Traffic]) -> int:
        """Everything one drain of the link returned; the number of uplink frames added."""
        items = list(items)
        added = 0
        changed = False
        for run in uplink_runs(items, self.clock):
            if isinstance(run, Gap):
                self._break_pending = True
            else:
                self._add_frames(*run)
                added += len(run[1])
            changed = True
        for item in items:
            if isinstance(item, Sent):  # commands are a series of their own
                changed |= self._add_command(item)
        if changed:
            self.version += 1
        return added

    def _break_threshold(self) -> float:
        if self._run_n < 2:
            return BREAK_FIRST_S
        period = (self._last_t - self._run_t0) / (self._run_n - 1)
        return max(BREAK_MIN_S, BREAK_PERIODS * period)

    def _add_frames(self, t: np.ndarray, block: FrameBlock) -> None:
        v = block.si_rows(CHANNELS)
        has_prev = math.isfinite(self._last_t)
        dt = np.empty_like(t)
        dt[0] = t[0] - self._last_t if has_prev else 0.0
        np.subtract(t[1:], t[:-1], out=dt[1:])
        cuts = np.flatnonzero(dt > self._break_threshold()).tolist()
        if self._break_pending and has_prev and cuts[:1] != [0]:
            cuts.insert(0, 0)
        self._break_pending = False
        if not cuts:
            self._store(t, v)  # the usual case: one unbroken piece
        else:
            # Split at every break; each piece after a break starts with a NaN row.
            if cuts[0] != 0:
                self._store(t[:cuts[0]], v[:, :cuts[0]])
            for lo, hi in zip(cuts, cuts[1:] + [t.size]):
                self._store_break(float(t[lo]))
                self._store(t[lo:hi], v[:, lo:hi])
        self.frames += t.size
        last = v[:, -1].tolist()
        self._latest = Reading(float(t[-1]), {
            name: (int(x) if name in self._integer else x) for name, x in zip(CHANNELS, last)})

    def _store_break(self, t: float) -> None:
        self._close_bin()
        row_t = np.array([t])
        self._recent.append(row_t, self._nan_row)
        self._long.append(row_t, self._nan_row)
        self._run_n = 0

    def _store(self, t: np.ndarray, v: np.ndarray) -> None:
        self._recent.append(t, v)
        if self._run_n == 0:
            self._run_t0 = float(t[0])
        self._run_n += t.size
        self._last_t = float(t[-1])
        self._bin(t, v)

    def _bin(self, t: np.ndarray, v: np.ndarray) -> None:
        """Means per 10 ms bin into the long store; the last bin stays open for later frames."""
        k = np.floor(t / BIN_S).astype(np.int64)
        starts = np.flatnonzero(k[1:] != k[:-1]) + 1
        starts = np.concatenate(([0], starts)) if starts.size else np.zeros(1, np.int64)
        counts = np.empty(starts.size, np.int64)
        counts[:-1] = starts[1:] - starts[:-1]
        counts[-1] = t.size - starts[-1]
        sum_t = np.add.reduceat(t, starts)
        sum_v = np.add.reduceat(v, starts, axis=1)
        if self._bin_n and int(k[0]) == self._bin_k:
            sum_t[0] += self._bin_sum_t
            sum_v[:, 0] += self._bin_sum
            counts[0] += self._bin_n
        else:
            self._close_bin()
        if starts.size > 1:
            closed = slice(0, starts.size - 1)
            self._long.append(sum_t[closed] / counts[closed], sum_v[:, closed] / counts[closed])
        self._bin_k = int(k[starts[-1]])
        self._bin_sum_t = float(sum_t[-1])
        self._bin_sum = sum_v[:, -1].copy()
        self._bin_n = int(counts[-1])

    def _close_bin(self) -> None:
        if self._bin_n:
            self._long.append(np.array([self._bin_sum_t / self._bin_n]),
                              (self._bin_sum / self._bin_n)[:, None])
        self._bin_n = 0
        self._bin_k = None

    def _add_command(self, item: Sent) -> bool:
        values = command_values(item.data)
        if values is None:
            return False
        self.commands += 1
        if values == self._last_command:
            return False  # a step series: the robot holds the last command anyway
        self._last_command = values
        self._commands.append(np.array([item.mono]), np.array(values, dtype=np.float64)[:, None])
        return True

    # -- reading ---------------------------------------------------------------------------

    def latest(self) -> Reading | None:
        """The newest frame, or None before the first one."""
        return self._latest

    def last(self, channel: str) -> int | float | None:
        """The newest value of one channel (None before the first frame)."""
        if channel not in self._index:
            raise KeyError(f"no channel {channel!r}; channels: {', '.join(CHANNELS)}")
        return None if self._latest is None else self._latest.values[channel]

    def last_command(self) -> Mapping[str, float] | None:
        if self._last_command is None:
            return None
        return dict(zip(COMMAND_CHANNELS, self._last_command))

    def _span(self, seconds: float, now: float | None) -> tuple[float, float]:
        end = self.end if now is None else now
        return end - seconds, end

    def series(self, seconds: float, now: float | None = None,
               channels: Iterable[str] | None = None) -> Series:
        """The last ``seconds`` up to ``now`` (default: the newest sample) of the channels
        asked for (default all): every frame when the recent store covers the span, else the
        10 ms means."""
        names = tuple(CHANNELS if channels is None else channels)
        rows = [self._index[n] for n in names]  # KeyError names an unknown channel
        t0, t1 = self._span(seconds, now)
        if math.isnan(t0) or not self._recent.size:
            return Series(np.empty(0), {n: np.empty(0) for n in names}, False)
        recent_covers = not self._recent.wrapped or self._recent.oldest() <= t0
        store = self._recent if recent_covers or not self._long.size else self._long
        t, v = store.between(t0, t1, rows)
        if store is self._long and self._bin_n and self._bin_sum_t / self._bin_n <= t1:
            # the open bin is the newest sample: show it rather than lag by one bin
            t = np.append(t, self._bin_sum_t / self._bin_n)
            v = np.append(v, (self._bin_sum[rows] / self._bin_n)[:, None], axis=1)
        return Series(t, dict(zip(names, v)), store is self._long)

    def window(self, channel: str, seconds: float, now: float | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
        """(t, values) of one channel over the last ``seconds``; see ``series``."""
        s = self.series(seconds, now, (channel,))
        return s.t, s.values[channel]

    def command_window(self, channel: str, seconds: float, now: float | None = None
                       ) -> tuple[np.ndarray, np.ndarray]:
        """The commanded ``channel`` as a drawn step line over the last ``seconds``: the
        command in force at the start, every change, and the last one held until ``now``."""
        x, ys = self.command_steps(seconds, now, (channel,))
        return x, ys[channel]

    def command_steps(self, seconds: float, now: float | None = None,
                      channels: Iterable[str] | None = None
                      ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(x, {channel: y}) of the commanded step lines over the last ``seconds``."""
        names = tuple(COMMAND_CHANNELS if channels is None else channels)
        rows = [COMMAND_CHANNELS.index(n) for n in names]
        t0, t1 = self._span(seconds, now)
        ring = self._commands
        if not ring.size or math.isnan(t0):
            return np.empty(0), {n: np.empty(0) for n in names}
        t, v = ring.between(-math.inf, t1, rows)
        if not t.size:
            return np.empty(0), {n: np.empty(0) for n in names}
        first = max(0, int(np.searchsorted(t, t0, side="right")) - 1)  # the one in force at t0
        t, v = t[first:], v[:, first:]
        t = t.copy()
        t[0] = max(t[0], t0)
        x = np.append(np.repeat(t, 2)[1:], t1)
        return x, {n: np.repeat(v[i], 2) for i, n in enumerate(names)}


def command_values(data: bytes) -> tuple[float, ...] | None:
    """vx, vy, vz of a write that is (or ends with, after the link's re-align preamble) a valid
    velocity command in mode 0; None for anything else (raw text, lights, recharge modes)."""
    frame = _command_frame(data, COMMAND)
    if frame is None:
        return None
    values = decode(COMMAND, frame)
    if values["mode"] != 0:
        return None
    return tuple(float(values[n]) for n in COMMAND_CHANNELS)


def _command_frame(data: bytes, spec: FrameSpec) -> bytes | None:
    # A write of several frames leaves the robot holding the last one.
    frame = bytes(data[-spec.length:])
    try:
        check_frame(spec, frame)
    except ProtocolError:
        return None
    return frame
