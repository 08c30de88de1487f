"""How often a port read as its bytes arrive hands its reads over (a parse, the capture tap,
the window's ingest): at the pace the window asked for, whatever the line's rate, and a flood
at once.  A fake port and a fake clock: no timing in the test."""
from __future__ import annotations

import types

from peers import Recorder
from wire import uplink

from assistant.link import LineSettings, Link
from assistant.link import core
from assistant.traffic import Received


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def monotonic(self) -> float:
        return self.now

    def time(self) -> float:
        return 1.7e9 + self.now


class ArrivingPort:
    """A port read as its bytes arrive (as the simulator's: a blocking read that the next
    chunk ends), each chunk ``apart`` seconds after the one before it on the fake clock."""
    prompt_read = True

    def __init__(self, clock: FakeClock, chunks: list[bytes], apart: float) -> None:
        self.clock, self.chunks, self.apart = clock, list(chunks), apart
        self.timeout = 0
        self.rest = b""

    @property
    def in_waiting(self) -> int:
        return len(self.rest)

    def read(self, size: int) -> bytes:
        if not self.rest:
            if not self.chunks:
                self.clock.now += self.timeout or 0  # nothing comes: the wait runs out
                return b""
            self.clock.now += self.apart
            self.rest = self.chunks.pop(0)
        data, self.rest = self.rest[:size], self.rest[size:]
        return data

    def write(self, data: bytes) -> int:
        return len(data)


def serve(monkeypatch, chunks: list[bytes], apart: float, poll: float):
    clock = FakeClock()
    monkeypatch.setattr(core, "time", types.SimpleNamespace(monotonic=clock.monotonic,
                                                            time=clock.time))
    rec = Recorder()
    link = Link(LineSettings("loop://"), rec)
    port = ArrivingPort(clock, chunks, apart)
    link._port = port
    link._wait_mode = link._choose_wait(port)
    assert link._wait_mode == "read"

    def rest(seconds: float) -> bool:  # the loop's rest between reads of a busy line
        clock.now += max(0.0, seconds)
        return False

    link._wakeup = types.SimpleNamespace(clear=lambda: None, set=lambda: None, wait=rest)
    link.set_poll_interval(poll)
    hand_overs = []
    while port.chunks or port.rest or link._pending:
        before = len(rec.traffic)
        link._serve_prompt(port, None)
        for item in rec.traffic[before:]:
            if isinstance(item, Received) and item.data:
                hand_overs.append((clock.now, item))
    return hand_overs


def test_a_fast_line_read_as_it_arrives_is_handed_over_at_the_asked_pace(monkeypatch):
    # 480 frames/s as a USB bridge delivers them, 2-3 frames every 5 ms, for 1.8 s;
    # the window asks for 0.6 s (a stream too fast to read).  Handed over at 0.1 s (the
    # polled port's limit, for the kernel's buffer) and at every 2 KB, it was 18 hand-overs;
    # each costs about the same whatever its size.
    stream = b"".join(uplink(vx=i) for i in range(864))
    chunks = [stream[i:i + 57] for i in range(0, len(stream), 57)]  # 364 reads, 5 ms apart
    hand_overs = serve(monkeypatch, chunks, 0.005, 0.6)
    assert len(hand_overs) == 3  # at 0.6, 1.2 and after the last read
    # every read is still stamped when it came: the arrivals of each hand-over are its reads
    got = b"".join(item.data for _, item in hand_overs)
    assert got == b"".join(chunks)
    assert sum(len(item.arrivals) for _, item in hand_overs) == len(chunks)
    assert len(set(mono for _, item in hand_overs for _, mono in item.arrivals)) == len(chunks)


def test_a_flood_read_is_handed_over_at_once_whatever_the_pace(monkeypatch):
    flood = b"".join(uplink(vx=i) for i in range(200))  # 4800 bytes in one read
    hand_overs = serve(monkeypatch, [flood, flood], 0.005, 0.6)
    assert [len(item.data) for _, item in hand_overs] == [len(flood), len(flood)]
