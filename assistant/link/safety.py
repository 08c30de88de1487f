"""Exit guards: however the program ends — normal exit, Ctrl-C, SIGTERM, an unhandled
exception in any thread — every open link sends zero velocity first.  Most WHEELTEC firmware
keeps executing the last command for ever, so this is the last line of defence.
"""
from __future__ import annotations

import atexit
import signal
import sys
import threading
from typing import Callable

from .core import live_links, stop_all_links

_installed = False
STOP_WAIT_S = 1.5  # how long SIGTERM waits for the links to stop before the program goes on


def _stop_everything_moving() -> None:
    for link in live_links():
        try:
            link.stop_motion()
        except Exception:  # a guard must never raise from inside another failure
            pass


def install_exit_guards(on_terminate: Callable[[int], None] | None = None) -> None:
    """Install once per process.  ``on_terminate(signum)`` replaces the default reaction to
    SIGTERM (raising SystemExit in the main thread), e.g. to quit a Qt event loop; either way
    the links have been told to stop and close first."""
    global _installed
    if _installed:
        return
    _installed = True
    atexit.register(stop_all_links)

    previous_hook = sys.excepthook

    def excepthook(kind, value, tb):
        # An unhandled exception in the window does not end a Qt program: stop the robot and
        # let the user decide; a command line program ends and its link closes with zero.
        _stop_everything_moving()
        previous_hook(kind, value, tb)

    sys.excepthook = excepthook

    previous_thread_hook = threading.excepthook

    def thread_excepthook(args):
        _stop_everything_moving()
        previous_thread_hook(args)

    threading.excepthook = thread_excepthook

    if threading.current_thread() is threading.main_thread() and hasattr(signal, "SIGTERM"):
        def on_sigterm(signum, frame):
            # The handler runs in the main thread between two bytecodes, possibly inside a
            # lock that stopping a link takes (its command lock, an Event's): taken here, that
            # hung the program with the robot still driving.  Another thread stops the links;
            # if it waits on the main thread, the exit below lets it go (and a link whose loop
            # runs in the main thread sends its zero on the way out).
            helper = threading.Thread(target=stop_all_links, name="exit guard", daemon=True)
            helper.start()
            helper.join(STOP_WAIT_S)
            if on_terminate is not None:
                on_terminate(signum)
            else:
                raise SystemExit(128 + signum)

        signal.signal(signal.SIGTERM, on_sigterm)
