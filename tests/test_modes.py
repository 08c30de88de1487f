"""Auto-recharge as the host sees it, without Qt: asked for, confirmed only by a later 0x7C
frame's byte 5, dropped with a reason; which mode the streamed frames carry, and what a Stop
does to it; the one-shot frames of the docking speeds, the lights and the buzzer.  On a
virtual clock."""
from __future__ import annotations

import pytest
from wire import MANUAL_COMMAND, command, recharge, xor_all

from assistant.session import NewestFrame
from assistant.session.modes import (CONFIRM_WAIT_S, DropReason, RechargeModel, RechargeState,
                                     buzzer_frame, docking_frame, lights_frame, s_series_shown)
from assistant.session.outgoing import Outgoing, Source, StopCause


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


@pytest.fixture
def setup():
    clock, outgoing = Clock(), Outgoing()
    return clock, outgoing, RechargeModel(outgoing, clock)


def frame_at(clock: Clock, **values) -> NewestFrame:
    return NewestFrame(recharge(**values), 0.0, clock.t)


def test_a_request_streams_in_its_mode_and_is_confirmed_only_by_a_later_0x7c_frame(setup):
    clock, outgoing, model = setup
    old = frame_at(clock, mode=1)  # from before the request: says nothing about it
    clock.t += 0.1
    model.request(1)
    assert outgoing.stream_mode == (1, 0)
    assert model.update(old).state is RechargeState.REQUESTED
    clock.t += 0.05
    view = model.update(frame_at(clock, mode=0))
    assert view.state is RechargeState.REQUESTED and view.mode == 1
    clock.t += 0.05
    view = model.update(frame_at(clock, current_ma=1500, ir=3, charging=1, mode=1))
    assert view.state is RechargeState.CONFIRMED
    assert view.reading.current == 1.5 and view.reading.ir_receivers == 3
    assert view.reading.charging and view.reading.recharge_on


def test_without_any_0x7c_frame_it_is_dropped_no_charger_board_and_the_stream_goes_back_to_0(setup):
    clock, outgoing, model = setup
    model.request(2)
    clock.t += CONFIRM_WAIT_S - 0.1
    assert model.update(None).state is RechargeState.REQUESTED
    clock.t += 0.2
    view = model.update(None)
    assert (view.state, view.mode, view.reason) == (RechargeState.DROPPED, 2,
                                                    DropReason.NO_CHARGER)
    assert outgoing.stream_mode == (0, 0)  # a mode-2 frame would turn it on for a moment
    clock.t += 5
    assert model.update(None).reason is DropReason.NO_CHARGER  # said until asked again


def test_0x7c_frames_that_keep_saying_off_mean_the_chassis_did_not_take_it(setup):
    clock, outgoing, model = setup
    model.request(1)
    clock.t += CONFIRM_WAIT_S + 0.01
    view = model.update(frame_at(clock, mode=0))
    assert view.state is RechargeState.DROPPED and view.reason is DropReason.NOT_TAKEN


def test_confirmed_then_byte_5_goes_to_0_is_dropped_by_the_chassis(setup):
    clock, outgoing, model = setup
    model.request(1)
    clock.t += 0.1
    assert model.update(frame_at(clock, mode=1)).state is RechargeState.CONFIRMED
    clock.t += 0.1
    view = model.update(frame_at(clock, mode=0))
    assert view.state is RechargeState.DROPPED and view.reason is DropReason.TURNED_OFF
    assert outgoing.stream_mode[0] == 0
    model.request(1)  # asked again: the reason goes
    assert model.update(None).state is RechargeState.REQUESTED


def test_confirmed_then_the_0x7c_frames_stop(setup):
    clock, outgoing, model = setup
    model.request(1)
    clock.t += 0.1
    newest = frame_at(clock, mode=1)
    assert model.update(newest).state is RechargeState.CONFIRMED
    clock.t += 2
    assert model.update(newest).reason is DropReason.FRAMES_STOPPED


def test_a_stop_streams_mode_0_again_and_says_which_recharge_it_ended(setup):
    clock, outgoing, model = setup
    model.set_flag(1)
    model.request(1)
    outgoing.note_zero()
    outcome = outgoing.stop(StopCause.STOP)
    assert outcome.send_zero and outcome.ended_mode == 1
    assert outgoing.stream_mode == (0, 1)  # the flag (S-series watchdog) stays
    clock.t += 0.05
    # the chassis has not had the zero yet: it still says on, which is not "on elsewhere"
    assert model.update(frame_at(clock, mode=1)).state is RechargeState.ENDING
    clock.t += 0.1
    assert model.update(frame_at(clock, mode=0)).state is RechargeState.OFF
    clock.t += 1
    assert model.update(frame_at(clock, mode=1)).state is RechargeState.ON_ELSEWHERE


@pytest.mark.parametrize("cause, ends", [
    (StopCause.STOP, True), (StopCause.PORT_CLOSED, True), (StopCause.WINDOW_CLOSED, True),
    (StopCause.LINK_LOST, True), (StopCause.TYPED_SPACE, False)])
def test_every_stop_that_puts_a_zero_out_ends_the_recharge_mode(cause, ends):
    outgoing = Outgoing()
    outgoing.set_stream_mode(2)
    outcome = outgoing.stop(cause)  # nothing was streaming: a typed space sends no zero
    assert outgoing.stream_mode[0] == (0 if ends else 2)
    assert outcome.ended_mode == (2 if ends else 0)


def test_a_plain_frame_from_the_hex_box_ends_the_recharge_mode_and_modes_3_4_do_not_latch():
    outgoing = Outgoing()
    heard = []
    outgoing.subscribe_mode(lambda mode, flag: heard.append((mode, flag)))
    outgoing.set_stream_mode(1)
    outgoing.note_sent(Source.REPEAT, docking_frame(0.2, 0, 0))
    assert outgoing.latched() is None and outgoing.stream_mode[0] == 1
    outgoing.note_sent(Source.REPEAT, MANUAL_COMMAND)  # mode 0, vx 0.1: the firmware ends it
    assert outgoing.stream_mode[0] == 0 and outgoing.latched() is not None
    assert heard == [(1, 0), (0, 0)]


def test_the_one_shot_frames_are_the_documented_bytes():
    assert docking_frame(-0.15, 0, 0.1) == command(vx=-150, vz=100, mode=3)
    body = bytes([0x7B, 0x04, 0x01, 0xFF, 0x80, 0x00, 0, 0, 0])
    assert lights_frame((0xFF, 0x80, 0x00)) == body + bytes([xor_all(body), 0x7D])
    assert lights_frame(None) == command(mode=4)
    assert buzzer_frame() == command(mode=0x0F, flag=0xF0)
    with pytest.raises(ValueError):
        lights_frame((256, 0, 0))


def test_the_s_series_controls_show_when_said_or_when_0xfa_frames_came():
    assert not s_series_shown(False, None)
    assert s_series_shown(True, None)
    assert s_series_shown(False, NewestFrame(b"\xfa" + bytes(18), 0.0, 0.0))
