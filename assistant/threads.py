"""Running a command's workers (one per port) from the main thread while it stays reachable.

The command lines run a thread per port and wait in the main thread, because that is the thread
Python delivers Ctrl-C (KeyboardInterrupt) and the exit guards' Terminated to.  A plain
``join()`` with no timeout would hold those off until every worker had ended: the wait is a
loop of short joins instead, and what it raises is the caller's to act on (cancel the workers,
close the links) before it joins them for good.
"""
from __future__ import annotations

import threading
from collections.abc import Sequence

POLL_S = 0.2  # the longest a Ctrl-C waits to be taken


def start_and_wait(threads: Sequence[threading.Thread], poll_s: float = POLL_S) -> None:
    """Start every thread, then return once all have ended.  KeyboardInterrupt and any other
    exception raised in this thread while it waits come out of here with the threads still
    running: see ``join_all`` for the wait after it."""
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        for t in threads:
            t.join(poll_s)


def join_all(threads: Sequence[threading.Thread], timeout_s: float) -> list[threading.Thread]:
    """Join each thread that was started, waiting at most ``timeout_s`` for each; the threads
    still alive after it (daemons left to the interpreter's exit)."""
    for t in threads:
        if t.ident is not None:  # a thread never started (an interrupt while starting them)
            t.join(timeout_s)
    return [t for t in threads if t.is_alive()]
