"""Writes the field tables of ``wheeltec.lua`` from ``assistant/protocol/fields.py``.

The dissector's tables are data generated from the one field table per frame type, so its
field names, offsets, scales, units and meanings cannot drift from the decoder's: a test
compares the shipped file with what this produces.  After changing fields.py run::

    python -m assistant.wireshark.generate          # rewrites the block in wheeltec.lua
    python -m assistant.wireshark.generate --check  # exit status 1 when the file is stale

Only the block between the BEGIN and END lines is generated; the dissector's code around it
is written by hand.

Display-filter names: a field of a frame the chassis sends is ``wheeltec.<name>``
(``wheeltec.vx``, ``wheeltec.battery``, ``wheeltec.distance3``), a field of a command frame
``wheeltec.command.<name>`` (``wheeltec.command.vx``, every mode's table in one namespace, so
modes 0-2 keep one series, as in the CSV and MCAP exports); header, tail and BCC are
``wheeltec.header``, ``wheeltec.tail`` and ``wheeltec.bcc`` for every frame.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Iterable

from ..capture.export import IDLE_FLUSH_NS
from ..protocol.annotate import decimals
from ..protocol.fields import (COMMAND_RAW, COMMAND_VARIANTS, DOWNLINK_SPECS, UPLINK_SPECS, Field,
                               FrameSpec, Text, command_mode_spec)

BEGIN = "-- BEGIN GENERATED FIELD TABLES"
END = "-- END GENERATED FIELD TABLES"
PLUGIN = Path(__file__).with_name("wheeltec.lua")

_COMMON = ("const", "bcc")  # header, tail, BCC: one field each for every frame type


def abbrev(spec: FrameSpec, f: Field) -> str:
    """The display-filter name of a field (see the module's docstring)."""
    if f.kind in _COMMON:
        return f"wheeltec.{f.name}"
    if spec.direction == "down":
        return f"wheeltec.command.{f.name}"
    return f"wheeltec.{f.name}"


def _lua_str(text: str) -> str:
    out = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{out}"'


def _lua_text(t: Text) -> str:
    return f"{{en = {_lua_str(t.en)}, zh = {_lua_str(t.zh)}}}"


def _lua_num(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(float(x))


def _field_kind(f: Field) -> str:
    """The ProtoField type: scaled values are doubles in SI units, the rest integers."""
    if f.kind in _COMMON:
        return "u8hex"
    if f.scaled:
        return "double"
    return f.kind


def _protofields(specs: Iterable[FrameSpec]) -> list[tuple[str, Field, str]]:
    """(abbrev, first field with it, type) for every field of every table, in table order;
    fields of several tables that share a name must share a type and a scale."""
    seen: dict[str, tuple[Field, str]] = {}
    order: list[tuple[str, Field, str]] = []
    for spec in specs:
        for f in spec.fields:
            name = abbrev(spec, f)
            kind = _field_kind(f)
            if name in seen:
                first, first_kind = seen[name]
                if (first_kind, first.divisor, first.unit) != (kind, f.divisor, f.unit):
                    raise ValueError(f"{name}: {spec.name}.{f.name} is not the same type as the "
                                     f"field of that name in another table; rename one")
                continue
            seen[name] = (f, kind)
            order.append((name, f, kind))
    return order


def _blurb(f: Field, specs: list[FrameSpec]) -> str:
    """A field's description; header, tail and BCC, shared by every frame type, get one that
    holds for all of them."""
    if f.kind == "bcc":
        return "Checksum: XOR of every byte of the frame before it, the header included."
    if f.kind == "const":
        values: dict[int, list[str]] = {}
        for spec in (*UPLINK_SPECS, *DOWNLINK_SPECS):  # the frame types, not the modes
            byte = spec.header if f.name == "header" else spec.tail
            values.setdefault(byte, []).append(spec.name)
        which = "; ".join(f"0x{b:02X} {', '.join(names)}" for b, names in values.items())
        return f"Frame {'start' if f.name == 'header' else 'end'} byte, by frame type: {which}."
    return f.explain.en


def _meanings(f: Field) -> list[str]:
    out = []
    named = {k: v for k, v in f.meanings.items() if k != -1}
    if named:
        items = ", ".join(f"[{k}] = {_lua_text(v)}" for k, v in sorted(named.items()))
        out.append(f"meanings = {{{items}}}")
    if -1 in f.meanings:
        out.append(f"other = {_lua_text(f.meanings[-1])}")
    return out


def _lua_field(spec: FrameSpec, f: Field) -> str:
    parts = [f"name = {_lua_str(f.name)}", f"abbr = {_lua_str(abbrev(spec, f))}",
             f"offset = {f.offset}", f"size = {f.size}", f"kind = {_lua_str(f.kind)}",
             f"label = {_lua_text(f.label)}"]
    if f.scaled:
        # decimals: as many as the pane shows (annotate.decimals: one step of the field)
        parts += [f"divisor = {_lua_num(f.divisor)}", f"decimals = {decimals(f)}",
                  f"unit = {_lua_str(f.unit)}", f"raw_unit = {_lua_str(f.raw_unit)}"]
    if f.value is not None:
        parts.append(f"value = 0x{f.value:02X}")
    parts += _meanings(f)
    return "{" + ", ".join(parts) + "}"


def _lua_table(spec: FrameSpec) -> list[str]:
    lines = [f"  {spec.name} = {{",
             f"    name = {_lua_str(spec.name)}, direction = {_lua_str(spec.direction)}, "
             f"length = {spec.length}, header = 0x{spec.header:02X}, tail = 0x{spec.tail:02X},",
             f"    label = {_lua_text(spec.label)},",
             "    fields = {"]
    lines += [f"      {_lua_field(spec, f)}," for f in spec.fields]
    lines += ["    },", "  },"]
    return lines


def tables() -> list[FrameSpec]:
    """Every table the dissector reads frames with: the uplink types, then each command mode's."""
    out = list(UPLINK_SPECS)
    for spec in DOWNLINK_SPECS:
        out += [v for v in COMMAND_VARIANTS if v.length == spec.length and v.header == spec.header]
    return out


def block() -> str:
    """The generated Lua, BEGIN and END lines included."""
    specs = tables()
    lines = [BEGIN + ": written by `python -m assistant.wireshark.generate` from",
             "-- assistant/protocol/fields.py; do not edit them here (a test compares them).",
             "local GEN = {}",
             "",
             "-- A line quiet this long with bytes held is flushed (link.core.IDLE_FLUSH_S).",
             f"GEN.IDLE_FLUSH_US = {IDLE_FLUSH_NS // 1000}",
             "",
             "-- Every ProtoField: display-filter name, label, type, description.",
             "GEN.FIELDS = {"]
    for name, f, kind in _protofields(specs):
        label = f.label.en + (f" ({f.unit})" if f.unit else "")
        lines.append(f"  {{abbr = {_lua_str(name)}, label = {_lua_str(label)}, "
                     f"kind = {_lua_str(kind)}, blurb = {_lua_str(_blurb(f, specs))}}},")
    lines += ["}", "", "-- The field tables, one per frame type and per command mode.",
              "GEN.TABLES = {"]
    for spec in specs:
        lines += _lua_table(spec)
    lines += ["}", "",
              "-- What each direction's stream carries: the tables its parser frames with.",
              "GEN.UP = {" + ", ".join(_lua_str(s.name) for s in UPLINK_SPECS) + "}",
              "GEN.DOWN = {" + ", ".join(_lua_str(s.name) for s in DOWNLINK_SPECS) + "}",
              "-- A command frame's bytes 2-8 are read with the table of its mode (byte 1).",
              "GEN.COMMAND_BY_MODE = {" + ", ".join(
                  f"[{m}] = {_lua_str(command_mode_spec(m).name)}" for m in range(256)
                  if command_mode_spec(m) is not COMMAND_RAW) + "}",
              f"GEN.COMMAND_UNKNOWN_MODE = {_lua_str(COMMAND_RAW.name)}",
              END]
    return "\n".join(lines) + "\n"


def spliced(text: str) -> str:
    """``text`` (the dissector) with its generated block replaced by ``block()``."""
    start = text.find(BEGIN)
    end = text.find(END)
    if start < 0 or end < start:
        raise ValueError(f"{PLUGIN.name} has no '{BEGIN}' ... '{END}' block")
    stop = text.index("\n", end) + 1
    return text[:start] + block() + text[stop:]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m assistant.wireshark.generate",
                                description="Write the field tables of wheeltec.lua from "
                                            "assistant/protocol/fields.py.")
    p.add_argument("--check", action="store_true",
                   help="only compare: exit status 1 when wheeltec.lua is not what fields.py makes")
    args = p.parse_args(argv)
    text = PLUGIN.read_text(encoding="utf-8")
    new = spliced(text)
    if args.check:
        if new != text:
            print(f"{PLUGIN} is stale: run python -m assistant.wireshark.generate", file=sys.stderr)
            return 1
        return 0
    if new != text:
        with open(PLUGIN, "w", encoding="utf-8", newline="\n") as f:
            f.write(new)
        print(f"wrote {PLUGIN}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
