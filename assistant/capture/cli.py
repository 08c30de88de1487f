"""The command line's side of captures: ``export``, ``--record FILE`` for monitor, send and
sim, and ``decode --file CAPTURE``.  Errors are ValueError with one plain line (the main
command line prints it and exits with status 2), or OutputFailed for an export that failed
part-way (status 4); it does not import the main command line at import time (that would be
a cycle)."""
from __future__ import annotations

import argparse
import json
import sys
from typing import Callable, TextIO

from ..exit_status import OutputFailed
from ..protocol import DOWNLINK_SPECS, UPLINK_SPECS, StreamParser
from .export import FORMATS, ExportWriteFailed, PcapResult, export
from .format import Capture, CaptureError, sniff
from .recorder import Recorder
from .replay import replay_source

PROG = "wheeltec-assistant"


class CaptureInputError(ValueError):
    """A capture the command line cannot use; ``str()`` is the one line it prints."""


def add_record_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--record", metavar="FILE",
                        help="also record the session to FILE (a .wtcap capture: every read and "
                             "write with its time; replay it with replay://FILE, export it with "
                             f"{PROG} export)")


def add_export_parser(subparsers, parser_class=None) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "export", help="export a capture to CSV, MCAP or pcap",
        description="Export a capture (.wtcap, from --record or the window) for other tools: "
                    "csv = one file per frame type that occurs (PREFIX.uplink.csv, "
                    ".recharge.csv, .ultrasonic.csv, .command.csv), a row per frame, units in "
                    "the column names (pandas, PlotJuggler); mcap = JSON channels /wheeltec/* "
                    "and /serial/raw (Foxglove, PlotJuggler; needs the mcap package); pcap = "
                    "one packet per read, write and event, link type 250 (Wireshark shows RTAC "
                    "Serial TX/RX; with the dissector of 'wireshark-plugin', every WHEELTEC "
                    "frame and field).")
    if parser_class is not None and not isinstance(p, parser_class):
        raise TypeError(f"subparsers make {type(p).__name__}, not {parser_class.__name__}")
    p.add_argument("capture", metavar="CAPTURE")
    p.add_argument("--to", choices=FORMATS, required=True, help="the format to write")
    p.add_argument("-o", "--output", metavar="OUT",
                   help="the file to write (csv: a prefix or a folder); default: beside the "
                        "capture, with the format's suffix")
    p.set_defaults(run=run_export)
    return p


def run_export(args: argparse.Namespace, out: TextIO, stdin=None) -> int:
    try:
        result = export(args.capture, args.to, args.output)
    except ExportWriteFailed as e:  # a full disk part-way: what was written is no use either
        raise OutputFailed(str(e)) from None
    except CaptureError as e:
        raise CaptureInputError(str(e)) from None
    for path in result.paths:
        out.write(f"wrote {path}\n")
    if isinstance(result, PcapResult):  # packets, not decoded frames
        out.write(result.report() + "\n")
    else:
        what = ", ".join(f"{n} {name}" for name, n in result.frames.items()) or "no frames"
        out.write(f"{result.reads} reads; {what}\n")
    trouble = "; ".join(t for t in (result.damage, result.truncated) if t)
    if trouble:  # what could be read was exported; the file is not whole, and that is said
        out.flush()
        raise CaptureInputError(f"{trouble} (exported)")
    return 0


def start_recording(path: str | None, link, report: Callable[[str], None] | None = None
                    ) -> Recorder | None:
    """A Recorder on ``link`` for ``--record``; CaptureInputError when the file cannot be made
    (or is the capture the link replays).  A write that fails later (a full disk) is said
    once through ``report``; the link runs on."""
    if path is None:
        return None
    if path == "":
        raise CaptureInputError("--record needs a file name")
    say = report or (lambda text: print(f"{PROG}: error: {text}", file=sys.stderr))
    source = replay_source(link.settings.url)
    try:
        return Recorder(path, link=link, on_error=say, inputs=[source] if source else ())
    except CaptureError as e:
        raise CaptureInputError(str(e)) from None


def finish_recording(recorder: Recorder | None) -> str | None:
    """Close it; the error text when recording failed (already said), else None."""
    if recorder is None:
        return None
    recorder.close()
    return recorder.error


def is_capture_file(path: str | None) -> bool:
    """True for a regular file that starts like a capture (a FIFO or a device is never
    opened here: decode's own checks refuse or read those)."""
    import os
    import stat
    if not path or path == "-":
        return False
    try:
        if not stat.S_ISREG(os.stat(path).st_mode):
            return False
    except (OSError, ValueError):
        return False
    return sniff(path)


def decode_capture(args: argparse.Namespace, out: TextIO) -> int:
    """``decode --file CAPTURE``: the events of the reads as the link fed them, each with the
    time of the read its last byte came in (``--json``: the objects ``monitor --json``
    printed), found in bulk (capture/decode.py)."""
    from ..traffic import event_json
    from ..protocol.annotate import clock_text, render_summary
    from .decode import EventLines, GapLine, decoded_events
    stream = getattr(args, "stream", None)
    try:
        cap = Capture(args.file, stream)
    except CaptureError as e:
        raise CaptureInputError(str(e)) from None
    if cap.multi and stream is None:  # two ports' bytes are not one stream to parse
        listed = ", ".join(f"--stream {s['id']} ({s['port'] or s['name']})" for s in cap.streams)
        cap.close()
        raise CaptureInputError(f"'{args.file}' holds {len(cap.streams)} ports; decode one at "
                                f"a time: {listed}")
    parser = StreamParser(DOWNLINK_SPECS if args.commands else UPLINK_SPECS)
    lines = EventLines(args.json, args.lang, not args.brief, clock_text, event_json)
    with cap:
        try:
            for item in decoded_events(cap, parser, commands=args.commands):
                if isinstance(item, GapLine):
                    _emit(out, args, {"kind": "gap", "t": round(item.t, 6),
                                      "offset": item.offset, "duration": round(item.duration, 3)},
                          f"--- gap of {item.duration:.2f} s: the link was lost ---")
                    continue
                out.write("\n".join([lines.line(event, t) for event, t in item]) + "\n")
        except CaptureError as e:
            raise CaptureInputError(str(e)) from None
        summary = parser.summary()
        out.write((json.dumps(summary) if args.json else render_summary(summary, args.lang)) + "\n")
        if cap.trouble:
            out.flush()
            raise CaptureInputError(f"{cap.trouble} (decoded)")
    return 0


def _emit(out: TextIO, args: argparse.Namespace, obj: dict, text: str) -> None:
    out.write((json.dumps(obj) if args.json else text) + "\n")


def start_streams_recording(path: str | None, links: list,
                            report: Callable[[str], None] | None = None):
    """``--record FILE`` of several links: one capture with a stream per link (format 2.0);
    CaptureInputError when the file cannot be made (or is a capture one of them replays)."""
    if path is None:
        return None
    if path == "":
        raise CaptureInputError("--record needs a file name")
    from .recorder import StreamsRecorder
    say = report or (lambda text: print(f"{PROG}: error: {text}", file=sys.stderr))
    sources = [s for s in (replay_source(link.settings.url) for link in links) if s]
    try:
        return StreamsRecorder(path, links, on_error=say, inputs=sources)
    except CaptureError as e:
        raise CaptureInputError(str(e)) from None
