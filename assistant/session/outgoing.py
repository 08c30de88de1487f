"""What the window is putting on the wire and from which pane, and what stopping does to it,
free of Qt.

Several panes can send at once: the drive panel streams a velocity, the send pane repeats an
entry every N ms, sends a file in chunks or spreads one entry out with a delay between
characters.  One ``Outgoing`` is shared by them all: each pane shows here what it sends while
it sends it, and registers how to end it.  ``stop()`` ends every one of them (the send pane's
timers stop before the window queues the zero frame, so zero is last on the wire), and the
drive panel's state line reads ``activities()`` to say what really goes out, whichever pane
sends it.  The panes keep the timers; this module keeps the rules.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Callable

from ..protocol.codec import bcc, decode
from ..protocol.fields import COMMAND

# A file goes out in pieces this far apart, each as big as the line carries in that time, so
# the link's write queue never holds more than a piece or two: what Stop cancels is really
# not sent.
FILE_GAP_S = 0.02
MIN_PIECE = 16
MAX_CHARACTER_DELAY_MS = 1000
DEFAULT_BAUD = 115200


class Source(Enum):
    """Who is sending, in the order the drive panel names them."""

    DRIVE = "drive"  # the drive panel's velocity, streamed by the link at its command rate
    REPEAT = "repeat"  # the send pane's "Send every N ms"
    FILE = "file"  # a file from the send pane, in chunks
    PACED = "paced"  # one entry from the send pane, a character delay between its bytes


@dataclass(frozen=True)
class Activity:
    """One thing going out now.  ``data``: the payload (REPEAT, PACED) or the frame (DRIVE);
    ``period_s``: how often it is sent again (REPEAT, DRIVE); ``done``/``total``: bytes of a
    FILE or PACED send; ``name``: the file's name."""

    source: Source
    data: bytes = b""
    period_s: float | None = None
    done: int = 0
    total: int = 0
    name: str = ""

    @property
    def fraction(self) -> float:
        return self.done / self.total if self.total else 0.0


class StopCause(Enum):
    STOP = "stop"  # the STOP button, Space or Esc
    TYPED_SPACE = "typed_space"  # a space typed into a text box while something streams
    PORT_CLOSED = "port_closed"  # the person closed the port (the link sends zero as it closes)
    LINK_LOST = "link_lost"  # the port went away: nothing can be sent
    WINDOW_CLOSED = "window_closed"  # the window is closing (the link sends zero as it closes)


@dataclass(frozen=True)
class StopOutcome:
    ended: tuple[Activity, ...]  # what was going out when the stop came
    send_zero: bool  # whether the stopper must put a zero frame on the wire itself


def zero_needed(cause: StopCause, ended: tuple[Activity, ...]) -> bool:
    """A stop by hand always puts zero on the wire, even when nothing was sending (the firmware
    keeps the last velocity it was given, whoever gave it).  A space typed into a text box
    stops what streams, and sends zero only if something did: every typed space must not put a
    frame on the wire.  Closing the port or the window leaves the zero to the link, which sends
    it as it closes; a lost port takes nothing."""
    if cause is StopCause.STOP:
        return True
    if cause is StopCause.TYPED_SPACE:
        return bool(ended)
    return False


class Outgoing:
    """Everything being sent, by source; the one place a stop ends them all.

    Every method runs in the thread that owns the panes (the GUI thread); listeners are called
    in it, synchronously.
    """

    def __init__(self) -> None:
        self._activities: dict[Source, Activity] = {}
        self._stoppers: list[Callable[[StopCause], None]] = []
        self._listeners: list[Callable[[tuple[Activity, ...]], None]] = []
        self._latched: tuple[Source, dict] | None = None

    # -- what goes out ---------------------------------------------------------------------

    def show(self, activity: Activity) -> None:
        """``activity`` is going out now (begun, or changed: progress, a new payload)."""
        if self._activities.get(activity.source) != activity:
            self._activities[activity.source] = activity
            self._changed()

    def end(self, source: Source) -> None:
        if self._activities.pop(source, None) is not None:
            self._changed()

    def activities(self) -> tuple[Activity, ...]:
        """What is going out, in Source order."""
        return tuple(self._activities[s] for s in Source if s in self._activities)

    def get(self, source: Source) -> Activity | None:
        return self._activities.get(source)

    @property
    def busy(self) -> bool:
        return bool(self._activities)

    # -- the last velocity the firmware was given ------------------------------------------

    def note_sent(self, source: Source, data: bytes) -> None:
        """Raw bytes a pane has handed to the link: the last valid command frame in them is
        what the firmware keeps (most firmware has no watchdog)."""
        values = last_command(data)
        if values is None:
            return
        moving = any(values[k] != 0 for k in ("vx", "vy", "vz"))
        latched = (source, values) if moving else None
        if latched != self._latched:
            self._latched = latched
            self._changed()

    def note_zero(self) -> None:
        """A zero frame went out (a stop, the drive panel's zero stream)."""
        if self._latched is not None:
            self._latched = None
            self._changed()

    def latched(self) -> tuple[Source, dict] | None:
        """(who sent it, its values) of a moving command frame sent as raw bytes and not yet
        followed by a zero, or None."""
        return self._latched

    # -- stopping --------------------------------------------------------------------------

    def add_stopper(self, stopper: Callable[[StopCause], None]) -> None:
        """``stopper(cause)`` ends whatever its pane sends (its timers), and calls ``end``."""
        self._stoppers.append(stopper)

    def stop(self, cause: StopCause) -> StopOutcome:
        """End everything that goes out.  The caller sends zero when ``send_zero`` says so,
        after this returns: by then nothing else is left to send."""
        ended = self.activities()
        for stopper in list(self._stoppers):
            stopper(cause)
        if self._activities:  # a pane that kept sending must not be reported as stopped
            self._activities.clear()
            self._changed()
        if cause is not StopCause.TYPED_SPACE or ended:
            self.note_zero()
        return StopOutcome(ended, zero_needed(cause, ended))

    # -- listeners -------------------------------------------------------------------------

    def subscribe(self, listener: Callable[[tuple[Activity, ...]], None]) -> None:
        self._listeners.append(listener)

    def _changed(self) -> None:
        activities = self.activities()
        for listener in list(self._listeners):
            listener(activities)


def last_command(data: bytes) -> dict | None:
    """The values of the last whole, valid command frame in ``data``, or None."""
    size = COMMAND.length
    for i in range(len(data) - size, -1, -1):
        if data[i] == 0x7B and data[i + size - 1] == 0x7D and \
                bcc(data[i:i + size - 2]) == data[i + size - 2]:
            return decode(COMMAND, bytes(data[i:i + size]))
    return None


class Transmission:
    """Bytes that go out piece by piece: a file in chunks paced to the line, or an entry with a
    delay between its characters (CuteCom's "char delay").  The pane's timer asks for the
    next piece every ``gap_s``; a stop simply asks for no more."""

    def __init__(self, data: bytes, *, character_delay_ms: int = 0, baud: int = DEFAULT_BAUD,
                 name: str = "") -> None:
        if not 0 <= character_delay_ms <= MAX_CHARACTER_DELAY_MS:
            raise ValueError(f"the character delay must lie in 0..{MAX_CHARACTER_DELAY_MS} ms")
        self.data = bytes(data)
        self.name = name
        self.sent = 0
        if character_delay_ms > 0:
            self.piece, self.gap_s = 1, character_delay_ms / 1000.0
        else:
            # 10 bits a byte (8N1): what the line carries in one gap, never less than MIN_PIECE
            per_gap = max(1, int(baud)) / 10.0 * FILE_GAP_S
            self.piece, self.gap_s = max(MIN_PIECE, math.floor(per_gap)), FILE_GAP_S

    @property
    def total(self) -> int:
        return len(self.data)

    @property
    def finished(self) -> bool:
        return self.sent >= len(self.data)

    @property
    def fraction(self) -> float:
        return self.sent / len(self.data) if self.data else 1.0

    def next_piece(self) -> bytes:
        """The next piece to hand to the link (b"" once everything went)."""
        piece = self.data[self.sent:self.sent + self.piece]
        self.sent += len(piece)
        return piece


__all__ = ["Activity", "FILE_GAP_S", "MAX_CHARACTER_DELAY_MS", "Outgoing", "Source",
           "StopCause", "StopOutcome", "Transmission", "last_command", "zero_needed"]
