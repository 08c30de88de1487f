"""Sessions (CuteCom's word; profiles here, since ``session/`` is the traffic a window keeps):
a named set of what a person sets up for one robot — port, baud rate, line settings, chassis
model, limits, command rate, preamble, send history and macros — saved, loaded, renamed and
deleted, the last one used restored at start.  Qt-free and JSON-serialisable.

The book lives in one settings value (``sessions/book``, a JSON text) of any store with
QSettings' ``value``/``setValue`` (QSettings itself in the window and on the command line,
a dict in tests): one value, so a name may hold any character and a half-written book
cannot be read back.
"""
from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from typing import Any, Protocol

from ..messages import QT_TRANSLATE_NOOP, Message

BOOK_KEY = "sessions/book"
BOOK_VERSION = 1
MAX_NAME = 64
# the line settings a profile keeps, as the port bar saves them (its keys under port/)
PORT_KEYS = ("url", "baud", "data_bits", "parity", "stop_bits", "flow", "dtr", "rts",
             "auto_reconnect")


class Store(Protocol):
    def value(self, key: str, default: Any = None) -> Any: ...

    def setValue(self, key: str, value: Any) -> None: ...  # noqa: N802 - QSettings' name


class MemoryStore(dict):
    """A dict with QSettings' two methods (tests, and the command line without Qt)."""

    def value(self, key: str, default: Any = None) -> Any:
        return self.get(key, default)

    def setValue(self, key: str, value: Any) -> None:  # noqa: N802
        self[key] = value


class ProfileError(ValueError):
    """A name that cannot be used, or a session that is not there: ``str()`` is one line in
    English, the Message it is (``args[0]``) translatable."""


def _error(template: str, **args: object) -> ProfileError:
    return ProfileError(Message("Profiles", template, **args))


@dataclass
class Profile:
    """What one session sets up.  Every field has a default, so a session saved by an older
    version loads with what it lacks as it was."""
    port: dict[str, Any] = field(default_factory=dict)  # PORT_KEYS -> value
    model: str = ""  # the drive panel's chassis ('' keeps the window's)
    max_linear: float | None = None  # m/s
    max_angular: float | None = None  # rad/s
    key_speed: int | None = None  # percent of the limits a held key drives at
    command_rate_hz: int | None = None
    preamble: bool | None = None
    history: list[dict[str, str]] = field(default_factory=list)  # SendEntry.to_strings()
    macros: list[dict[str, Any]] = field(default_factory=list)  # session/macros.Macro.to_dict()

    @property
    def url(self) -> str:
        return str(self.port.get("url", "") or "")

    @property
    def baud(self) -> int | None:
        try:
            return int(self.port["baud"])
        except (KeyError, TypeError, ValueError):
            return None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Profile:
        """The inverse of ``to_dict``; ValueError for anything that is not one.  Unknown keys
        (a newer version's) are ignored."""
        if not isinstance(d, Mapping):
            raise ValueError(f"not a session: {d!r}")
        known = {f.name for f in fields(cls)}
        p = cls(**{k: v for k, v in d.items() if k in known})
        if not isinstance(p.port, dict) or not all(isinstance(k, str) for k in p.port):
            raise ValueError("a session's port must be an object")
        p.port = {k: v for k, v in p.port.items() if k in PORT_KEYS}
        p.model = str(p.model or "")
        for name in ("max_linear", "max_angular"):
            v = getattr(p, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"a session's {name} must be a number, got {v!r}")
        for name in ("key_speed", "command_rate_hz"):
            v = getattr(p, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))
                                  or not math.isfinite(v)):
                raise ValueError(f"a session's {name} must be a number, got {v!r}")
            if v is not None:
                setattr(p, name, int(v))
        if p.preamble is not None:
            p.preamble = bool(p.preamble)
        for name in ("history", "macros"):
            rows = getattr(p, name)
            if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
                raise ValueError(f"a session's {name} must be a list of objects")
        return p


def check_name(name: str) -> str:
    """The name as kept (blanks at the ends cut); ProfileError when it cannot be one."""
    name = str(name).strip()
    if not name:
        raise _error(QT_TRANSLATE_NOOP("Profiles", "A session needs a name."))
    if len(name) > MAX_NAME:
        raise _error(QT_TRANSLATE_NOOP("Profiles", "A session's name is at most {n} characters."),
                     n=MAX_NAME)
    if any(not c.isprintable() for c in name):
        raise _error(QT_TRANSLATE_NOOP("Profiles", "A session's name cannot hold control "
                                                   "characters."))
    return name


class ProfileBook:
    """The saved sessions of one settings store, in the order they were first saved."""

    def __init__(self, store: Store) -> None:
        self.store = store
        self._profiles: dict[str, dict[str, Any]] = {}
        self._last: str | None = None
        self.problem = ""  # a book that could not be read: why (it is then started afresh)
        self._read()

    def _read(self) -> None:
        text = self.store.value(BOOK_KEY)
        if not text:
            return
        try:
            book = json.loads(str(text))
            sessions = book["sessions"]
            if not isinstance(sessions, dict):
                raise ValueError("its sessions are not an object")
            for d in sessions.values():
                Profile.from_dict(d)  # each one readable, or the book is not
            self._profiles = dict(sessions)
            last = book.get("last")
            self._last = last if last in self._profiles else None
        except (ValueError, KeyError, TypeError) as e:
            self.problem = f"the saved sessions could not be read ({e}); they were set aside"
            self.store.setValue(BOOK_KEY + ".unreadable", str(text))

    def _write(self) -> None:
        self.store.setValue(BOOK_KEY, json.dumps(
            {"version": BOOK_VERSION, "last": self._last, "sessions": self._profiles},
            ensure_ascii=False))
        sync = getattr(self.store, "sync", None)
        if sync is not None:
            sync()  # a crash later must not lose what was saved

    def names(self) -> list[str]:
        return list(self._profiles)

    def __contains__(self, name: str) -> bool:
        return name in self._profiles

    @property
    def last_used(self) -> str | None:
        return self._last

    def get(self, name: str) -> Profile:
        """The session called ``name``; ProfileError (naming those there are) if none is."""
        if name not in self._profiles:
            raise self.unknown(name)
        return Profile.from_dict(self._profiles[name])

    def unknown(self, name: str) -> ProfileError:
        saved = ", ".join(self._profiles) or "none"
        return _error(QT_TRANSLATE_NOOP("Profiles", "no session named '{name}' (saved: {saved})"),
                      name=name, saved=saved)

    def save(self, name: str, profile: Profile) -> str:
        """Keep ``profile`` as ``name`` (replacing one of that name); it is the last used."""
        name = check_name(name)
        self._profiles[name] = profile.to_dict()
        self._last = name
        self._write()
        return name

    def use(self, name: str) -> Profile:
        """Load ``name`` and remember it as the last used."""
        profile = self.get(name)
        self._last = name
        self._write()
        return profile

    def rename(self, old: str, new: str) -> str:
        new = check_name(new)
        if old not in self._profiles:
            raise self.unknown(old)
        if new != old and new in self._profiles:
            raise _error(QT_TRANSLATE_NOOP("Profiles", "A session named '{name}' exists already."),
                         name=new)
        # the same place in the order, under its new name
        self._profiles = {(new if k == old else k): v for k, v in self._profiles.items()}
        if self._last == old:
            self._last = new
        self._write()
        return new

    def delete(self, name: str) -> None:
        if name not in self._profiles:
            raise self.unknown(name)
        del self._profiles[name]
        if self._last == name:
            self._last = None
        self._write()


__all__ = ["BOOK_KEY", "MemoryStore", "PORT_KEYS", "Profile", "ProfileBook", "ProfileError",
           "Store", "check_name"]
