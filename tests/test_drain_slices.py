"""The window takes a flood in slices bounded by time: a slice stops taking reads once its
budget is spent, the rest follows in later slices, and nothing is lost.  The clock the window
reads is a fake one that the session's work advances, so these check the behaviour, not this
machine's speed."""
from __future__ import annotations

import time
from types import SimpleNamespace

from wire import uplink

from assistant.traffic import Received
from assistant.ui.link_worker import _Inbox
from assistant.protocol import UPLINK_SPECS
from assistant.protocol.parser import StreamParser
from assistant.session.pacing import DRAIN_SLICE, SLICE_BUDGET_S, SLICE_STEP

FRAMES_PER_READ = 10


def flood(window, reads: int, cost_per_read: float, monkeypatch) -> list[float]:
    """Put ``reads`` reads in the link's inbox, as a flood leaves them, and make the window's
    clock advance ``cost_per_read`` for every read the session takes.  Returns the list the
    time each drain spent is appended to."""
    clock = [1000.0]

    def monotonic() -> float:
        clock[0] += 1e-6
        return clock[0]

    connection = window.connection
    monkeypatch.setattr(connection.core, "clock", monotonic)
    session = window.session
    real_ingest = session.ingest

    def ingest(items):
        items = list(items)
        clock[0] += cost_per_read * len(items)
        return real_ingest(items)

    monkeypatch.setattr(session, "ingest", ingest)
    spent: list[float] = []
    real_drain = connection.drain

    def drain():
        t0 = clock[0]
        real_drain()
        spent.append(clock[0] - t0)

    monkeypatch.setattr(connection, "drain", drain)
    connection._slice.timeout.disconnect()
    connection._slice.timeout.connect(connection.drain)

    parser = StreamParser(UPLINK_SPECS)
    inbox = _Inbox(SimpleNamespace(traffic=SimpleNamespace(emit=lambda: None)))
    for i in range(reads):
        data = b"".join(uplink(vx=(i * FRAMES_PER_READ + k) % 1000)
                        for k in range(FRAMES_PER_READ))
        offset = parser.offset
        inbox.items.append(Received(time.time(), time.monotonic(), offset, data,
                                    parser.feed(data)))
    window.controller._inbox = inbox
    return spent


def test_a_slice_of_costly_reads_stops_once_its_time_is_spent_and_the_rest_follows(
        qtbot, window, monkeypatch):
    reads, cost = 100, 0.003  # 4 reads are already 12 ms
    spent = flood(window, reads, cost, monkeypatch)
    telemetry_calls: list[int] = []
    real = window.session._telemetry.ingest
    monkeypatch.setattr(window.session._telemetry, "ingest",
                        lambda items: (telemetry_calls.append(len(items)), real(items))[1])
    window.drain()
    # one read (what reads cost is not known yet), then the 2-3 that still fit the budget
    assert reads - 4 <= window.controller.backlog <= reads - 3
    assert window.connection._slice.isActive()  # the rest follows after a pause
    qtbot.waitUntil(lambda: window.controller.backlog == 0, timeout=10000)
    assert window.session.stats.frames == reads * FRAMES_PER_READ  # nothing lost
    assert max(spent) <= SLICE_BUDGET_S + 1e-3  # no slice ran on past its budget
    # the series took each step's share as it came, never the session's 32 reads at once
    assert max(telemetry_calls) <= SLICE_STEP


def test_cheap_reads_are_taken_a_whole_slice_at_a_time(qtbot, window, monkeypatch):
    reads, cost = 60, 0.0001
    flood(window, reads, cost, monkeypatch)
    window.drain()
    assert window.controller.backlog == reads - DRAIN_SLICE
    qtbot.waitUntil(lambda: window.controller.backlog == 0, timeout=10000)
    assert window.session.stats.frames == reads * FRAMES_PER_READ


def test_a_slice_takes_reads_until_its_budget_would_be_passed(qtbot, window, monkeypatch):
    cost = SLICE_BUDGET_S / 21.5  # 21 reads fit, a 22nd would end past the budget
    flood(window, 100, cost, monkeypatch)
    window.drain()
    taken = 100 - window.controller.backlog
    assert taken == 21  # as many as fit, a few between two looks at the clock
    assert taken * cost <= SLICE_BUDGET_S
