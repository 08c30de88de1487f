"""Field-by-field readings of a frame, and their plain-text rendering.

The manual's walkthrough (its §3.1), done right: every field's bytes, raw value, SI value and
meaning, straight from the field tables.  The command line prints these; the window's decoded
table and hover text read the same ``FieldReading`` objects.
"""
from __future__ import annotations

import functools
import math
import time
from collections.abc import Iterable
from dataclasses import dataclass

from .codec import battery_percent, bcc, raw_values
from .fields import SUMMARY_GROUPS, Field, FrameSpec, Text
from .hextext import format_hex
from .parser import BadChecksum, Event, Frame, Stray


@dataclass(frozen=True)
class FieldReading:
    field: Field
    data: bytes  # the field's bytes as on the wire
    raw: int
    value: int | float  # SI for scaled fields, else the integer
    note: str = ""  # extra meaning: a named value, a battery percentage, a checksum verdict

    @property
    def span_text(self) -> str:
        s = self.field.span
        return f"{s.start}" if len(s) == 1 else f"{s.start}-{s.stop - 1}"


_WORDS = {
    "ok": Text("ok", "正确"),
    "expected": Text("expected", "应为"),
    "bytes": Text("bytes", "字节"),
    "byte": Text("byte", "字节"),
    "field": Text("field", "字段"),
    "raw": Text("raw", "原始值"),
    "value": Text("value", "数值"),
    "bad": Text("bad checksum", "校验错误"),
    "stray": Text("stray bytes", "无主字节"),
    "stray_explain": Text("bytes that belong to no frame", "不属于任何帧的字节"),
    "bad_explain": Text("header, length and tail fit but the BCC does not; skipped, the scan "
                        "goes on from the next byte",
                        "帧头、长度、帧尾相符但校验不符；已跳过，从下一字节继续查找"),
    "summary": Text("summary", "统计"),
    "frames": Text("frames", "帧"),
}


def word(key: str, lang: str) -> str:
    return _WORDS[key].get(lang)


def decimals(f: Field) -> int:
    """Enough decimals to resolve one step of the field (exact for mm/s, mV, mrad/s)."""
    return max(0, math.ceil(math.log10(f.divisor))) if f.divisor > 1 else 0


def format_si(f: Field, value: int | float) -> str:
    if not f.scaled:
        return str(value)
    return f"{value:.{decimals(f)}f} {f.unit}"


def read_fields(spec: FrameSpec, data: bytes, lang: str = "en") -> list[FieldReading]:
    """One reading per field, header to tail."""
    raws = raw_values(spec, data)
    expected_bcc = bcc(data[: spec.bcc_index])
    out = []
    for f in spec.fields:
        raw = raws[f.name]
        note = f.meaning(raw, lang)
        if f.kind == "bcc":
            note = (word("ok", lang) if raw == expected_bcc
                    else f"✗ {word('expected', lang)} 0x{expected_bcc:02X}")
        elif f.kind == "const" and raw != f.value:
            note = f"✗ {word('expected', lang)} 0x{f.value:02X}"
        elif f.group == "battery":
            soc = battery_percent(raw / f.divisor)
            if soc is not None:
                note = f"{soc[0]:.0f} %, {soc[1]}"
        out.append(FieldReading(f, data[f.offset:f.offset + f.size], raw, f.si(raw), note))
    return out


# The field groups a line's summary shows unless the user chose otherwise: everything but
# the six IMU values, too many to read in a line (the decoded table has them).
DEFAULT_SUMMARY: frozenset[str] = frozenset(
    g for s in SUMMARY_GROUPS if s.default for g in s.groups)


def summary_groups(keys: Iterable[str]) -> frozenset[str]:
    """The field groups of the chosen ``SUMMARY_GROUPS`` keys (unknown keys are ignored)."""
    chosen = set(keys)
    return frozenset(g for s in SUMMARY_GROUPS if s.key in chosen for g in s.groups)


def line_summary(spec: FrameSpec, data: bytes, groups: frozenset[str] = DEFAULT_SUMMARY) -> str:
    """The values worth reading on a frame's line, as ``name value unit``: the value fields
    whose group is in ``groups``.  '' when ``data`` is not one whole frame."""
    if len(data) != spec.length:
        return ""
    template, picks, spec_ = _summary_plan(spec, groups)
    raws = spec.wire_struct.unpack(data)
    # One unpack and one format call: the hex pane writes a summary for every line it paints.
    return template.format(*[raws[i] if d is None else raws[i] / d for i, d in picks])


def summary_width(spec: FrameSpec, groups: frozenset[str] = DEFAULT_SUMMARY) -> int:
    """The most characters ``line_summary`` can return for a frame of this type."""
    template, picks, _ = _summary_plan(spec, groups)
    widest = []
    for i, d in picks:  # each value at whichever end of its range prints longer
        f = spec.fields[i]
        shape = "d" if d is None else f".{decimals(f)}f"
        widest.append(max((v if d is None else v / d for v in f.raw_range),
                          key=lambda v: len(format(v, shape))))
    return len(template.format(*widest))


_PLANS: dict[tuple[int, frozenset[str]], tuple[str, list[tuple[int, float | None]], FrameSpec]] = {}


def _summary_plan(spec: FrameSpec, groups: frozenset[str]
                  ) -> tuple[str, list[tuple[int, float | None]], FrameSpec]:
    """The summary as one format template and, per placeholder, (field index, divisor or
    None): what ``format_si`` would print for each field, compiled once per frame type and
    choice of groups."""
    plan = _PLANS.get((id(spec), groups))
    if plan is None or plan[2] is not spec:
        parts, picks = [], []
        for i, f in enumerate(spec.fields):
            if not f.is_value or f.group not in groups:
                continue
            unit = f.unit.replace("{", "{{").replace("}", "}}")
            if f.scaled:
                parts.append(f"{f.name} {{{len(picks)}:.{decimals(f)}f}} {unit}")
                picks.append((i, float(f.divisor)))
            else:
                parts.append(f"{f.name} {{{len(picks)}:d}}")
                picks.append((i, None))
        plan = _PLANS[(id(spec), groups)] = ("  ".join(parts), picks, spec)
    return plan


_clock_second: tuple[int, str] = (-1, "")


def clock_text(t: float) -> str:
    """A host time as HH:MM:SS.mmm in local time: how monitor and the hex log stamp lines."""
    global _clock_second
    second = math.floor(t)
    cached = _clock_second  # one read: another thread may be replacing it
    if cached[0] != second:
        # Only the milliseconds change between lines of the same second; localtime and
        # strftime are the dearest part of a stamp.
        cached = _clock_second = (second, time.strftime("%H:%M:%S", time.localtime(second)))
    return cached[1] + f".{int(t % 1 * 1000):03d}"


def printable(data: bytes) -> str:
    """ASCII where printable, '.' elsewhere: enough to read a boot banner."""
    return "".join(chr(b) if 0x20 <= b < 0x7F else "." for b in data)


def hexdump(data: bytes, offset: int = 0, width: int = 16) -> list[str]:
    """xxd-like lines: stream offset, hex, text."""
    return [f"    {offset + i:>8}  {format_hex(data[i:i + width]):<{3 * width - 1}}  "
            f"|{printable(data[i:i + width])}|" for i in range(0, len(data), width)]


def render_event(event: Event, lang: str = "en", explain: bool = True) -> str:
    """A readable block of text for one event."""
    if isinstance(event, Frame):
        return render_frame(event.table, event.data, event.offset, lang, explain)
    if isinstance(event, BadChecksum):
        return (f"@{event.offset} {word('bad', lang)}: {event.spec.label.get(lang)}, "
                f"BCC 0x{event.actual:02X}, {word('expected', lang)} 0x{event.expected:02X}"
                + (f" — {word('bad_explain', lang)}" if explain else "")
                + f"\n    {format_hex(event.data)}")
    if isinstance(event, Stray):
        head = (f"@{event.offset} {word('stray', lang)} ({event.length})"
                + (f" — {word('stray_explain', lang)}" if explain else ""))
        return "\n".join([head] + hexdump(event.data, event.offset))
    raise TypeError(f"not an event: {event!r}")


def render_frame(spec: FrameSpec, data: bytes, offset: int, lang: str = "en",
                 explain: bool = True) -> str:
    readings = read_fields(spec, data, lang)
    head = f"@{offset} {spec.label.get(lang)} ({spec.length} {word('bytes', lang)}): {format_hex(data)}"
    if not explain:
        values = ", ".join(f"{r.field.name}={format_si(r.field, r.value)}"
                           for r in readings if r.field.is_value and r.field.exported)
        return f"@{offset} {spec.name} {values}"
    label_w = max(_width(r.field.label.get(lang)) for r in readings) + 2
    lines = [head]
    for r in readings:
        f = r.field
        raw = "" if f.kind == "const" else (f"0x{r.raw:02X}" if f.kind == "bcc" else str(r.raw))
        if f.raw_unit and raw:
            raw += f" {f.raw_unit}"
        value = format_si(f, r.value) if f.is_value else ""
        if r.note:
            value = f"{value} ({r.note})" if value else r.note
        label = f.label.get(lang)
        lines.append(f"  {r.span_text:<6}{format_hex(r.data):<13}{label}"
                     f"{' ' * (label_w - _width(label))}{raw:<14}{value}".rstrip())
        lines.append(f"  {'':<19}{f.explain.get(lang)}")
    return "\n".join(lines)


@functools.lru_cache(maxsize=4096)  # the few labels, measured for every line of every frame
def _width(text: str) -> int:
    """Display width in a terminal: CJK characters take two columns."""
    return sum(2 if ord(ch) >= 0x1100 and not 0x2000 <= ord(ch) < 0x3000 else 1 for ch in text)


def render_summary(summary: dict, lang: str = "en") -> str:
    frames = ", ".join(f"{name} {n}" for name, n in summary["frames"].items())
    return (f"{word('summary', lang)}: {summary['bytes']} {word('bytes', lang)}; "
            f"{word('frames', lang)}: {frames}; {word('bad', lang)}: {summary['bad_checksum']}; "
            f"{word('stray', lang)}: {summary['stray_bytes']}")
