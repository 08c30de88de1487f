"""One port's connection below the window, free of Qt: its session, what goes out on it
(``Outgoing``), the pace its link is drained at, and the check that the chassis fits the
model it is driven as.  A second port is a second ``Connection``.

The window's Qt shell (ui/connection.py) owns the link's thread and gives the drain its turns;
it hands the link's inbox to ``take``, which moves one slice of traffic into the session.
Which thread: the one that owns the views (the GUI thread in the window).
"""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol

from ..link.core import Traffic
from ..protocol.codec import decode
from ..protocol.fields import RECHARGE, UPLINK
from . import NewestFrame, Session
from .drive import Mismatch, ModelCheck
from .outgoing import Outgoing
from .pacing import DrainPacing


class Inbox(Protocol):
    """What the link hands over (link/worker.py's LinkController is one)."""

    @property
    def backlog(self) -> int: ...

    def drain(self, limit: int | None = None, *, signal_next: bool = True) -> list[Traffic]: ...


class Connection:
    """A port's session, outgoing rules and drain pacing.  ``clock``: what the drain's slices
    are timed by (monotonic seconds)."""

    def __init__(self, *, clock: Callable[[], float] = time.monotonic) -> None:
        self.clock = clock
        self.session = Session()
        # What every pane of this port sends, and what Stop ends.
        self.outgoing = Outgoing()
        self.pacing = DrainPacing()
        self._model_check = ModelCheck()
        self._model_checked: NewestFrame | None = None
        self._ingest_listeners: list[Callable[[list[Traffic]], object]] = []
        # The chassis this port is the second port of (None: its own): see ``pair``.
        self.primary: Connection | None = None
        self._handed: NewestFrame | None = None

    def on_ingest(self, listener: Callable[[list[Traffic]], object]) -> None:
        """``listener(items)`` hears every batch the session takes (the health badges)."""
        self._ingest_listeners.append(listener)

    def pair(self, primary: "Connection | None") -> None:
        """This port is ``primary``'s chassis's second port (one C50X board talks on USART3 and
        on USART1, the charger's 0x7C frames on the second): every 0x7C frame it brings is
        also that chassis's newest (its Modes page shows it).  None: its own chassis again."""
        if primary is self:
            raise ValueError("a port cannot be its own second port")
        self.primary = primary
        self._handed = None
        self._hand_over()

    def _hand_over(self) -> None:
        primary = self.primary
        if primary is None:
            return
        frame = self.session.newest(RECHARGE.name)
        if frame is not None and frame is not self._handed:
            self._handed = frame
            primary.session.adopt(RECHARGE.name, frame)

    def new_link(self, baud: int) -> None:
        """A port is being opened at ``baud``: counts start again, the pace is counted afresh."""
        self.pacing.new_link()
        self.session.new_link(baud)

    def link_opened(self) -> None:
        """The link reports OPEN: what the chassis reports is judged afresh."""
        self._model_check.reset()

    def take(self, inbox: Inbox, start: float, *, pull: bool, signal_next: bool,
             series: bool) -> float:
        """One slice of the drain, begun at ``start``: reads moved from ``inbox`` into the
        session a step at a time until the slice's budget is spent (see pacing.DrainSlice).
        ``pull``: the pane pulls after this slice (its cost counts in the budget);
        ``signal_next``: the link signals its next read (the drain has no turns of its own);
        ``series``: the plots or the path sample the series after this slice.  Returns when
        the slice's work ended (this connection's clock)."""
        session, listeners = self.session, self._ingest_listeners
        budget = self.pacing.slice(start, pull, inbox.backlog)
        now = start
        while True:
            step_start = now
            step = budget.step()
            if not step:  # the pull has this slice; the reads wait for the next
                break
            items = inbox.drain(step, signal_next=signal_next)
            if items:
                session.ingest(items)
                for listener in listeners:
                    listener(items)
                if self.primary is not None:
                    self._hand_over()
            more = inbox.backlog > 0
            if more:
                # A flood: each step brings the series its own share, not the 32 reads'
                # worth the session gathers otherwise (one step doing that took 16 ms).
                session.catch_up()
            now = self.clock()
            if not budget.took(len(items), step_start, now, more):
                break
        if series:
            session.catch_up()
        return now

    def check_model(self, chassis: str) -> tuple[Mismatch | None, float] | None:
        """Does what the chassis reports fit ``chassis``?  Each new status frame once, so a
        moment's noise is not a verdict: (the mismatch or None, the value that shows it), or
        None when no new status frame came since the last call."""
        newest = self.session.newest()
        if newest is None or newest is self._model_checked:
            return None
        self._model_checked = newest
        v = decode(UPLINK, newest.data, validate=False)
        mismatch = self._model_check.update(chassis, v["vx"], v["vy"], v["vz"])
        return mismatch, v["vy"] if mismatch is Mismatch.SIDEWAYS else v["vz"]


__all__ = ["Connection", "Inbox"]
