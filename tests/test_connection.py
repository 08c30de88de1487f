"""A port's connection without a window: one slice of the drain moves the link's reads into
the session within its budget and nothing is lost over the slices; every batch is heard by
the views that asked; the chassis is checked against its model once per status frame.  The
inbox is a fake one and the clock a fake one that the session's work advances."""
from __future__ import annotations

import time

from test_qt_free import run_with_qt_blocked
from wire import uplink

from assistant.link.core import Received
from assistant.protocol import UPLINK_SPECS
from assistant.protocol.parser import StreamParser
from assistant.session.connection import Connection
from assistant.session.drive import Mismatch
from assistant.session.pacing import DRAIN_SLICE, SLICE_STEP

FRAMES_PER_READ = 10


class FakeInbox:
    """A link's inbox: reads waiting, taken oldest first."""

    def __init__(self, items) -> None:
        self.items = list(items)
        self.signal_next_asked: list[bool] = []

    @property
    def backlog(self) -> int:
        return len(self.items)

    def drain(self, limit=None, *, signal_next=True):
        self.signal_next_asked.append(signal_next)
        n = len(self.items) if limit is None else limit
        taken, self.items = self.items[:n], self.items[n:]
        return taken


def reads(n: int, **frame) -> list[Received]:
    parser = StreamParser(UPLINK_SPECS)
    out = []
    for _ in range(n):
        data = b"".join(uplink(**frame) for _ in range(FRAMES_PER_READ))
        offset = parser.offset
        out.append(Received(time.time(), time.monotonic(), offset, data, parser.feed(data)))
    return out


def costly(connection: Connection, cost_per_read: float) -> list[float]:
    """The connection's clock advances ``cost_per_read`` for every read its session takes."""
    clock = [1000.0]
    connection.clock = lambda: clock[0]
    real = connection.session.ingest

    def ingest(items):
        items = list(items)
        clock[0] += cost_per_read * len(items)
        return real(items)

    connection.session.ingest = ingest
    return clock


def test_a_slice_takes_what_its_budget_allows_and_the_next_slices_the_rest():
    connection = Connection()
    clock = costly(connection, 0.003)  # four reads are 12 ms: the whole budget
    inbox = FakeInbox(reads(100))
    end = connection.take(inbox, clock[0], pull=False, signal_next=True, series=False)
    # one read (what reads cost is not known yet), then the three that still fit
    assert inbox.backlog == 100 - 4 and end == clock[0]
    first = len(inbox.signal_next_asked)
    slices = 1
    while inbox.backlog:
        connection.take(inbox, clock[0], pull=False, signal_next=False, series=False)
        slices += 1
    assert slices == 100 // 4
    assert connection.session.stats.frames == 100 * FRAMES_PER_READ  # nothing lost
    asked = inbox.signal_next_asked
    assert all(asked[:first]) and not any(asked[first:])


def test_cheap_reads_are_taken_a_whole_slice_at_a_time_and_every_batch_is_heard():
    connection = Connection()
    heard: list[int] = []
    connection.on_ingest(lambda items: heard.append(len(items)))
    clock = costly(connection, 1e-5)
    inbox = FakeInbox(reads(60))
    connection.take(inbox, clock[0], pull=False, signal_next=True, series=False)
    assert inbox.backlog == 60 - DRAIN_SLICE
    assert sum(heard) == DRAIN_SLICE and max(heard) <= SLICE_STEP


def test_the_series_catch_up_after_a_slice_only_when_the_plots_sample_them():
    connection = Connection()
    connection.pacing.read_cost = 1e-5  # cheap reads: the three in one step, none waiting
    session = connection.session
    connection.take(FakeInbox(reads(3)), 0.0, pull=False, signal_next=True, series=False)
    assert session._series_pending  # behind the hex pane, they wait for a reader
    connection.take(FakeInbox(reads(3)), 0.0, pull=False, signal_next=True, series=True)
    assert not session._series_pending


def test_a_new_link_starts_the_counts_and_the_line_rate_afresh():
    connection = Connection()
    connection.take(FakeInbox(reads(3)), 0.0, pull=False, signal_next=True, series=False)
    connection.pacing.pane(1.0, connection.session.log.next_seq)
    connection.new_link(115200)
    assert connection.session.stats.frames == 0
    assert connection.pacing.pane(1.1, connection.session.log.next_seq).poll_s > 0
    assert connection.pacing.line_rate.add(1.2, connection.session.log.next_seq) == 0.0


def test_a_sideways_speed_on_a_differential_chassis_is_said_after_a_few_status_frames():
    connection = Connection()
    assert connection.check_model("diff") is None  # no frame yet
    results = []
    for _ in range(6):
        connection.take(FakeInbox(reads(1, vy=200)), 0.0, pull=False, signal_next=True,
                        series=False)
        results.append(connection.check_model("diff"))
        assert connection.check_model("diff") is None  # the same frame is judged once
    assert results[0] == (None, 0.0)  # (the yaw rate, when nothing is wrong sideways)
    assert results[-1] == (Mismatch.SIDEWAYS, 0.2)
    assert connection.check_model("mec") is None  # nothing new: no verdict either way
    connection.link_opened()
    connection.take(FakeInbox(reads(1, vy=200)), 0.0, pull=False, signal_next=True,
                    series=False)
    assert connection.check_model("diff") == (None, 0.0)  # a new link is judged afresh


def test_the_connection_and_its_pacing_work_where_qt_cannot_be_imported():
    result = run_with_qt_blocked("""
from assistant.session.connection import Connection
from assistant.session.pacing import DrainPacing
from assistant.session.drive_stream import DriveStream
c = Connection()
assert c.take(type('I', (), {'backlog': 0, 'drain': lambda s, n, signal_next: []})(), 0.0,
              pull=False, signal_next=True, series=False) >= 0
assert not any(m.split('.')[0] in ('PySide6', 'shiboken6') for m in sys.modules)
print('qt-free')
""")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().endswith("qt-free")


def test_a_costly_pull_in_a_flood_has_a_slice_of_its_own_and_the_reads_follow():
    from assistant.session.pacing import SLICE_BUDGET_S
    connection = Connection()
    clock = costly(connection, SLICE_BUDGET_S / 10)
    inbox = FakeInbox(reads(40))
    connection.take(inbox, clock[0], pull=False, signal_next=False, series=False)
    left = inbox.backlog
    connection.pacing.pulled(clock[0], 0.8 * SLICE_BUDGET_S)  # the pane's last pull: 80 %
    end = connection.take(inbox, clock[0], pull=True, signal_next=False, series=False)
    assert inbox.backlog == left and end == clock[0]  # no read beside the pull
    connection.take(inbox, clock[0], pull=False, signal_next=False, series=False)
    assert inbox.backlog < left  # the next slice takes them
