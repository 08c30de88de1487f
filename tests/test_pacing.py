"""The drain's pace without a window: how fast the hex pane refreshes and the link reads as
the lines come faster or slower, and how much of a backlog one slice takes.  Every time is
handed in (a fake clock), so these check the rules, not this machine's speed."""
from __future__ import annotations

import pytest

from assistant.session.pacing import (CLOCK_PASS_BUDGET_S, DRAIN_SLICE, FAST_PANE_TICKS,
                                      FAST_PULL_TICKS, LIVE_TABLE_S, LIVE_TICK_S, PULL_ALONE,
                                      SLICE_BUDGET_S, SLICE_STEP, TICK_S, VERIFY_POLL_S, ClockPass,
                                      DrainPacing, LineRate)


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


def run_slice(pacing: DrainPacing, backlog: int, cost_per_read: float, *, pull: bool = False,
              steps: list[int] | None = None):
    """One slice over a backlog of reads costing ``cost_per_read`` each: the reads it took
    (``steps``: each step's size is appended)."""
    now = 50.0
    budget = pacing.slice(now, pull, backlog)
    while True:
        step_start = now
        step = budget.step()
        if not step:
            return budget.taken
        if steps is not None:
            steps.append(step)
        got = min(step, backlog)
        backlog -= got
        now += got * cost_per_read
        if not budget.took(got, step_start, now, backlog > 0):
            return budget.taken


def test_cheap_reads_are_taken_a_whole_slice_at_a_time():
    assert run_slice(DrainPacing(), 100, 1e-5) == DRAIN_SLICE


def test_a_slice_takes_reads_while_one_more_fits_its_budget():
    cost = SLICE_BUDGET_S / 21.5  # 21 reads fit, a 22nd would end past the budget
    steps: list[int] = []
    assert run_slice(DrainPacing(), 100, cost, steps=steps) == 21
    assert steps[0] == 1  # nothing known of what reads cost: one read says
    assert max(steps) == SLICE_STEP  # then as many as fit, a few between looks at the clock
    assert run_slice(DrainPacing(), 100, 0.003) == 4  # 1 read, then the 3 that still fit
    assert run_slice(DrainPacing(), 100, 2 * SLICE_BUDGET_S) == 1  # one read past it is all


def test_what_reads_cost_in_one_slice_sizes_the_next_slices_steps():
    pacing = DrainPacing()
    run_slice(pacing, 100, 0.003)
    assert pacing.read_cost == pytest.approx(0.003)
    steps: list[int] = []
    assert run_slice(pacing, 100, 0.003, steps=steps) == 4
    assert steps == [4]  # four fit the budget: one step, no look at the clock between
    steps.clear()
    run_slice(pacing, 100, 0.006, steps=steps)  # reads got dearer: the first step is too big
    assert steps == [4] and pacing.read_cost == pytest.approx(0.006)
    steps.clear()
    assert run_slice(pacing, 100, 0.006, steps=steps) == 2 and steps == [2]


def test_a_pull_due_counts_as_much_as_the_last_one_took():
    pacing = DrainPacing()
    pacing.pulled(0.0, SLICE_BUDGET_S / 2)
    cost = SLICE_BUDGET_S / 21.5
    assert run_slice(pacing, 21, cost, pull=False) == 21
    assert run_slice(pacing, 10, cost, pull=True) == 10  # 10 fit beside the pull
    assert run_slice(pacing, 0, cost, pull=True) == 0


def test_a_costly_pull_with_a_backlog_has_a_slice_to_itself():
    pacing = DrainPacing()
    run_slice(pacing, 100, SLICE_BUDGET_S / 10)  # what reads cost is known
    pacing.pulled(0.0, PULL_ALONE * SLICE_BUDGET_S)
    budget = pacing.slice(50.0, True, 100)  # the pull and 100 reads: far past the budget
    assert budget.step() == 0  # no reads in this slice: they follow in the next
    assert pacing.slice(50.0, False, 100).step() > 0  # no pull due: reads
    assert pacing.slice(50.0, True, 2).step() > 0  # the pull and 2 reads fit together
    pacing.pulled(0.0, PULL_ALONE * SLICE_BUDGET_S / 2)  # a cheap pull shares its slice
    assert pacing.slice(50.0, True, 100).step() > 0


def test_a_slice_ends_when_the_backlog_is_empty_or_a_step_brings_nothing():
    assert run_slice(DrainPacing(), 6, 1e-5) == 6
    budget = DrainPacing().slice(0.0, False)
    assert not budget.took(0, 0.0, 0.0, True)  # nothing came though some was said to wait


def test_a_clock_wake_up_takes_turns_until_its_budget_is_spent_and_the_first_always():
    turns = ClockPass(10.0, budget_s=0.012)
    assert turns.more(10.050)  # the first turn is taken, however late the wake-up
    assert not turns.more(10.050) and turns.cut  # ...and nothing after it then
    turns = ClockPass(10.0, budget_s=0.012)
    assert turns.more(10.0) and turns.more(10.005) and turns.more(10.0119)
    assert not turns.cut and turns.turns == 3
    assert not turns.more(10.012) and turns.cut  # spent: the rest wait for the next wake-up
    assert ClockPass(0.0).budget_s == CLOCK_PASS_BUDGET_S
