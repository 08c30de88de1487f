"""BCC, and the conversion of single frames between bytes and SI values, driven by the tables."""
from __future__ import annotations

import math
from functools import reduce
from operator import xor
from typing import Mapping

from .fields import COMMAND, Field, FrameSpec


class ProtocolError(ValueError):
    """A value or a frame that the protocol cannot carry; the message says which and why."""


def bcc(data: bytes | bytearray | memoryview) -> int:
    """The WHEELTEC checksum: XOR of every byte given (callers pass bytes 0 .. length-3)."""
    return reduce(xor, bytes(data), 0)


_C_TYPE = {"u8": "uint8", "i16": "int16", "u16": "uint16", "u32": "uint32"}


def round_half_away(x: float) -> int:
    """Nearest integer, halves away from zero, so that -v always encodes as -(v)."""
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def to_raw(f: Field, value: float | int) -> int:
    """The wire integer for an SI (or plain integer) value; out-of-range is an error."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ProtocolError(f"{f.name}: {value!r} is not a number") from None
    if not math.isfinite(x):
        raise ProtocolError(f"{f.name}: {value!r} is not a finite number")
    wire = x * f.divisor if f.scaled else x
    # a finite value can scale past float (1e306 m/s): infinite, and outside every range
    raw = round_half_away(wire) if math.isfinite(wire) else wire
    if not f.scaled and raw != x:
        raise ProtocolError(f"{f.name}: {value!r} must be a whole number")
    lo, hi = f.raw_range
    if not lo <= raw <= hi:
        if f.scaled:
            lo_si, hi_si = lo / f.divisor, hi / f.divisor
            raise ProtocolError(
                f"{f.name} = {x:g} {f.unit} is {raw} {f.raw_unit} on the wire, outside the "
                f"{_C_TYPE[f.kind]} range {lo}..{hi} ({lo_si:g}..{hi_si:g} {f.unit})")
        raise ProtocolError(f"{f.name} = {raw} is outside the {_C_TYPE[f.kind]} range {lo}..{hi}")
    return raw


def encode(spec: FrameSpec, values: Mapping[str, float | int]) -> bytes:
    """A complete frame from SI values (missing value fields are 0); BCC and tail appended."""
    unknown = set(values) - {f.name for f in spec.value_fields}
    if unknown:
        raise ProtocolError(f"{spec.name} frame has no field {', '.join(sorted(unknown))}")
    raws = []
    for f in spec.fields:
        if f.kind == "const":
            raws.append(f.value)
        elif f.kind == "bcc":
            raws.append(0)  # filled in below
        else:
            raws.append(to_raw(f, values.get(f.name, 0)))
    frame = bytearray(spec.wire_struct.pack(*raws))
    frame[spec.bcc_index] = bcc(frame[: spec.bcc_index])
    return bytes(frame)


def encode_command(vx: float = 0.0, vy: float = 0.0, vz: float = 0.0,
                   mode: int = 0, flag: int = 0) -> bytes:
    """The 11-byte velocity command for vx, vy in m/s and vz in rad/s."""
    return encode(COMMAND, {"mode": mode, "flag": flag, "vx": vx, "vy": vy, "vz": vz})


STOP_FRAME = encode_command()


def check_frame(spec: FrameSpec, data: bytes) -> None:
    """Raise ProtocolError unless ``data`` is one whole, valid frame of ``spec``."""
    if len(data) != spec.length:
        raise ProtocolError(f"{spec.name} frame is {spec.length} bytes, got {len(data)}")
    if data[0] != spec.header:
        raise ProtocolError(f"{spec.name} frame starts with 0x{spec.header:02X}, got 0x{data[0]:02X}")
    if data[-1] != spec.tail:
        raise ProtocolError(f"{spec.name} frame ends with 0x{spec.tail:02X}, got 0x{data[-1]:02X}")
    expected = bcc(data[: spec.bcc_index])
    if data[spec.bcc_index] != expected:
        raise ProtocolError(
            f"{spec.name} frame BCC is 0x{data[spec.bcc_index]:02X}, expected 0x{expected:02X}")


def raw_values(spec: FrameSpec, data: bytes) -> dict[str, int]:
    """Every field's raw integer, header and tail included (no validation)."""
    return dict(zip((f.name for f in spec.fields), spec.wire_struct.unpack(data)))


def decode(spec: FrameSpec, data: bytes, *, validate: bool = True) -> dict[str, int | float]:
    """SI values of the exported fields of one frame."""
    if validate:
        check_frame(spec, data)
    raw = raw_values(spec, data)
    return {f.name: f.si(raw[f.name]) for f in spec.exported_fields}


# 6S packs: 20.0 V = 0 %, 25.2 V = 100 % (the vendor's formula); 3S packs 10.0 - 12.5 V.
_PACKS = ((17.0, 27.0, 20.0, 25.2, "6S"), (9.0, 13.5, 10.0, 12.5, "3S"))


def battery_percent(volts: float) -> tuple[float, str] | None:
    """State of charge by the vendor's linear formula, with the pack it assumes, or None
    when the voltage fits no known pack."""
    for lo_seen, hi_seen, empty, full, pack in _PACKS:
        if lo_seen <= volts <= hi_seen:
            return max(0.0, min(100.0, (volts - empty) / (full - empty) * 100.0)), pack
    return None
