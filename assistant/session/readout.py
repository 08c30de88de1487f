"""The live readout's values: the newest frame of a type, field by field from its field table,
as numbers with their units — what an engineer checks first after flashing (battery, the IMU at
rest, the velocities, flag_stop), without decoding a line.  Qt-free."""
from __future__ import annotations

from dataclasses import dataclass

from ..protocol.codec import battery_percent, decode
from ..protocol.fields import Field, FrameSpec

# Digits shown per field group: enough to see a sensor move, few enough to read at 4 Hz.
DECIMALS = {"velocity": 3, "accel": 2, "gyro": 3, "battery": 2, "current": 2, "distance": 3}


@dataclass(frozen=True)
class ReadoutValue:
    field: Field
    value: int | float
    text: str  # the value with its unit, or its meaning for a flag


def field_text(f: Field, value: int | float, lang: str = "en") -> str:
    """A value as the readout shows it: a scaled field with its unit, a flag with its meaning."""
    if f.unit:
        return f"{value:.{DECIMALS.get(f.group, 3)}f} {f.unit}"
    meaning = f.meanings.get(int(value))
    if meaning is None and value and -1 in f.meanings:
        meaning = f.meanings[-1]  # "any non-zero value"
    return f"{int(value)} ({meaning.get(lang)})" if meaning is not None else str(int(value))


def readout(spec: FrameSpec, data: bytes, lang: str = "en") -> dict[str, ReadoutValue]:
    """Every exported field of one frame, by field name, in the table's order."""
    values = decode(spec, data, validate=False)
    out = {}
    for f in spec.fields:
        if f.name in values:
            out[f.name] = ReadoutValue(f, values[f.name], field_text(f, values[f.name], lang))
    return out


def battery_text(volts: float) -> str:
    """"23.43 V · 66 % (6S)" — the charge by the vendor's formula when the pack is known."""
    charge = battery_percent(volts)
    if charge is None:
        return f"{volts:.2f} V"
    percent, pack = charge
    return f"{volts:.2f} V · {percent:.0f} % ({pack})"
