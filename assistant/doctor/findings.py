"""What the port doctor found: findings in both languages, each with the one command or click
that fixes it, and the report they make up.  Like the field tables, every finding carries its
English and its Chinese, so the command line, ``--json`` and the window all render the same
words without Qt.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..protocol.fields import Text

OK, NOTE, PROBLEM = "ok", "note", "problem"
LEVELS = (OK, NOTE, PROBLEM)


@dataclass(frozen=True)
class Finding:
    """One thing the doctor saw.  ``problem``: it keeps the port from working; ``note``: worth
    knowing or doing, the port works without it; ``ok``: what is fine (a person reading the
    report needs to see what was checked, not only what failed)."""
    cause: str  # the check that found it: usb, driver, brltty, permission, holder, udev, ...
    level: str
    said: Text
    fix: Text | None = None
    port: str | None = None  # the device the finding is about
    facts: dict = field(default_factory=dict)  # for --json: what the words were made from

    def __post_init__(self) -> None:
        if self.level not in LEVELS:
            raise ValueError(f"level must be one of {LEVELS}, got {self.level!r}")

    def to_json(self) -> dict:
        return {"cause": self.cause, "level": self.level, "port": self.port,
                "said": {"en": self.said.en, "zh": self.said.zh},
                "fix": {"en": self.fix.en, "zh": self.fix.zh} if self.fix else None,
                "facts": self.facts}


@dataclass(frozen=True)
class Report:
    """The findings of one run, and the chassis ports that can be opened now."""
    platform: str  # linux, win32, ...
    findings: tuple[Finding, ...]
    usable: tuple[str, ...]  # chassis ports (or the port asked about) that look openable
    port: str | None = None  # the port asked about, if any

    @property
    def problems(self) -> tuple[Finding, ...]:
        return tuple(f for f in self.findings if f.level == PROBLEM)

    @property
    def exit_status(self) -> int:
        """0 when a chassis port (the one asked about) is usable, 1 otherwise."""
        from ..exit_status import CHECK_FAILED, OK
        return OK if self.usable else CHECK_FAILED

    def to_json(self) -> dict:
        return {"platform": self.platform, "port": self.port, "usable": list(self.usable),
                "exit_status": self.exit_status,
                "findings": [f.to_json() for f in self.findings]}
