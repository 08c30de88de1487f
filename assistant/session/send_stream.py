"""What the send pane puts on the wire and when, free of Qt: the box's entry sent once or
every N ms, a macro's repeat, a file in pieces, an entry spread out by a character delay, and
what ends each of them.

The pane lays out the widgets, runs the two timers this asks for (``repeat_period_ms``,
``piece_gap_ms``) and forwards intents (an entry edited, Send, "Send every" ticked, a macro
clicked, a file read, Cancel, the link opened or closed); every tick of its timers comes back
here (``repeat_tick``, ``piece_tick``).  The rules:

* **Encoded once**: the box's entry is composed when it changes, not on every tick; what the
  preview shows is what goes out.  A macro is composed when its repeat starts.
* **The entry as it is now**: each tick of the box's repeat sends the box's bytes of that
  moment; an entry that turns invalid (or empty) ends the repeat.
* **Armed, then started**: ticking "Send every" arms the repeat, Send starts it (the first
  one at once).  Unticking ends the box's repeat; a macro's repeat ends on its second click.
* **One stream at a time**: the box's repeat, a macro's repeat and a file never interleave
  their bytes: a repeat started ends the other, a file ends a repeat, and a repeat's tick is
  skipped while the last one still goes out byte by byte.
* **Stop, zero last**: this registers with ``Outgoing``; its ``stop()`` ends the repeat and
  every transmission here and now, before the stopper puts the zero on the wire, so no tick
  can follow the zero.  A closed link ends everything too and nothing resumes when it opens.
* Every byte handed to the link is noted in ``Outgoing`` (a moving frame the firmware keeps).

What happens is told to the listeners as a ``Report`` (the pane says it in its language).
Which thread: the one that owns the pane (the GUI thread).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import Enum

from ..protocol.compose import ComposeError, Composition, SendEntry, compose
from .macros import Macro
from .outgoing import DEFAULT_BAUD, Activity, Outgoing, Source, StopCause, Transmission

MIN_INTERVAL_MS = 10
DEFAULT_INTERVAL_MS = 100


class Ended(Enum):
    """Why a repeat or a transmission ended (besides a ``StopCause``)."""

    REPLACED = "replaced"  # another stream took its place; nothing left to send; macros changed
    LINK_CLOSED = "link_closed"
    FILE = "file"  # a file is being sent
    MACRO_CHANGED = "macro_changed"  # the repeating macro was edited
    CLICKED_AGAIN = "clicked_again"  # the repeating macro's button clicked again
    INVALID = "invalid"  # the box's entry is not valid any more
    CANCELLED = "cancelled"  # the Cancel button


class Note(Enum):
    SENT = "sent"  # ``total`` bytes went out (once, or paced to the end)
    SENT_AGAIN = "sent_again"  # the repeat went out ``count`` times
    FILE_SENT = "file_sent"  # the file ``name`` went out whole (``total`` bytes)
    ARMED = "armed"  # "Send every" ticked: Send starts it every ``count`` ms
    REPEAT_ENDED = "repeat_ended"  # ``why``; ``name``: the macro's
    CANCELLED = "cancelled"  # a transmission ended early (``why``): ``sent`` of ``total``
    NOT_OPEN = "not_open"  # nothing was sent: the link is not open
    BUSY = "busy"  # nothing was sent: a file is still going out
    BAD_ENTRY = "bad_entry"  # nothing was sent: ``error`` (a macro, a preset, a settings file)


@dataclass(frozen=True)
class Report:
    note: Note
    why: Ended | StopCause | None = None
    count: int = 0
    sent: int = 0
    total: int = 0
    name: str = ""
    error: ComposeError | None = None
    stopped: bool = False  # it ended by ``Outgoing.stop`` (STOP, Space, Esc, a closing port…)


class SendStream:
    """The send pane's sending on one link (see the module's docstring).  ``send(data)`` hands
    bytes to the link; ``remember(entry, data)`` keeps a sent entry in the pane's history."""

    def __init__(self, outgoing: Outgoing, send: Callable[[bytes], object],
                 remember: Callable[[SendEntry, bytes], object] | None = None) -> None:
        self.outgoing = outgoing
        self._send = send
        self._remember = remember or (lambda entry, data: None)
        self.link_open = False
        self.interval_ms = DEFAULT_INTERVAL_MS
        self.character_delay_ms = 0
        self.baud = DEFAULT_BAUD
        self.entry: SendEntry | None = None
        self.composition: Composition | None = None  # the box's bytes (None: invalid)
        self.error: ComposeError | None = None
        self.armed = False  # "Send every" ticked
        self.repeating = False  # a repeat runs: the box's, or ``macro``'s
        self.macro: Macro | None = None
        self._macro_data = b""
        self.count = 0  # times the repeat went out
        self.repeat_serial = 0  # a new number for every repeat started (the timer restarts)
        self.transmission: Transmission | None = None  # a file or a paced entry going out
        self.transmission_source: Source | None = None
        self.last_transmission: Transmission | None = None  # (its progress stays shown)
        self._stopping = False
        self._listeners: list[Callable[[Report], object]] = []
        outgoing.add_stopper(self._on_stop)

    def subscribe(self, listener: Callable[[Report], object]) -> None:
        self._listeners.append(listener)

    # -- what the timers should do ---------------------------------------------------------

    @property
    def repeat_period_ms(self) -> int | None:
        """The repeat's timer period, or None when no repeat runs."""
        if not self.repeating:
            return None
        return self.macro.period_ms if self.macro is not None else self.interval_ms

    @property
    def piece_gap_ms(self) -> int | None:
        """The transmission's timer period, or None when nothing goes out piece by piece."""
        t = self.transmission
        return None if t is None else max(1, round(t.gap_s * 1000))

    @property
    def sending_file(self) -> bool:
        return self.transmission is not None and self.transmission_source is Source.FILE

    def sendable(self) -> Composition | None:
        """The box's bytes if they can go out now (valid, not empty, the link open)."""
        comp = self.composition
        if not self.link_open or comp is None or comp.empty:
            return None
        return comp

    # -- intents ---------------------------------------------------------------------------

    def set_entry(self, entry: SendEntry) -> None:
        """The box's entry (every keystroke): composed only when it changed.  A box repeat
        whose entry turns invalid or empty ends."""
        if entry != self.entry:
            self.entry = entry
            try:
                self.composition, self.error = compose(entry), None
            except ComposeError as e:
                self.composition, self.error = None, e
        comp = self.composition
        if self.repeating and self.macro is None and (comp is None or comp.empty):
            self._end_repeat(Ended.INVALID)

    def set_interval(self, ms: int) -> None:
        self.interval_ms = max(MIN_INTERVAL_MS, int(ms))

    def set_link_open(self, is_open: bool) -> bool:
        """Sending needs an open link; closing it ends every stream (nothing resumes when it
        opens again).  True when something was ended."""
        if is_open == self.link_open:
            return False
        self.link_open = is_open
        if is_open:
            return False
        if self.transmission is not None:
            self._end_repeat(StopCause.LINK_LOST, quiet=not (self.repeating or self.armed))
            self._cancel(StopCause.LINK_LOST)
            return True
        if self.repeating or self.armed:
            self._end_repeat(Ended.LINK_CLOSED)
            return True
        return False

    def arm(self, on: bool) -> bool:
        """"Send every" ticked or unticked; True when it is armed now.  It arms only with
        something to send and no file going out; unticked, the box's repeat ends."""
        if not on:
            self.armed = False
            if self.repeating and self.macro is None:
                self._stop_box_repeat()
            return False
        if self.sendable() is None or self.sending_file:
            self.armed = False
            return False
        self.armed = True
        self._report(Report(Note.ARMED, count=self.interval_ms))
        return True

    def send(self) -> bool:
        """Send: the box's entry once, or (armed) its repeat started, the first one now."""
        comp = self.sendable()
        if comp is None or self.transmission is not None:
            return False
        if self.armed:
            if self.macro is not None:  # the box's repeat takes the timer over
                self._end_repeat(Ended.REPLACED, disarm=False)
            self._remember(self.entry, comp.data)  # once, not on every tick
            self._start_repeat(None, b"")
            return True
        self._remember(self.entry, comp.data)
        self._once(comp.data)
        return True

    def send_entry(self, entry: SendEntry) -> bool:
        """A preset or a macro sent once (composed for this click)."""
        if not self.link_open:
            self._report(Report(Note.NOT_OPEN))
            return False
        try:
            comp = compose(entry)
        except ComposeError as e:  # a hand-edited settings file
            self._report(Report(Note.BAD_ENTRY, error=e))
            return False
        if comp.empty or self.transmission is not None:
            return False
        self._remember(entry, comp.data)
        self._once(comp.data)
        return True

    def click_macro(self, macro: Macro) -> bool:
        """A macro's button: sent once; for one that repeats, its repeat started (or, if it
        is the one repeating, ended)."""
        if not macro.repeats:
            return self.send_entry(macro.entry)
        if self.macro is not None and self.macro.name == macro.name:
            self._end_repeat(Ended.CLICKED_AGAIN)
            return True
        if not self.link_open:
            self._report(Report(Note.NOT_OPEN))
            return False
        try:
            data = macro.composition().data
        except ComposeError as e:
            self._report(Report(Note.BAD_ENTRY, error=e))
            return False
        if self.sending_file:
            self._report(Report(Note.BUSY))
            return False
        if self.repeating or self.armed:  # one stream at a time
            self._end_repeat(Ended.REPLACED)
        self._remember(macro.entry, data)
        self._start_repeat(macro, data)
        return True

    def end_macro(self, why: Ended = Ended.REPLACED, names: tuple[str | None, ...] = ()) -> None:
        """The repeating macro's repeat ends (the macros replaced; with ``names``: only if it
        is one of them, edited or removed)."""
        if self.macro is not None and (not names or self.macro.name in names):
            self._end_repeat(why)

    def rename_macro(self, old: str, macro: Macro) -> None:
        """The macro ``old`` is ``macro`` now: renamed, a repeat of it goes on."""
        if self.macro is not None and self.macro.name == old:
            self.macro = macro

    @property
    def macro_name(self) -> str | None:
        """The name of the macro whose repeat runs, or None."""
        return self.macro.name if self.macro is not None else None

    def send_file(self, name: str, read: Callable[[], bytes | None]) -> bool:
        """A file's raw bytes, in pieces paced to the line (a repeat ends first).  ``read()``
        is asked for them only when they can go out: None when they cannot be had (the
        caller has said why)."""
        if not self.link_open:
            self._report(Report(Note.NOT_OPEN))
            return False
        if self.transmission is not None:
            self._report(Report(Note.BUSY))
            return False
        data = read()
        if not data:
            return False
        if self.repeating:  # one stream at a time: their bytes must not interleave
            self._end_repeat(Ended.FILE)
        self._start(Transmission(data, character_delay_ms=self.character_delay_ms,
                                 baud=self.baud, name=name), Source.FILE)
        return True

    def cancel(self) -> None:
        """The Cancel button: the file or paced entry going out ends."""
        self._cancel(Ended.CANCELLED)

    # -- the timers' ticks -----------------------------------------------------------------

    def repeat_tick(self) -> None:
        """The repeat's timer: the repeat goes out again (skipped while the last one still
        goes out byte by byte); nothing left to send ends it."""
        if not self.repeating:
            return
        macro = self.macro
        if macro is not None:
            data = self._macro_data if self.link_open else None
            period_s = macro.period_ms / 1000.0
        else:
            comp = self.sendable()
            data = comp.data if comp is not None else None
            period_s = self.interval_ms / 1000.0
        if data is None:
            self._end_repeat(Ended.REPLACED)
            return
        self.outgoing.show(Activity(Source.REPEAT, data, period_s,
                                    name=macro.name if macro is not None else ""))
        if self.transmission is not None:
            return
        if not self._paced(data, Source.REPEAT):
            self._put(data, Source.REPEAT)
        self.count += 1
        self._report(Report(Note.SENT_AGAIN, count=self.count))

    def piece_tick(self) -> None:
        """The transmission's timer: its next piece goes out."""
        t, source = self.transmission, self.transmission_source
        if t is None:
            return
        piece = t.next_piece()
        if piece:
            self._put(piece, source)
        if t.finished:
            self._end_transmission()
            if source is Source.FILE:
                self._report(Report(Note.FILE_SENT, total=t.total, name=t.name))
            elif not self.repeating:
                self._report(Report(Note.SENT, total=t.total))
        elif source is not Source.REPEAT:
            self.outgoing.show(Activity(source, t.data[:11], None, t.sent, t.total, t.name))

    # -- inside ------------------------------------------------------------------------------

    def _put(self, data: bytes, source: Source) -> None:
        self._send(bytes(data))
        self.outgoing.note_sent(source, data)

    def _once(self, data: bytes) -> None:
        if not self._paced(data, Source.PACED):
            self._put(data, Source.PACED)
            self._report(Report(Note.SENT, total=len(data)))

    def _paced(self, data: bytes, source: Source) -> bool:
        """With a character delay, start sending ``data`` byte by byte; False without one."""
        if self.character_delay_ms <= 0:
            return False
        self._start(Transmission(data, character_delay_ms=self.character_delay_ms), source)
        return True

    def _start(self, transmission: Transmission, source: Source) -> None:
        self.transmission, self.transmission_source = transmission, source
        self.last_transmission = transmission
        self.piece_tick()  # the first piece now, not a gap later

    def _start_repeat(self, macro: Macro | None, data: bytes) -> None:
        self.macro, self._macro_data = macro, data
        self.repeating = True
        self.count = 0
        self.repeat_serial += 1
        self.repeat_tick()  # the first one now, not an interval later

    def _stop_box_repeat(self) -> None:
        self.repeating = False
        self.outgoing.end(Source.REPEAT)
        if self.transmission is not None and self.transmission_source is Source.REPEAT:
            self._end_transmission()

    def _end_repeat(self, why: Ended | StopCause, quiet: bool = False,
                    disarm: bool = True) -> None:
        """The repeat (running or only armed) ends; said unless ``quiet``."""
        name = self.macro.name if self.macro is not None else ""
        if disarm:
            self.armed = False
        self._stop_box_repeat()
        self.macro, self._macro_data = None, b""
        if not quiet:
            self._report(Report(Note.REPEAT_ENDED, why, name=name))

    def _end_transmission(self) -> None:
        source = self.transmission_source
        self.transmission = None
        if source in (Source.FILE, Source.PACED):
            self.outgoing.end(source)

    def _cancel(self, why: Ended | StopCause) -> None:
        t = self.transmission
        if t is None:
            return
        self._end_transmission()
        self._report(Report(Note.CANCELLED, why, sent=t.sent, total=t.total))

    def _on_stop(self, cause: StopCause) -> None:
        """Outgoing.stop: the repeat and every transmission end here and now, before the
        stopper puts zero on the wire."""
        self._stopping = True
        try:
            if self.repeating or self.armed:
                self._end_repeat(cause)
            if self.transmission is not None:
                self._cancel(cause)
        finally:
            self._stopping = False

    def _report(self, report: Report) -> None:
        if self._stopping:
            report = replace(report, stopped=True)
        for listener in list(self._listeners):
            listener(report)


__all__ = ["DEFAULT_INTERVAL_MS", "Ended", "MIN_INTERVAL_MS", "Note", "Report", "SendStream"]
