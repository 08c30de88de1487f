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


class Session:
    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        self.log = TrafficLog(capacity)
        self.stats = LinkStats()
        self.telemetry = Telemetry()
        self.odometry = Odometry()

    def new_link(self, baud: int) -> None:
        """A port is being opened: counts, plots and the path start again; the log goes on
        (what the last port said stays readable above)."""
        self.stats.reset()
        self.telemetry.reset()
        self.telemetry.set_baud(baud)
        self.odometry.reset()
        self.odometry.set_baud(baud)

    def ingest(self, items: Iterable[Traffic]) -> int:
        """Everything one drain of the link returned; the number of new log entries."""
        items = list(items)
        self.stats.ingest(items)
        self.telemetry.ingest(items)
        self.odometry.ingest(items)
        return self.log.ingest(items)


__all__ = ["BAD", "FRAME", "GAP", "SENT", "STRAY", "LinkStats", "LogEntry", "Odometry",
           "Session", "StatsSnapshot", "Telemetry", "TrafficLog"]
