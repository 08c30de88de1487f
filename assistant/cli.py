"""The ``wheeltec-assistant`` command line.  Imports no Qt: it runs on a headless robot too.

Messages are in English; the field annotations of ``decode`` can be printed in Chinese with
``--lang zh`` because the field tables carry both languages.  Bad input of any kind prints
one line on stderr naming the problem and exits with status 2, never a traceback; every exit
status is one of ``exit_status``'s (the README's table).
"""
from __future__ import annotations

import argparse
import errno
import json
import math
import os
import re
import stat
import sys
import threading
import time
from typing import Iterator, NoReturn, Sequence, TextIO

from . import __version__
from .exit_status import (BAD_INPUT, INTERRUPTED, OUTPUT_FAILED, PORT, SIGNALLED, OutputFailed,
                          open_failed)
from .pathcheck import PathError, check_input, per_port, refusal
from .protocol import (COMMAND, DOWNLINK_SPECS, UPLINK_SPECS, HexError, ParseBatch,
                       ProtocolError, StreamParser, encode_command, format_hex, parse_hex)
from .protocol.annotate import clock_text, render_event, render_summary
from .std_streams import utf8_when_redirected
from .threads import Workers
from .traffic import event_end, event_json

PROG = "wheeltec-assistant"
EXIT_USAGE = BAD_INPUT
FILE_CHUNK = 1 << 20
MAX_HEX_TEXT = 64 << 20  # characters of hex text read from standard input (a capture is binary)
FIFO_WAIT_S = 3.0  # how long decode --file waits for a FIFO's writer to start
# The firmware clamps every commanded |v| to this (m/s or rad/s; 6.0 on high-speed Ackermann).
FIRMWARE_CLAMP = 3.5


# What a binary byte on a text stdin turns into (surrogateescape, or a NUL)
_UNDECODABLE = re.compile("[\udc80-\udcff\x00]")
_BINARY_STDIN = ("standard input holds binary bytes, not hex text; "
                 "for a binary capture use --file PATH (or --file - to read it from stdin)")


class UsageError(Exception):
    """Bad input from the user: one line on stderr, exit status 2."""


EXIT_OUTPUT = OUTPUT_FAILED  # standard output failed (a full disk); a closed pipe (| head) ends quietly


class OutputError(Exception):
    """Standard output failed.  Not an OSError on purpose: the link's loop takes an OSError
    for a lost port (and would reconnect), while this one ends the program, zero sent."""

    def __init__(self, error: OSError) -> None:
        super().__init__(error.strerror or str(error))
        self.error = error


class _Output:
    """A text stream whose write and flush raise OutputError instead of OSError; ``None``
    (a closed standard output) fails at the first write."""

    def __init__(self, stream: TextIO | None) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        if self.stream is None:
            raise OutputError(OSError(errno.EBADF, "standard output is closed"))
        try:
            return self.stream.write(text)
        except OSError as e:
            raise OutputError(e) from None

    def flush(self) -> None:
        if self.stream is None:
            return
        try:
            self.stream.flush()
        except OSError as e:
            raise OutputError(e) from None

    def __getattr__(self, name: str):
        return getattr(self.stream, name)


class _ArgParser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # argparse would print the whole usage first
        raise UsageError(f"{message} (see '{self.prog} --help')")


# -- decode ------------------------------------------------------------------------------------

def _read_sources(args: argparse.Namespace, stdin: TextIO) -> Iterator[bytes]:
    if args.hex and args.file is not None:
        raise UsageError("give hex bytes or --file, not both")
    if args.hex:
        yield _hex(" ".join(args.hex), "the arguments", _pane_tags(args))
        return
    if args.file == "":
        raise UsageError("--file needs a path ('-' for binary bytes on standard input)")
    if args.file:
        if args.file == "-":  # a binary stream on standard input: cat /dev/ttyUSB0 | decode --file -
            f = getattr(stdin, "buffer", None)
            if f is None:
                raise UsageError("standard input is not a byte stream here")
            _refuse_endless(_fd_stat(stdin), "standard input", tty=_isatty(stdin))
        else:
            f = _open_capture(args.file)
        with f:
            while True:
                try:
                    chunk = f.read(FILE_CHUNK)
                except OSError as e:
                    raise UsageError(f"cannot read '{args.file}': {e.strerror or e}") from None
                if not chunk:
                    return
                yield chunk
    if stdin is None:
        raise UsageError("no input: give hex bytes, --file PATH, or hex on standard input")
    _refuse_endless(_fd_stat(stdin), "standard input", tty=_isatty(stdin))
    if stdin.isatty():
        print("reading hex from standard input; end with Ctrl-D", file=sys.stderr)
    pieces, size = [], 0
    while True:  # in pieces, so that binary bytes or an endless stream are refused early
        try:
            piece = stdin.read(FILE_CHUNK)
        except UnicodeDecodeError:
            raise UsageError(_BINARY_STDIN) from None
        if not piece:
            break
        if _UNDECODABLE.search(piece):
            raise UsageError(_BINARY_STDIN)
        size += len(piece)
        if size > MAX_HEX_TEXT:
            raise UsageError(f"standard input holds more than {MAX_HEX_TEXT >> 20} M characters "
                             f"of hex text; for a capture that big use a binary file: "
                             f"--file PATH")
        pieces.append(piece)
    yield _hex("".join(pieces), "standard input", _pane_tags(args))


def _isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, OSError, ValueError):
        return False


def _fd_stat(stream) -> os.stat_result | None:
    """The stat of the file descriptor under ``stream``, or None (a StringIO has none)."""
    try:
        return os.fstat(stream.fileno())
    except (AttributeError, OSError, ValueError):  # io.UnsupportedOperation is both
        return None


def _refuse_endless(st: os.stat_result | None, name: str, *, tty: bool = False) -> None:
    """Refuse input that never ends or is not a capture: a directory, a disk, and a character
    device other than the null device (``/dev/zero`` would be read for ever, a serial port
    is for ``monitor``).  ``tty``: standard input is a terminal, where a person may type.
    A pipe (a FIFO) and a socket end when their writer does."""
    if st is None:
        return
    problem = refusal(st, name, "capture file", fifo=True, null=True, socket=True, terminal=tty)
    if problem:
        raise UsageError(problem)


def _open_capture(path: str):
    """Open a binary capture for reading, refusing what would never end or never start
    (pathcheck): devices (``/dev/zero``), directories, sockets, and a FIFO that no program
    writes to within FIFO_WAIT_S (opening one would otherwise wait for a writer for ever)."""
    name = f"'{path}'"
    try:
        st = check_input(path, "capture file", fifo=True, null=True)
    except PathError as e:
        raise UsageError(str(e)) from None
    try:
        if stat.S_ISFIFO(st.st_mode) and hasattr(os, "O_NONBLOCK"):
            return _open_fifo(path, name)
        return open(path, "rb")
    except OSError as e:
        raise UsageError(f"cannot read {name}: {e.strerror or e}") from None


def _open_fifo(path: str, name: str):
    import select
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)  # does not wait for a writer
    try:
        # Readable once a writer has written or has come and gone; never, with no writer.
        ready, _, _ = select.select([fd], [], [], FIFO_WAIT_S)
        if not ready:
            raise UsageError(f"cannot read {name}: it is a FIFO that no program wrote to in "
                             f"{FIFO_WAIT_S:g} s; start the writer first "
                             f"(e.g. cat /dev/ttyUSB0 > {path})")
        os.set_blocking(fd, True)  # from here on, a quiet writer is waited for like a pipe
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def _pane_tags(args: argparse.Namespace) -> tuple[str, ...]:
    """Of lines copied from the window's traffic pane, the ones decode reads: what was sent
    with --commands, else what was received (frames, bad frames, stray bytes)."""
    return ("TX",) if args.commands else ("RX", "??")


def _hex(text: str, where: str, tags: tuple[str, ...] | None = None) -> bytes:
    try:
        return parse_hex(text, tags)
    except HexError as e:
        raise UsageError(f"bad hex in {where}: {e}") from None


def _looks_like_hex_text(head: bytes) -> bool:
    return bool(head) and all(chr(b) in "0123456789abcdefABCDEFxX ,\t\r\n" for b in head)


def cmd_decode(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    from .capture.cli import decode_capture, is_capture_file
    if not args.hex and is_capture_file(args.file):  # a capture: read by read, with times
        return decode_capture(args, out)
    parser = StreamParser(DOWNLINK_SPECS if args.commands else UPLINK_SPECS)
    head = b""

    def emit(batch: ParseBatch) -> None:
        for event in batch.events():
            if args.json:
                out.write(json.dumps(event_json(event)) + "\n")
            else:
                out.write(render_event(event, args.lang, explain=not args.brief) + "\n")
                if not args.brief:
                    out.write("\n")

    for chunk in _read_sources(args, stdin):
        if not head:
            head = chunk[:4096]
            if args.file == "-" and head.startswith(b'{"format": "wheeltec-capture"'):
                raise UsageError("standard input holds a capture (.wtcap); give its path: "
                                 "decode --file PATH")
        emit(parser.feed(chunk))
    emit(parser.flush())
    summary = parser.summary()
    out.write((json.dumps(summary) if args.json else render_summary(summary, args.lang)) + "\n")
    if args.file and args.file != "-" and not any(parser.frames.values()) \
            and _looks_like_hex_text(head):
        print(f"note: '{args.file}' looks like hex text, not a binary capture; "
              f"pass it on standard input instead: {PROG} decode < {args.file}", file=sys.stderr)
    return 0


# -- encode ------------------------------------------------------------------------------------

def cmd_encode(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    try:
        frame = encode_command(args.vx, args.vy, args.vz, args.mode, args.flag)
    except ProtocolError as e:
        raise UsageError(str(e)) from None
    for name in ("vx", "vy", "vz"):
        value = getattr(args, name)
        if abs(value) > FIRMWARE_CLAMP:
            unit = COMMAND.field(name).unit
            print(f"note: the firmware clamps |{name}| to {FIRMWARE_CLAMP} {unit}; "
                  f"{value:g} {unit} will not be reached", file=sys.stderr)
    if args.binary:
        out.flush()
        binary = getattr(sys.stdout, "buffer", None)
        if binary is None:
            raise OutputError(OSError(errno.EBADF, "standard output is closed"))
        try:
            binary.write(frame)
            binary.flush()
        except OSError as e:
            raise OutputError(e) from None
    else:
        out.write(format_hex(frame) + "\n")
    return 0


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"'{text}' is not a finite number")
    return value


# The longest --duration a command takes: a week of driving or watching.
# Beyond it a value is a typo; and a wait near 1e12 s overflows the platform's timed wait
# (threading.TIMEOUT_MAX is about 292 years), which killed send's timer and left it hanging.
MAX_DURATION_S = 7 * 24 * 3600.0
MAX_RATE_HZ = 1000.0  # the firmware's fastest control loop


def _bounded(low: float, high: float, unit: str, *, low_open: bool = True):
    """An argparse type: a finite number above ``low`` (or from it: ``low_open=False``) and
    at most ``high``.  argparse names the option before the message ("argument --rate: ...")."""

    def parse(text: str) -> float:
        value = _finite_float(text)
        if value < low or (low_open and value == low) or value > high:
            above = f"above {low:g}" if low_open else f"at least {low:g}"
            raise argparse.ArgumentTypeError(
                f"must be {above} and at most {high:g} {unit}, got {text}")
        return value

    parse.__name__ = "number"  # argparse's "invalid <name> value" should it ever get that far
    return parse


def _byte(text: str) -> int:
    try:
        value = int(text, 0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a whole number") from None
    if not 0 <= value <= 0xFF:
        raise argparse.ArgumentTypeError(f"{value} does not fit one byte (0..255)")
    return value


# -- the live link: monitor, send, ports ---------------------------------------------------------

EXIT_LINK = PORT  # the port could not be opened or went away


def _line_settings(args: argparse.Namespace):
    from .link import LineSettings
    _apply_session(args)
    try:
        return LineSettings(args.port, baud=args.baud,
                            open_without_reset=getattr(args, "open_without_reset", None),
                            **getattr(args, "session_line", {}))
    except ValueError as e:
        raise UsageError(str(e)) from None


DEFAULT_BAUD, DEFAULT_RATE_HZ = 115200, 20.0


def _apply_session(args: argparse.Namespace) -> None:
    """``--session NAME`` (monitor, send): what the window saved under that name fills what
    the command line leaves out (the port, the baud rate and line settings; send's command
    rate and preamble).  An unknown name is bad input, said in one line."""
    if getattr(args, "session_applied", False):
        return
    args.session_applied = True
    name = getattr(args, "session", None)
    profile = _saved_session(name) if name is not None else None
    if args.port is None:
        if profile is None:
            raise UsageError("give a PORT, or --session NAME")
        if not profile.url:
            raise UsageError(f"the session '{name}' names no port; give a PORT")
        args.port = profile.url
    if args.baud is None:
        args.baud = (profile.baud if profile is not None else None) or DEFAULT_BAUD
    if profile is not None:
        line = {k: profile.port[k] for k in ("data_bits", "parity", "stop_bits", "flow", "dtr",
                                             "rts") if k in profile.port}
        for k in ("data_bits",):
            if k in line:
                line[k] = int(line[k])
        if "stop_bits" in line:
            line["stop_bits"] = float(line["stop_bits"])
        for k in ("dtr", "rts"):
            if k in line:
                line[k] = str(line[k]).lower() in ("true", "1")
        args.session_line = line
    if hasattr(args, "rate"):
        if args.rate is None:
            args.rate = (float(profile.command_rate_hz) if profile is not None
                         and profile.command_rate_hz else DEFAULT_RATE_HZ)
        if profile is not None and profile.preamble:
            args.preamble = True


def _saved_session(name: str):
    """The session the window saved as ``name`` (in its settings: see app.saved_session)."""
    from .app import saved_session
    try:
        return saved_session(name)  # ProfileError (a ValueError): one line, status 2
    except ImportError:
        raise UsageError("--session reads the window's settings, which need PySide6") from None


class _Reporter:
    """A link listener for the command line: link states on stderr, traffic as text or JSON
    on stdout.  Runs in the main thread (the link's loop runs there)."""

    def __init__(self, out: TextIO, as_json: bool, lang: str = "en", show: bool = True) -> None:
        from .traffic import ArrivalTimes
        self.out, self.as_json, self.lang, self.show = out, as_json, lang, show
        self._arrivals = ArrivalTimes()
        self.first_t: float | None = None  # monotonic time of the first read with frames
        self.first_n = 0  # the frames it brought
        self.last_t: float | None = None
        self.uplink = 0
        self.gaps: list[float] = []
        # The connected stretches before the last gap: frames after each one's first read,
        # and the time they took (a gap is not time the chassis was heard in).
        self._done_frames = 0
        self._done_s = 0.0
        self._segment_start = 0  # self.uplink when the current stretch began
        self.last_status = None
        self.text_log = None  # monitor --log: session/text_log.LinkTextLog

    def on_status(self, status) -> None:
        from .link import LinkState
        self.last_status = status
        if self.text_log is not None:
            self.text_log.on_status(status)
        # _printable: the port as typed is in the reason (sim://<ESC>), which must stay one line
        if status.failure:
            print(f"{PROG}: error: {_printable(status.reason)}", file=sys.stderr)
        elif status.state != LinkState.OPENING and status.reason != "closed":
            text = _printable(f"{status.state.value}: {status.device or status.url}")
            print(f"{PROG}: {text} ({_printable(status.reason)})" if status.reason
                  else f"{PROG}: {text}", file=sys.stderr)

    def on_notice(self, text: str) -> None:
        print(f"{PROG}: {text}", file=sys.stderr)

    def on_traffic(self, item) -> None:
        from .traffic import Gap, Received
        if self.text_log is not None:
            self.text_log.on_traffic(item)
        if isinstance(item, Gap):
            self._end_segment()
            self.gaps.append(item.duration)
            if self.show:
                self._emit({"kind": "gap", "t": round(item.t_back, 6), "offset": item.offset,
                            "duration": round(item.duration, 3)},
                           f"--- gap of {item.duration:.2f} s: the link was lost ---")
            return
        if not isinstance(item, Received):
            return
        block = item.batch.blocks.get("uplink")
        n = len(block) if block is not None else 0
        if n:
            # By the read each frame's last byte came in (the link hands several reads over
            # at once; a replay, each recorded read alone): the same figure either way.
            size = block.spec.length
            if self.first_t is None:
                self._segment_start = self.uplink
                first_end = int(block.offsets[0]) + size
                read = next(((end, mono) for end, mono in item.arrival_stamps()
                             if end >= first_end), None)
                if read is None:  # stamps that do not cover it: the whole item at its time
                    self.first_t, self.first_n = item.mono, n
                else:
                    self.first_t = read[1]
                    self.first_n = int((block.offsets + size <= read[0]).sum())
            self.uplink += n
            self.last_t = self._arrivals.mono(int(block.offsets[-1]) + size, item)
        if not self.show:
            return
        # each event at the time its last byte arrived (the link stamps every read)
        for event in item.batch.events():
            t = self._arrivals.wall(event_end(event), item)
            self._emit(dict(event_json(event), t=round(t, 6)),
                       f"{clock_text(t)} {render_event(event, self.lang, explain=False)}")
        self._arrivals.add(item)

    def _emit(self, obj: dict, text: str) -> None:
        self.out.write((json.dumps(obj) if self.as_json else text) + "\n")
        self.out.flush()

    def _end_segment(self) -> None:
        frames, seconds = self._segment()
        self._done_frames += frames
        self._done_s += seconds
        self.first_t = self.last_t = None

    def _segment(self) -> tuple[int, float]:
        """The current connected stretch: the frames of its reads after the first, and the
        time from its first read with frames to its last (a read holds several frames, so
        counting the first read's too would overstate the rate)."""
        if self.first_t is None or self.last_t <= self.first_t:
            return 0, 0.0
        return self.uplink - self._segment_start - self.first_n, self.last_t - self.first_t

    def rate_hz(self) -> float | None:
        """Uplink frames per second while connected: each stretch between gaps counted as
        above, the gaps themselves left out."""
        frames, seconds = self._segment()
        frames += self._done_frames
        seconds += self._done_s
        return frames / seconds if seconds > 0 else None


def cmd_monitor(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    ports = list(getattr(args, "ports", None) or [])
    if len(ports) > 1:  # several chassis: each port its own link and thread (monitor_many.py)
        return _monitor_ports(args, ports, out)
    if hasattr(args, "ports"):
        args.port = ports[0] if ports else None
    from .link import Link, LinkState, install_exit_guards
    from .link.safety import Terminated, raise_if_terminated
    install_exit_guards()
    from .capture.cli import finish_recording, start_recording
    settings = _line_settings(args)
    reporter = _Reporter(out, args.json, args.lang)
    reporter.text_log = _start_text_log(args)
    replay = args.port.lower().startswith("replay://")  # a capture takes no stop frame
    link = Link(settings, reporter, reconnect=not args.no_reconnect,
                zero_on_close=not (args.no_stop_frame or replay))
    recorder = start_recording(args.record, link)
    terminated = None
    try:
        status = link.run(args.duration)
        raise_if_terminated()  # a signal that came while the loop was on its way out
    except KeyboardInterrupt:
        status = link.status  # the loop sent zero and closed the port on its way out
    except Terminated as e:  # SIGTERM, SIGHUP, SIGQUIT: the same, and the summary still
        status, terminated = link.status, e.signum
    finally:
        record_failed = finish_recording(recorder)  # said when it happened
        if reporter.text_log is not None:
            reporter.text_log.close()
            record_failed = record_failed or reporter.text_log.failed
    if status.failure:
        return open_failed(status.failure)
    summary = link.parser.summary()
    rate = reporter.rate_hz()
    summary["rate_hz"] = round(rate, 3) if rate is not None else None
    summary["gaps"] = len(reporter.gaps)
    try:
        out.write((json.dumps(summary) if args.json else
                   render_summary(summary, args.lang)
                   + (f"; {rate:.2f} frames/s" if rate is not None else "")
                   + (f"; {len(reporter.gaps)} gap(s)" if reporter.gaps else "")) + "\n")
        out.flush()
    except OutputError:
        if terminated is None:
            raise
        _silence_stdout()  # the terminal that closed (SIGHUP) was stdout: nothing to tell
    if terminated is not None:
        return SIGNALLED + terminated
    lost = status.state == LinkState.CLOSED and status.reason.startswith("the port went away")
    if lost:
        return EXIT_LINK
    if record_failed:  # a full disk: said when it happened; not bad input
        return OUTPUT_FAILED
    cut = getattr(link.end_of_stream, "truncation", "")
    if cut:  # a replayed capture played up to where it was cut off: as decode says it
        print(f"{PROG}: error: {cut} (replayed)", file=sys.stderr)
        return EXIT_USAGE
    return 0


# -- monitor of several ports ------------------------------------------------------------------

class _PortReporter(_Reporter):
    """One port's listener when ``monitor`` watches several: each line tagged with the port
    (JSON: a ``port`` field with the port as given; text: ``[NAME]``, its short name), written
    whole under the lock all the ports' reporters share (each link runs in its own thread)."""

    def __init__(self, out: TextIO, as_json: bool, lang: str, port: str, name: str,
                 lock: threading.Lock) -> None:
        super().__init__(out, as_json, lang)
        self.port, self.tag, self._lock = port, f"[{name}]", lock
        self.away = False  # lost and not back (yet): the port's trouble at the end

    def _emit(self, obj: dict, text: str) -> None:
        line = json.dumps({"port": self.port, **obj}) if self.as_json else f"{self.tag} {text}"
        with self._lock:
            self.out.write(line + "\n")
            self.out.flush()

    # the states and notices on stderr, a whole line at a time too (print writes the text
    # and its newline apart: two ports' lines ran into one another)
    def on_status(self, status) -> None:
        from .link import LinkState
        if status.state in (LinkState.LOST, LinkState.OPEN):
            self.away = status.state == LinkState.LOST
        with self._lock:
            super().on_status(status)

    def on_notice(self, text: str) -> None:
        with self._lock:
            super().on_notice(text)


# Which port's trouble the exit status says when several ports had some: a port that could
# not be opened or went away first, then a recording that failed, then bad input.
_WORST = {0: 0, EXIT_USAGE: 1, OUTPUT_FAILED: 2, EXIT_LINK: 3}


def _monitor_ports(args: argparse.Namespace, ports: list[str], out: TextIO) -> int:
    """``monitor PORT PORT ...``: each port its own link in its own thread (a lost one is
    said and waited for, or with --no-reconnect left ended, while the others go on); Ctrl-C
    or a termination signal closes them all, each with its stop frame.  Then one summary per
    port; the exit status is the worst of the ports' (_WORST)."""
    from .capture.format import stream_names
    from .link import Link, install_exit_guards
    from .link.safety import Terminated
    names = stream_names(ports)
    # --log FILE: each port its own, FILE.NAME.txt (two ports' lines in one file could not be
    # told apart); every file is checked before any port opens
    text_logs = []
    try:
        for name in names:
            text_logs.append(_start_text_log(args, None if args.log is None
                                             else per_port(args.log, name)))
    except UsageError:
        for log in text_logs:
            if log is not None:
                log.close()
        raise
    install_exit_guards()
    lock = threading.Lock()
    links, reporters = [], []
    for port, name, text_log in zip(ports, names, text_logs):
        args.port = port
        settings = _line_settings(args)
        reporter = _PortReporter(out, args.json, args.lang, port, name, lock)
        reporter.text_log = text_log
        replay = port.lower().startswith("replay://")  # a capture takes no stop frame
        links.append(Link(settings, reporter, reconnect=not args.no_reconnect,
                          zero_on_close=not (args.no_stop_frame or replay)))
        reporters.append(reporter)
    from .capture.cli import finish_recording, start_streams_recording
    recorder = start_streams_recording(args.record, links)
    workers = Workers()
    for link, port in zip(links, ports):
        workers.add(link.run, args.duration, name=f"monitor {port}")
    terminated = None
    try:
        workers.start_and_wait()  # short waits: Ctrl-C is taken in this thread
    except KeyboardInterrupt:
        pass
    except Terminated as e:  # the exit guard has closed the links already (zero sent)
        terminated = e.signum
    finally:
        for link in links:
            link.close()
        workers.wait(5.0)
        record_failed = finish_recording(recorder)  # said when it happened
        for reporter in reporters:
            if reporter.text_log is not None:
                reporter.text_log.close()
                record_failed = record_failed or reporter.text_log.failed
    codes = []
    for link, reporter, port in zip(links, reporters, ports):
        status = link.status  # as the loop left it (closed)
        if status.failure:
            codes.append(open_failed(status.failure))
            continue
        summary = link.parser.summary()
        rate = reporter.rate_hz()
        summary["rate_hz"] = round(rate, 3) if rate is not None else None
        summary["gaps"] = len(reporter.gaps)
        try:
            reporter._emit(summary, render_summary(summary, args.lang)
                           + (f"; {rate:.2f} frames/s" if rate is not None else "")
                           + (f"; {len(reporter.gaps)} gap(s)" if reporter.gaps else ""))
        except OutputError:
            if terminated is None:
                raise
            _silence_stdout()
        cut = getattr(link.end_of_stream, "truncation", "")
        if cut:
            print(f"{PROG}: error: {port}: {cut} (replayed)", file=sys.stderr)
        codes.append(EXIT_LINK if reporter.away else EXIT_USAGE if cut else 0)
    if terminated is not None:
        return SIGNALLED + terminated
    if record_failed:
        codes.append(OUTPUT_FAILED)
    return max(codes, key=_WORST.__getitem__)


def _start_text_log(args: argparse.Namespace, path: str | None = None):
    """``--log FILE``: the window's text log from the command line (appended to, flushed per
    line), into ``path`` when given (a port's own, with several); a path that cannot be
    written is refused before the port opens."""
    if args.log is None:
        if args.log_decoded or args.log_rotate_mb is not None:
            raise UsageError("--log-decoded and --log-rotate-mb need --log FILE")
        return None
    from .pathcheck import check_output
    from .session.text_log import LinkTextLog, TextLogOptions
    try:
        options = TextLogOptions(path or args.log, decoded=args.log_decoded,
                                 rotate_mb=args.log_rotate_mb or 0.0, keep=args.log_keep)
        check_output(options.path, "text log")
        return LinkTextLog(options, on_failure=lambda text: print(f"{PROG}: error: {text}",
                                                                  file=sys.stderr))
    except (ValueError, PathError) as e:
        raise UsageError(str(e)) from None
    except OSError as e:
        raise UsageError(f"cannot write '{path or args.log}': {e.strerror or e}") from None


class _SendReporter(_Reporter):
    """``send``'s listener: announces the drive once the port is open and ends it after its
    duration; when the port goes away it keeps the link trying for ``wait`` seconds, and
    ends it as soon as a zero frame has reached the port that came back.

    Runs in the link's thread, except the timers, which only call ``link.close()``."""

    def __init__(self, out: TextIO, duration: float, wait: float) -> None:
        super().__init__(out, False, show=False)
        self.duration, self.wait = duration, wait
        self.link = None
        self.announce = ""
        self.lost_after: float | None = None  # seconds of driving before the port went away
        self.back_after: float | None = None  # seconds from then until it was open again
        self.zero_after_return = False
        self._opened_at: float | None = None
        self._lost_at: float | None = None
        self._timer: threading.Timer | None = None

    def on_status(self, status) -> None:
        from .link import LinkState
        super().on_status(status)
        now = time.monotonic()
        if status.state == LinkState.OPEN and self._opened_at is None:
            self._opened_at = now
            print(self.announce, file=sys.stderr)
            self._close_in(self.duration)
        elif status.state == LinkState.LOST and self._lost_at is None:
            self._lost_at = now
            self.lost_after = now - self._opened_at
            self._close_in(self.wait)  # the drive is over; this is how long to look for it
        elif status.state == LinkState.OPEN and self._lost_at is not None \
                and self.back_after is None:
            self.back_after = now - self._lost_at  # the link sends zero to it next

    def on_traffic(self, item) -> None:
        from .traffic import Sent
        if isinstance(item, Sent) and item.kind == "zero" and self.back_after is not None:
            self.zero_after_return = True
            self.link.close()  # which sends one more zero
        else:
            super().on_traffic(item)

    def _close_in(self, seconds: float) -> None:
        self.cancel()
        self._timer = _Deadline(seconds, self.link.close)
        self._timer.start()

    def cancel(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
            if self._timer is not threading.current_thread():
                self._timer.join()
            self._timer = None


class _Deadline(threading.Timer):
    """A daemon Timer that calls its function even when the wait itself fails: a wait the
    platform cannot time (an OverflowError beyond threading.TIMEOUT_MAX, e.g. 1e12 s) used to
    kill the thread, leaving the link streaming zeros and the program never ending.  Failing
    safe means ending the drive (or the wait for the port) at once."""

    def __init__(self, seconds: float, function) -> None:
        super().__init__(seconds, function)
        self.daemon = True

    def run(self) -> None:
        try:
            self.finished.wait(self.interval)
        except BaseException:  # noqa: BLE001 - whatever broke the wait, the drive ends
            pass
        try:
            if not self.finished.is_set():
                self.function()
        finally:
            self.finished.set()


def cmd_send(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    from .link import Link, install_exit_guards
    from .link.safety import Terminated, on_suspension, raise_if_terminated, signal_name
    install_exit_guards()
    settings = _line_settings(args)
    reporter = _SendReporter(out, args.duration, args.reconnect_for)
    link = Link(settings, reporter, reconnect=args.reconnect_for > 0,
                command_rate=args.rate, preamble=args.preamble)
    reporter.link = link
    suspended: list[int] = []

    def continued(signum: int) -> None:
        # Ctrl-Z put zero on the wire before the stop; continued (fg), the drive is not
        # resumed: send ends, zero last, and says so.
        suspended.append(signum)
        link.close()

    forget_suspension = on_suspension(after=continued)
    from .capture.cli import finish_recording, start_recording
    recorder = start_recording(args.record, link)
    try:
        # In recharge mode (1, 2) every frame of the stream, its zeros too, keeps the mode;
        # the link's last frame, as it closes, is the plain mode-0 zero: stop, and end docking.
        frame = link.set_command(args.vx, args.vy, args.vz, args.mode, args.flag)
    except (ValueError, ProtocolError) as e:
        raise UsageError(str(e)) from None
    # said once the port is open: a port that cannot be opened was never sent anything
    reporter.announce = (f"{PROG}: sending {format_hex(frame)} at {args.rate:g} Hz "
                         f"for {args.duration:g} s")
    try:
        status = link.run()  # ended by the reporter's timers: the drive, or the wait for the port
        raise_if_terminated()  # a signal that came while the loop was on its way out
    except KeyboardInterrupt:
        # The loop sent zero and closed the port on its way out.
        print(f"{PROG}: interrupted; sent {link.frames_sent} frames, the last one zero",
              file=sys.stderr)
        return INTERRUPTED
    except Terminated as e:  # SIGTERM, SIGHUP (the terminal closed), SIGQUIT: the same
        try:
            print(f"{PROG}: {signal_name(e.signum)}; sent {link.frames_sent} frames, the last "
                  f"one zero", file=sys.stderr)
        except (OSError, ValueError):  # the terminal that closed was stderr too
            pass
        return e.code
    finally:
        forget_suspension()
        reporter.cancel()
        finish_recording(recorder)  # a failed recording was said when it happened
    if suspended and reporter.lost_after is None:  # (a lost port is said below: it matters more)
        print(f"{PROG}: {signal_name(suspended[0])}: zero was sent before it stopped, and the "
              f"drive is not resumed; sent {link.frames_sent} frames, the last one zero",
              file=sys.stderr)
        return SIGNALLED + suspended[0]
    if status.failure:
        return open_failed(status.failure)
    if reporter.lost_after is not None:
        if reporter.zero_after_return:
            print(f"{PROG}: the port went away after {reporter.lost_after:.1f} s of driving and "
                  f"came back {reporter.back_after:.1f} s later; zero was sent to it, so the "
                  f"chassis has been told to stop (the drive was cut short)", file=sys.stderr)
        else:
            waited = (f" and did not come back within {args.reconnect_for:g} s"
                      if args.reconnect_for > 0 else "")
            print(f"{PROG}: the port went away after {reporter.lost_after:.1f} s of driving"
                  f"{waited}: the chassis may still be driving the last command; stop it by "
                  f"hand", file=sys.stderr)
        return EXIT_LINK
    out.write(f"sent {link.frames_sent} frames; last: {format_hex(link.last_command_frame)}\n")
    if recorder is not None and recorder.error:
        return OUTPUT_FAILED  # a full disk, said when it happened
    return 0


def cmd_ports(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    from .link import list_ports
    ports = list_ports()
    if args.json:
        for p in ports:
            out.write(json.dumps({
                "device": p.device, "description": p.description,
                "vid": p.usb.vid if p.usb else None, "pid": p.usb.pid if p.usb else None,
                "serial_number": p.usb.serial_number if p.usb else None,
                "adapter": p.adapter, "likely_chassis": p.likely_chassis,
                "link_target": p.link_target}) + "\n")
        return 0
    for p in ports:
        out.write(("* " if p.likely_chassis else "  ") + p.label() + "\n")
    if not ports:
        out.write("no serial ports found\n")
    out.write("(the simulated chassis is always there: sim://diff, sim://akm, sim://mec, "
              "sim://omni, sim://4wd)\n")
    return 0


# -- the files shipped for the desktop: udev-rule, install-desktop -------------------------------

def cmd_udev_rule(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    from .resources import udev_rule
    out.write(udev_rule(args.chip))
    return 0


def _usb_ids(text: str) -> tuple[int, int]:
    vid, sep, pid = text.partition(":")
    try:
        if sep and len(vid) == 4 and len(pid) == 4:
            return int(vid, 16), int(pid, 16)
    except ValueError:
        pass
    raise argparse.ArgumentTypeError(f"'{text}' is not a USB ID such as 1a86:7523")


def cmd_install_desktop(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    from .resources import install_desktop, remove_desktop
    if sys.platform in ("win32", "darwin"):
        raise UsageError("install-desktop is for Linux desktops; see the README for Windows")
    try:
        done = remove_desktop() if args.remove else install_desktop()
    except OSError as e:  # a full disk or a folder it may not write: an output that failed
        raise OutputFailed(f"cannot write '{e.filename}': {e.strerror or e}") from None
    for path in done.files:
        out.write(f"{'removed' if args.remove else 'wrote'} {path}\n")
    if done.exec_command:
        out.write(f"the menu entry starts: {done.exec_command}\n")
    return 0


def _baud(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a baud rate") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"baud rate must be positive, got {value}")
    return value


# -- the parser --------------------------------------------------------------------------------

def _add_window_options(p: argparse.ArgumentParser) -> None:
    """The options of the command line with no command: the window's."""
    p.add_argument("--port", metavar="URL",
                   help="with no command: open the window on this port (e.g. sim://diff, "
                        "/dev/ttyUSB0, COM7)")
    p.add_argument("--lang", dest="ui_lang", choices=("en", "zh"),
                   help="with no command: the window's language (default: as last time, "
                        "else the system's)")
    p.add_argument("--session", dest="window_session", metavar="NAME",
                   help="with no command: load this session saved in the window (File → "
                        "Sessions)")
    from .link.held_lines import add_reset_options
    add_reset_options(p)  # with no command: the window's line setting


def _window_args(argv: Sequence[str] | None) -> argparse.Namespace | None:
    """The arguments, when they name no command (the window), parsed without building every
    command's parser: that imports the modules of verify, doctor, tee, wireshark and the
    simulator's command line, a tenth of a second of the window's start.  None when anything
    is left over or wrong (a command, --help, --version, a typo): the full parser parses them
    then, and says what is wrong as it always has."""
    p = _ArgParser(prog=PROG, add_help=False)
    _add_window_options(p)
    try:
        args, rest = p.parse_known_args(argv)
    except UsageError:
        return None
    return None if rest else args


def build_parser() -> argparse.ArgumentParser:
    p = _ArgParser(
        prog=PROG,
        description="Debug and verify WHEELTEC robot chassis over their serial port. "
                    "With no command, open the window.",
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    _add_window_options(p)
    from .link.held_lines import add_reset_options
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_ArgParser)

    d = sub.add_parser(
        "decode", help="decode chassis traffic given as hex or as a binary capture",
        description="Decode WHEELTEC frames from hex bytes (arguments or standard input; "
                    "spaces, commas and 0x prefixes allowed; lines copied from the window's "
                    "traffic pane too: their bytes are read, the rest skipped) or from a "
                    "binary capture file. "
                    "Every good frame, every bad-checksum candidate and every run of stray "
                    "bytes is reported in stream order, then a summary.")
    d.add_argument("hex", nargs="*", metavar="HEX", help="hex bytes, e.g. 7B 00 00 9B ...")
    d.add_argument("--file", metavar="PATH",
                   help="a binary capture to decode ('-' for binary bytes on standard input)")
    d.add_argument("--json", action="store_true", help="one JSON object per line")
    d.add_argument("--stream", type=int, metavar="N",
                   help="of a capture of several ports: decode port N (0, 1, ...)")
    d.add_argument("--commands", action="store_true",
                   help="decode PC-to-chassis command frames instead of chassis traffic")
    d.add_argument("--brief", action="store_true", help="one line per event, no explanations")
    d.add_argument("--lang", choices=("en", "zh"), default="en",
                   help="language of the field annotations (default en)")
    d.set_defaults(run=cmd_decode)

    e = sub.add_parser(
        "encode", help="print the command frame for a velocity",
        description="Print the 11-byte command frame (BCC and tail included) for a target "
                    "velocity: vx, vy in m/s, vz in rad/s (+ = counter-clockwise).")
    e.add_argument("--vx", type=_finite_float, default=0.0, help="forward, m/s")
    e.add_argument("--vy", type=_finite_float, default=0.0, help="left, m/s (mecanum/omni)")
    e.add_argument("--vz", type=_finite_float, default=0.0, help="yaw rate, rad/s")
    e.add_argument("--mode", type=_byte, default=0, help="mode byte (0 = velocity control)")
    e.add_argument("--flag", type=_byte, default=0, help="flag byte (S-series: watchdog off)")
    e.add_argument("--binary", action="store_true", help="write the raw bytes to stdout")
    e.set_defaults(run=cmd_encode)

    m = sub.add_parser(
        "monitor", help="decode live traffic from a port",
        description="Open PORT (a device path, COM port, or URL such as sim://diff or "
                    "socket://host:port) and decode everything the chassis says, one line per "
                    "frame, until Ctrl-C or --duration; then a summary with the measured rate. "
                    "A stop frame is sent when the port closes.")
    m.add_argument("ports", metavar="PORT", nargs="*",
                   help="the port (may be left out with --session); several ports are watched "
                        "at once, each line tagged with its port")
    m.add_argument("--baud", type=_baud, help="baud rate (default 115200)")
    m.add_argument("--session", metavar="NAME",
                   help="a session saved in the window (File → Sessions): its port, baud rate "
                        "and line settings, where not given here")
    add_reset_options(m)
    m.add_argument("--json", action="store_true",
                   help="one JSON object per line (as decode --json, plus the host time t)")
    m.add_argument("--duration", type=_bounded(0, MAX_DURATION_S, "s"), metavar="S",
                   help="stop after S seconds (at most a week)")
    m.add_argument("--lang", choices=("en", "zh"), default="en",
                   help="language of the field names in text output (default en)")
    m.add_argument("--no-reconnect", action="store_true",
                   help="end when the port goes away instead of waiting for it to come back")
    m.add_argument("--no-stop-frame", action="store_true",
                   help="do not send the stop frame on close (for devices that are not a chassis)")
    from .capture.cli import add_export_parser, add_record_option
    add_record_option(m)
    m.add_argument("--log", metavar="FILE",
                   help="also write the traffic pane's lines to the text file FILE, each with "
                        "its time (appended to, flushed per line, UTF-8); with several ports, "
                        "each its own FILE.PORT (log.ttyUSB1.txt)")
    m.add_argument("--log-decoded", action="store_true",
                   help="with --log: each frame's reading after its hex, as the pane shows it "
                        "(default: hex only)")
    m.add_argument("--log-rotate-mb", type=_bounded(0, 1e6, "MB"), metavar="N",
                   help="with --log: begin a new file past N MB (FILE.1 the newest older one)")
    m.add_argument("--log-keep", type=int, default=5, metavar="K",
                   help="with --log-rotate-mb: the older files kept (default 5)")
    m.set_defaults(run=cmd_monitor)

    s = sub.add_parser(
        "send", help="drive: stream a velocity command for a while, then stop",
        description="Stream the velocity command to PORT at --rate for --duration seconds, "
                    "then send zero and exit.  Ctrl-C stops at once, with zero.  Lift the "
                    "wheels first.")
    s.add_argument("port", metavar="PORT", nargs="?",
                   help="the port (may be left out with --session)")
    s.add_argument("--session", metavar="NAME",
                   help="a session saved in the window (File → Sessions): its port, baud rate, "
                        "line settings, command rate and preamble, where not given here")
    s.add_argument("--vx", type=_finite_float, default=0.0, help="forward, m/s")
    s.add_argument("--vy", type=_finite_float, default=0.0, help="left, m/s (mecanum/omni)")
    s.add_argument("--vz", type=_finite_float, default=0.0,
                   help="yaw rate, rad/s (+ = counter-clockwise)")
    s.add_argument("--mode", type=_byte, default=0,
                   help="mode byte of every streamed frame (0 = velocity control; 1, 2 = "
                        "auto-recharge, kept by the zero frames too); the last frame is always "
                        "mode 0 zero, which also ends recharge")
    s.add_argument("--flag", type=_byte, default=0, help="flag byte (S-series: watchdog off)")
    s.add_argument("--duration", type=_bounded(0, MAX_DURATION_S, "s"), default=1.0, metavar="S",
                   help="seconds to drive (default 1, at most a week)")
    s.add_argument("--rate", type=_bounded(0, MAX_RATE_HZ, "Hz"), metavar="HZ",
                   help="frames per second (default 20, at most 1000)")
    s.add_argument("--baud", type=_baud, help="baud rate (default 115200)")
    add_reset_options(s)
    s.add_argument("--reconnect-for", type=_bounded(0, 3600, "s", low_open=False), default=10.0,
                   metavar="S",
                   help="if the port goes away while driving, keep trying to reopen it for S "
                        "seconds and send zero there (default 10; 0 = do not wait)")
    s.add_argument("--preamble", action="store_true",
                   help="9 zero bytes before every frame: re-aligns a receiver that is out of phase")
    add_record_option(s)
    s.set_defaults(run=cmd_send)

    pt = sub.add_parser("ports", help="list serial ports, likely chassis first",
                        description="List the serial ports; '*' marks the USB bridges WHEELTEC "
                                    "boards use (CH9102, CH343, CH340, CP2102) and the vendor's "
                                    "/dev/wheeltec_controller link.")
    pt.add_argument("--json", action="store_true", help="one JSON object per port")
    pt.set_defaults(run=cmd_ports)

    u = sub.add_parser("udev-rule", help="print the udev rule for /dev/wheeltec_controller",
                       description="Print the udev rule that gives the chassis's USB-serial "
                                   "bridge (CH9102, CH343, CH340, CP2102) the name "
                                   "/dev/wheeltec_controller.  Install it with: "
                                   f"{PROG} udev-rule | sudo tee /etc/udev/rules.d/99-wheeltec.rules")
    u.add_argument("--chip", type=_usb_ids, metavar="VID:PID",
                   help="the rule for this chip alone (e.g. 1a86:7523, a CH340), as "
                        f"'{PROG} doctor' suggests for the chip it sees")
    u.set_defaults(run=cmd_udev_rule)

    i = sub.add_parser("install-desktop", help="add the window to the desktop's application menu",
                       description="Copy the desktop entry and the icons into "
                                   "~/.local/share (no root needed), the entry pointing at this "
                                   "installation.")
    i.add_argument("--remove", action="store_true", help="remove what install-desktop wrote")
    i.set_defaults(run=cmd_install_desktop)

    from .sim.cli import add_parser as add_sim_parser
    add_sim_parser(sub, _ArgParser)
    from .verify.cli import add_parser as add_verify_parser  # post-flash checks (issue 14)
    add_verify_parser(sub, _ArgParser)
    add_export_parser(sub, _ArgParser)  # the capture's export
    from .doctor.cli import add_parser as add_doctor_parser  # why is there no port? (issue 25)
    add_doctor_parser(sub, _ArgParser)
    from .tee.cli import add_parser as add_tee_parser  # watch while ROS drives (issue 25.5)
    add_tee_parser(sub, _ArgParser)
    from .wireshark.cli import add_parser as add_wireshark_parser  # the dissector (issue 24)
    add_wireshark_parser(sub, _ArgParser)
    return p


def main(argv: Sequence[str] | None = None, out: TextIO | None = None,
         stdin: TextIO | None = None) -> int:
    real_stdout = out is None
    if real_stdout:
        _fill_closed_std_fds()
        utf8_when_redirected()  # decode > x on Windows: else the ANSI code page, no ≈ nor Chinese
    out = _Output(out if out is not None else sys.stdout)
    stdin = stdin if stdin is not None else sys.stdin
    try:
        args = _window_args(argv)
        if args is None:
            args = build_parser().parse_args(argv)
        if not getattr(args, "run", None):
            from .app import run_window  # Qt is imported only when the window opens
            more = {"session": args.window_session} if args.window_session is not None else {}
            if args.open_without_reset is not None:
                more["open_without_reset"] = args.open_without_reset
            return run_window(args.port, args.ui_lang, **more)
        from .url_schemes import register
        register()  # sim:// and replay:// open wherever a port does
        if out.stream is None:  # refused before a port is opened or a wheel turns
            raise OutputError(OSError(errno.EBADF, "it is closed (give it somewhere to go: "
                                                   "> /dev/null discards it)"))
        code = args.run(args, out, stdin)
        out.flush()  # a full disk shows here, not in an "Exception ignored" at exit
        return code
    except OutputError as e:
        if real_stdout:
            _silence_stdout()  # what is still buffered must not fail again at exit
        if isinstance(e.error, BrokenPipeError):
            return 0  # the reader went away (| head): not an error of ours
        print(f"{PROG}: error: cannot write to standard output: {e}", file=sys.stderr)
        return EXIT_OUTPUT
    except OutputFailed as e:  # a file that failed part-way (a full disk): not bad input
        print(f"{PROG}: error: {_printable(str(e))}", file=sys.stderr)
        return OUTPUT_FAILED
    except (UsageError, ValueError) as e:
        # ValueError: the option checks of sub-commands that cannot import this module's
        # UsageError (the simulator's), always one line of plain words.
        print(f"{PROG}: error: {_printable(str(e))}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        _silence_stdout()  # the reader went away (| head): not an error of ours
        return 0
    except KeyboardInterrupt:
        return INTERRUPTED


def _printable(text: str) -> str:
    """``text`` with control characters spelled out (a typed value may hold a CR or an
    escape sequence, which would garble the terminal or split the one-line message)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (AttributeError, OSError, ValueError):
        pass


def _fill_closed_std_fds() -> None:
    """Put the null device where standard input, output or error is closed (``>&-``): else
    the serial port opened next would get that number, and whatever writes to "stderr" (a
    library's warning, a crash report) would write to the robot."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            try:
                null = os.open(os.devnull, os.O_RDWR)
            except OSError:
                return
            if null != fd:  # a lower one was free after all: do not leak it
                os.close(null)
