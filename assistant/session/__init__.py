"""What a session keeps, free of Qt: the bounded traffic log, the link statistics, the
telemetry behind the plots and the odometry; views sample it on their own tick.  The window
feeds it what the link worker reported."""
from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from ..protocol.fields import UPLINK, UPLINK_SPECS
from ..traffic import Received, Traffic
from .log import BAD, DEFAULT_CAPACITY, FRAME, GAP, SENT, STRAY, LogEntry, TrafficLog
from .odometry import Odometry
from .stats import LinkStats, StatsSnapshot
from .telemetry import Telemetry


# The log takes every drain at once (the hex pane shows it); the statistics, the telemetry and
# the odometry take what piled up only when somebody reads them, or when this many items wait.
# Behind the hex pane the statistics are read twice a second (the status bar) and the series
# not at all, so they run on many reads at a time: at 100 frames/s most of their cost is per
# call.  Behind the plots the window has the series catch up at every tick.
PENDING_LIMIT = 32


@dataclass(frozen=True)
class NewestFrame:
    data: bytes  # the frame's wire bytes
    t: float  # host wall-clock time of the read that brought it
    mono: float  # host monotonic time of that read


class Session:
    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        self.log = TrafficLog(capacity)
        # What "now" is for the age of the last frame and the rates: None for the host's
        # monotonic clock, or a replay's recorded clock (its reads carry recorded times).
        self.clock: Callable[[], float] | None = None
        self._stats = LinkStats(clock=self.now)
        self._telemetry = Telemetry()
        self._odometry = Odometry()
        self._stats_pending: list[Traffic] = []
        self._series_pending: list[Traffic] = []  # the telemetry's and the odometry's
        self._flag_stop: int | None = None
        self._newest: dict[str, NewestFrame] = {}
        self._newest_specs = tuple(s.name for s in UPLINK_SPECS)

    def now(self) -> float:
        """The monotonic time the last frame's age is measured against (see ``clock``)."""
        return time.monotonic() if self.clock is None else self.clock()

    # Reading any of the three through the session first gives it what is pending, so what
    # is read is never behind the log.  (A view holding one directly is fed by the window's
    # tick, which catches up before it samples.)
    @property
    def stats(self) -> LinkStats:
        self._catch_up_stats()
        return self._stats

    @property
    def telemetry(self) -> Telemetry:
        self._catch_up_series()
        return self._telemetry

    @property
    def odometry(self) -> Odometry:
        self._catch_up_series()
        return self._odometry

    @property
    def flag_stop(self) -> int | None:
        """flag_stop of the newest status frame of this link (None before the first one):
        what the drive panel shows, known without the series catching up."""
        return self._flag_stop

    def newest(self, name: str = UPLINK.name) -> NewestFrame | None:
        """The newest good frame of a type on this link (None before the first one): what the
        live readout shows, known without the series catching up."""
        return self._newest.get(name)

    def adopt(self, name: str, frame: NewestFrame) -> None:
        """``frame`` is this chassis's newest of type ``name`` though another port brought it
        (the same board's second port: USART1's 0x7C frames beside USART3's status)."""
        self._newest[name] = frame

    def new_link(self, baud: int) -> None:
        """A port is being opened: counts, plots and the path start again; the log goes on
        (what the last port said stays readable above)."""
        # What is pending is the old port's: it is in the log, and its counts start again.
        self._stats_pending.clear()
        self._series_pending.clear()
        self._flag_stop = None
        self._newest.clear()
        self.log.new_link(baud)
        self._stats.reset()
        self._stats.set_baud(baud)  # its arrival times are put back by the bytes that followed
        self._telemetry.reset()
        self._telemetry.set_baud(baud)
        self._odometry.reset()
        self._odometry.set_baud(baud)

    def ingest(self, items: Iterable[Traffic]) -> int:
        """Everything one drain of the link returned; the number of new log entries."""
        items = list(items)
        missing = len(self._newest_specs)
        found: set[str] = set()
        for item in reversed(items):
            if not isinstance(item, Received):
                continue
            for name, block in item.batch.blocks.items():
                if name not in found and len(block):
                    found.add(name)
                    self._newest[name] = NewestFrame(block.raw[-1:].tobytes(), item.t, item.mono)
                    if name == UPLINK.name:
                        self._flag_stop = int(block.raw["flag_stop"][-1])
            if len(found) == missing:
                break
        self._stats_pending += items
        self._series_pending += items
        if len(self._stats_pending) > PENDING_LIMIT:
            self._catch_up_stats()
        if len(self._series_pending) > PENDING_LIMIT:
            self._catch_up_series()
        return self.log.ingest(items)

    def catch_up(self) -> None:
        """Give the statistics, the telemetry and the odometry what is pending, in one call each
        (each keeps every read and its time)."""
        self._catch_up_stats()
        self._catch_up_series()

    def _catch_up_stats(self) -> None:
        if self._stats_pending:
            items, self._stats_pending = self._stats_pending, []
            self._stats.ingest(items)

    def _catch_up_series(self) -> None:
        if self._series_pending:
            items, self._series_pending = self._series_pending, []
            self._telemetry.ingest(items)
            self._odometry.ingest(items)


__all__ = ["BAD", "FRAME", "GAP", "NewestFrame", "PENDING_LIMIT", "SENT", "STRAY", "LinkStats",
           "LogEntry", "Odometry", "Session", "StatsSnapshot", "Telemetry", "TrafficLog"]
