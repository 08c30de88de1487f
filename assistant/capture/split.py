"""The export of a capture of several ports (format 2.0): each stream is opened as a capture
of its own (``Capture(path, stream=N)``) and handed to the one-port writers of export.py,
which do not know that streams exist:

- CSV: the files of each port under the prefix with the port's name after it
  (``run.ttyUSB0.uplink.csv``, ``run.ttyUSB1.uplink.csv``);
- pcap: one file per port (``run.ttyUSB0.pcap``); classic pcap has one link per file;
- MCAP: one file, each port's channels under its name (``/ttyUSB0/wheeltec/imu``,
  ``/ttyUSB0/serial/raw``, ``/ttyUSB0/events``): each port is written by the one-port writer
  to a temporary file, and the messages of all of them are merged in time order into the
  output; the metadata ``capture`` is the file's header, ``capture/NAME`` each port's.

A capture of one port never comes here: it is exported exactly as before.
"""
from __future__ import annotations

import heapq
import json
import os
import shutil
import tempfile
from typing import Callable

from ..pathcheck import StagedFiles, per_port
from .format import Capture

Writer = Callable[[Capture, "str | None"], object]


def export_streams(cap: Capture, to: str, out: str | None, writer: Writer):
    """Export every stream of ``cap`` (opened for all of them) with ``writer``, the one-port
    export to ``to``; one ExportResult for the whole, its frame counts by port."""
    from .export import ExportResult, _csv_prefix
    result = ExportResult([])
    if to == "mcap":
        return _merged_mcap(cap, out, writer)
    if to == "csv":
        prefix = _csv_prefix(cap.path, out)
        targets = [f"{prefix}.{s['name']}" for s in cap.streams]
    else:
        base = out or os.path.splitext(cap.path)[0] + "." + to
        targets = [per_port(base, s["name"], "." + to) for s in cap.streams]
    for stream, target in zip(cap.streams, targets):
        with _view(cap, stream["id"]) as view:
            part = writer(view, target)
        _add(result, part, stream["name"])
        # each view reads the whole file: any of them says what is wrong with it
        result.truncated, result.damage = view.truncation, view.damage
    return result


def _view(cap: Capture, stream: int) -> Capture:
    view = Capture(cap.path, stream=stream)
    view.protected = list(getattr(cap, "protected", ()))
    return view


def _add(result, part, name: str) -> None:
    result.paths.extend(part.paths)
    for key, n in part.frames.items():
        result.frames[f"{name} {key}"] = result.frames.get(f"{name} {key}", 0) + n
    result.reads += part.reads
    result.decoded += part.decoded
    result.messages += part.messages


def _merged_mcap(cap: Capture, out: str | None, writer: Writer):
    from .export import ExportResult, ExportWriteFailed, _cannot_write, _open_out
    from .export_mcap import _mcap_writer_class
    from .. import __version__
    path = out or os.path.splitext(cap.path)[0] + ".mcap"
    make_writer = _mcap_writer_class()  # a missing package is said before any file is made
    result = ExportResult([path])
    folder = tempfile.mkdtemp(prefix="wheeltec-export-")
    try:
        parts = []
        for stream in cap.streams:
            part_path = os.path.join(folder, f"{stream['id']}.mcap")
            with _view(cap, stream["id"]) as view:
                part = writer(view, part_path)
                header = dict(view.header)
                result.truncated, result.damage = view.truncation, view.damage
            part.paths = []
            _add(result, part, stream["name"])
            parts.append((stream["name"], part_path, header))
        with StagedFiles() as stage:
            f = _open_out(stage, path, cap)
            try:
                _merge(make_writer(f), parts, cap.header, __version__)
            except OSError as e:
                raise ExportWriteFailed(_cannot_write(path, e)) from None
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    # "NAME /wheeltec/imu" -> the merged file's topic, "/NAME/wheeltec/imu"
    result.frames = {"/" + key.replace(" ", "", 1): n for key, n in result.frames.items()}
    return result


def _merge(writer, parts: list[tuple[str, str, dict]], header: dict, version: str) -> None:
    """The messages of each one-port MCAP file in ``parts`` into ``writer``, their channels
    under ``/NAME``, all of them in log-time order."""
    from mcap.reader import make_reader
    writer.start(profile="", library=f"wheeltec-assistant {version}")
    files = [open(p, "rb") for _, p, _ in parts]
    try:
        streams = []
        for (name, _, _), f in zip(parts, files):
            reader = make_reader(f)
            summary = reader.get_summary()
            schemas = {sid: writer.register_schema(s.name, s.encoding, s.data)
                       for sid, s in summary.schemas.items()}
            channels = {cid: writer.register_channel(f"/{name}{c.topic}", c.message_encoding,
                                                     schemas.get(c.schema_id, 0), c.metadata)
                        for cid, c in summary.channels.items()}
            streams.append(_renumbered(reader, channels))
        seq = 0
        for _, _, channel, m in heapq.merge(*streams, key=lambda x: (x[0], x[1])):
            writer.add_message(channel, m.log_time, m.data, m.publish_time, seq & 0xFFFFFFFF)
            seq += 1
        writer.add_metadata("capture", _text_values(header))
        for name, _, own in parts:
            writer.add_metadata(f"capture/{name}", _text_values(own))
        writer.finish()
    finally:
        for f in files:
            f.close()


def _renumbered(reader, channels: dict[int, int]):
    """A one-port file's messages in log-time order, each with its channel in the output."""
    for i, (_, _, m) in enumerate(reader.iter_messages(log_time_order=True)):
        yield m.log_time, i, channels[m.channel_id], m


def _text_values(header: dict) -> dict[str, str]:
    return {k: (v if isinstance(v, str) else json.dumps(v)) for k, v in header.items()}
