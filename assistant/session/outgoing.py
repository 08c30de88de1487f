"""What the window is putting on the wire and from which pane, and what stopping does to it,
free of Qt.

Several panes can send at once: the drive panel streams a velocity, the send pane repeats an
entry every N ms, sends a file in chunks or spreads one entry out with a delay between
characters.  One ``Outgoing`` is shared by them all: each pane shows here what it sends while
it sends it, and registers how to end it.  ``stop()`` ends every one of them (the send pane's
timers stop before the window queues the zero frame, so zero is last on the wire), and the
drive panel's state line reads ``activities()`` to say what really goes out, whichever pane
sends it.  The panes keep the timers; this module keeps the rules.

It also holds the stream's mode: bytes 1 and 2 (mode, flag) that every streamed command frame
carries, its zero and deadman frames included.  While auto-recharge is on (mode 1 or 2) a
plain mode-0 frame would cancel it, so the drive panel streams in this mode; a stop that puts
a zero on the wire (or closes the port) turns the mode back to 0, since that zero ends docking.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Callable

from ..protocol.codec import bcc, decode
from ..protocol.fields import COMMAND, command_spec

# A file goes out in pieces this far apart, each as big as the line carries in that time, so
# the link's write queue never holds more than a piece or two: what Stop cancels is really
# not sent.
FILE_GAP_S = 0.02
MIN_PIECE = 16
MAX_CHARACTER_DELAY_MS = 1000
DEFAULT_BAUD = 115200


class Source(Enum):
    """Who is sending, in the order the drive panel names them."""

    VERIFY = "verify"  # the guided check (Tools → Verify chassis…): ``name`` says what it does
    DRIVE = "drive"  # the drive panel's velocity, streamed by the link at its command rate
    REPEAT = "repeat"  # the send pane's "Send every N ms"
    FILE = "file"  # a file from the send pane, in chunks
    PACED = "paced"  # one entry from the send pane, a character delay between its bytes


@dataclass(frozen=True)
class Activity:
    """One thing going out now.  ``data``: the payload (REPEAT, PACED) or the frame (DRIVE,
    VERIFY);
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
    SUSPENDED = "suspended"  # Ctrl-Z (SIGTSTP): the link is held at zero (link/safety.py)


@dataclass(frozen=True)
class StopOutcome:
    ended: tuple[Activity, ...]  # what was going out when the stop came
    send_zero: bool  # whether the stopper must put a zero frame on the wire itself
    ended_mode: int = 0  # the recharge mode (1, 2) the stop's mode-0 zero cancels; 0: none


def zero_needed(cause: StopCause, ended: tuple[Activity, ...]) -> bool:
    """A stop by hand always puts zero on the wire, even when nothing was sending (the firmware
    keeps the last velocity it was given, whoever gave it).  A space typed into a text box
    stops what streams, and sends zero only if something did: every typed space must not put a
    frame on the wire.  Closing the port or the window leaves the zero to the link, which sends
    it as it closes; a lost port takes nothing; a suspension has held the link at zero."""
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
        self._mode, self._flag = 0, 0
        self._mode_listeners: list[Callable[[int, int], None]] = []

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
        if values is None or values["mode"] not in (0, 1, 2):
            return  # docking speeds, lights, the buzzer: the firmware keeps its velocity
        if values["mode"] == 0 and self._mode in (1, 2):
            self.set_stream_mode(0)  # a plain frame from the hex box has ended recharge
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

    # -- the stream's mode ------------------------------------------------------------------

    @property
    def stream_mode(self) -> tuple[int, int]:
        """(mode, flag): bytes 1 and 2 of every streamed command frame."""
        return self._mode, self._flag

    def set_stream_mode(self, mode: int, flag: int | None = None) -> None:
        """Stream in ``mode`` (0, or 1/2 for auto-recharge) from now on; ``flag`` None keeps
        the flag byte.  Listeners hear (mode, flag) when either changes."""
        flag = self._flag if flag is None else flag
        for name, v in (("mode", mode), ("flag", flag)):
            if not (isinstance(v, int) and 0 <= v <= 0xFF):
                raise ValueError(f"the {name} byte must lie in 0..255, got {v!r}")
        if (mode, flag) != (self._mode, self._flag):
            self._mode, self._flag = mode, flag
            for listener in list(self._mode_listeners):
                listener(mode, flag)

    def subscribe_mode(self, listener: Callable[[int, int], None]) -> None:
        self._mode_listeners.append(listener)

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
        zero_goes_out = cause is not StopCause.TYPED_SPACE or bool(ended)
        if zero_goes_out:
            self.note_zero()
        # The zero that follows is mode 0 (the link's close sends one too; a lost port's
        # return does): it ends docking, so the stream is in mode 0 from now on.
        ended_mode = self._mode if zero_goes_out and self._mode in (1, 2) else 0
        if zero_goes_out:
            self.set_stream_mode(0)
        return StopOutcome(ended, zero_needed(cause, ended), ended_mode)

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
            frame = bytes(data[i:i + size])
            return decode(command_spec(frame), frame)  # the fields of its mode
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
