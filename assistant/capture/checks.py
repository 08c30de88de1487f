"""What a sane capture holds, field by field: the reader checks every header field and every
EVENT record it reads against these rules (type, range, size, depth), so that a damaged or
hostile file gives one line naming the bad field and its byte, never a traceback, and the
rest of the file still plays.

A wall-clock time is sane from 1970 to 2106 (pcap's unsigned 32-bit seconds end there; the
window's clock, ``time.localtime``, fails for negative times on Windows and for far ones
everywhere).  A monotonic time is a non-negative signed 64-bit count of nanoseconds.  JSON
(the header, an event) is refused before it is parsed when it nests deeper than
MAX_JSON_DEPTH (Python's parser recurses: 100 000 ``[`` end in RecursionError), and holds
no NaN or infinity (json.dumps would write them back out as invalid JSON).
"""
from __future__ import annotations

import json
import math
import re

WALL_MIN_S = 0.0
WALL_MAX_S = float(1 << 32)  # 2106-02-07
MONO_MAX_NS = (1 << 63) - 1
MAX_JSON_DEPTH = 16  # ours nest two levels ({"line": {...}})
MAX_HEADER_DEPTH = 64  # a header deeper than this is not read at all; a field, up to 16
MAX_EVENT_BYTES = 1 << 16  # an event is a small JSON object
MAX_GAP_S = 1e9


class Damage(ValueError):
    """One bad field: ``str()`` says what is wrong with it (no path, no offset); ``key`` is
    the field's name when there is one."""

    def __init__(self, text: str, key: str | None = None) -> None:
        super().__init__(text)
        self.key = key


# -- JSON --------------------------------------------------------------------------------------

_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.DOTALL)
_NOT_BRACKETS = bytes(b for b in range(256) if b not in b"[]{}")


def json_depth(data: bytes, limit: int = MAX_JSON_DEPTH) -> int:
    """How deep the arrays and objects of ``data`` nest (strings skipped), counted up to
    ``limit + 1`` at most: the check is as cheap for 100 000 ``[`` as for one."""
    depth = peak = 0
    for c in _STRING.sub(b"", data).translate(None, _NOT_BRACKETS):
        if c in (0x5B, 0x7B):
            depth += 1
            if depth > peak:
                peak = depth
                if peak > limit:
                    return peak
        else:
            depth -= 1
    return peak


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text} is too large a number")
    return value


def json_object(data: bytes, what: str = "it", *, constants: bool = False,
                depth: int = MAX_JSON_DEPTH) -> dict:
    """``data`` as a JSON object, or Damage saying why not (too deep, not JSON, a NaN or an
    infinity in it, a number too long, not an object).  ``constants``: NaN, Infinity and
    numbers too large for a float are read (as floats), for the caller to judge field by
    field."""
    if json_depth(data, depth) > depth:
        raise Damage(f"{what} nests deeper than {depth} levels")
    strict = {} if constants else {"parse_constant": _no_constant, "parse_float": _finite_float}
    try:
        value = json.loads(data, **strict)
    except RecursionError:  # pragma: no cover - the depth check comes first
        raise Damage(f"{what} nests too deep") from None
    except ValueError as e:  # UnicodeDecodeError, the int digit limit, NaN: all ValueError
        raise Damage(f"{what} is not valid JSON ({_short(str(e))})") from None
    if not isinstance(value, dict):
        raise Damage(f"{what} is not a JSON object")
    return value


# -- values -------------------------------------------------------------------------------------

def _short(text: str, limit: int = 60) -> str:
    return text if len(text) <= limit else text[:limit - 1] + "…"


def shown(value) -> str:
    """A field's value in a message: short, on one line."""
    try:
        text = json.dumps(value, ensure_ascii=True)
    except (TypeError, ValueError):
        text = repr(value)
    return _short(text)


def is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


def is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _scalar(value) -> bool:
    return value is None or isinstance(value, (str, bool)) or is_number(value)


# Each rule: (test, what a good value is, in words)
_STR = (lambda v: isinstance(v, str), "text")
_STR_OR_NONE = (lambda v: v is None or isinstance(v, str), "text or null")
_BOOL = (lambda v: isinstance(v, bool), "true or false")
_BOOL_OR_NONE = (lambda v: v is None or isinstance(v, bool), "true, false or null")
_POSITIVE_INT = (lambda v: is_int(v) and 0 < v < 1 << 32, "a whole number from 1")
_SECONDS = (lambda v: is_number(v) and 0 <= v <= MAX_GAP_S, "a number of seconds")
_SCALARS = (lambda v: v is None or (isinstance(v, dict) and len(v) <= 64 and all(
    isinstance(k, str) and _scalar(x) for k, x in v.items())), "an object of plain values")

EVENT_FIELDS = {
    "event": _STR, "reason": _STR, "text": _STR, "url": _STR, "settings": _STR,
    "line": _STR, "state": _STR, "failure": _STR, "device": _STR_OR_NONE,
    "on": _BOOL, "dtr": _BOOL_OR_NONE, "rts": _BOOL_OR_NONE, "baud": _POSITIVE_INT,
    "gap_s": _SECONDS,
}

HEADER_FIELDS = {
    "tool": _STR, "tool_version": _STR, "port": _STR, "device": _STR, "os": _STR,
    "wall_time_iso": _STR, "notes": _STR, "source": _STR, "header_error": _STR,
    "model": _STR_OR_NONE, "dtr": _BOOL_OR_NONE, "rts": _BOOL_OR_NONE,
    "usb": _SCALARS, "line": _SCALARS,
    "black_box_seconds": (lambda v: is_number(v) and v > 0, "a positive number of seconds"),
}


def _depth_of(value) -> int:
    if isinstance(value, dict):
        return 1 + max(map(_depth_of, value.values()), default=0)
    if isinstance(value, list):
        return 1 + max(map(_depth_of, value), default=0)
    return 0


def _finite_throughout(value) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(_finite_throughout(v) for v in value.values())
    if isinstance(value, list):
        return all(_finite_throughout(v) for v in value)
    return True


def event(data: bytes) -> dict:
    """An EVENT record's payload as its JSON object, every known field of the right type;
    Damage otherwise.  Unknown fields and event names pass (a newer 1.x writer's)."""
    if len(data) > MAX_EVENT_BYTES:
        raise Damage(f"its event is {len(data)} bytes, more than an event holds "
                     f"({MAX_EVENT_BYTES})")
    obj = json_object(data, "its event")
    if "event" not in obj:
        raise Damage("its event has no name (no \"event\" field)")
    for key, value in obj.items():
        rule = EVENT_FIELDS.get(key)
        if rule is not None and not rule[0](value):
            raise Damage(f"its event's {key} ({shown(value)}) is not {rule[1]}", key)
    return obj


def header_problems(header: dict) -> list[Damage]:
    """The header's fields that are not what the format says, each a Damage naming its key
    (the reader drops those, or puts a stand-in for the clock pair: see format.Capture; a
    clock pair that is missing gets the stand-in without a word, as before)."""
    found = []
    for key, value in header.items():  # what a newer 1.x writer added: finite, shallow
        if key in HEADER_FIELDS or key in ("wall_time", "mono_ns"):
            continue
        if _depth_of(value) > MAX_JSON_DEPTH:
            found.append(Damage(f"its {key} nests deeper than {MAX_JSON_DEPTH} levels", key))
        elif not _finite_throughout(value):
            found.append(Damage(f"its {key} ({shown(value)}) holds a number that is not "
                                f"finite", key))
    for key, rule in HEADER_FIELDS.items():
        if key in header and not rule[0](header[key]):
            found.append(Damage(f"its {key} ({shown(header[key])}) is not {rule[1]}", key))
    line = header.get("line")
    if isinstance(line, dict) and "baud" in line and not _POSITIVE_INT[0](line["baud"]):
        found.append(Damage(f"its line's baud ({shown(line['baud'])}) is not a baud rate",
                            "line"))
    wall = header.get("wall_time")
    if "wall_time" in header and not (is_number(wall) and WALL_MIN_S <= wall < WALL_MAX_S):
        found.append(Damage(f"its wall_time ({shown(wall)}) is not a time from 1970 to 2106",
                            "wall_time"))
    mono = header.get("mono_ns")
    if "mono_ns" in header and not (is_int(mono) and 0 <= mono <= MONO_MAX_NS):
        found.append(Damage(f"its mono_ns ({shown(mono)}) is not a count of nanoseconds "
                            f"from 0 to 2^63", "mono_ns"))
    return found
