"""What a session keeps, free of Qt: the bounded traffic log, the link statistics, the
telemetry behind the plots and the odometry; views sample it on their own tick.  The window
feeds it what the link worker reported."""
from __future__ import annotations

from collections.abc import Iterable

from ..link.core import Received, Traffic
from ..protocol.parser import FrameBlock, ParseBatch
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
        self.stats.set_baud(baud)  # its arrival times are put back by the bytes that followed
        self.telemetry.reset()
        self.telemetry.set_baud(baud)
        self.odometry.reset()
        self.odometry.set_baud(baud)

    def ingest(self, items: Iterable[Traffic]) -> int:
        """Everything one drain of the link returned; the number of new log entries."""
        items = list(items)
        self.stats.ingest(items)
        # The series cost per read, not per frame: a flood of reads is one read to them.
        series_items = merge_reads(items) if len(items) > MERGE_ABOVE else items
        self.telemetry.ingest(series_items)
        self.odometry.ingest(series_items)
        return self.log.ingest(items)


# More reads than this in one drain (a flood, or a window that was busy) are merged for the
# telemetry and the odometry.  The log and the statistics keep every read and its time.
MERGE_ABOVE = 8


def merge_reads(items: list[Traffic]) -> list[Traffic]:
    """Runs of consecutive reads joined into one read each (its time is the last one's; the
    frame clock puts the frames back by the bytes that followed them)."""
    out: list[Traffic] = []
    run: list[Received] = []

    def close() -> None:
        if len(run) == 1:
            out.append(run[0])
        elif run:
            blocks = {}
            for name in run[0].batch.blocks:
                parts = [r.batch.blocks[name] for r in run if len(r.batch.blocks[name])]
                blocks[name] = (FrameBlock.concat(run[0].batch.blocks[name].spec, parts)
                                if parts else run[0].batch.blocks[name])
            batch = ParseBatch(blocks, [b for r in run for b in r.batch.bad],
                               [s for r in run for s in r.batch.stray])
            last = run[-1]
            out.append(Received(last.t, last.mono, run[0].offset,
                                b"".join(r.data for r in run), batch))
        run.clear()

    for item in items:
        if isinstance(item, Received) and (not run or item.offset == run[-1].offset
                                           + len(run[-1].data)):
            run.append(item)
        else:
            close()
            if isinstance(item, Received):
                run.append(item)
            else:
                out.append(item)
    close()
    return out


__all__ = ["BAD", "FRAME", "GAP", "SENT", "STRAY", "LinkStats", "LogEntry", "Odometry",
           "Session", "StatsSnapshot", "Telemetry", "TrafficLog"]
