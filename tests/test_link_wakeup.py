"""What keeps a command on time: the loop's next wait ends at the command's tick whatever the
read before it cost, and a link running beside a busy thread can take the interpreter back
soon enough to write its frame (bench/link.py measures the figures; these check the behaviour)."""
from __future__ import annotations

import sys
import types

import pytest
from peers import LinkRunner, Recorder
from wire import command, uplink

from assistant.link import LineSettings, Link, LinkListener, LinkState
from assistant.traffic import Received
from assistant.link import core


class FakeClock:
    def __init__(self) -> None:
        self.now = 100.0

    def monotonic(self) -> float:
        return self.now

    def time(self) -> float:
        return 1.7e9 + self.now


class OnePort:
    """A port with one uplink frame waiting; records what is written."""
    timeout = 0

    def __init__(self) -> None:
        self.waiting = uplink(vx=100)
        self.written = bytearray()

    @property
    def in_waiting(self) -> int:
        return len(self.waiting)

    def read(self, size: int) -> bytes:
        data, self.waiting = self.waiting[:size], self.waiting[size:]
        return data

    def write(self, data: bytes) -> int:
        self.written += data
        return len(data)


def test_the_wait_for_the_next_command_ends_at_its_tick_however_long_the_read_took(monkeypatch):
    clock = FakeClock()
    monkeypatch.setattr(core, "time", types.SimpleNamespace(monotonic=clock.monotonic,
                                                            time=clock.time))

    class SlowTaker(LinkListener):
        def on_traffic(self, item) -> None:
            if isinstance(item, Received):
                clock.now += 0.03  # the read took 30 ms to parse and hand over

    port = OnePort()
    link = Link(LineSettings("loop://"), SlowTaker(), command_rate=20)
    link._port = port
    waits: list[float] = []
    link._wakeup = types.SimpleNamespace(clear=lambda: None, set=lambda: None,
                                         wait=waits.append)
    link.set_command(vx=0.1)
    link._serve_once(None)
    assert bytes(port.written) == command(vx=100)  # the new command went out at once
    # The next frame is due 50 ms after the first; 30 of them went on the read, so the loop
    # waits 20 ms, not 50 (which would put the frame 30 ms late).
    assert waits == [pytest.approx(0.02)]


def test_a_running_link_keeps_the_switch_interval_short_and_puts_it_back_after():
    before = sys.getswitchinterval()
    assert before > core.SWITCH_INTERVAL_S  # Python's default, 5 ms
    first, second = Recorder(), Recorder()
    with LinkRunner(Link(LineSettings("loop://"), first)):
        first.wait_state(LinkState.OPEN)
        assert sys.getswitchinterval() <= core.SWITCH_INTERVAL_S
        with LinkRunner(Link(LineSettings("loop://"), second)):
            second.wait_state(LinkState.OPEN)
        # one link still runs: the interval stays short until the last one ends
        assert sys.getswitchinterval() <= core.SWITCH_INTERVAL_S
    assert sys.getswitchinterval() == before


def test_a_due_frame_goes_out_before_the_reads_waiting_for_their_hand_over_are_parsed(
        monkeypatch):
    # A port read as its bytes arrive keeps its reads until the hand-over; a write handed
    # them over first (they are shown before it), so the parse and the listener were in the
    # frame's latency: every fifth frame of a 100 Hz stream beside a 20 Hz chassis.
    clock = FakeClock()
    monkeypatch.setattr(core, "time", types.SimpleNamespace(monotonic=clock.monotonic,
                                                            time=clock.time))

    class SlowTaker(Recorder):
        def on_traffic(self, item) -> None:
            if isinstance(item, Received):
                clock.now += 0.03  # the parse and hand-over took 30 ms
            super().on_traffic(item)

    class StampedPort(OnePort):
        def __init__(self) -> None:
            super().__init__()
            self.writes: list[tuple[float, bytes]] = []

        def write(self, data: bytes) -> int:
            self.writes.append((clock.now, bytes(data)))
            return super().write(data)

    rec = SlowTaker()
    port = StampedPort()
    link = Link(LineSettings("loop://"), rec, command_rate=100)
    link._keep_read(uplink(vx=7), clock.now - 0.004)  # read 4 ms ago, not handed over yet
    link.set_command(vx=0.1)
    link._do_writes(port)
    assert port.writes == [(100.0, command(vx=100))]  # on time, not 30 ms late
    # the read is still told before the write
    kinds = [type(item).__name__ for item in rec.traffic]
    assert kinds == ["Received", "Sent"]
    assert rec.traffic[0].arrivals[-1][1] == pytest.approx(99.996)


def test_a_streamed_command_is_encoded_once_not_at_every_tick(monkeypatch):
    encoded = []
    real = core.Command.frame

    def counting(self):
        encoded.append(self)
        return real(self)

    monkeypatch.setattr(core.Command, "frame", counting)
    port = OnePort()
    link = Link(LineSettings("loop://"), Recorder(), command_rate=100)
    link.set_command(vx=0.1)  # (validated here: once)
    encoded.clear()
    for _ in range(5):
        link._next_command = 0.0  # due
        link._do_writes(port)
    assert bytes(port.written) == command(vx=100) * 5
    assert len(encoded) == 1


def test_a_woken_link_writes_the_new_command_before_it_empties_its_wake_pipe(peer, monkeypatch):
    # Each system call hands the interpreter back and takes it again; beside a busy thread
    # taking it again waits a switch interval.  The wake pipe was read as soon as the wait
    # ended, before the write: one more of those waits in every command's latency.
    import os
    calls: list[tuple[str, int]] = []
    real_read, real_write = os.read, os.write

    def logged_read(fd, n):
        calls.append(("read", fd))
        return real_read(fd, n)

    def logged_write(fd, data):
        calls.append(("write", fd))
        return real_write(fd, data)

    rec = Recorder()
    link = Link(LineSettings(peer.path), rec, command_rate=20)
    monkeypatch.setattr(os, "read", logged_read)
    monkeypatch.setattr(os, "write", logged_write)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        assert link._wait_mode == "select"
        peer.write(uplink(vx=1))  # the loop is in its wait, reading as bytes come
        rec.wait(lambda r: len(r.frames()) == 1)
        pipe, port = link._wake_pipe[0], link._port.fd
        del calls[:]
        link.set_command(vx=0.1)
        peer.read_until(lambda b: command(vx=100) in b)
        import select
        import time
        end = time.monotonic() + 5
        while select.select([pipe], [], [], 0)[0] and time.monotonic() < end:
            time.sleep(0.005)  # until the loop has emptied its pipe
        monkeypatch.undo()
        link.set_command()
    wrote = calls.index(("write", port))
    assert ("read", pipe) in calls
    assert wrote < calls.index(("read", pipe))
