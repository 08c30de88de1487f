"""``wheeltec-assistant tee PORT [--pty N] [--link PATH]... [--tcp HOST:PORT]... [--writer
NAME] [--record FILE]``: the command line of the tee (``hub.py``).

Standard output gets one line per endpoint, where to connect (a pty path, a --link path or a
``socket://`` URL), once the chassis port is open; standard error says who comes and goes,
who the writer is, and how it ended.  Exit statuses: ``exit_status.py``.
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import TextIO

PROG = "wheeltec-assistant"


def add_parser(subparsers, parser_class=None) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "tee", help="share a chassis port: watch and record while another program drives",
        description="Open the chassis PORT and offer it again as ptys (--pty, --link) and TCP "
                    "listeners (--tcp; open them as socket://HOST:PORT) that other programs -- "
                    "the vendor's ROS driver, this program's window -- open as if they were "
                    "the chassis. Every byte the chassis sends goes to each of them; the "
                    "commands of one writer (the first client to write, or --writer) go to "
                    "the chassis, and what the others write is dropped and counted. Ctrl-C, "
                    "SIGTERM, SIGHUP, the chassis port lost and the writer leaving while it "
                    "drives all put a zero command on the chassis last.")
    if parser_class is not None and not isinstance(p, parser_class):
        raise TypeError(f"subparsers make {type(p).__name__}, not {parser_class.__name__}")
    p.add_argument("port", metavar="PORT", help="the chassis port (a device, COM port or URL)")
    p.add_argument("--baud", type=int, default=115200, help="baud rate (default 115200)")
    from ..link.held_lines import add_reset_options
    add_reset_options(p)
    p.add_argument("--pty", type=int, default=0, metavar="N",
                   help="offer N ptys (POSIX); their paths are printed")
    p.add_argument("--link", action="append", default=[], metavar="PATH",
                   help="offer a pty under this name too, e.g. /tmp/wheeltec0 (a symlink, "
                        "removed at the end; repeat for more)")
    p.add_argument("--tcp", action="append", default=[], metavar="HOST:PORT",
                   help="listen here for socket://HOST:PORT clients (PORT alone: 127.0.0.1; "
                        "0: a free port; repeat for more)")
    p.add_argument("--writer", default="first", metavar="NAME",
                   help="who may send commands: 'first' (the first client to write, while it "
                        "stays; default), 'none', or an endpoint: a --link or pty path, a "
                        "--tcp HOST:PORT")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.add_argument("--reconnect-for", type=float, default=3.0, metavar="S",
                   help="if the chassis port goes away, try to reopen it for S seconds to "
                        "send it zero (default 3)")
    from ..capture.cli import add_record_option
    add_record_option(p)
    p.set_defaults(run=run_tee)
    return p


def run_tee(args: argparse.Namespace, out: TextIO, stdin=None) -> int:
    from ..exit_status import INTERRUPTED, OUTPUT_FAILED, PORT, open_failed
    from ..link import LineSettings, PortOpenError, install_exit_guards
    from ..link.safety import Terminated, signal_name
    from .endpoints import EndpointError, PtyEndpoint, TcpListener
    from .hub import Tee, TeeRecording

    def say(text: str) -> None:
        try:
            print(f"{PROG} tee: {text}", file=sys.stderr, flush=True)
        except (OSError, ValueError):  # the terminal that closed was stderr too
            pass

    if args.pty < 0 or args.pty > 64:
        raise ValueError(f"--pty takes 0..64, got {args.pty}")
    if (args.pty or args.link) and os.name != "posix":
        raise ValueError("--pty and --link need a POSIX system (Linux, macOS); on Windows use "
                         "--tcp HOST:PORT and open socket://HOST:PORT")
    if not (args.pty or args.link or args.tcp):
        raise ValueError("nothing to offer: give --pty N, --link PATH or --tcp HOST:PORT")
    if args.duration is not None and not 0 < args.duration <= 7 * 86400:
        raise ValueError(f"--duration must be above 0 and at most a week, got {args.duration:g}")
    if not 0 <= args.reconnect_for <= 3600:
        raise ValueError(f"--reconnect-for must be 0..3600 s, got {args.reconnect_for:g}")
    port = args.port
    if any(os.path.abspath(link) == os.path.abspath(port) for link in args.link):
        # --link /dev/wheeltec_controller with that same name as the PORT: the chassis is
        # opened where the link leads now, and the link leads to the tee until it ends.
        if not os.path.islink(port):
            raise ValueError(f"--link {port} is the chassis PORT itself and not a symlink: "
                             f"give the device it is (e.g. /dev/ttyACM0) as PORT")
        port = os.path.realpath(port)
        say(f"the chassis is opened as {port}; {args.port} leads to the tee until it ends")
    settings = LineSettings(port, baud=args.baud, open_without_reset=args.open_without_reset)
    endpoints: list = []
    recording = None
    tee = None
    try:
        owner = _sudo_user()
        try:
            for link in args.link:
                endpoints.append(PtyEndpoint(link, owner))
            for _ in range(args.pty):
                endpoints.append(PtyEndpoint(owner=owner))
            for where in args.tcp:
                endpoints.append(TcpListener(where))
        except EndpointError as e:
            raise ValueError(str(e)) from None
        ptys = [e for e in endpoints if isinstance(e, PtyEndpoint)]
        listeners = [e for e in endpoints if isinstance(e, TcpListener)]
        if args.record is not None:
            if not args.record:
                raise ValueError("--record needs a file name")
            recording = TeeRecording(args.record, settings, say)
        tee = Tee(settings, ptys, listeners, writer=args.writer, say=say, recording=recording,
                  reconnect_for=args.reconnect_for)
        if args.writer not in ("first", "none") and args.writer not in tee.endpoint_names():
            raise ValueError(f"--writer {args.writer!r} is none of the endpoints offered "
                             f"({', '.join(sorted(tee.endpoint_names()))}); or 'first', 'none'")
        endpoints = []  # the tee closes them from here on
    except BaseException:
        for endpoint in endpoints:
            endpoint.close()
        if tee is not None:
            tee.discard()
        if recording is not None:
            recording.close("not started")
        raise
    install_exit_guards()

    def announce() -> None:  # once the port is open: a script reads where to connect
        for endpoint in (*tee.ptys, *tee.listeners):
            print(endpoint.address, file=out, flush=True)
        writer = {"first": "the first client to write", "none": "nobody"}.get(
            args.writer, args.writer)
        say(f"{settings.url} is shared on {len(tee.ptys) + len(tee.listeners)} endpoint(s); "
            f"commands from {writer} go to the chassis; Ctrl-C stops (zero last)")

    tee.on_ready = announce
    try:
        result = tee.run(args.duration)
    except PortOpenError as e:
        print(f"{PROG}: error: {e.message}", file=sys.stderr)
        for endpoint in (*tee.ptys, *tee.listeners):
            endpoint.close()
        if recording is not None:
            recording.close("open failed")
        return open_failed(e.reason)
    except KeyboardInterrupt:
        say(f"interrupted; {_zero_words(tee.result.zero_sent)}")
        _counts(tee.result, say)
        return INTERRUPTED
    except Terminated as e:
        say(f"{signal_name(e.signum)}; {_zero_words(tee.result.zero_sent)}")
        _counts(tee.result, say)
        return e.code
    _counts(result, say)
    if result.reason == "lost":
        say(f"the chassis port went away ({tee._lost or 'lost'}); "
            + ("it came back and was sent zero" if result.zero_sent else
               f"it did not come back within {args.reconnect_for:g} s: the chassis may still "
               f"be driving the writer's last command; stop it by hand"))
        return PORT
    say(f"{'--duration ended' if result.reason == 'duration' else 'stopped'}; "
        f"{_zero_words(result.zero_sent)}")
    if recording is not None and recording.error:
        return OUTPUT_FAILED
    return 0


def _sudo_user() -> tuple[int, int] | None:
    """The user who ran ``sudo wheeltec-assistant tee``, whose programs open the ptys."""
    if os.name != "posix" or os.geteuid() != 0:
        return None
    try:
        return int(os.environ["SUDO_UID"]), int(os.environ["SUDO_GID"])
    except (KeyError, ValueError):
        return None


def _zero_words(sent: bool) -> str:
    return "zero sent to the chassis last" if sent else "zero could not be sent"


def _counts(result, say) -> None:
    say(f"{result.from_chassis} bytes from the chassis, {result.to_chassis} to it")
    for name, n in result.refused.items():
        say(f"{name} was read-only: {n} bytes it wrote were dropped")
    for name, n in result.dropped.items():
        say(f"{name} did not keep up: {n} uplink bytes it had no room for were dropped")
