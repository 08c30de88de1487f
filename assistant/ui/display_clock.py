"""One display clock per window: every live view (the drain of the link into the session, the
hex pane's decoded table, the readout, the health badges, the status bar and link quality,
the plots, the path, the modes page) takes its turns on one timer, so the turns of different
views fall on the same wake-ups and their repaints into the same paint.

Why: on these machines a wake-up of the GUI thread costs more than most of the work it does
(a thread that slept runs every line cold), and each view on a timer of its own woke the
window on its own: about 19 wake-ups a second at 100 frames/s for the drain, the pane's
table, the readout, the badges and the status bar, each with its own paint and flush of the
window.  On one clock they are the pane's pace (3-4 a second at that rate).

How: a view asks for a period and is started and stopped like a QTimer (a view out of sight
is stopped, and wakes nothing).  Its turns fall on multiples of its period counted from the
clock's start, so views whose periods divide each other (the periods below: 50, 100, 300 and
600 ms) share every wake-up, and the clock sleeps until the next turn any started view has.
A view may be ``poke``d instead of started (the drain, when the link has news after a quiet
spell): it then has a turn at once if its last was most of a period ago, else at its next
one — the leading-edge throttle every view used to build for itself.  A view with nothing new
to show should cost no more than the check that says so, and may stop itself until poked.
One wake-up's turns stop once its budget is spent (session/pacing.py's ClockPass); the views
still due have theirs a few ms later, so that in a flood the badges, the status bar, the
readout and the plots are not one long event of the window.

Which thread: the GUI thread.
"""
from __future__ import annotations

import math
import sys
import time
from typing import Callable

from PySide6.QtCore import QObject, Qt, QTimer

from ..session.pacing import SLICE_GAP_S, ClockPass

# A turn due this soon after the clock wakes is taken at that wake-up (timers fire a little
# early or late, and a millisecond's wait is another wake-up for nothing).
EARLY_S = 0.012
# A poked view has its turn at once when its last turn was at least this share of its period
# ago; else it waits for its next turn.
POKE_GAP = 0.8
# After a turn off the grid (a poke), the next on the grid is at least this share of a period
# later: a poke just before a grid time does not make two turns in a row.
MIN_GAP = 0.5


class ClockView:
    """One view's place on a DisplayClock: ``start``, ``stop``, ``active``, ``poke``,
    ``set_period`` (seconds), ``due``."""

    def __init__(self, clock: "DisplayClock", name: str, callback: Callable[[], object],
                 period: float) -> None:
        if not period > 0:
            raise ValueError("a view's period must be positive")
        self._clock = clock
        self.name = name
        self.callback = callback
        self.period = float(period)
        self.active = False
        self.last = -math.inf  # when its last turn was (clock time)

    def start(self) -> None:
        """Turns from the next one on its grid (as QTimer.start, counted from now: the view
        usually shows itself as it starts)."""
        self.active = True
        self.last = self._clock.now()
        self._clock.rearm()

    def stop(self, forget: bool = False) -> None:
        """No more turns until started or poked; ``forget``: the last turn is forgotten too,
        so the next poke has its turn at once (something new begins: a new link)."""
        self.active = False
        if forget:
            self.last = -math.inf
        self._clock.rearm()

    def isActive(self) -> bool:  # noqa: N802 - as QTimer's, for the views that had one
        return self.active

    def set_period(self, seconds: float) -> None:
        if not seconds > 0:
            raise ValueError("a view's period must be positive")
        if seconds != self.period:
            self.period = float(seconds)
            self._clock.rearm()

    def poke(self) -> None:
        """Something new to show: a turn now if the last was long enough ago, else at the
        next one; started either way."""
        if self.active:
            return  # its turn is coming
        self.active = True
        now = self._clock.now()
        if now - self.last >= POKE_GAP * self.period:
            self._clock.turn(self, now)
        self._clock.rearm()

    def due(self) -> float:
        """The clock time of its next turn: the first multiple of its period (from the
        clock's start) at least MIN_GAP of a period after its last turn."""
        clock, p = self._clock, self.period
        last = self.last if self.last > -math.inf else clock.now()
        earliest = last + MIN_GAP * p - clock.epoch
        return clock.epoch + max(0, math.ceil(earliest / p - 1e-9)) * p


class DisplayClock(QObject):
    """The window's one timer for its live views (see the module's docstring)."""

    def __init__(self, parent: QObject | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        super().__init__(parent)
        self.now = clock
        self.epoch = clock()
        self.views: list[ClockView] = []
        self.wakeups = 0  # how many times the timer woke the clock (tests, bench)
        self._timer = QTimer(self, singleShot=True)
        # A precise timer: a coarse one may fire 5 % early, before the turns it was set for.
        self._timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._timer.timeout.connect(self._wake)
        self._in_pass = False

    def add(self, name: str, callback: Callable[[], object], period: float) -> ClockView:
        """A view with its turn every ``period`` seconds once started; stopped to begin with.
        Views take their turns in the order they were added (the drain first)."""
        view = ClockView(self, name, callback, period)
        self.views.append(view)
        return view

    def remove(self, view: ClockView) -> None:
        if view in self.views:
            self.views.remove(view)
            self.rearm()

    def stop(self) -> None:
        """No more turns for any view (the window closes)."""
        for view in self.views:
            view.active = False
        self._timer.stop()

    def next_wake(self) -> float | None:
        """When the clock wakes next (clock time), or None: no view is started."""
        dues = [v.due() for v in self.views if v.active]
        return min(dues) if dues else None

    def rearm(self) -> None:
        if self._in_pass:
            return  # the pass arms the timer when it ends
        wake = self.next_wake()
        if wake is None:
            self._timer.stop()
            return
        ms = max(0, math.ceil((wake - self.now()) * 1000))
        if not self._timer.isActive() or abs(self._timer.remainingTime() - ms) > 1:
            self._timer.start(ms)

    def turn(self, view: ClockView, at: float) -> None:
        """Give ``view`` its turn now; ``at`` is when it counts as having had it."""
        view.last = at
        try:
            view.callback()
        except Exception:  # noqa: BLE001 - one view's failure must not stop the others' turns
            sys.excepthook(*sys.exc_info())  # as an exception in a timer's slot would be

    def _wake(self) -> None:
        self.wakeups += 1
        self._in_pass = True
        # The turns of one wake-up stop once its budget is spent (session/pacing.py): the
        # views still due have theirs at the next wake-up, after a pause for input and paints.
        turns = ClockPass(self.now())
        try:
            now = turns.start
            for view in list(self.views):
                if not view.active:
                    continue
                due = view.due()
                if due <= now + EARLY_S:
                    if not turns.more(self.now()):
                        break
                    # on the grid, unless it fell a whole period behind (a long stall)
                    self.turn(view, due if due > now - view.period else now)
        finally:
            self._in_pass = False
            if turns.cut:
                self._timer.start(round(SLICE_GAP_S * 1000))
            else:
                self.rearm()


__all__ = ["ClockView", "DisplayClock"]
