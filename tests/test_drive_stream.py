"""What the drive panel puts on the wire and when, without a widget: hold to drive, the link
given a command only when its frame changes, a Stop that ends every sender before its zero,
keys held until their real release.  The link is a fake that records what it was told."""
from __future__ import annotations

import pytest

import assistant.session.drive_stream as drive_stream
from assistant.link.core import Command
from assistant.protocol.codec import encode_command
from assistant.session.drive import RELEASE_DEBOUNCE_S, DriveKey, DriveLimits, DriveModel, Velocity
from assistant.session.drive_stream import DriveStream
from assistant.session.outgoing import Activity, Outgoing, Source, StopCause


class FakeLink:
    """A LinkController's face: what it streams (``link.command``) and every call, in order."""

    def __init__(self, calls: list) -> None:
        self.calls = calls
        self.command = Command()
        self.link = self

    def set_command(self, vx=0.0, vy=0.0, vz=0.0, mode=0, flag=0):
        self.calls.append(("command", vx, vy, vz, mode))
        self.command = Command(vx, vy, vz, mode, flag)
        return self.command.frame()

    def stop_motion(self, resend=False, mode=None, flag=None):
        self.calls.append(("zero", resend, mode))
        self.command = Command(mode=self.command.mode if mode is None else mode)


@pytest.fixture
def calls() -> list:
    return []


@pytest.fixture
def stream(calls) -> DriveStream:
    s = DriveStream(FakeLink(calls), Outgoing(), DriveModel("mec", DriveLimits(1.0, 2.0)))
    s.link_up()
    return s


def commands(calls) -> list:
    return [c for c in calls if c[0] == "command"]


def test_in_hold_mode_only_a_held_handle_drives_and_its_release_is_a_zero(stream, calls):
    assert not stream.axis("X", 0.5, armed=True, hold=True, handle_held=False)  # a groove click
    assert calls == []
    assert stream.axis("X", 0.5, armed=True, hold=True, handle_held=True)
    assert calls == [("command", 0.5, 0.0, 0.0, 0)]
    stream.axis_released("X", armed=True, hold=True)
    assert calls[-1] == ("zero", False, 0) and stream.velocity.is_zero
    assert not stream.typed("X", 0.3, armed=True, hold=True)  # boxes are read-only in hold


def test_in_latch_mode_the_slider_and_box_keep_their_value(stream, calls):
    assert stream.axis("Z", 1.0, armed=True, hold=False, handle_held=False)
    stream.axis_released("Z", armed=True, hold=False)
    assert stream.velocity == Velocity(0.0, 0.0, 1.0)
    assert stream.typed("X", 0.2, armed=True, hold=False)
    assert calls[-1] == ("command", 0.2, 0.0, 1.0, 0)
    stream.hold_changed(True)  # hold turned on with nothing held: the latched command stops
    assert calls[-1] == ("zero", False, 0)


def test_nothing_drives_unarmed(stream, calls):
    assert not stream.axis("X", 0.5, armed=False, hold=True, handle_held=True)
    assert not stream.typed("X", 0.5, armed=False, hold=False)
    stream.press(DriveKey.FORWARD, 1.0, armed=False)
    assert commands(calls) == [] and stream.velocity.is_zero


def test_the_link_is_given_a_command_only_when_its_frame_changes(stream, calls):
    for _ in range(3):
        stream.axis("X", 0.25, armed=True, hold=True, handle_held=True)
    assert commands(calls) == [("command", 0.25, 0.0, 0.0, 0)]
    stream.axis("X", 0.2501, armed=True, hold=True, handle_held=True)  # below the wire's mm/s
    assert len(commands(calls)) == 1
    stream.zero()
    stream.zero()  # a zero the link holds already is not given again
    assert [c for c in calls if c[0] == "zero"] == [("zero", False, 0)]


def test_the_frame_is_encoded_once_for_a_change_and_shown_and_reported_as_is(
        stream, monkeypatch):
    encoded = []
    real = drive_stream.encode_command
    monkeypatch.setattr(drive_stream, "encode_command",
                        lambda *a: (encoded.append(a), real(*a))[1])
    stream.axis("X", 0.3, armed=True, hold=True, handle_held=True)
    frame = stream.frame
    activity = stream.outgoing.get(Source.DRIVE)
    assert len(encoded) == 1
    assert frame == encode_command(0.3, 0, 0) and activity.data is frame
    assert activity.period_s == pytest.approx(1 / stream.rate_hz)


def test_a_stop_ends_every_sender_first_and_zero_is_last_even_when_nothing_drove(
        stream, calls):
    stream.outgoing.show(Activity(Source.REPEAT, b"\x7b", 0.1))
    stream.outgoing.add_stopper(lambda cause: (calls.append(("repeat ended", cause)),
                                               stream.outgoing.end(Source.REPEAT)))
    outcome = stream.stop(StopCause.STOP)
    assert calls == [("repeat ended", StopCause.STOP), ("zero", True, 0)]  # resent: a Stop
    assert outcome.send_zero and not stream.outgoing.busy
    stream.axis("Y", 0.4, armed=True, hold=True, handle_held=True)
    stream.stop(StopCause.STOP)
    assert calls[-1] == ("zero", False, 0)  # the link drove: the change is its zero


def test_a_stop_in_recharge_mode_zeroes_in_mode_0_and_the_stream_follows_the_mode(stream, calls):
    stream.outgoing.set_stream_mode(1)  # auto-recharge on: a zero in mode 1 keeps it on
    assert calls[-1] == ("zero", False, 1)
    stream.stop(StopCause.STOP)
    assert calls[-1] == ("zero", True, 0) and stream.outgoing.stream_mode == (0, 0)
    assert sum(c[0] == "zero" for c in calls) == 2  # the mode's change sent no zero of its own


def test_a_held_key_drives_until_its_real_release(stream, calls):
    stream.press(DriveKey.FORWARD, 0.5, armed=True)
    assert calls[-1] == ("command", 0.5, 0.0, 0.0, 0)
    stream.release(DriveKey.FORWARD, 10.0)  # an auto-repeat's release...
    stream.press(DriveKey.FORWARD, 0.5, armed=True)  # ...and its press: still one command
    stream.settle(10.0 + RELEASE_DEBOUNCE_S, 0.5, armed=True)
    assert len(commands(calls)) == 1 and not stream.velocity.is_zero
    stream.release(DriveKey.FORWARD, 11.0)
    stream.settle(11.0 + RELEASE_DEBOUNCE_S / 2, 0.5, armed=True)
    assert not stream.velocity.is_zero  # not yet: a press may still follow
    stream.settle(stream.next_release(), 0.5, armed=True)
    assert calls[-1] == ("zero", False, 0) and stream.next_release() is None


def test_focus_lost_stops_hold_mode_and_keys_but_not_a_latched_slider(stream, calls):
    stream.axis("X", 0.5, armed=True, hold=False, handle_held=True)
    stream.focus_lost(hold=False)
    assert not stream.velocity.is_zero  # latching is what latch mode is for
    stream.press(DriveKey.TURN_LEFT, 1.0, armed=True)
    stream.focus_lost(hold=False)  # the key's release will never arrive
    assert stream.velocity.is_zero and calls[-1][0] == "zero"
    stream.axis("X", 0.5, armed=True, hold=True, handle_held=True)
    stream.focus_lost(hold=True)
    assert stream.velocity.is_zero


def test_a_lost_link_drops_the_command_and_the_next_link_is_given_it_again(stream, calls):
    stream.axis("X", 0.5, armed=True, hold=False, handle_held=True)
    assert stream.outgoing.get(Source.DRIVE) is not None
    stream.link_down()
    assert stream.velocity.is_zero and stream.outgoing.get(Source.DRIVE) is None
    stream.link_up()
    stream.axis("X", 0.5, armed=True, hold=False, handle_held=True)
    assert commands(calls) == [("command", 0.5, 0.0, 0.0, 0)] * 2


def test_listeners_hear_every_hand_over_and_whether_the_frame_changed(stream):
    heard = []
    stream.subscribe(heard.append)
    stream.axis("X", 0.5, armed=True, hold=True, handle_held=True)
    stream.send()
    assert heard == [True, False]
