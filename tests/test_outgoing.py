"""The rules behind Stop and the held keys, without Qt: what a stop ends and when it sends zero,
which velocity the firmware was left with, how a file and a paced entry are cut into pieces,
and how a drive key survives X11's unflagged auto-repeat (on a virtual clock)."""
from __future__ import annotations

import pytest
from wire import MANUAL_COMMAND, STOP_COMMAND, command

from assistant.session.drive import RELEASE_DEBOUNCE_S, DriveKey, HeldKeys
from assistant.session.outgoing import (Activity, Outgoing, Source, StopCause, Transmission,
                                        last_command)

W, E = DriveKey.FORWARD, DriveKey.STRAFE_RIGHT


class FakePane:
    """A pane with a repeat: it shows it while it runs and ends it when told to stop."""

    def __init__(self, outgoing: Outgoing) -> None:
        self.outgoing = outgoing
        self.running = False
        self.stopped_by: list[StopCause] = []
        outgoing.add_stopper(self.stop)

    def start(self) -> None:
        self.running = True
        self.outgoing.show(Activity(Source.REPEAT, MANUAL_COMMAND, 0.1))

    def stop(self, cause: StopCause) -> None:
        self.stopped_by.append(cause)
        if self.running:
            self.running = False
            self.outgoing.end(Source.REPEAT)


def test_stop_ends_a_repeat_and_asks_for_zero():
    out = Outgoing()
    pane = FakePane(out)
    pane.start()
    seen = []
    out.subscribe(seen.append)
    outcome = out.stop(StopCause.STOP)
    assert not pane.running and pane.stopped_by == [StopCause.STOP]
    assert [a.source for a in outcome.ended] == [Source.REPEAT]
    assert outcome.send_zero
    assert out.activities() == () and not out.busy
    assert seen[-1] == ()


def test_stop_by_hand_sends_zero_even_when_nothing_was_sending():
    assert Outgoing().stop(StopCause.STOP).send_zero


def test_a_typed_space_sends_zero_only_if_something_was_sending():
    out = Outgoing()
    assert not out.stop(StopCause.TYPED_SPACE).send_zero
    FakePane(out).start()
    assert out.stop(StopCause.TYPED_SPACE).send_zero


@pytest.mark.parametrize("cause", [StopCause.PORT_CLOSED, StopCause.WINDOW_CLOSED,
                                   StopCause.LINK_LOST])
def test_closing_ends_everything_and_leaves_the_zero_to_the_link(cause):
    out = Outgoing()
    pane = FakePane(out)
    pane.start()
    out.show(Activity(Source.FILE, b"\x01", None, 10, 100, "a.bin"))
    outcome = out.stop(cause)
    assert not pane.running and not out.busy
    assert {a.source for a in outcome.ended} == {Source.REPEAT, Source.FILE}
    assert not outcome.send_zero


def test_activities_come_in_source_order_and_an_unchanged_show_is_not_news():
    out = Outgoing()
    seen = []
    out.subscribe(seen.append)
    out.show(Activity(Source.REPEAT, MANUAL_COMMAND, 0.1))
    out.show(Activity(Source.DRIVE, command(vx=300), 0.05))
    out.show(Activity(Source.DRIVE, command(vx=300), 0.05))
    assert [a.source for a in out.activities()] == [Source.DRIVE, Source.REPEAT]
    assert len(seen) == 2


def test_a_moving_frame_sent_once_is_remembered_until_a_zero():
    out = Outgoing()
    out.note_sent(Source.PACED, b"junk" + MANUAL_COMMAND)
    source, values = out.latched()
    assert source is Source.PACED and values["vx"] == pytest.approx(0.1)
    out.note_sent(Source.PACED, b"text that is no frame")
    assert out.latched() is not None
    out.note_sent(Source.PACED, STOP_COMMAND)
    assert out.latched() is None
    out.note_sent(Source.REPEAT, MANUAL_COMMAND)
    out.stop(StopCause.STOP)
    assert out.latched() is None


def test_last_command_takes_the_last_valid_frame_only():
    bad = bytearray(command(vx=200))
    bad[9] ^= 1
    assert last_command(MANUAL_COMMAND + bytes(bad))["vx"] == pytest.approx(0.1)
    assert last_command(bytes(bad)) is None
    assert last_command(b"") is None


def test_a_file_goes_in_pieces_the_line_can_carry_between_two_ticks():
    data = bytes(range(256)) * 20  # 5120 bytes
    t = Transmission(data, baud=115200, name="f.bin")
    assert t.piece == 230 and t.gap_s == pytest.approx(0.02)  # 11520 B/s * 20 ms
    pieces = []
    while not t.finished:
        pieces.append(t.next_piece())
    assert b"".join(pieces) == data
    assert all(len(p) == 230 for p in pieces[:-1])
    assert t.fraction == 1.0 and t.next_piece() == b""


def test_a_character_delay_sends_one_byte_a_gap():
    t = Transmission(STOP_COMMAND, character_delay_ms=5)
    assert (t.piece, t.gap_s) == (1, 0.005)
    assert [t.next_piece() for _ in range(11)] == [bytes([b]) for b in STOP_COMMAND]
    assert t.finished
    with pytest.raises(ValueError):
        Transmission(b"x", character_delay_ms=-1)


def test_a_slow_line_still_gets_pieces_of_some_size():
    assert Transmission(b"x" * 100, baud=1200).piece == 16


# -- held keys on a virtual clock ------------------------------------------------------------

def test_an_unflagged_release_press_pair_keeps_the_key_held():
    keys = HeldKeys()
    now = 10.0
    assert keys.press(W)
    for _ in range(20):  # X11 auto-repeat, every ~33 ms, a release and a press together
        keys.release(W, now)
        assert W in keys  # the release is pending
        assert not keys.press(W)  # the repeat's press: no change
        now += 0.033
        assert not keys.settle(now)
        assert keys.held == {W}
    assert keys.next_due() is None


def test_the_real_release_counts_within_60_ms():
    keys = HeldKeys()
    keys.press(W)
    keys.press(E)
    keys.release(E, 5.0)
    assert not keys.settle(5.0 + RELEASE_DEBOUNCE_S - 0.001)
    assert keys.held == {W, E}
    assert keys.next_due() == pytest.approx(5.0 + RELEASE_DEBOUNCE_S)
    assert keys.settle(5.06)
    assert keys.held == {W}
    assert RELEASE_DEBOUNCE_S < 0.06


def test_clear_forgets_pending_releases():
    keys = HeldKeys()
    keys.press(W)
    keys.release(W, 1.0)
    keys.clear()
    assert not keys and keys.next_due() is None
    keys.release(W, 2.0)  # a release of a key not held is nothing
    assert keys.next_due() is None
