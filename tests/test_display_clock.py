"""The display clock: one timer for a window's live views, their turns on one grid so views
with nesting periods share wake-ups, a stopped view wakes nothing, a poke is a leading-edge
throttle.  The clock's time is a fake one the tests move; its timer's wake-ups are called by
hand (``_wake``), so these check the schedule, not this machine's timers."""
from __future__ import annotations

import pytest

from assistant.ui.display_clock import DisplayClock


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def rig(qtbot):
    clock = Clock()
    display = DisplayClock(clock=clock)
    yield clock, display
    display.stop()


def run_until(clock: Clock, display: DisplayClock, end: float) -> list[float]:
    """Wake the clock whenever its timer would, until ``end``; the times it woke."""
    woke = []
    while True:
        wake = display.next_wake()
        if wake is None or wake > end:
            return woke
        clock.t = max(clock.t, wake)
        woke.append(round(clock.t - 100.0, 3))
        display._wake()


def test_views_whose_periods_nest_share_every_wake_up(rig):
    clock, display = rig
    turns = {"pane": [], "readout": [], "status": []}
    for name, period in (("pane", 0.3), ("readout", 0.3), ("status", 0.6)):
        view = display.add(name, lambda n=name: turns[n].append(round(clock.t - 100.0, 3)),
                           period)
        view.start()
    woke = run_until(clock, display, 100.0 + 3.0)
    # ten wake-ups in 3 s, not 10 + 10 + 5: the status bar's turns fall on the pane's
    assert woke == turns["pane"] == turns["readout"]
    assert len(woke) == 10
    assert len(turns["status"]) == 5 and set(turns["status"]) <= set(woke)


def test_a_stopped_view_wakes_nothing_and_a_started_one_counts_from_now(rig):
    clock, display = rig
    turns = []
    view = display.add("readout", lambda: turns.append(clock.t), 0.3)
    assert display.next_wake() is None and not display._timer.isActive()
    clock.t += 0.05
    view.start()
    assert display._timer.isActive()
    # its first turn on its grid, at least half a period after the start
    assert display.next_wake() == pytest.approx(100.3)
    view.stop()
    assert display.next_wake() is None and not display._timer.isActive()
    assert turns == []


def test_a_poke_after_a_quiet_spell_takes_its_turn_at_once_and_then_keeps_the_grid(rig):
    clock, display = rig
    turns = []
    view = display.add("drain", lambda: turns.append(round(clock.t - 100.0, 3)), 0.1)
    clock.t += 5.0  # quiet for seconds
    view.poke()
    assert turns == [5.0]  # at once, no timer in between
    assert view.active
    clock.t += 0.01
    view.poke()  # more right after: it waits for its turn
    assert turns == [5.0]
    # the next turn on the grid is at least half a period after the poked one
    assert display.next_wake() == pytest.approx(105.1)
    run_until(clock, display, 105.25)
    assert turns == [5.0, 5.1, 5.2]


def test_a_poke_soon_after_a_turn_waits_for_the_next_one(rig):
    clock, display = rig
    turns = []
    view = display.add("table", lambda: (turns.append(round(clock.t - 100.0, 3)),
                                         view.stop()), 0.3)
    view.poke()
    assert turns == [0.0] and not view.active  # (this view stops itself once shown)
    clock.t += 0.1
    view.poke()  # a third of a period later: throttled
    assert turns == [0.0]
    run_until(clock, display, 101.0)
    assert turns == [0.0, 0.3]


def test_a_view_that_fails_does_not_take_the_others_turns(rig, monkeypatch):
    import sys
    clock, display = rig
    said, turns = [], []
    monkeypatch.setattr(sys, "excepthook", lambda *info: said.append(info[1]))

    def broken():
        raise RuntimeError("a refresh fell over")

    display.add("broken", broken, 0.1).start()
    display.add("fine", lambda: turns.append(clock.t), 0.1).start()
    run_until(clock, display, 100.35)
    assert len(turns) == 3 and len(said) == 3  # each failure reported, as a slot's would be
    assert "fell over" in str(said[0])
    assert display._timer.isActive()  # and the clock goes on


def test_a_change_of_period_moves_the_next_wake_up(rig):
    clock, display = rig
    view = display.add("drain", lambda: None, 0.1)
    view.start()
    assert display.next_wake() == pytest.approx(100.1)
    view.set_period(0.3)
    assert display.next_wake() == pytest.approx(100.3)
    with pytest.raises(ValueError):
        view.set_period(0)


def test_the_timer_really_fires_the_turns(qtbot):
    display = DisplayClock()
    turns = []
    display.add("readout", lambda: turns.append(1), 0.05).start()
    try:
        qtbot.waitUntil(lambda: len(turns) >= 3, timeout=3000)
    finally:
        display.stop()
    assert display.wakeups >= 3


def test_a_view_stopped_and_forgotten_takes_its_next_poke_at_once(rig):
    clock, display = rig
    turns = []
    view = display.add("table", lambda: turns.append(clock.t), 0.3)
    view.poke()
    clock.t += 0.05
    view.stop()
    view.poke()
    assert len(turns) == 1  # stopped, but its last turn was just now: throttled
    view.stop(forget=True)  # something new begins (a new link)
    view.poke()
    assert len(turns) == 2


def test_a_wake_up_whose_turns_ran_past_their_budget_leaves_the_rest_for_the_next(rig):
    # In a flood the badges, the status bar and the readout at one wake-up were one event of
    # 100-180 ms: once the budget is spent the views still due wait a few ms for their turns.
    from assistant.session.pacing import CLOCK_PASS_BUDGET_S, SLICE_GAP_S
    clock, display = rig
    turns = []

    def costly(name: str, cost: float):
        def turn():
            turns.append((name, round(clock.t - 100.0, 4)))
            clock.t += cost  # the turn's work moves the fake clock
        return turn

    for name, cost in (("badges", 2 * CLOCK_PASS_BUDGET_S), ("status", 0.001),
                       ("readout", 0.001)):
        display.add(name, costly(name, cost), 0.6).start()
    clock.t = display.next_wake()
    display._wake()
    assert [n for n, _ in turns] == ["badges"]  # past the budget: the others wait
    assert display._timer.isActive()
    assert display._timer.remainingTime() <= round(SLICE_GAP_S * 1000)  # a few ms, not 0.6 s
    display._wake()
    assert [n for n, _ in turns] == ["badges", "status", "readout"]  # cheap: both at once
    # each had one turn of its period; the next wake-up is the grid's again
    assert display.next_wake() == pytest.approx(100.0 + 1.2)


def test_cheap_turns_share_one_wake_up_whatever_the_budget(rig):
    clock, display = rig
    turns = []
    for name in ("drain", "table", "readout", "status"):
        display.add(name, lambda n=name: (turns.append(n), setattr(clock, "t", clock.t + 0.002)),
                    0.3).start()
    clock.t = display.next_wake()
    display._wake()
    assert turns == ["drain", "table", "readout", "status"]  # 8 ms in all: one wake-up
