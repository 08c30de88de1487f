"""The encodings of standard output and error, set once when the command starts.

Redirected output (a file, a pipe) is always UTF-8, whatever the platform: Windows would
otherwise write it in the ANSI code page (cp1252, cp936), which has no ``≈`` for the decoded
fields and, in cp1252, no Chinese at all, so ``decode > x`` failed half-way.  A console keeps
its own encoding (Windows' console takes any text since Python 3.6; a Linux terminal is in the
locale's), but a character it cannot show becomes ``?`` instead of ending the command.
"""
from __future__ import annotations

import sys
from typing import TextIO


def utf8_when_redirected() -> None:
    """Set up ``sys.stdout`` and ``sys.stderr`` as the module says."""
    # stderr's own default is backslashreplace: an error message is never lost to a character.
    _set_up(sys.stdout, console_errors="replace")
    _set_up(sys.stderr, console_errors="backslashreplace")


def _set_up(stream: TextIO | None, console_errors: str) -> None:
    reconfigure = getattr(stream, "reconfigure", None)  # None: no console (pythonw, a log stand-in)
    if reconfigure is None:
        return
    try:
        console = stream.isatty()
    except (OSError, ValueError):  # a closed stream: nothing will be written to it
        return
    errors = stream.errors or "strict"
    try:
        if console:
            if errors == "strict":
                reconfigure(errors=console_errors)
        else:
            # UTF-8 encodes every character; only a lone surrogate can fail, and the stream's
            # own errors handler (surrogateescape in a C locale) still decides about that one.
            reconfigure(encoding="utf-8", errors=errors)
    except (OSError, ValueError):
        pass  # a stream that cannot be changed any more keeps what it had
