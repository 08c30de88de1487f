"""Running a command's workers (a thread per port) while the main thread stays reachable.

The command lines run a thread per port and wait in the main thread, because that is the thread
Python delivers Ctrl-C (KeyboardInterrupt) and the exit guards' Terminated to.  The wait is a
loop of short waits, and what interrupts it is the caller's to act on (cancel the workers,
close the links) before it waits for them to end.

The waits are on an Event each worker sets as it ends, never ``Thread.join``: in CPython 3.11
(bpo-45274's handling in ``Thread._wait_for_tstate_lock``) a KeyboardInterrupt that lands
inside ``join(timeout)`` of a thread still running releases that thread's state lock and marks
it stopped, so every later ``join`` and ``is_alive`` says it has ended while it runs on.
``verify PORT PORT`` then summed up a port as "NO REPORT" while its run was still writing
its report, and ``monitor`` could have ended the process before a link had closed its port.
"""
from __future__ import annotations

import threading
from collections.abc import Callable

POLL_S = 0.2  # the longest a Ctrl-C waits to be taken


class Workers:
    """Threads (daemons: a worker that hangs never holds the process) that the main thread
    starts and waits for."""

    def __init__(self) -> None:
        self._threads: list[threading.Thread] = []
        self._ended: list[threading.Event] = []

    def add(self, target: Callable[..., object], *args, name: str) -> None:
        ended = threading.Event()

        def run() -> None:
            try:
                target(*args)
            finally:
                ended.set()

        self._threads.append(threading.Thread(target=run, name=name, daemon=True))
        self._ended.append(ended)

    def start_and_wait(self, poll_s: float = POLL_S) -> None:
        """Start every worker, then return once all have ended.  KeyboardInterrupt (or any
        exception raised in this thread while it waits) comes out of here with the workers
        still running; ``wait`` waits for them after it."""
        for t in self._threads:
            t.start()
        while not all(e.is_set() for e in self._ended):
            for e in self._ended:
                e.wait(poll_s)

    def wait(self, timeout_s: float) -> list[str]:
        """Wait at most ``timeout_s`` for each worker started to end; the names of those
        still running after it."""
        started = [(t, e) for t, e in zip(self._threads, self._ended) if t.ident is not None]
        for _, ended in started:
            ended.wait(timeout_s)
        return [t.name for t, ended in started if not ended.is_set()]
