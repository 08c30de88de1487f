"""What the send pane puts on the wire and when, without a widget or a display: the entry
composed once, Send every armed then started, the entry as it is now, one stream at a time, a
Stop that ends every repeat and piece before the zero.  The timers are the test's: it calls
``repeat_tick``/``piece_tick`` where the pane's QTimers would.  Expected bytes come from
tests/wire.py, never from the encoder."""
from __future__ import annotations

import pytest
from wire import MANUAL_COMMAND, STOP_COMMAND, VX02_VZ05_COMMAND

import assistant.session.send_stream as send_stream
from assistant.link.core import Command
from assistant.protocol.compose import SendEntry, SendMode
from assistant.session.drive import DriveLimits, DriveModel
from assistant.session.drive_stream import DriveStream
from assistant.session.macros import Macro
from assistant.session.outgoing import Outgoing, Source, StopCause
from assistant.session.send_stream import Ended, Note, SendStream

MANUAL = SendEntry(SendMode.FRAME, "7B 00 00 00 64 00 00 00 00")
TURN = SendEntry(SendMode.FRAME, "7B 00 00 00 C8 00 00 01 F4")


class Wire:
    """Everything handed to the link, in order: the send pane's bytes and the drive stream's
    calls (its zero)."""

    def __init__(self) -> None:
        self.events: list[tuple] = []
        self.command = Command()
        self.link = self

    def send(self, data: bytes) -> None:
        self.events.append(("bytes", data))

    def set_command(self, vx=0.0, vy=0.0, vz=0.0, mode=0, flag=0):
        self.events.append(("command", vx, vy, vz))
        self.command = Command(vx, vy, vz, mode, flag)
        return self.command.frame()

    def stop_motion(self, resend=False, mode=None, flag=None):
        self.events.append(("zero", resend))
        self.command = Command()

    def sent(self) -> list[bytes]:
        return [e[1] for e in self.events if e[0] == "bytes"]


@pytest.fixture
def wire() -> Wire:
    return Wire()


@pytest.fixture
def outgoing() -> Outgoing:
    return Outgoing()


@pytest.fixture
def reports() -> list:
    return []


@pytest.fixture
def stream(wire, outgoing, reports) -> SendStream:
    s = SendStream(outgoing, wire.send)
    s.subscribe(reports.append)
    s.set_link_open(True)
    s.set_entry(MANUAL)
    return s


# -- encoded once ---------------------------------------------------------------------------

def test_the_entry_is_composed_once_per_change_not_per_keystroke_or_tick(monkeypatch, wire,
                                                                       outgoing):
    composed = []
    real = send_stream.compose
    monkeypatch.setattr(send_stream, "compose", lambda e: composed.append(e) or real(e))
    s = SendStream(outgoing, wire.send)
    s.set_link_open(True)
    for _ in range(3):  # the pane re-reads the box on every signal: the same entry
        s.set_entry(MANUAL)
    assert s.arm(True) and s.send()
    for _ in range(20):
        s.repeat_tick()
    assert wire.sent() == [MANUAL_COMMAND] * 21
    assert composed == [MANUAL]  # once: the preview's bytes are what goes out
    s.set_entry(TURN)
    s.repeat_tick()
    assert composed == [MANUAL, TURN] and wire.sent()[-1] == VX02_VZ05_COMMAND


def test_a_repeating_macro_is_composed_when_it_starts(monkeypatch, stream, wire):
    composed = []
    real = Macro.composition
    monkeypatch.setattr(Macro, "composition", lambda m: composed.append(m.name) or real(m))
    stream.click_macro(Macro("go", MANUAL, 50))
    for _ in range(10):
        stream.repeat_tick()
    assert composed == ["go"] and wire.sent() == [MANUAL_COMMAND] * 11


# -- what is sent, and when -----------------------------------------------------------------

def test_send_sends_the_entry_once_and_the_moving_frame_is_latched(stream, wire, outgoing,
                                                                  reports):
    assert stream.send()
    assert wire.sent() == [MANUAL_COMMAND]
    assert reports[-1].note is Note.SENT and reports[-1].total == 11
    source, values = outgoing.latched()  # the firmware keeps it: the drive panel says so
    assert source is Source.PACED and values["vx"] == pytest.approx(0.1)
    assert stream.repeat_period_ms is None and not outgoing.busy


def test_nothing_goes_out_on_a_closed_link_or_an_invalid_or_empty_entry(stream, wire):
    stream.set_entry(SendEntry(SendMode.FRAME, "7B 00"))
    assert stream.composition is None and stream.error is not None
    assert not stream.send() and not stream.arm(True)
    stream.set_entry(SendEntry(SendMode.HEX, ""))
    assert not stream.send()
    stream.set_entry(MANUAL)
    stream.set_link_open(False)
    assert not stream.send()
    assert not stream.send_entry(MANUAL)
    assert wire.sent() == []


def test_send_every_is_armed_by_its_tick_and_started_by_send_the_first_one_at_once(
        stream, wire, reports):
    stream.set_interval(40)
    assert stream.arm(True)
    assert wire.sent() == [] and stream.repeat_period_ms is None  # armed only
    assert reports[-1].note is Note.ARMED and reports[-1].count == 40
    stream.send()
    assert wire.sent() == [MANUAL_COMMAND] and stream.repeat_period_ms == 40
    stream.repeat_tick()
    stream.repeat_tick()
    assert len(wire.sent()) == 3 and reports[-1].note is Note.SENT_AGAIN and reports[-1].count == 3
    stream.set_interval(1)  # the box's floor
    assert stream.repeat_period_ms == send_stream.MIN_INTERVAL_MS


def test_each_tick_sends_the_entry_as_it_is_now_and_an_invalid_one_ends_it(stream, wire,
                                                                         reports):
    stream.arm(True)
    stream.send()
    stream.set_entry(SendEntry(SendMode.FRAME, "7B 00 00 00 00 00 00 00 00"))
    stream.repeat_tick()
    assert wire.sent() == [MANUAL_COMMAND, STOP_COMMAND]
    stream.set_entry(SendEntry(SendMode.FRAME, "7B 00 00 00 6G"))
    assert stream.repeat_period_ms is None and not stream.armed
    assert reports[-1].note is Note.REPEAT_ENDED and reports[-1].why is Ended.INVALID
    stream.repeat_tick()  # a tick the timer had queued: nothing
    assert len(wire.sent()) == 2


def test_the_repeat_is_shown_once_not_on_every_tick(stream, outgoing):
    heard = []
    outgoing.subscribe(heard.append)
    stream.arm(True)
    stream.send()
    assert heard and heard[0][0].source is Source.REPEAT
    heard.clear()
    for _ in range(5):
        stream.repeat_tick()
    assert heard == []  # the same activity each tick: the state line is not redrawn
    assert outgoing.get(Source.REPEAT).data == MANUAL_COMMAND
    assert outgoing.get(Source.REPEAT).period_s == pytest.approx(0.1)


def test_unticking_ends_the_boxs_repeat_and_the_closed_link_ends_everything(stream, wire,
                                                                          outgoing, reports):
    stream.arm(True)
    stream.send()
    stream.arm(False)
    assert stream.repeat_period_ms is None and not outgoing.busy
    stream.arm(True)
    stream.send()
    stream.set_link_open(False)
    assert reports[-1].why is Ended.LINK_CLOSED and not reports[-1].stopped
    assert not stream.armed and stream.repeat_period_ms is None and not outgoing.busy
    stream.set_link_open(True)  # reopening does not resume: the robot must not start itself
    stream.repeat_tick()
    assert len(wire.sent()) == 2


# -- one stream at a time -------------------------------------------------------------------

def test_a_macro_takes_the_timer_from_the_box_and_the_box_from_a_macro(stream, wire, reports):
    stream.arm(True)
    stream.send()
    assert stream.click_macro(Macro("turn", TURN, 30))
    assert not stream.armed and stream.macro_name == "turn" and stream.repeat_period_ms == 30
    assert [r.why for r in reports if r.note is Note.REPEAT_ENDED] == [Ended.REPLACED]
    stream.repeat_tick()
    assert wire.sent() == [MANUAL_COMMAND, VX02_VZ05_COMMAND, VX02_VZ05_COMMAND]
    assert stream.arm(True)  # armed while the macro runs: the macro goes on
    stream.repeat_tick()
    assert stream.macro_name == "turn" and len(wire.sent()) == 4
    stream.send()  # the box's repeat: the macro ends, the box stays ticked
    assert stream.macro_name is None and stream.armed and stream.repeat_period_ms == 100
    assert wire.sent()[-1] == MANUAL_COMMAND
    assert stream.click_macro(Macro("turn", TURN, 30))
    assert stream.click_macro(Macro("turn", TURN, 30))  # its second click ends it
    assert reports[-1].why is Ended.CLICKED_AGAIN and reports[-1].name == "turn"
    assert stream.repeat_period_ms is None


def test_unticking_the_box_leaves_a_macros_repeat_running(stream, wire):
    stream.click_macro(Macro("turn", TURN, 30))
    stream.arm(True)
    stream.arm(False)
    assert stream.macro_name == "turn" and stream.repeat_period_ms == 30
    stream.set_interval(500)  # the box's interval is not the macro's
    assert stream.repeat_period_ms == 30
    stream.repeat_tick()
    assert wire.sent() == [VX02_VZ05_COMMAND] * 2


def test_a_macro_edited_or_removed_ends_its_repeat_renamed_it_goes_on(stream):
    stream.click_macro(Macro("turn", TURN, 30))
    stream.rename_macro("turn", Macro("spin", TURN, 30))
    assert stream.macro_name == "spin"
    stream.end_macro(Ended.MACRO_CHANGED, ("other",))
    assert stream.macro_name == "spin"
    stream.end_macro(Ended.MACRO_CHANGED, ("spin", None))
    assert stream.macro_name is None and stream.repeat_period_ms is None


def test_a_file_ends_a_repeat_and_goes_in_pieces_that_nothing_interleaves(stream, wire,
                                                                         outgoing, reports):
    stream.baud = 9600  # 19 bytes a 20 ms gap: MIN_PIECE is 16
    stream.arm(True)
    stream.send()
    data = bytes(range(100))
    assert stream.send_file("f.bin", lambda: data)
    assert reports[0].note is Note.ARMED
    assert [r.why for r in reports if r.note is Note.REPEAT_ENDED] == [Ended.FILE]
    assert stream.piece_gap_ms == 20 and stream.sending_file
    assert not stream.arm(True) and not stream.send()  # nothing else while it goes
    assert stream.click_macro(Macro("turn", TURN, 30)) is False
    assert reports[-1].note is Note.BUSY
    assert outgoing.get(Source.FILE).done == 19
    while stream.transmission is not None:
        stream.piece_tick()
    assert b"".join(wire.sent()[1:]) == data
    assert reports[-1].note is Note.FILE_SENT and reports[-1].name == "f.bin"
    assert stream.piece_gap_ms is None and not outgoing.busy


def test_a_file_that_cannot_be_had_is_never_read_on_a_closed_link(stream, wire):
    read = []
    stream.set_link_open(False)
    assert not stream.send_file("f", lambda: read.append(1) or b"x")
    assert read == []
    stream.set_link_open(True)
    assert not stream.send_file("f", lambda: None)  # the pane said why
    assert wire.sent() == []


def test_a_character_delay_spreads_each_repeat_out_and_skips_ticks_meanwhile(stream, wire):
    stream.character_delay_ms = 5
    stream.arm(True)
    stream.send()
    assert stream.piece_gap_ms == 5 and wire.sent() == [MANUAL_COMMAND[:1]]
    stream.repeat_tick()  # the last one is still going out byte by byte: skipped
    assert stream.count == 1
    for _ in range(10):
        stream.piece_tick()
    assert b"".join(wire.sent()) == MANUAL_COMMAND and stream.transmission is None
    stream.repeat_tick()
    assert stream.count == 2 and wire.sent()[-1] == MANUAL_COMMAND[:1]


# -- Stop: everything ends, then the zero ------------------------------------------------------

def drive_over(wire: Wire, outgoing: Outgoing) -> DriveStream:
    drive = DriveStream(wire, outgoing, DriveModel("mec", DriveLimits(1.0, 2.0)))
    drive.link_up()
    return drive


@pytest.mark.parametrize("cause", [StopCause.STOP, StopCause.TYPED_SPACE])
def test_stop_ends_the_repeat_before_the_zero_and_no_tick_follows_it(stream, wire, outgoing,
                                                                     reports, cause):
    drive = drive_over(wire, outgoing)
    stream.arm(True)
    stream.send()
    stream.repeat_tick()
    drive.stop(cause)
    assert wire.events[-1] == ("zero", True)  # zero last, resent: the firmware kept MANUAL
    assert reports[-1].note is Note.REPEAT_ENDED and reports[-1].why is cause
    assert reports[-1].stopped
    assert not stream.armed and stream.repeat_period_ms is None
    assert not outgoing.busy and outgoing.latched() is None
    stream.repeat_tick()  # a tick the timer had queued before the stop
    assert wire.events[-1] == ("zero", True)


def test_stop_cancels_a_file_and_a_paced_entry_and_says_how_far_it_got(stream, wire, outgoing,
                                                                      reports):
    drive = drive_over(wire, outgoing)
    assert stream.send_file("f.bin", lambda: bytes(1000))
    stream.piece_tick()
    drive.stop(StopCause.STOP)
    assert reports[-1].note is Note.CANCELLED and reports[-1].why is StopCause.STOP
    assert (reports[-1].sent, reports[-1].total) == (460, 1000) and reports[-1].stopped
    assert stream.piece_gap_ms is None
    stream.piece_tick()
    assert wire.events[-1][0] == "zero"
    stream.character_delay_ms = 200
    stream.send()
    drive.stop(StopCause.STOP)
    assert stream.transmission is None and wire.events[-1][0] == "zero"
    assert wire.sent()[-1] == MANUAL_COMMAND[:1]


def test_a_closed_link_during_a_file_ends_it_with_how_far_it_got(stream, reports):
    stream.send_file("f.bin", lambda: bytes(1000))
    stream.set_link_open(False)
    assert reports[-1].note is Note.CANCELLED and reports[-1].why is StopCause.LINK_LOST
    assert not reports[-1].stopped and stream.transmission is None
