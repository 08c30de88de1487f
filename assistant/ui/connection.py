"""One port of the window: its link on a thread of its own (``LinkController``) and its
Qt-free ``Connection`` (session/connection.py: the session, the outgoing rules, the drain's
pace), fed on the window's display clock.  A second port is a second ``PortConnection``.

The link's inbox is drained into the session on the display clock while traffic comes, at
once after a quiet spell (the link signals only then), and a flood in slices with a pause
between them (session/pacing.py keeps the rules; this keeps the timers).  Views are handed
their connection: the hex pane (``pane``) sets the pace, others hear every batch through
``core.on_ingest``, the drive panel forwards to ``drive``.
Which thread: the GUI thread.
"""
from __future__ import annotations

from typing import Callable, Protocol

from PySide6.QtCore import QObject, QTimer, Slot

from ..link import LineSettings
from .link_worker import LinkController
from ..session import Session
from ..session.connection import Connection
from ..session.drive_stream import DriveStream
from ..session.outgoing import Outgoing
from ..session.pacing import SLICE_GAP_S, TICK_S
from .display_clock import DisplayClock


class Pane(Protocol):
    """The view whose pace the drain keeps (ui/receive_pane.py's ReceivePane)."""

    def isVisible(self) -> bool: ...  # noqa: N802 - Qt's

    def behind(self, session: Session) -> bool: ...

    def pull(self, session: Session) -> int: ...


class PortConnection(QObject):
    """A port's link and connection (see the module's docstring).  ``name`` tells its turns
    on the clock from another port's."""

    def __init__(self, clock: DisplayClock, parent: QObject | None = None, *,
                 name: str = "") -> None:
        super().__init__(parent)
        self.core = Connection()
        self.controller = LinkController(self)
        # What the drive panel puts on this port's wire and when (the panel forwards to it).
        self.drive = DriveStream(self.controller, self.core.outgoing)
        self.pane: Pane | None = None
        # the plots or the path sample the series at every drain (another tab than Traffic)
        self.series_live = False
        # called after each drain's take, before the pane's pull (MainWindow: the text log)
        self.drained: list[Callable[[], None]] = []
        # told the pane's pace (seconds) at each drain it is in sight: the views that refresh
        # with it (on a stream too fast to read, at the pane's slower pace: their repaints
        # then fall in the pane's, one paint of the window instead of two)
        self.pace_followers: list[Callable[[float], None]] = []
        # ...and told how often the pane shows what is new (the health badges: judging the
        # last seconds at every other of those drains, half the judging, none the staler)
        self.show_followers: list[Callable[[float], None]] = []
        self.verify_evidence = None  # a guided check's Evidence while it runs
        self._drain_view = clock.add(f"drain {name}".strip(), self._drain_turn, TICK_S)
        self._slice = QTimer(self, singleShot=True, interval=round(SLICE_GAP_S * 1000))
        self._slice.timeout.connect(self.drain)
        self.controller.traffic_ready.connect(self.schedule_drain)

    @property
    def session(self) -> Session:
        return self.core.session

    @property
    def outgoing(self) -> Outgoing:
        return self.core.outgoing

    # -- the link --------------------------------------------------------------------------

    def open(self, settings: LineSettings, **link_options) -> None:
        """What the previous link said stays in the log, before the new one opens."""
        self.drain()
        self.core.new_link(settings.baud)
        self.controller.open(settings, **link_options)

    def close(self) -> None:
        """The link closed (it sends zero as it closes), and what it said drained."""
        self.controller.close()
        self.drain()

    def shutdown(self) -> None:
        self._slice.stop()

    # -- the pace: the link's, the drain's --------------------------------------------------

    def set_pace(self, *, live: bool | None = None, verifying: bool | None = None) -> None:
        """The plots or the path are shown (``live``), a guided check runs (``verifying``):
        the drain's period and the link's read interval follow; a page shown again shows
        what came meanwhile."""
        pacing = self.core.pacing
        if live is not None:
            pacing.live = live
        if verifying is not None:
            pacing.verifying = verifying
        self._drain_view.set_period(pacing.tick_s)
        self._drain_view.poke()
        self.controller.set_poll_interval(pacing.poll_s)

    def set_verifying(self, evidence) -> None:
        """A guided check starts (its Evidence, fed in the link's thread, not by the drain:
        see LinkController.traffic_tap) or ends (None): the link reads at VERIFY_POLL_S
        meanwhile, the drain runs at the live tick."""
        self.verify_evidence = evidence
        self.controller.traffic_tap = None if evidence is None else evidence.add
        self.set_pace(verifying=evidence is not None)

    # -- the drain --------------------------------------------------------------------------

    @Slot()
    def schedule_drain(self) -> None:
        """The link has news after a quiet spell (it signals only then: while the drain has
        its turns on the clock, the link hands over without waking the window).  A
        leading-edge throttle: drained at once if the last drain was most of a period ago,
        else at the drain's next turn."""
        if self._slice.isActive():
            return  # a flood's slices take it
        self._drain_view.poke()

    def _drain_turn(self) -> None:
        """The drain's turn on the clock: what the link handed over since, and the pane's
        lines held back.  A turn that finds nothing asks the link to signal its next read
        and gives up the turns until then: a quiet port wakes nothing."""
        if self._slice.isActive():
            return
        pane = self.pane
        if self.controller.backlog or (pane is not None and pane.behind(self.core.session)):
            self.drain()
            return
        self.controller.signal_next()
        if self.controller.backlog:  # a read came in between: no signal for it
            self.drain()
            return
        self._drain_view.stop()

    @Slot()
    def drain(self) -> None:
        """Move what the link reported into the session and let the pane sample."""
        # A flood is taken in slices, the event loop running between them, and a slice stops
        # taking reads once its budget is spent (the pane's pull, when due, counting as much
        # as it took last time), so no slice keeps the window from answering for long.
        core = self.core
        start = core.clock()
        pull = self._pane_due(start)
        # While the drain has its turns, the link need not wake the window for what comes.
        now = core.take(self.controller, start, pull=pull,
                        signal_next=not self._drain_view.active, series=self.series_live)
        for follow in self.drained:  # (the text log: the pane's lines, paused or not)
            follow()
        if pull:
            self.pane.pull(core.session)
            core.pacing.pulled(now, core.clock() - now)
        if self.controller.backlog:
            # One chain of slices, whoever drained, with the pause counted from the end of
            # this one's work (counted from its start, it had passed before the work ended).
            self._slice.start()

    def _pane_due(self, now: float) -> bool:
        """Whether the hex pane shows what is new at this drain; sets the link's pace and
        the drain's to the pane's (the lines held back are shown at the drain's next turn)."""
        pane = self.pane
        if pane is None or not pane.isVisible():
            return False
        pace = self.core.pacing.pane(now, self.core.session.log.next_seq)
        if pace.poll_s != self.controller.poll_interval:
            self.controller.set_poll_interval(pace.poll_s)
        if pace.period_s is not None:
            self._drain_view.set_period(pace.period_s)
        for follow in self.pace_followers:  # the decoded table, the readout: the pane's pace
            follow(pace.pane_s)
        for follow in self.show_followers:
            follow(pace.show_s)
        return pace.pull


__all__ = ["Pane", "PortConnection"]
