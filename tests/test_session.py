"""The session's traffic log and statistics, without a display."""
from __future__ import annotations

import numpy as np

from wire import MANUAL_UPLINK, STOP_COMMAND, command, uplink

from assistant.traffic import Gap, Received, Sent
from assistant.protocol import StreamParser
from assistant.session import (BAD, FRAME, GAP, PENDING_LIMIT, SENT, STRAY, LinkStats, Session,
                               TrafficLog)


def received(parser: StreamParser, data: bytes, t: float = 100.0, mono: float = 10.0) -> Received:
    offset = parser.offset
    return Received(t, mono, offset, data, parser.feed(data))


def test_every_byte_appears_once_frames_bad_frames_and_stray_text_apart():
    p = StreamParser()
    bad = uplink(vx=1, bcc_delta=1)
    data = MANUAL_UPLINK + b"boot\r\n" + bad + MANUAL_UPLINK + b"xy" + bad + MANUAL_UPLINK
    log = TrafficLog()
    log.ingest([received(p, data)])
    entries = log.entries_since(0)
    assert [e.kind for e in entries] == [FRAME, STRAY, BAD, FRAME, STRAY, BAD, FRAME]
    assert b"".join(e.data for e in entries) == data
    assert [e.offset for e in entries] == [0, 24, 30, 54, 78, 80, 104]
    b = entries[2]
    assert b.spec.name == "uplink" and b.actual == b.expected ^ 1
    assert [e.seq for e in entries] == list(range(7))


def test_sent_frames_are_logged_marked_and_recognised_as_commands():
    log = TrafficLog()
    log.ingest([Sent(1.0, 1.0, command(vx=100), "command"), Sent(2.0, 2.0, b"AT\r\n", "raw"),
                Sent(3.0, 3.0, STOP_COMMAND, "zero")])
    e = log.entries_since(0)
    assert [x.kind for x in e] == [SENT] * 3
    assert e[0].spec is not None and e[0].spec.name == "command" and e[1].spec is None
    assert [x.offset for x in e] == [0, 11, 15]
    assert [x.note for x in e] == ["command", "raw", "zero"]


def test_the_log_is_capped_and_a_view_resumes_where_it_paused():
    p = StreamParser()
    log = TrafficLog(capacity=50)
    log.ingest([received(p, MANUAL_UPLINK * 10)])
    paused_at = log.next_seq  # a view has shown 10 entries, then pauses
    log.ingest([received(p, MANUAL_UPLINK * 30)])
    resumed = log.entries_since(paused_at)
    assert [e.seq for e in resumed] == list(range(10, 40))  # nothing lost inside the cap
    log.ingest([received(p, MANUAL_UPLINK * 45)])
    assert len(log) == 50 and log.first_seq == 35 and log.next_seq == 85
    assert log.entries_since(0)[0].seq == 35  # what fell out of the cap is gone
    assert log.entries_since(85) == []


def test_a_burst_far_beyond_the_cap_builds_only_what_is_kept():
    p = StreamParser()
    log = TrafficLog(capacity=100)
    items = [received(p, (b"!" + MANUAL_UPLINK) * 1000) for _ in range(5)]
    assert log.ingest(items) == 10_000
    kept = log.entries_since(0)
    assert len(kept) == 100 and kept[-1].seq == 9_999
    assert [e.kind for e in kept[-2:]] == [STRAY, FRAME]
    assert kept[-1].offset == 5 * 25_000 - 24 and kept[-1].data == MANUAL_UPLINK


def test_a_gap_is_an_entry_with_its_duration():
    log = TrafficLog()
    log.ingest([Gap(10.0, 12.5, 480)])
    (e,) = log.entries_since(0)
    assert e.kind == GAP and e.note == "2.5" and e.offset == 480


def test_stats_count_and_rate_over_the_last_second():
    now = [100.0]
    stats = LinkStats(clock=lambda: now[0])
    p = StreamParser()
    for i in range(40):  # 2 s at 20 Hz
        stats.ingest([received(p, MANUAL_UPLINK, mono=98.0 + i * 0.05)])
    stats.ingest([received(p, uplink(bcc_delta=3) + b"zz" + MANUAL_UPLINK, mono=99.99)])
    stats.ingest([Sent(0, 99.0, STOP_COMMAND, "zero"), Gap(1, 2, 0)])
    s = stats.snapshot()
    assert s.frames == 41 and s.frames_by_type == {"uplink": 41}
    assert s.bad_checksum == 1 and s.stray_bytes == 26
    assert s.bytes_in == 41 * 24 + 26 and s.bytes_out == 11 and s.gaps == 1
    assert 19 <= s.frames_per_s <= 21
    assert abs(s.last_frame_age_s - 0.01) < 1e-9
    now[0] = 105.0
    s = stats.snapshot()
    assert s.frames_per_s == 0 and s.last_frame_age_s > 5


def test_session_feeds_both():
    session = Session(capacity=10)
    p = StreamParser()
    assert session.ingest([received(p, MANUAL_UPLINK * 3)]) == 3
    assert session.stats.frames == 3 and len(session.log) == 3


def test_the_fitted_rate_and_jitter_come_from_frame_counts_and_arrival_times():
    now = [200.0]
    stats = LinkStats(clock=lambda: now[0])
    p = StreamParser()
    import random
    rng = random.Random(3)
    for i in range(60):  # 3 s at 20 Hz, each frame read on its own with ±2 ms of read delay
        stats.ingest([received(p, MANUAL_UPLINK, mono=197.0 + i * 0.05 + rng.uniform(0, 0.004))])
    s = stats.snapshot()
    assert abs(s.fitted_rate_hz - 20.0) < 0.2
    assert 0.3 < s.jitter_ms < 2.5
    stats.ingest([Gap(0, 1, 0)])
    assert stats.snapshot().jitter_ms is None  # a gap starts a new run


def test_a_flood_of_reads_reaches_the_series_whole_and_in_time_order():
    p = StreamParser()
    reads = [received(p, uplink(vx=i) + (b"x" if i % 3 == 0 else b""), mono=10.0 + i * 0.001)
             for i in range(20)]
    session = Session()
    session.ingest(reads + [Sent(0, 11.0, STOP_COMMAND, "zero")])
    tel = session.telemetry
    assert tel.frames == 20 and session.stats.frames == 20 and session.stats.writes == 1
    s = tel.series(60.0)
    assert [round(v * 1000) for v in s.values["vx"]] == list(range(20))
    assert np.all(np.diff(s.t) >= 0) and s.t[-1] <= reads[-1].mono
    assert len(session.log) == 20 + sum(len(r.batch.stray) for r in reads) + 1


def test_the_series_catch_up_when_read_and_never_run_behind_the_log():
    p = StreamParser()
    session = Session()
    for i in range(PENDING_LIMIT + 10):
        session.ingest([received(p, uplink(vx=i % 100), mono=10.0 + i * 0.05)])
        if i == 3:
            assert session.telemetry.frames == 4  # reading it gave it what was pending
    # what piled up past the limit was handed over without anyone reading
    assert len(session._series_pending) <= PENDING_LIMIT
    assert session.odometry.pose.x > 0 and session.stats.frames == PENDING_LIMIT + 10
    assert session.flag_stop == 0
    session.new_link(115200)
    assert session.flag_stop is None
    session.ingest([received(p, uplink(flag_stop=1, vx=5), mono=20.0),
                    Sent(0, 20.01, STOP_COMMAND, "zero")])
    assert session.flag_stop == 1  # known before the series catch up
    assert session.stats.frames == 1 and session.telemetry.frames == 1


def test_a_new_link_sets_the_baud_everywhere_frame_times_are_put_back():
    session = Session()
    session.new_link(9600)
    assert session.stats.byte_rate == session.telemetry.clock.byte_rate == 960.0
    assert session.odometry.clock.byte_rate == 960.0


def test_each_line_is_stamped_when_its_last_byte_arrived_never_at_an_invented_pace():
    log = TrafficLog()
    p = StreamParser()
    frames = [uplink(vx=i) for i in range(4)]
    # One hand-over of three reads (as the link gathers them between two parses): two frames
    # at 10.00, one at 10.01 and the first half of the fourth at 10.02; its end comes later.
    data = frames[0] + frames[1] + frames[2] + frames[3][:12]
    log.ingest([Received(1000.02, 10.02, 0, data, p.feed(data),
                         ((48, 10.00), (72, 10.01), (84, 10.02)))])
    rest = frames[3][12:] + b"boot"
    log.ingest([Received(1000.05, 10.05, 84, rest, p.feed(rest))])
    log.ingest([Received(1000.40, 10.40, 100, b"", p.flush())])  # the line went quiet
    t = [(e.kind, round(e.t, 3)) for e in log.entries_since(0)]
    assert t == [(FRAME, 1000.0), (FRAME, 1000.0), (FRAME, 1000.01), (FRAME, 1000.05),
                 (STRAY, 1000.05)]  # the stray "boot" came at 10.05, decided at 10.40
    # a read of thirty frames at once: all thirty when that read happened, none spread
    block = uplink() * 30
    log.ingest([received(p, block, t=2000.0, mono=20.0)])
    assert {e.t for e in log.entries_since(5)} == {2000.0}


def test_the_rate_holds_steady_when_reads_come_0_3_s_apart():
    now = [0.0]
    stats = LinkStats(clock=lambda: now[0])
    p = StreamParser()
    seen = []
    for i in range(20):  # 100 frames/s, 30 frames a read
        stats.ingest([received(p, uplink() * 30, mono=10.0 + 0.3 * i)])
        for dt in (0.0, 0.1, 0.2, 0.29):
            now[0] = 10.0 + 0.3 * i + dt
            seen.append(stats.snapshot().frames_per_s)
    assert all(99 <= r <= 101 for r in seen[8:]), seen  # not 90, 120, 90 ...
    now[0] += 0.7
    assert 0 < stats.snapshot().frames_per_s < 60  # gone quiet: falling
    now[0] += 1.0
    assert stats.snapshot().frames_per_s == 0


def test_a_wall_clock_set_back_does_not_freeze_the_stamps():
    log = TrafficLog()
    p = StreamParser()
    log.ingest([received(p, uplink() * 2, t=5000.0, mono=10.0)])
    log.ingest([received(p, uplink() * 2, t=1000.0, mono=10.1)])  # NTP set the clock back
    t = [e.t for e in log.entries_since(0)]
    assert t[1] == 5000.0 and t[2] == t[3] == 1000.0


def test_a_write_between_two_reads_sits_between_them_in_time_whatever_came_between_two_clocks():
    # Each read and write reads the monotonic clock, then the wall clock: the GIL (5 ms
    # switch interval) or the scheduler may come between the two, so one item's wall time can
    # run a few ms ahead of the next one's while the monotonic times are in order.  The log
    # shows them in the order they happened, times never going back (under load at 100
    # frames/s the hex pane had a TX line after the frame read 0.3 ms after it).
    log = TrafficLog()
    p = StreamParser()
    log.ingest([received(p, uplink(vx=1), t=1000.000, mono=10.000)])
    log.ingest([Sent(1000.0060, 10.0010, command(vx=100), "command")])  # wall read 5 ms late
    log.ingest([received(p, uplink(vx=2), t=1000.0013, mono=10.0013)])
    log.ingest([Gap(1000.0020, 1000.0040, p.offset)])  # a gap's wall times, clock read promptly
    log.ingest([received(p, uplink(vx=3), t=1000.0100, mono=10.0100)])
    t = [e.t for e in log.entries_since(0)]
    assert [e.kind for e in log.entries_since(0)] == [FRAME, SENT, FRAME, GAP, FRAME]
    assert all(b >= a for a, b in zip(t, t[1:])), t
    assert t[0] == 1000.0 and t[-1] == 1000.01  # nothing moved that was in order
    # a wall clock set back by more than a moment's jitter still shows (see above)
    log.ingest([received(p, uplink(), t=990.0, mono=10.02)])
    assert log.entries_since(0)[-1].t == 990.0


def test_a_reads_lines_are_timed_at_once_exactly_as_one_at_a_time():
    # The log and the health badges time every line of a read in one call (ArrivalTimes.monos);
    # each time is the one ``mono`` gives that line: the read's own stamps for bytes it
    # brought, the reads before it for a line that ended in them, in or out of stream order.
    import random
    from assistant.traffic import ArrivalTimes
    rng = random.Random(7)
    for _ in range(200):
        arrivals = ArrivalTimes(keep=rng.choice((4, 64)))
        offset, mono = 0, 10.0
        for _ in range(rng.randrange(0, 12)):  # the reads before, remembered
            offset += rng.randrange(0, 60)
            mono += rng.random() / 100
            size = rng.randrange(1, 60)
            arrivals.add(Received(0.0, mono, offset, b"x" * size, None))
            offset += size
        if rng.random() < 0.1:  # stamps out of stream order (never made so): still the same
            arrivals._recent.rotate(1)
        stamps, end = [], offset
        for _ in range(rng.randrange(0, 4)):
            end += rng.randrange(1, 200)
            mono += rng.random() / 100
            stamps.append((end, mono))
        item = Received(0.0, mono + 0.001, offset, b"x" * (end - offset), None, tuple(stamps))
        ends = sorted(rng.randrange(max(0, offset - 400), end + 2) for _ in range(30))
        assert list(arrivals.monos(ends, item)) == [arrivals.mono(e, item) for e in ends]
    assert arrivals.monos([], item).size == 0


def test_a_big_reads_lines_are_logged_as_a_small_reads_are(monkeypatch):
    # More than FEW_LINES lines in a read are timed at once; they must be the entries the
    # one-at-a-time path makes: the same times, in order, never behind the line above, a wall
    # clock set back by less than WALL_JITTER_S held at the line above.
    from assistant.session import log as log_module

    def logged() -> list[tuple]:
        log, p = TrafficLog(), StreamParser()
        offset, mono = 0, 10.0
        for i, (n, wall) in enumerate(((40, 1000.0), (3, 1000.1), (60, 1000.05), (40, 999.0))):
            data = b"".join(uplink(vx=i * 100 + k) for k in range(n))
            half = len(data) // 2
            # two reads in one hand-over, the second a little later
            stamps = ((offset + half, mono), (offset + len(data), mono + 0.004))
            log.ingest([Received(wall, mono + 0.004, offset, data, p.feed(data), stamps)])
            offset, mono = offset + len(data), mono + 0.1
        return [(e.seq, e.kind, e.t, e.offset, e.data) for e in log.entries_since(0)]

    many = logged()
    monkeypatch.setattr(log_module, "FEW_LINES", 10 ** 9)
    assert many == logged()
    assert len(many) == 143
