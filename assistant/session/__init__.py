"""What a session keeps, free of Qt: the bounded traffic log, the link statistics, the
telemetry behind the plots and the odometry; views sample it on their own tick.  The window
feeds it what the link worker reported."""
from __future__ import annotations

from collections.abc import Iterable

from ..link.core import Traffic
from .log import BAD, DEFAULT_CAPACITY, FRAME, GAP, SENT, STRAY, LogEntry, TrafficLog
from .odometry import Odometry
from .stats import LinkStats, StatsSnapshot
from .telemetry import Telemetry


# The log takes every drain at once (the hex pane shows it); the statistics, the telemetry and
# the odometry take what piled up only when somebody reads them, or when this many items wait.
# A window showing only the hex pane reads them twice a second, so each runs a fifth as often
# as the drain, on five reads at a time: at 100 frames/s most of their cost is per call.
PENDING_LIMIT = 64


class Session:
    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        self.log = TrafficLog(capacity)
        self._stats = LinkStats()
        self._telemetry = Telemetry()
        self._odometry = Odometry()
        self._pending: list[Traffic] = []

    # Reading any of the three through the session first gives it what is pending, so what
    # is read is never behind the log.  (A view holding one directly is fed by the window's
    # tick, which catches up before it samples.)
    @property
    def stats(self) -> LinkStats:
        self.catch_up()
        return self._stats

    @property
    def telemetry(self) -> Telemetry:
        self.catch_up()
        return self._telemetry

    @property
    def odometry(self) -> Odometry:
        self.catch_up()
        return self._odometry

    def new_link(self, baud: int) -> None:
        """A port is being opened: counts, plots and the path start again; the log goes on
        (what the last port said stays readable above)."""
        self._pending.clear()  # the old port's: what it said is in the log, and it is gone
        self._stats.reset()
        self._stats.set_baud(baud)  # its arrival times are put back by the bytes that followed
        self._telemetry.reset()
        self._telemetry.set_baud(baud)
        self._odometry.reset()
        self._odometry.set_baud(baud)

    def ingest(self, items: Iterable[Traffic]) -> int:
        """Everything one drain of the link returned; the number of new log entries."""
        items = list(items)
        self._pending += items
        if len(self._pending) > PENDING_LIMIT:
            self.catch_up()
        return self.log.ingest(items)

    def catch_up(self) -> None:
        """Give the statistics, the telemetry and the odometry what is pending, in one call each
        (each keeps every read and its time)."""
        if self._pending:
            items, self._pending = self._pending, []
            self._stats.ingest(items)
            self._telemetry.ingest(items)
            self._odometry.ingest(items)


__all__ = ["BAD", "FRAME", "GAP", "PENDING_LIMIT", "SENT", "STRAY", "LinkStats", "LogEntry", "Odometry",
           "Session", "StatsSnapshot", "Telemetry", "TrafficLog"]
