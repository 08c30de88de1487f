"""Captures, free of Qt: record a link to a file, keep a black box of the last minutes, play a
capture back as the ``replay://`` port, and export it to CSV, MCAP or pcap.

The file format is in ``format.py`` (and in the README, "Capture format").  Importing the
package registers ``replay://`` with pyserial.  What the window (and any other caller) uses:

Recording (``Recorder``; every call but the link's own is safe from any thread)::

    rec = Recorder(path, notes="", on_error=callback)   # CaptureError: the file cannot be made
    rec.attach(link)            # or tee.add(rec): the link calls rec.rx/tx/status/modem
    rec.marker("wheel slipped") # an EVENT {"event": "marker", "text": ...}
    rec.elapsed_s, rec.bytes_written, rec.error   # for the Record button's label
    rec.close()                 # (tee.remove(rec) first when it was in a Tee)

``on_error(text)`` comes once, from the link's thread, when a write fails (a full disk): the
link runs on, the file keeps what was written, ``rec.error`` holds the text.  A file name in
the house style: ``default_name()`` (``wheeltec-YYYYmmdd-HHMMSS.wtcap``).

Black box (``BlackBox``, the last 10 minutes in a few MB)::

    box = BlackBox()            # seconds=600, max_bytes=16 MiB; tee = Tee(box); link.recorder = tee
    box.save(path, notes="")    # -> records written; CaptureError in one line
    box.span_s, box.memory_bytes, box.marker(text)

Replay (``Player``, with the transport the window shows)::

    player = Player(path, speed=1.0, hold_at_end=True)  # CaptureError: not a capture, newer...
    LineSettings(player.url()) -> Link(...)   # the port reads from this player
    player.play(); player.pause(); player.paused; player.set_speed(0.25 .. 16, or 0 = max)
    player.seek(t_s); player.position_s; player.duration_s; player.finished
    player.markers  -> [Marker(t_s, text)];  player.gaps -> [GapSpan(lost_s, back_s, reason)]
    player.generation   # +1 at each seek: the stream jumped, views may start afresh
    player.truncated, player.truncation     # a capture whose end was cut off, in words
    player.problems, player.damage          # what the reader skipped (checks.py), per line / in one
    player.close()      # after the link has closed

Several ports in one capture (format 2.0: ``monitor --record`` of several, ``StreamsRecorder``)::

    streams(path) -> [ReplayStream(id, name, port, model, line, url)]   # one for a 1.x capture
    Player(path, stream=s.id)   # one port of it; a Player of such a file without stream= is
                                # refused (ReplayError naming the streams); replay://PATH?stream=N
    StreamsRecorder(path, [link, link, ...], on_error=callback)   # .taps[i] on link i; .close()

Writing to a replay raises ``ReplayWriteRefused`` (a SerialException); the link reports its
message as a notice and carries on.  The end of a capture (not held, not looping) raises
``ReplayEnded`` in the port, and the link closes as if asked to.  A replayed read is stamped
with its recorded time, so the log and the plots show when things happened; the recorded
writes and the port's losses and returns come out of the link, in their places, as the Sent
and Gap items it reported live (``Player.recorded``, ``Replayed``).

Export (``export(path, "csv" | "mcap" | "pcap", out=None) -> ExportResult``; CaptureError in
one line, MissingDependency when the mcap package is not installed).  Every output is written
under a temporary name and renamed when complete; an output that is the capture itself (by
any link) is refused, as are FIFOs, sockets, devices and folders, for reading and writing
alike (``assistant.pathcheck``).  ``result.damage`` / ``result.truncated``: what the reader
skipped or found cut off (the export holds everything else).
"""
from __future__ import annotations

import time

import serial

from .export import FORMATS, ExportResult, MissingDependency, export
from .export_mcap import MCAP_CHANNELS
from .format import (EVENT, FORMAT_NAME, FORMAT_VERSION, RX, SUFFIX, TX, Capture, CaptureError,
                     CaptureWriter, NewerCapture, NotACapture, Record, is_capture_head,
                     make_header, open_capture, sniff)
from .recorder import BlackBox, Recorder, StreamsRecorder, Tee, link_header
from .replay import (GapSpan, Marker, Player, ReplayEnded, ReplayError, ReplayStream,
                     ReplayWriteRefused, parse_replay_url, streams)


def default_name(when: float | None = None) -> str:
    """``wheeltec-YYYYmmdd-HHMMSS.wtcap`` for the local time ``when`` (now)."""
    return time.strftime("wheeltec-%Y%m%d-%H%M%S", time.localtime(when)) + SUFFIX


def register() -> None:
    """Let ``serial.serial_for_url`` open ``replay://`` URLs (safe to call more than once)."""
    if __name__ not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(__name__)


register()

__all__ = [
    "EVENT", "FORMATS", "FORMAT_NAME", "FORMAT_VERSION", "MCAP_CHANNELS", "RX", "SUFFIX", "TX",
    "BlackBox", "Capture", "CaptureError", "CaptureWriter", "ExportResult", "GapSpan", "Marker",
    "MissingDependency", "NewerCapture", "NotACapture", "Player", "Record", "Recorder",
    "ReplayEnded", "ReplayError", "ReplayStream", "ReplayWriteRefused", "StreamsRecorder", "Tee",
    "default_name", "export", "streams",
    "is_capture_head", "link_header", "make_header", "open_capture", "parse_replay_url",
    "register", "sniff",
]
