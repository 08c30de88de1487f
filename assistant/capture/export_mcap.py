"""The MCAP export (Foxglove, PlotJuggler): JSON messages on JSON-schema channels, log time =
publish time (what PlotJuggler plots against) = the wall-clock time in ns, and the capture's
header as the metadata record "capture".  A channel is registered with its first message, so
a file has no empty channel; every schema says which of its fields are ``required``.

- The frame channels (MCAP_FRAME_CHANNELS: ``/wheeltec/status``, ``/imu``, ``/odom``, ``/cmd``
  ...): flat JSON numbers, each field named as its CSV column (``vx_m_s``, ``battery_v``):
  what PlotJuggler parses and Foxglove's Plot panel lists.  A frame's time is its message's
  log time (the read that completed it), and is not repeated in the message: a "t" series
  would be the clock plotted against itself.  Nor is the frame's stream offset, which plotted
  is a byte count, not a value the chassis reported: a frame's place in the stream is in the
  ``/serial/raw`` message of its read (same log time), ``decode`` and the CSV files.
- ``/wheeltec/pose`` (foxglove.PoseInFrame in frame "odom") and ``/tf`` (foxglove.
  FrameTransform odom → base_link): the path dead-reckoned from the status frames' vx, vy, vz
  by the odometry view's own integration (protocol/motion.py), so Foxglove's 3D panel draws it.
- ``/serial/raw``: each read and write, ``{"dir": "rx"|"tx", "offset", "data": base64}``, its
  offset where its first byte sits in that direction's stream.
- ``/events``: foxglove.Log (the Log panel): the port's events, markers, bad checksums and
  stray runs (events.py), "file:line" being the stream and the offset (``rx:1234``).
"""
from __future__ import annotations

import binascii
import json
import os
from typing import Callable, Sequence

import numpy as np

from ..messages import QT_TRANSLATE_NOOP, Message
from ..pathcheck import StagedFiles
from ..protocol import UPLINK_SPECS
from ..protocol.fields import UPLINK, Field, FrameSpec
from ..protocol.motion import DeadReckoning
from .events import EventRow
from .export import (COMMAND_LAYOUTS, ExportResult, ExportWriteFailed, MissingDependency,
                     Stretch, _cannot_write, _digits, _field_cells, _int_cells, _interleave,
                     _join, _ndig, _open_out, column_name, stretches)
from .format import EVENT, RX, TX, Capture, RecordIndex

# Channel -> (frame type, fields): the uplink is split the way robot tools expect it.
MCAP_FRAME_CHANNELS: dict[str, tuple[str, tuple[str, ...] | None]] = {
    "/wheeltec/status": ("uplink", ("flag_stop", "battery")),
    "/wheeltec/imu": ("uplink", ("ax", "ay", "az", "gx", "gy", "gz")),
    "/wheeltec/odom": ("uplink", ("vx", "vy", "vz")),
    "/wheeltec/cmd": ("command", None),  # None: every exported field; modes 0-2
    "/wheeltec/charge": ("recharge", None),
    "/wheeltec/ultrasonic": ("ultrasonic", None),
    # the command frames of the other modes, a channel per layout (see COMMAND_LAYOUTS)
    **{f"/wheeltec/cmd/{lay.name.removeprefix('command_')}": (lay.name, None)
       for lay in COMMAND_LAYOUTS[1:]},
}
# A frame type added to the field tables and not split above gets a channel of its own, named
# after it, with every exported field: a new frame type is exported without an entry here.
MCAP_FRAME_CHANNELS.update({
    f"/wheeltec/{spec.name}": (spec.name, None) for spec in UPLINK_SPECS
    if spec.name not in {frame for frame, _ in MCAP_FRAME_CHANNELS.values()}})
POSE, TF, RAW, EVENTS = "/wheeltec/pose", "/tf", "/serial/raw", "/events"
# Every channel a file may have, each only when it has a message.
MCAP_CHANNELS = tuple(MCAP_FRAME_CHANNELS) + (POSE, TF, RAW, EVENTS)
# The frames of the 3D panel: the fixed odometry frame and the robot's, as in ROS (REP-105).
ODOM_FRAME, BASE_FRAME = "odom", "base_link"


def _spec(name: str) -> FrameSpec:
    from ..protocol import spec_by_name
    return spec_by_name(name)


def _channel_fields(topic: str) -> tuple[FrameSpec, tuple[Field, ...]]:
    frame, names = MCAP_FRAME_CHANNELS[topic]
    spec = _spec(frame)
    fields = spec.exported_fields if names is None else tuple(spec.field(n) for n in names)
    return spec, fields


# -- schemas ---------------------------------------------------------------------------------
# The foxglove.* ones have the fields of Foxglove's own (foxglove-sdk schemas/jsonschema) that
# are written here, with its types and bounds (the Log has two more: kind, bytes); Foxglove
# knows a channel by its schema's name.

def _object(title: str, props: dict, description: str = "") -> dict:
    """An object schema with every property required and no other: what is written, exactly."""
    out = {"title": title, "type": "object", "properties": props, "required": list(props),
           "additionalProperties": False}
    if description:
        out["description"] = description
    return out


def _time(description: str) -> dict:
    return {**_object("time", {"sec": {"type": "integer", "minimum": 0},
                               "nsec": {"type": "integer", "minimum": 0,
                                        "maximum": 999_999_999}}),
            "description": description}


def _vector3(description: str) -> dict:
    return _object("foxglove.Vector3", {k: {"type": "number"} for k in "xyz"}, description)


def _quaternion(description: str) -> dict:
    return _object("foxglove.Quaternion", {k: {"type": "number"} for k in "xyzw"}, description)


_LOG_LEVELS = [{"title": name, "const": i} for i, name in
               enumerate(("UNKNOWN", "DEBUG", "INFO", "WARNING", "ERROR", "FATAL"))]


def _schema(topic: str) -> dict:
    if topic == RAW:
        return _object("wheeltec.SerialRaw", {
            "dir": {"type": "string", "enum": ["rx", "tx"],
                    "description": "rx: read from the port; tx: written to it"},
            "offset": {"type": "integer", "minimum": 0,
                       "description": "where the first byte sits in its direction's stream"},
            "data": {"type": "string", "contentEncoding": "base64"}},
            "One read from the port or write to it")
    if topic == EVENTS:
        return _object("foxglove.Log", {
            "timestamp": _time("when it happened"),
            "level": {"title": "foxglove.LogLevel", "oneOf": _LOG_LEVELS},
            "message": {"type": "string"},
            "name": {"type": "string", "enum": ["link", "parser", "marker"],
                     "description": "who said it"},
            "file": {"type": "string", "enum": ["rx", "tx"],
                     "description": "the byte stream it sits in"},
            "line": {"type": "integer", "minimum": 0,
                     "description": "its stream offset (a link event: the bytes read before it)"},
            "kind": {"type": "string", "description": "as in events.csv: gap, lost, open, "
                     "close, marker, bad_checksum, stray, modem, ..."},
            "bytes": {"type": "integer", "minimum": 0,
                      "description": "bytes of the bad frame or stray run; 0 otherwise"}},
            "An event of the port or of the parser")
    if topic == POSE:
        return _object("foxglove.PoseInFrame", {
            "timestamp": _time("the time of the read that brought the status frames"),
            "frame_id": {"type": "string"},
            "pose": _object("foxglove.Pose", {
                "position": _vector3("m, dead-reckoned from the start (0, 0, 0)"),
                "orientation": _quaternion("the heading, about z")})},
            "The odometry pose (REP-103: x forward, y left, counter-clockwise +)")
    if topic == TF:
        return _object("foxglove.FrameTransform", {
            "timestamp": _time("the time of the read that brought the status frames"),
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": _vector3("m"),
            "rotation": _quaternion("the heading, about z")},
            "odom → base_link: where the odometry puts the robot")
    spec, fields = _channel_fields(topic)
    props = {column_name(f): {"type": "number" if f.scaled else "integer",
                              "description": f.label.en + (f" ({f.unit})" if f.unit else "")}
             for f in fields}
    title = topic.removeprefix("/wheeltec/").replace("/", ".")  # cmd, cmd.lights, imu, ...
    return _object(f"wheeltec.{title}", props, spec.label.en)


# -- messages ----------------------------------------------------------------------------------

# frame type -> its channels (the status frame's three), in MCAP_FRAME_CHANNELS order
_TOPICS_OF_FRAME: dict[str, tuple[str, ...]] = {
    frame: tuple(t for t, (f, _) in MCAP_FRAME_CHANNELS.items() if f == frame)
    for frame, _ in MCAP_FRAME_CHANNELS.values()}


def _json_literals(topic: str, fields: Sequence[Field]) -> list[bytes]:
    """The text around the cells of a frame channel's JSON message: '{"vx_m_s":', ...'}'."""
    names = [column_name(fl) for fl in fields]
    return [f'{{"{names[0]}":'.encode()] + [f',"{name}":'.encode() for name in names[1:]] + [b"}"]


def _frame_messages(block, topics: Sequence[str], wall_ns: np.ndarray,
                    channel: Callable[[str], int]) -> tuple:
    """The messages of a block of frames on each of its frame type's channels, made as one
    row of text per frame holding its message on each channel, one after the other: the
    messages of a read then lie in time order already, and are moved as one slice
    (_BulkMessages), not one per channel (a third of the export's time for the status
    frame's three)."""
    cells: list[tuple[np.ndarray, np.ndarray]] = []
    literals: list[bytes] = []
    lengths = []  # each channel's message lengths
    for topic in topics:
        _, fields = _channel_fields(topic)
        mine = [_field_cells(block, fl) for fl in fields]
        lits = _json_literals(topic, fields)
        lengths.append(sum(len(x) for x in lits) + sum(n for _, n in mine))
        literals = literals[:-1] + [literals[-1] + lits[0]] + lits[1:] if literals else lits
        cells += mine
    body, _ = _join(cells, literals)
    k, n = len(topics), len(block)
    ids = np.array([channel(topic) for topic in topics], np.int64)
    return (np.tile(ids, n), np.repeat(wall_ns, k), body, np.stack(lengths, axis=1).ravel())


def _decimal_cells(values: np.ndarray, decimals: int) -> tuple[np.ndarray, np.ndarray]:
    """Decimal text of floats rounded to ``decimals`` places ("-0.012500"), NUL-padded on
    the left: (uint8 matrix, lengths), as _int_cells gives integers."""
    scaled = np.rint(np.asarray(values, dtype=np.float64) * 10.0 ** decimals).astype(np.int64)
    n = scaled.size
    if not n:
        return np.zeros((0, decimals + 2), np.uint8), np.zeros(0, np.int64)
    neg = scaled < 0
    a = np.abs(scaled)
    ndig = np.maximum(decimals + 1, _ndig(a))  # at least "0" before the point
    width = int(ndig.max())
    digits = _digits(a, ndig, width)
    whole = width - decimals
    out = np.zeros((n, width + 2), dtype=np.uint8)  # a column for the sign, one for the point
    out[:, 1:whole + 1] = digits[:, :whole]
    out[:, whole + 1] = ord(".")
    out[:, whole + 2:] = digits[:, whole:]
    rows = neg.nonzero()[0]
    out[rows, width - ndig[rows]] = ord("-")  # just before the first digit
    return out, ndig + 1 + neg


def _timestamps(wall_ns: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The sec and nsec cells of a foxglove time (never before 1970: the schema's minimum)."""
    ns = np.maximum(wall_ns, 0)
    return [_int_cells(ns // 1_000_000_000), _int_cells(ns % 1_000_000_000)]


_POSE_LITERALS = [b'{"timestamp":{"sec":', b',"nsec":',
                  b'},"frame_id":"' + ODOM_FRAME.encode() + b'","pose":{"position":{"x":',
                  b',"y":', b',"z":0},"orientation":{"x":0,"y":0,"z":', b',"w":', b"}}}"]
_TF_LITERALS = [b'{"timestamp":{"sec":', b',"nsec":',
                b'},"parent_frame_id":"' + ODOM_FRAME.encode() + b'","child_frame_id":"'
                + BASE_FRAME.encode() + b'","translation":{"x":',
                b',"y":', b',"z":0},"rotation":{"x":0,"y":0,"z":', b',"w":', b"}}"]


class _Path:
    """The robot's path, dead-reckoned stretch by stretch with the odometry view's own
    integration (protocol/motion.py): the status frames' vx, vy, vz at their frames' times
    (the read that completed each), the link's gaps (a "reconnected" event) breaking it as
    a replayed Gap breaks the view's."""

    def __init__(self, cap: Capture) -> None:
        self.motion = DeadReckoning()
        self.mono0 = cap.mono0

    def poses(self, st: Stretch) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(mono_ns, x, y, θ) once per read that brought status frames: the frames of a read
        share its time, so after the first of them each adds nothing (dt = 0), and the pose
        after the last is the pose at that time, none between lost."""
        index = st.index
        gaps = np.array(sorted(int(index.mono_ns[i]) for i, ev in index.events.items()
                               if ev.get("event") == "reconnected"), dtype=np.int64)
        block = st.blocks.get(UPLINK.name)
        if block is None or not len(block):
            if gaps.size:
                self.motion.mark_gap()
            empty = np.empty(0)
            return np.empty(0, np.int64), empty, empty, empty
        monos = st.times[UPLINK.name]
        velocity = block.si_rows(("vx", "vy", "vz"))
        t = (monos - self.mono0) / 1e9
        pieces = []
        cuts = np.searchsorted(monos, gaps, side="left").tolist()  # the frames after each gap
        for k, (lo, hi) in enumerate(zip([0] + cuts, cuts + [monos.size])):
            if k:
                self.motion.mark_gap()
            if hi > lo:
                steps = self.motion.integrate(t[lo:hi], *velocity[:, lo:hi])
                pieces.append((steps.x, steps.y, steps.theta))
        x, y, theta = (np.concatenate(p) for p in zip(*pieces))
        last = np.ones(monos.size, dtype=bool)  # the last frame of each read
        last[:-1] = monos[1:] != monos[:-1]
        return monos[last], x[last], y[last], theta[last]

    def messages(self, st: Stretch, to_ns: float, ids: Callable[[str], int]) -> list[tuple]:
        """The stretch's /wheeltec/pose and /tf messages."""
        monos, x, y, theta = self.poses(st)
        if not monos.size:
            return []
        wall_ns = _wall_ns(monos, to_ns)
        cells = _timestamps(wall_ns) + [_decimal_cells(x, 6), _decimal_cells(y, 6),
                                        _decimal_cells(np.sin(theta / 2), 9),
                                        _decimal_cells(np.cos(theta / 2), 9)]
        # one row per pose with both messages (as _frame_messages does: one slice a read)
        body, _ = _join(cells + cells, _POSE_LITERALS[:-1] + [_POSE_LITERALS[-1] + _TF_LITERALS[0]]
                        + _TF_LITERALS[1:])
        values = sum(n for _, n in cells)
        lengths = np.stack([values + sum(map(len, _POSE_LITERALS)),
                            values + sum(map(len, _TF_LITERALS))], axis=1).ravel()
        return [(np.tile(np.array([ids(POSE), ids(TF)], np.int64), monos.size),
                 np.repeat(wall_ns, 2), body, lengths)]


def _mcap_writer_class() -> Callable:
    """What makes an mcap Writer on a file; MissingDependency when the package is missing."""
    try:
        from mcap.writer import CompressionType, Writer
    except ImportError:
        raise MissingDependency(Message("capture", QT_TRANSLATE_NOOP(
            "capture", "MCAP export needs the mcap package: pip install "
            "'wheeltec-assistant[mcap]' (or pip install mcap)"))) from None
    try:
        import zstandard  # noqa: F401
        compression = CompressionType.ZSTD
    except ImportError:
        compression = CompressionType.NONE
    return lambda f: Writer(f, compression=compression)



_MESSAGE_HEAD = np.dtype([("op", "u1"), ("len", "<u8"), ("ch", "<u2"), ("seq", "<u4"),
                          ("log", "<u8"), ("pub", "<u8")])  # an MCAP message record's head


def _message_index_class():
    """A MessageIndex whose entries are kept as arrays and written in one piece (mcap's own
    writes each entry with two struct packs: 2.3 M calls an hour of capture)."""
    from mcap.records import MessageIndex

    class _ArrayMessageIndex(MessageIndex):
        def __init__(self, channel_id: int) -> None:
            super().__init__(channel_id=channel_id, records=[])
            self.arrays: list[np.ndarray] = []

        def add(self, times: np.ndarray, offsets: np.ndarray) -> None:
            pairs = np.empty((times.size, 2), dtype="<u8")
            pairs[:, 0] = times
            pairs[:, 1] = offsets
            self.arrays.append(pairs)

        def write(self, stream) -> None:
            from mcap.opcode import Opcode
            if self.records:  # entries add_message put here (none in an export)
                self.add(np.array([t for t, _ in self.records], np.int64),
                         np.array([o for _, o in self.records], np.int64))
                self.records = []
            data = b"".join(a.tobytes() for a in self.arrays)
            stream.start_record(Opcode.MESSAGE_INDEX)
            stream.write2(self.channel_id)
            stream.write4(len(data))
            stream.write(data)
            stream.finish_record()

    return _ArrayMessageIndex


class _BulkMessages:
    """Adds many messages to an mcap Writer.  The writer's ``add_message`` costs a few µs a
    message (a dataclass, struct packs, a seek per record); three channels per uplink frame
    made it the whole export.  Here the bodies of a batch are put in time order with one
    slice per run of messages already adjacent, the record heads are a numpy structured
    array, heads and bodies are interleaved by numpy (``_interleave``), and the records go to
    the writer's chunk builder in one piece, with the index entries (kept as arrays) and
    statistics ``add_message`` would have made; where the installed mcap is not shaped as
    expected, it falls back to ``add_message``."""

    def __init__(self, writer) -> None:
        self.writer = writer
        self._builder = getattr(writer, "_Writer__chunk_builder", None)
        self._stats = getattr(writer, "_Writer__statistics", None)
        self._finalize = getattr(writer, "_Writer__maybe_finalize_chunk", None)
        self.fast = all(x is not None for x in (self._builder, self._stats, self._finalize)) \
            and hasattr(self._builder, "record_writer") and hasattr(self._builder, "message_indices")
        if self.fast:
            try:
                self._index_class = _message_index_class()
                import mcap.opcode  # noqa: F401
            except (ImportError, TypeError):
                self.fast = False
        self.count = 0

    def add(self, channels: np.ndarray, times: np.ndarray, body: bytes, starts: np.ndarray,
            lengths: np.ndarray, sequences: np.ndarray) -> None:
        """Messages in time order: channel id, log time (= publish time), and their data,
        ``body[starts[i]:starts[i] + lengths[i]]``."""
        n = int(channels.size)
        if n == 0:
            return
        self.count += n
        if not self.fast:
            for ch, t, s, ln, seq in zip(channels.tolist(), times.tolist(), starts.tolist(),
                                         lengths.tolist(), sequences.tolist()):
                self.writer.add_message(ch, t, body[s:s + ln], t, seq)
            return
        # the bodies in time order: one slice per run of messages already back to back in
        # ``body`` (the frames of a read on one channel), not one per message
        ends = starts + lengths
        cut = np.flatnonzero(starts[1:] != ends[:-1]) + 1
        first = np.concatenate(([0], cut))
        last = np.concatenate((cut, [n])) - 1
        view = memoryview(body)
        body = np.frombuffer(b"".join([view[s:e] for s, e in zip(starts[first].tolist(),
                                                                 ends[last].tolist())]), np.uint8)
        starts = np.zeros(n, dtype=np.int64)
        np.cumsum(lengths[:-1], out=starts[1:])
        # split so a chunk is finalised about as often as add_message would
        step = max(1, n // max(1, int(lengths.sum() + 31 * n) // (1 << 20) + 1))
        for lo in range(0, n, step):
            hi = min(n, lo + step)
            s0, s1 = int(starts[lo]), int(starts[hi - 1] + lengths[hi - 1])
            self._add_slice(channels[lo:hi], times[lo:hi], body[s0:s1], starts[lo:hi] - s0,
                            lengths[lo:hi], sequences[lo:hi])

    def _add_slice(self, channels, times, body, starts, lengths, sequences) -> None:
        n = channels.size
        head = np.empty(n, dtype=_MESSAGE_HEAD)
        head["op"] = 0x05
        head["len"] = lengths + 22
        head["ch"] = channels
        head["seq"] = sequences
        head["log"] = head["pub"] = times
        size = _MESSAGE_HEAD.itemsize  # 31
        records = _interleave(head, body, starts, lengths)
        out_pos = np.arange(n, dtype=np.int64) * size
        out_pos[1:] += np.cumsum(lengths[:-1])
        builder = self._builder
        record_offsets = builder.record_writer.count + out_pos
        t_lo, t_hi = int(times.min()), int(times.max())
        if builder.num_messages == 0:
            builder.message_start_time = t_lo
        else:
            builder.message_start_time = min(builder.message_start_time, t_lo)
        builder.message_end_time = max(builder.message_end_time, t_hi)
        for ch in np.unique(channels).tolist():
            sel = channels == ch
            index = builder.message_indices.get(ch)
            if not isinstance(index, self._index_class):
                old = index
                index = builder.message_indices[ch] = self._index_class(ch)
                if old is not None:
                    index.records = list(old.records)
            index.add(times[sel], record_offsets[sel])
            self._stats.channel_message_counts[ch] += int(sel.sum())
        builder.num_messages += n
        builder.record_writer.write(records)
        st = self._stats
        if st.message_count == 0:
            st.message_start_time = t_lo
        else:
            st.message_start_time = min(st.message_start_time, t_lo)
        st.message_end_time = max(st.message_end_time, t_hi)
        st.message_count += n
        self._finalize()




def export_mcap(cap: Capture, out: str | None = None) -> ExportResult:
    """The capture as an MCAP file (see the module's docstring for its channels)."""
    path = out or os.path.splitext(cap.path)[0] + ".mcap"
    result = ExportResult([path])
    from .. import __version__
    make_writer = _mcap_writer_class()  # a missing package is said before any file is made
    with StagedFiles() as stage:
        f = _open_out(stage, path, cap)
        writer = make_writer(f)
        writer.start(profile="", library=f"wheeltec-assistant {__version__}")
        ids: dict[str, int] = {}

        def channel(topic: str) -> int:
            """The channel's id, registered (with its schema) at its first message."""
            if topic not in ids:
                schema = _schema(topic)
                schema_id = writer.register_schema(schema["title"], "jsonschema",
                                                   json.dumps(schema).encode())
                ids[topic] = writer.register_channel(topic, "json", schema_id)
            return ids[topic]

        bulk = _BulkMessages(writer)
        path_of = _Path(cap)
        to_ns = cap.wall0 * 1e9 - cap.mono0  # wall ns = mono ns + this (as float, then int)
        offsets = {RX: 0, TX: 0}  # the stream offset of each direction's next read
        seq = 0
        try:
            for st in stretches(cap):
                parts = []  # (channel ids, log times, body, lengths)
                for frame, topics in _TOPICS_OF_FRAME.items():
                    block = st.blocks.get(frame)
                    if block is None:
                        continue
                    parts.append(_frame_messages(block, topics, _wall_ns(st.times[frame], to_ns),
                                                 channel))
                    for topic in topics:
                        result.frames[topic] = result.frames.get(topic, 0) + len(block)
                    result.decoded += len(block)
                parts += path_of.messages(st, to_ns, channel)
                parts.append(_raw_messages(st.index, offsets, channel, to_ns))
                parts.append(_event_messages(st.events(), channel, to_ns))
                parts = [p for p in parts if p[0].size]
                if not parts:
                    continue
                channels = np.concatenate([p[0] for p in parts])
                times = np.concatenate([p[1] for p in parts])
                lens = np.concatenate([p[3] for p in parts])
                body = b"".join(p[2] for p in parts)
                order = np.argsort(times, kind="stable")
                starts = np.concatenate(([0], np.cumsum(lens)[:-1]))
                sequences = np.arange(seq, seq + order.size, dtype=np.int64) & 0xFFFFFFFF
                seq += order.size
                # the body stays in channel order: the records are laid out in time order
                # from its slices
                bulk.add(channels[order], times[order], body, starts[order], lens[order], sequences)
                result.reads += int((st.index.kinds != EVENT).sum())
            writer.add_metadata("capture", {k: (v if isinstance(v, str) else json.dumps(v))
                                            for k, v in cap.header.items()})
            writer.finish()
        except OSError as e:
            raise ExportWriteFailed(_cannot_write(path, e)) from None
    result.messages = bulk.count
    result.truncated, result.damage = cap.truncation, cap.damage
    return result


def _wall_ns(mono_ns: np.ndarray, to_ns: float) -> np.ndarray:
    return (mono_ns.astype(np.float64) + to_ns).astype(np.int64)


_NO_MESSAGES = (np.empty(0, np.int64), np.empty(0, np.int64), b"", np.empty(0, np.int64))
_RAW_JSON = {RX: b'{"dir":"rx","offset":%d,"data":"%s"}',
             TX: b'{"dir":"tx","offset":%d,"data":"%s"}'}


def _raw_messages(index: RecordIndex, offsets: dict[int, int], channel: Callable[[str], int],
                  to_ns: float) -> tuple:
    """A /serial/raw message per read and write; ``offsets``: where each direction's stream
    is at the first of them, moved on past the last."""
    sel = (index.kinds != EVENT).nonzero()[0]
    if sel.size == 0:
        return _NO_MESSAGES
    kinds = index.kinds[sel]
    lengths = index.lengths[sel]
    at = np.empty(sel.size, dtype=np.int64)
    for kind in (RX, TX):  # each read's place in its own direction's stream
        mine = kinds == kind
        run = np.cumsum(lengths[mine])
        at[mine] = offsets[kind] + run - lengths[mine]
        if run.size:
            offsets[kind] += int(run[-1])
    starts = index.starts[sel]
    view = memoryview(index.data)
    b64 = binascii.b2a_base64
    pieces = [_RAW_JSON[k] % (o, b64(view[s:e], newline=False)) for k, o, s, e in
              zip(kinds.tolist(), at.tolist(), starts.tolist(), (starts + lengths).tolist())]
    lens = np.fromiter(map(len, pieces), dtype=np.int64, count=len(pieces))
    return (np.full(sel.size, channel(RAW), np.int64), _wall_ns(index.mono_ns[sel], to_ns),
            b"".join(pieces), lens)


def _event_messages(events: Sequence[EventRow], channel: Callable[[str], int], to_ns: float
                    ) -> tuple:
    """A foxglove.Log message per event of the link and the parser."""
    if not events:
        return _NO_MESSAGES
    wall_ns = _wall_ns(np.array([e.mono_ns for e in events], np.int64), to_ns)
    bodies = []
    for e, ns in zip(events, np.maximum(wall_ns, 0).tolist()):  # a foxglove time is >= 0
        log = {"timestamp": {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000},
               "level": e.level, "message": e.text, "name": e.source, "file": e.stream,
               "line": e.offset, "kind": e.kind, "bytes": e.length}
        bodies.append(json.dumps(log, ensure_ascii=False, separators=(",", ":")).encode("utf-8"))
    return (np.full(len(events), channel(EVENTS), np.int64), wall_ns, b"".join(bodies),
            np.array([len(b) for b in bodies], np.int64))
