"""The boundary of a Qt virtual override (``paintEvent``, ``event``, ``eventFilter``, a model's
``data``...): Qt calls it from C++, and an exception escaping it kills PySide6 outright — a
segmentation fault with no zero frame on the wire.  Every override in ``ui/`` goes through
``qt_override``: it catches the exception there, writes it with its traceback to the window's
log, lets the widget degrade (draw the line as unreadable, let the event take its default
path, stop driving) and keeps the window running.

Which thread: the GUI thread, where Qt calls every override.
"""
from __future__ import annotations

import functools
import logging
import traceback
from collections import Counter
from typing import Any, Callable

log = logging.getLogger("wheeltec.ui")

# A paint that fails fails again at every frame of the view; the log gets the traceback the
# first few times a place fails the same way, then a count now and then, not a flood.
TRACEBACKS_PER_SITE = 3
COUNT_EVERY = 1000

failures: Counter[str] = Counter()  # per override, how many exceptions were caught


def report_failure(site: str, error: BaseException) -> None:
    """Log an exception caught at a boundary (the traceback the first times, then a count).
    Never raises: it runs inside the failure of something else."""
    try:
        failures[site] += 1
        n = failures[site]
        if n <= TRACEBACKS_PER_SITE:
            text = "".join(traceback.format_exception(type(error), error, error.__traceback__))
            log.error("an exception in %s was caught so the window keeps running "
                      "(%d so far):\n%s", site, n, text.rstrip())
        elif n % COUNT_EVERY == 0:
            log.error("%s has failed %d times (%s: %s)", site, n, type(error).__name__, error)
    except Exception:  # logging itself failed (a full disk): the window must still go on
        pass


def qt_override(fallback: Any = None, *,
                degrade: Callable[..., Any] | None = None) -> Callable[[Callable], Callable]:
    """Decorate a Qt virtual override.  On an exception: ``degrade(self, *args)`` runs (to put
    the widget in a safe state), and the override returns ``fallback(self, *args)`` when it is
    callable (e.g. the base class's handler), else ``fallback`` itself."""

    def wrap(method: Callable) -> Callable:
        site = method.__qualname__

        @functools.wraps(method)
        def guarded(self, *args):
            try:
                return method(self, *args)
            except Exception as error:
                report_failure(site, error)
                if degrade is not None:
                    try:
                        degrade(self, *args)
                    except Exception as inner:
                        report_failure(f"{site} (degrading)", inner)
                if callable(fallback):
                    try:
                        return fallback(self, *args)
                    except Exception as inner:
                        report_failure(f"{site} (fallback)", inner)
                        return None
                return fallback

        return guarded

    return wrap
