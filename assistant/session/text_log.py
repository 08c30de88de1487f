"""The text log (File → Log to text file…, ``monitor --log``): what the traffic pane shows,
written to a plain UTF-8 file line by line with each line's time, appended, flushed per line,
rotated at a chosen size, as CuteCom's log is.  Qt-free.

The lines are made from the session's ``TrafficLog`` entries, the same ones the pane paints,
by the same rules (``entry_lines``): the pane's stamp, its tag, its hex, its reading (the
fields the pane's Fields menu shows) and its words for a bad checksum and a lost link, in the
language the caller gives.  The writer follows the log by sequence number, so pausing or
clearing the pane changes nothing here, and a reconnect is only more lines: the log is the
window's, not the link's.  What happens to the port that is not a pane line (lost, back) is
written as an event line, ``HH:MM:SS.mmm ## text``.

A write that fails (a full disk, a folder gone) ends the log: ``failure`` says why in one
line, and nothing after it is written; whoever drives the writer shows that and goes on.
"""
from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TextIO

from ..link.core import LinkState, LinkStatus
from ..messages import QT_TRANSLATE_NOOP, Message
from ..protocol.annotate import DEFAULT_SUMMARY, clock_text, line_summary, printable
from .log import BAD, FRAME, GAP, SENT, STRAY, LogEntry, TrafficLog

STRAY_ROW_BYTES = 32  # a long stray run is cut into rows this wide, xxd-like (the pane's too)
EVENT_TAG = "##"  # an event line: "HH:MM:SS.mmm ## port lost: ..."
DEFAULT_ROTATE_MB = 10.0
DEFAULT_KEEP = 5
MAX_KEEP = 99
_CONTEXT = "TextLog"


@dataclass(frozen=True)
class LineWords:
    """The pane's words in its language (the window hands its translations in)."""
    bad: str = "✗ BCC 0x{actual:02X}, expected 0x{expected:02X}"
    gap: str = "link lost for {seconds} s"


ENGLISH = LineWords()
_TAGS = {FRAME: "RX ", BAD: "RX ", STRAY: "?? ", SENT: "TX "}


def entry_lines(e: LogEntry, *, decoded: bool = True,
                groups: frozenset[str] = DEFAULT_SUMMARY,
                words: LineWords = ENGLISH) -> list[str]:
    """The pane's line(s) for one entry, trailing blanks cut: a long stray run is several.
    ``decoded`` False leaves out what the pane adds after the bytes (a frame's reading, a
    stray run's text); a bad checksum's verdict stays, as it says what the bytes are."""
    stamp = clock_text(e.t) + " "
    if e.kind == GAP:
        return [f"{stamp}-- {words.gap.format(seconds=e.note)} --"]
    tag = _TAGS[e.kind]
    if e.spec is not None and e.kind in (FRAME, BAD, SENT):
        line = f"{stamp}{tag}{e.data.hex(' ').upper()} "
        if e.kind == BAD:
            line += " " + (words.bad.format(actual=e.actual, expected=e.expected)
                           if e.actual >= 0 else "✗")
        elif decoded:
            line += " " + line_summary(e.spec, e.data, groups)
        return [line.rstrip()]
    spans = ([(i, min(i + STRAY_ROW_BYTES, len(e.data)))
              for i in range(0, len(e.data), STRAY_ROW_BYTES)]
             if e.kind == STRAY and len(e.data) > STRAY_ROW_BYTES else [(0, len(e.data))])
    out = []
    for lo, hi in spans:
        data = e.data[lo:hi]
        pad = 3 * max(0, STRAY_ROW_BYTES - len(data)) if e.kind == STRAY else 1
        line = f"{stamp}{tag}{data.hex(' ').upper()}"
        if decoded:
            line += " " * (1 + pad) + "|" + printable(data) + "|"
        out.append(line.rstrip())
    return out


def event_line(t: float, text: str) -> str:
    return f"{clock_text(t)} {EVENT_TAG} {text}"


@dataclass(frozen=True)
class TextLogOptions:
    path: str
    decoded: bool = True  # hex + the pane's reading; False: hex only
    rotate_mb: float = 0.0  # start a new file past this size (0: never)
    keep: int = DEFAULT_KEEP  # rotated files kept: path.1 (newest) .. path.keep

    def __post_init__(self) -> None:
        if not self.path:
            raise ValueError("no file name given for the text log")
        if not (self.rotate_mb >= 0 and self.rotate_mb < 1e6):
            raise ValueError(f"the rotation size must lie in 0..1000000 MB, got {self.rotate_mb!r}")
        if not 0 <= self.keep <= MAX_KEEP:
            raise ValueError(f"the rotated files kept must lie in 0..{MAX_KEEP}, got {self.keep!r}")

    @property
    def rotate_bytes(self) -> int:
        return int(self.rotate_mb * 1024 * 1024)


def rotated_name(path: str, n: int) -> str:
    return f"{path}.{n}"


class TextLog:
    """One text log file being written.  Every method runs in one thread (the window's, or
    the command line's link loop)."""

    def __init__(self, options: TextLogOptions, *, words: LineWords = ENGLISH,
                 groups: frozenset[str] = DEFAULT_SUMMARY,
                 opener: Callable[[str], TextIO] | None = None) -> None:
        """Opens (appends to) the file at once: OSError if it cannot be."""
        self.options = options
        self.words = words
        self.groups = groups
        self._open = opener or _append
        self._file: TextIO | None = self._open(options.path)
        self._size = self._file.tell()
        self._seq: int | None = None  # the next log entry to write (None: from now on)
        self.lines = 0  # lines written, event lines included
        self.rotations = 0
        self.failure: Message | None = None  # why the log stopped, if a write failed

    @property
    def active(self) -> bool:
        return self._file is not None

    def start_at(self, seq: int) -> None:
        """Write the log's entries from sequence number ``seq`` on (the first follow
        otherwise starts at what is new then)."""
        self._seq = seq

    def follow(self, log: TrafficLog) -> int:
        """Write what ``log`` holds that is not written yet; the lines written.  Entries that
        fell out of its cap before they could be written are said in an event line."""
        if self._file is None:
            return 0
        if self._seq is None:
            self._seq = log.next_seq
            return 0
        if self._seq >= log.next_seq:
            return 0
        lost = log.first_seq - self._seq
        entries = log.entries_since(self._seq)
        self._seq = log.next_seq
        lines: list[str] = []
        if lost > 0:
            t = entries[0].t if entries else 0.0
            lines.append(event_line(t, Message(
                _CONTEXT, QT_TRANSLATE_NOOP("TextLog", "{n} line(s) came too fast to be logged"),
                n=lost).translated(self.translate)))
        return self.write_lines(lines + self.lines_of(entries))

    def lines_of(self, entries: Iterable[LogEntry]) -> list[str]:
        out: list[str] = []
        for e in entries:
            out += entry_lines(e, decoded=self.options.decoded, groups=self.groups,
                               words=self.words)
        return out

    # the event lines' language: the window sets QCoreApplication.translate here
    translate: Callable[[str, str], str] = staticmethod(lambda _context, text: text)

    def event(self, t: float, text: str) -> int:
        """An event line (the port lost, back): not a pane line, marked ``##``."""
        return self.write_lines([event_line(t, text)])

    def write_lines(self, lines: list[str]) -> int:
        """Each line written and flushed on its own (a crash loses at most the line being
        written); on a failure the log ends and ``failure`` says why."""
        if self._file is None:
            return 0
        written = 0
        limit = self.options.rotate_bytes
        try:
            for line in lines:
                data = line + "\n"
                size = len(data.encode("utf-8"))
                if limit and self._size and self._size + size > limit:
                    self._rotate()
                self._file.write(data)
                self._file.flush()
                self._size += size
                written += 1
        except OSError as e:
            self._fail(e)
        except ValueError as e:  # a file closed under it
            self._fail(OSError(str(e)))
        self.lines += written
        return written

    def _rotate(self) -> None:
        """path → path.1 → path.2 …, the oldest beyond ``keep`` removed; a new path begun."""
        path, keep = self.options.path, self.options.keep
        self._file.close()
        self._file = None
        if keep == 0:
            os.remove(path)
        else:
            oldest = rotated_name(path, keep)
            if os.path.exists(oldest):
                os.remove(oldest)
            for n in range(keep - 1, 0, -1):
                if os.path.exists(rotated_name(path, n)):
                    os.replace(rotated_name(path, n), rotated_name(path, n + 1))
            os.replace(path, rotated_name(path, 1))
        self._file = self._open(path)
        self._size = 0
        self.rotations += 1

    def _fail(self, error: OSError) -> None:
        self.failure = Message(
            _CONTEXT, QT_TRANSLATE_NOOP("TextLog", "The text log {path} stopped: {reason}"),
            path=self.options.path, reason=error.strerror or str(error))
        self._close_file()

    def close(self) -> None:
        """Stop writing (safe to call twice)."""
        self._close_file()

    def _close_file(self) -> None:
        f, self._file = self._file, None
        if f is not None:
            try:
                f.close()
            except (OSError, ValueError):
                pass  # what could not be flushed was already said as the failure


class LinkTextLog:
    """``monitor --log``: a text log fed straight from a link's listener calls (the link's
    thread), through a traffic log of its own, so its lines are the window's lines."""

    def __init__(self, options: TextLogOptions, on_failure: Callable[[str], None]) -> None:
        self.text_log = TextLog(options)
        self._log = TrafficLog()
        self._on_failure = on_failure
        self._lost = False
        self.text_log.start_at(0)

    @property
    def failed(self) -> bool:
        return self.text_log.failure is not None

    def on_traffic(self, item) -> None:
        self._log.ingest([item])
        self.text_log.follow(self._log)
        self._check()

    def on_status(self, status: LinkStatus) -> None:
        """The first open, a lost port and its return, as event lines (in English, as the
        command line speaks)."""
        where = status.device or status.url
        if status.state == LinkState.LOST:
            self._lost = True
            self.text_log.event(status.t, f"port lost: {status.reason or where}")
        elif status.state == LinkState.OPEN:
            self.text_log.event(status.t, f"port back: {where}" if self._lost
                                else f"log started: {where}")
            self._lost = False
        self._check()

    def _check(self) -> None:
        if self.text_log.failure is not None and self._on_failure is not None:
            say, self._on_failure = self._on_failure, None
            say(str(self.text_log.failure))

    def close(self) -> None:
        self.text_log.close()


def _append(path: str) -> TextIO:
    # newline="\n": one line ending on every platform, so a Windows log reads as a Linux one
    return open(path, "a", encoding="utf-8", newline="\n")


__all__ = ["DEFAULT_KEEP", "DEFAULT_ROTATE_MB", "ENGLISH", "EVENT_TAG", "LineWords", "LinkTextLog",
           "STRAY_ROW_BYTES", "TextLog", "TextLogOptions", "entry_lines", "event_line",
           "rotated_name"]
