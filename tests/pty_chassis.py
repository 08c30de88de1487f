"""The simulated chassis served on a pty in a thread, for tests that need a real port to
lose: ``unplug()`` closes the pty's master, which is what a pulled USB cable looks like to
the program holding the other end."""
from __future__ import annotations

import threading

from assistant.sim import SimConfig
from assistant.sim.serve import serve_pty


class Chassis:
    """The simulated chassis on a pty (on a stand), in a thread; ``sent`` is every byte the
    program under test wrote to it, ``unplug()`` closes the pty as a pulled cable does."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.sent = bytearray()
        self.changed = threading.Condition()
        self._ready: list[str] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=serve_pty, args=(config or SimConfig(stand=True),),
                                        kwargs={"on_ready": self._on_ready, "stop": self._stop,
                                                "tap": self._tap}, daemon=True)

    def _on_ready(self, path: str) -> None:
        with self.changed:
            self._ready.append(path)
            self.changed.notify_all()

    def _tap(self, direction: str, data: bytes) -> None:
        if direction == "tx":  # what the chassis received
            with self.changed:
                self.sent.extend(data)
                self.changed.notify_all()

    def __enter__(self) -> "Chassis":
        self._thread.start()
        with self.changed:
            assert self.changed.wait_for(lambda: self._ready, 5)
        self.path = self._ready[0]
        return self

    def wait_sent(self, predicate, timeout: float = 20.0) -> None:
        with self.changed:
            assert self.changed.wait_for(lambda: predicate(bytes(self.sent)), timeout), \
                bytes(self.sent).hex(" ")

    def unplug(self) -> None:
        self._stop.set()
        self._thread.join(5)

    def __exit__(self, *exc) -> None:
        self.unplug()
