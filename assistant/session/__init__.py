"""What a session keeps, free of Qt: the bounded traffic log and the link statistics; views
sample it on their own tick.  The window feeds it what the link worker reported."""
from __future__ import annotations

from collections.abc import Iterable

from ..link.core import Traffic
from .log import BAD, DEFAULT_CAPACITY, FRAME, GAP, SENT, STRAY, LogEntry, TrafficLog
from .stats import LinkStats, StatsSnapshot


class Session:
    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        self.log = TrafficLog(capacity)
        self.stats = LinkStats()

    def ingest(self, items: Iterable[Traffic]) -> int:
        """Everything one drain of the link returned; the number of new log entries."""
        items = list(items)
        self.stats.ingest(items)
        return self.log.ingest(items)


__all__ = ["BAD", "FRAME", "GAP", "SENT", "STRAY", "LinkStats", "LogEntry", "Session",
           "StatsSnapshot", "TrafficLog"]
