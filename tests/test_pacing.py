"""The drain's pace without a window: how fast the hex pane refreshes and the link reads as
the lines come faster or slower, and how much of a backlog one slice takes.  Every time is
handed in (a fake clock), so these check the rules, not this machine's speed."""
from __future__ import annotations

import pytest

from assistant.session.pacing import (DRAIN_SLICE, FAST_PANE_TICKS, FAST_PULL_TICKS, LIVE_TABLE_S,
                                      LIVE_TICK_S, SLICE_BUDGET_S,
                                      SLICE_STEP, TICK_S, VERIFY_POLL_S, DrainPacing, LineRate)


def feed(pacing: DrainPacing, lines_per_s: float, seconds: float, start: float = 100.0,
         seq: int = 0, tick: float = TICK_S):
    """Drains every ``tick`` while the log grows at ``lines_per_s``; the last PanePace, the
    time and the log's sequence number it ended at."""
    t, pace, total = start, None, float(seq)
    for _ in range(round(seconds / tick)):
        t += tick
        total += lines_per_s * tick
        seq = int(total)
        pace = pacing.pane(t, seq)
        if pace.pull:
            pacing.pulled(t, 0.0)
    return pace, t, seq


def test_the_line_rate_is_nothing_until_a_fifth_of_a_second_was_seen_then_counts_lines():
    rate = LineRate()
    assert rate.add(10.0, 0) == 0.0
    assert rate.add(10.1, 30) == 0.0  # too short a span to say
    assert rate.add(10.5, 150) == pytest.approx(300.0)


def test_the_line_rate_forgets_what_came_more_than_its_span_ago():
    rate = LineRate(span_s=2.0)
    rate.add(0.0, 0)
    rate.add(1.0, 1000)  # a burst, then a slow stream
    for i in range(1, 31):
        r = rate.add(1.0 + 0.1 * i, 1000 + i)
    assert r == pytest.approx(10.0, rel=0.1)


def test_a_slow_stream_is_shown_at_every_drain_and_read_at_the_tick():
    pacing = DrainPacing()
    pace, _, _ = feed(pacing, 20, 3.0)
    assert pace.pull and pace.poll_s == TICK_S and pace.period_s == TICK_S
    assert pace.show_s == pytest.approx(LIVE_TABLE_S)
    assert not pacing.fast


def test_lines_too_fast_to_read_are_drained_at_the_fast_pace_and_shown_at_every_other():
    pacing = DrainPacing()
    pace, t, seq = feed(pacing, 200, 3.0)
    assert pacing.fast
    assert pace.poll_s == pace.period_s == pytest.approx(FAST_PANE_TICKS * TICK_S)
    assert pace.pane_s == pytest.approx(FAST_PANE_TICKS * TICK_S)  # the readout's period
    assert pace.show_s == pytest.approx(FAST_PULL_TICKS * TICK_S)  # the health badges'
    pacing.pulled(t, 0.0)
    early = pacing.pane(t + TICK_S, seq + 20)
    assert not early.pull  # a drain a tick after the last pull holds the lines back
    next_drain = pacing.pane(t + FAST_PANE_TICKS * TICK_S, seq + 120)
    assert not next_drain.pull  # and so does the next drain at the fast pace
    late = pacing.pane(t + 2 * FAST_PANE_TICKS * TICK_S, seq + 240)
    assert late.pull  # the one after it shows them


def test_a_stream_near_the_line_between_the_paces_is_not_flipped_back_and_forth():
    pacing = DrainPacing()
    _, t, seq = feed(pacing, 200, 3.0)
    assert pacing.fast
    _, t, seq = feed(pacing, 45, 4.0, start=t, seq=seq)  # under 50, over 40: still fast
    assert pacing.fast
    _, t, seq = feed(pacing, 30, 4.0, start=t, seq=seq)
    assert not pacing.fast
    _, t, seq = feed(pacing, 45, 4.0, start=t, seq=seq)  # over 40, under 50: still slow
    assert not pacing.fast


def test_the_plots_path_and_a_guided_check_keep_their_own_pace():
    pacing = DrainPacing()
    assert (pacing.tick_s, pacing.poll_s) == (TICK_S, TICK_S)
    pacing.live = True
    assert (pacing.tick_s, pacing.poll_s) == (LIVE_TICK_S, LIVE_TICK_S)
    pace, _, _ = feed(pacing, 200, 3.0)
    assert pace.period_s is None  # the pane does not slow the drain the plots need
    pacing.live, pacing.verifying = False, True
    assert (pacing.tick_s, pacing.poll_s) == (LIVE_TICK_S, VERIFY_POLL_S)
    pace, _, _ = feed(pacing, 20, 1.0, start=200.0)
    assert pace.poll_s == VERIFY_POLL_S and pace.period_s is None


def test_a_new_link_counts_its_lines_afresh():
    pacing = DrainPacing()
    _, t, seq = feed(pacing, 200, 3.0)
    pacing.new_link()
    assert pacing.line_rate.add(t + 0.1, seq) == 0.0


def run_slice(pacing: DrainPacing, backlog: int, cost_per_read: float, *, pull: bool = False):
    """One slice over a backlog of reads costing ``cost_per_read`` each: the reads it took."""
    now = 50.0
    budget = pacing.slice(now, pull)
    while True:
        step_start = now
        got = min(budget.step(), backlog)
        backlog -= got
        now += got * cost_per_read
        if not budget.took(got, step_start, now, backlog > 0):
            return budget.taken


def test_cheap_reads_are_taken_a_whole_slice_at_a_time():
    assert run_slice(DrainPacing(), 100, 1e-5) == DRAIN_SLICE


def test_a_slice_stops_before_a_step_that_would_end_past_its_budget():
    cost = SLICE_BUDGET_S / 22  # a step of 4 reads is 2/11 of the budget
    taken = run_slice(DrainPacing(), 100, cost)
    assert taken == 5 * SLICE_STEP  # a 6th step would end past the budget
    assert run_slice(DrainPacing(), 100, 0.003) == SLICE_STEP  # one costly step is all


def test_a_pull_due_counts_as_much_as_the_last_one_took():
    pacing = DrainPacing()
    pacing.pulled(0.0, SLICE_BUDGET_S / 2)
    cost = SLICE_BUDGET_S / 22
    assert run_slice(pacing, 100, cost, pull=False) == 5 * SLICE_STEP
    assert run_slice(pacing, 100, cost, pull=True) == 2 * SLICE_STEP


def test_a_slice_ends_when_the_backlog_is_empty_or_a_step_brings_nothing():
    assert run_slice(DrainPacing(), 6, 1e-5) == 6
    budget = DrainPacing().slice(0.0, False)
    assert not budget.took(0, 0.0, 0.0, True)  # nothing came though some was said to wait
