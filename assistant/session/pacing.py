"""How fast a connection's link is drained into its session and its hex pane refreshed, free
of Qt: the pace of the drain's turns, the link's read interval, whether the pane pulls at a
drain, how much of the link's backlog one slice of the drain takes, and how long one wake-up
of the window's display clock runs.

The window's display clock gives the drain its turns and a timer chains a flood's slices
(ui/connection.py, ui/display_clock.py); this module keeps the rules, and reads no clock itself: every time is
handed in, so a test drives it with a fake one.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

# The link is drained into the session, and the hex pane refreshed, at most at 10 Hz: nobody
# reads 480 lines a second, every refresh repaints each visible line (they all scroll), and on
# these machines every wake-up has a price.  A read after a quiet tick is drained at once.
# Every period of the display clock is a multiple of the ones before it (50, 100, 300,
# 600 ms), so the views' turns fall on the same wake-ups.
TICK_S = 0.1
# the hex pane's decoded table refreshes a few times a second at the most: readable (a multiple
# of the window's other display periods: see ui/display_clock.py)
LIVE_TABLE_S = 0.3
DRAIN_SLICE = 24  # reads per slice at most
# A slice also ends once its time is spent: it takes the reads a few at a time and looks at
# the clock in between.  A flood's reads are ~4 KB (~150 lines each for the log to build and
# frames for the series to decode), and a fixed 24 of them, with the series catching up on 32
# reads at once and the pane's pull in the same slice, ran for 30-46 ms.
SLICE_BUDGET_S = 0.012
# Reads taken between two looks at the clock at the most.  How many is from what the last
# reads cost: as many as still fit the budget, one while nothing is known yet (a fixed 4
# reads of a flood were one step of 15-55 ms, past the budget before the first look).
SLICE_STEP = 4
# A pull due that took at least this share of the budget last time has a slice of its own:
# it and a step of reads together ran past the budget, whatever the step was.
PULL_ALONE = 0.5
# The display clock's turns at one wake-up: once this much of the wake-up is spent, the views
# still due have their turns at the next one, SLICE_GAP_S later (the health badges, the
# status bar, the readout and the plots at one wake-up ran for 100-180 ms in a flood).
CLOCK_PASS_BUDGET_S = 0.012
# The next slice of a backlog waits this long, on one timer: slices chained on 1 ms timers
# (and a tick starting a second chain) were measured to run back to back for 90 ms before
# any other timer got a turn; a real pause lets input, paints and timers in.
SLICE_GAP_S = 0.004
# While the plots or the path are shown, data is taken at 20 Hz: fresh enough for their
# redraw (which waits until the curves have moved two pixels), with two thirds of the
# wake-ups 30 Hz would cost.
LIVE_TICK_S = 0.05
# Above this many new lines a second the pane (and its decoded table) refreshes every sixth
# tick only, and the link is asked to read at that pace too: the lines scroll too fast to
# read either way (pause to read them), each refresh paints a whole screen of new lines, and
# each read and parse costs about the same whatever its size.  Every sixth rather than every
# third tick: painting the pane was more than half the window's work at 100 frames/s, and
# a screenful that stays 0.6 s is no less readable than one that stays 0.3 s (bench/
# gui_ingest.py, in one run at load ~5: the GUI thread 5.8 -> 4.95 % of a core at 100
# frames/s, 5.8 -> 4.8 % at 480).
FAST_LINES_PER_S = 50
# ...and back to every tick only below this many: a stream near the line between the two
# paces (the estimate moves by a read's worth of lines) is not flipped from one to the other.
SLOW_LINES_PER_S = 40
LINE_RATE_S = 2.0  # the lines a second are counted over about this long
FAST_PANE_TICKS = 6
# ...and the pane itself (its painting, and the window's flush of it, still most of the
# window's work at 100 frames/s) shows what is new at every other one of those drains: the
# data and the readout keep the drain's pace; the screenful of hex lines and the decoded
# table (the newest frame among them) stay 1.2 s.
FAST_PULL_TICKS = 2 * FAST_PANE_TICKS
# While a guided check runs the link reads every few ms, so each frame is timed to a few ms
# (the rise times it judges are 50-300 ms), and the drain feeds its evidence at 20 Hz.
VERIFY_POLL_S = 0.002
# The reads of a fast stream come about a pane's pace apart, a little less now and then: a
# pull this share of that pace after the last one is not early.
PULL_SLACK = 0.8


class LineRate:
    """New log lines a second, over about the last LINE_RATE_S, from the log's sequence
    numbers alone (reading the statistics would make them catch up at every tick).  The lines
    come a hand-over at a time, so over one second the estimate moved by a third either way."""

    def __init__(self, span_s: float = LINE_RATE_S) -> None:
        self.span_s = span_s
        self._marks: deque[tuple[float, int]] = deque()  # (time, the log's next_seq)

    def add(self, now: float, next_seq: int) -> float:
        """The log's ``next_seq`` at ``now``; the rate (0 until 0.2 s have been seen)."""
        marks = self._marks
        marks.append((now, next_seq))
        while len(marks) > 2 and marks[1][0] < now - self.span_s:
            marks.popleft()
        span = now - marks[0][0]
        return (marks[-1][1] - marks[0][1]) / span if span >= 0.2 else 0.0

    def clear(self) -> None:
        self._marks.clear()


@dataclass(frozen=True)
class PanePace:
    """What one drain with the pane in sight does: ``pull`` (the pane shows what is new),
    ``poll_s`` (the link's read interval to ask for), ``period_s`` (the drain's period, or
    None: the live pace of the plots, the path or a check keeps it)."""

    pull: bool
    poll_s: float
    period_s: float | None
    pane_s: float = TICK_S  # the pane's own pace (its decoded table's refresh, at the least)
    # how often the pane shows what is new (FAST_PULL_TICKS on a stream too fast to read):
    # the health badges' pace (their verdicts are on the last 8 s)
    show_s: float = TICK_S


class DrainPacing:
    """One connection's drain pace.  ``live``: the plots or the path are shown (the data is
    taken at LIVE_TICK_S); ``verifying``: a guided check runs (the link reads at
    VERIFY_POLL_S, the drain at the live tick)."""

    def __init__(self) -> None:
        self.live = False
        self.verifying = False
        self.fast = False  # lines too fast to read: the pane's pace is FAST_PANE_TICKS
        self.last_pull = 0.0  # when the pane last pulled
        self.pull_cost = 0.0  # how long that pull took
        self.read_cost: float | None = None  # what a read cost the drain (None: not known)
        self.line_rate = LineRate()

    @property
    def tick_s(self) -> float:
        """The drain's period with no pane to pace it."""
        return LIVE_TICK_S if self.live or self.verifying else TICK_S

    @property
    def poll_s(self) -> float:
        """The link's read interval with no pane to pace it."""
        if self.verifying:
            return VERIFY_POLL_S
        return LIVE_TICK_S if self.live else TICK_S

    def new_link(self) -> None:
        """A new line, a new pace: the lines a second are counted afresh."""
        self.line_rate.clear()

    def pane(self, now: float, next_seq: int) -> PanePace:
        """A drain at ``now`` with the hex pane in sight and the log at ``next_seq``."""
        rate = self.line_rate.add(now, next_seq)
        fast = self.fast = rate > (SLOW_LINES_PER_S if self.fast else FAST_LINES_PER_S)
        # Lines too fast to read: the link may gather them for a whole refresh (as long as
        # the line is slow enough for that), one read and one parse per refresh.
        pace = (FAST_PANE_TICKS if fast else 1) * TICK_S
        poll = VERIFY_POLL_S if self.verifying else pace
        period = None if self.live or self.verifying else pace
        early = PULL_SLACK * FAST_PULL_TICKS * TICK_S - (now - self.last_pull)
        return PanePace(not (fast and early > 0), poll, period, max(pace, LIVE_TABLE_S),
                        FAST_PULL_TICKS * TICK_S if fast else max(pace, LIVE_TABLE_S))

    def pulled(self, at: float, cost: float) -> None:
        """The pane pulled at ``at`` and took ``cost`` seconds."""
        self.last_pull, self.pull_cost = at, cost

    def slice(self, start: float, pull: bool, waiting: int = 0) -> "DrainSlice":
        """The budget of a slice starting at ``start``; a pull due in it counts as much as the
        last one took.  ``waiting``: the reads in the link's inbox.  A pull that took half
        the budget, with more reads waiting than the rest of it takes, has the slice to
        itself (no reads: they follow in the next)."""
        alone = (pull and self.pull_cost >= PULL_ALONE * SLICE_BUDGET_S
                 and self.pull_cost + waiting * (self.read_cost or 0.0) > SLICE_BUDGET_S)
        return DrainSlice(start + SLICE_BUDGET_S - (self.pull_cost if pull else 0.0), start,
                          self, reads=not alone)


_ROUNDING_S = 1e-9  # a read that fits exactly fits, whatever the sums of times round to


class DrainSlice:
    """One slice of a drain: reads taken a step at a time, at most DRAIN_SLICE, while one more
    read still fits before the deadline; a step is as many reads as fit, from what the last
    reads cost (``DrainPacing.read_cost``: one slice tells the next), at most SLICE_STEP.
    ``reads=False``: a slice that takes none (the pull has it)."""

    def __init__(self, deadline: float, start: float, pacing: DrainPacing | None = None, *,
                 reads: bool = True) -> None:
        self.deadline = deadline
        self.taken = 0
        self.reads = reads
        self._now = start
        self._pacing = pacing if pacing is not None else DrainPacing()

    @property
    def read_cost(self) -> float | None:
        return self._pacing.read_cost

    def step(self) -> int:
        """How many reads to take next (0: none in this slice)."""
        left = DRAIN_SLICE - self.taken
        if not self.reads or left <= 0:
            return 0
        cost = self._pacing.read_cost
        if cost is None:
            return 1  # the first read says what reads cost
        fits = int((self.deadline - self._now + _ROUNDING_S) / cost) if cost > 0 else SLICE_STEP
        return max(1, min(SLICE_STEP, left, fits))

    def took(self, got: int, step_start: float, now: float, more: bool) -> bool:
        """A step that began at ``step_start`` took ``got`` reads and ended at ``now``;
        ``more``: reads are still waiting.  True to take another step."""
        self.taken += got
        self._now = now
        if got:
            self._pacing.read_cost = cost = (now - step_start) / got
        else:
            cost = self._pacing.read_cost or 0.0
        return bool(more and got and self.taken < DRAIN_SLICE
                    and now + cost <= self.deadline + _ROUNDING_S)


class ClockPass:
    """One wake-up of the display clock: the views due take their turns in order while
    ``more(now)`` says the pass's budget is not spent (the first turn is always taken)."""

    def __init__(self, start: float, budget_s: float = CLOCK_PASS_BUDGET_S) -> None:
        self.start = start
        self.budget_s = budget_s
        self.turns = 0
        self.cut = False  # a view due was left for the next wake-up

    def more(self, now: float) -> bool:
        """Whether the next view due has its turn in this pass (then it is counted)."""
        if self.turns and now - self.start >= self.budget_s:
            self.cut = True
            return False
        self.turns += 1
        return True


__all__ = ["CLOCK_PASS_BUDGET_S", "ClockPass", "DRAIN_SLICE", "DrainPacing", "DrainSlice",
           "FAST_LINES_PER_S", "FAST_PANE_TICKS", "FAST_PULL_TICKS", "LINE_RATE_S", "LIVE_TICK_S",
           "LineRate", "PULL_ALONE", "PanePace", "SLICE_BUDGET_S", "SLICE_GAP_S", "SLICE_STEP",
           "SLOW_LINES_PER_S", "TICK_S", "VERIFY_POLL_S"]
