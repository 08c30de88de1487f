"""Macros: the send pane's own quick-send buttons (CuteCom's macros), each a name, an entry
of the send box (a WHEELTEC frame, whose BCC and tail are added as the box adds them; raw hex;
or text) and an optional repeat period.  A repeating macro is one more stream the window's
``Outgoing`` knows: Stop, Space and Esc end it as they end the box's "Send every".

Qt-free: the list's rules (unique names, renaming, moving, what a saved row may hold) live
here; the pane keeps the buttons and the timer.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from ..messages import QT_TRANSLATE_NOOP, Message
from ..protocol.compose import ComposeError, Composition, SendEntry, compose

MIN_PERIOD_MS = 10  # as the box's "Send every"
MAX_PERIOD_MS = 3_600_000
MAX_NAME = 40


class MacroError(ValueError):
    """One line in English; ``args[0]`` the translatable Message."""


def _error(template: str, **args: object) -> MacroError:
    return MacroError(Message("Macros", template, **args))


@dataclass(frozen=True)
class Macro:
    name: str
    entry: SendEntry
    period_ms: int = 0  # 0: sent once per click; else again every period_ms until stopped

    def __post_init__(self) -> None:
        name = self.name.strip()
        if not name:
            raise _error(QT_TRANSLATE_NOOP("Macros", "A macro needs a name."))
        if len(name) > MAX_NAME or any(not c.isprintable() for c in name):
            raise _error(QT_TRANSLATE_NOOP("Macros", "A macro's name is one line of at most "
                                                     "{n} characters."), n=MAX_NAME)
        object.__setattr__(self, "name", name)
        if self.period_ms and not MIN_PERIOD_MS <= self.period_ms <= MAX_PERIOD_MS:
            raise _error(QT_TRANSLATE_NOOP("Macros", "A macro repeats every {low} to {high} ms "
                                                     "(0: once)."),
                         low=MIN_PERIOD_MS, high=MAX_PERIOD_MS)

    @property
    def repeats(self) -> bool:
        return self.period_ms > 0

    def composition(self) -> Composition:
        """The bytes one press sends (a frame with its BCC); ComposeError if none."""
        comp = compose(self.entry)
        if comp.empty:
            raise ComposeError(Message("Macros", QT_TRANSLATE_NOOP("Macros", "nothing to send")))
        return comp

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, **self.entry.to_strings(), "period_ms": self.period_ms}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Macro:
        """The inverse of ``to_dict`` (a quick-send saved before macros had a period is a
        macro sent once); ValueError for anything else."""
        try:
            period = int(float(d.get("period_ms", 0) or 0))
        except (TypeError, ValueError, OverflowError):
            raise ValueError(f"not a macro period: {d.get('period_ms')!r}") from None
        return cls(str(d.get("name", "")), SendEntry.from_strings(d), period)


def load_macros(rows: Sequence[Mapping[str, Any]]) -> list[Macro]:
    """The rows that are macros whose entry still composes, the first of each name."""
    out: list[Macro] = []
    for row in rows:
        try:
            macro = Macro.from_dict(row)
            macro.composition()
        except (ValueError, ComposeError):
            continue
        if all(m.name != macro.name for m in out):
            out.append(macro)
    return out


def put(macros: Sequence[Macro], macro: Macro, replacing: str | None = None) -> list[Macro]:
    """``macros`` with ``macro`` in: in the place of ``replacing`` (an edit, a rename) or of
    one of its name, else at the end.  MacroError if its name is another macro's."""
    old = replacing if replacing is not None else macro.name
    if macro.name != old and any(m.name == macro.name for m in macros):
        raise _error(QT_TRANSLATE_NOOP("Macros", "A macro named '{name}' exists already."),
                     name=macro.name)
    out = list(macros)
    for i, m in enumerate(out):
        if m.name == old:
            out[i] = macro
            return out
    return out + [macro]


def renamed(macros: Sequence[Macro], old: str, new: str) -> list[Macro]:
    current = next((m for m in macros if m.name == old), None)
    if current is None:
        raise _error(QT_TRANSLATE_NOOP("Macros", "There is no macro named '{name}'."), name=old)
    return put(macros, replace(current, name=new), replacing=old)


def moved(macros: Sequence[Macro], name: str, step: int) -> list[Macro]:
    """``name`` moved ``step`` places (-1: to the left), kept within the list."""
    out = list(macros)
    i = next((k for k, m in enumerate(out) if m.name == name), None)
    if i is None:
        return out
    j = max(0, min(len(out) - 1, i + step))
    out.insert(j, out.pop(i))
    return out


def removed(macros: Sequence[Macro], name: str) -> list[Macro]:
    return [m for m in macros if m.name != name]


__all__ = ["MAX_PERIOD_MS", "MIN_PERIOD_MS", "Macro", "MacroError", "load_macros", "moved",
           "put", "removed", "renamed"]
