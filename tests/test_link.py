"""The serial link over real pty pairs and loop://: reading, timestamps, the command stream,
the zero frames that keep a robot from running away, losing the port and getting it back."""
from __future__ import annotations

import errno
import os
import time

import pytest
from peers import LinkRunner, PtyPeer, Recorder, Streaming
from wire import MANUAL_UPLINK, STOP_COMMAND, command, uplink

from assistant.link import LineSettings, Link, LinkState, PortOpenError, describe_open_error
from assistant.traffic import Gap, Received
from assistant.link.line import open_port

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")


def frames_in(data: bytes, frame: bytes) -> int:
    return data.count(frame)


def test_frames_written_by_the_peer_decode_with_host_timestamps(peer):
    rec = Recorder()
    with LinkRunner(Link(LineSettings(peer.path), rec)):
        rec.wait_state(LinkState.OPEN)
        t0 = time.time()
        for vx in (155, -155, 1000):
            peer.write(uplink(vx=vx, battery_mv=23431))
        peer.write(MANUAL_UPLINK)
        rec.wait(lambda r: len(r.frames()) == 4)
        t1 = time.time()
    got = rec.frames()
    assert [round(f.values()["vx"], 3) for f in got] == [0.155, -0.155, 1.0, 0.155]
    assert got[3].values()["battery"] == pytest.approx(23.431)
    assert [f.offset for f in got] == [0, 24, 48, 72]
    stamps = [item.t for item in rec.traffic if hasattr(item, "batch") and item.batch]
    assert all(t0 - 0.01 <= t <= t1 + 0.01 for t in stamps)
    assert stamps == sorted(stamps)


def test_a_boot_banner_shows_up_as_stray_text_when_the_line_goes_quiet(peer):
    rec = Recorder()
    with LinkRunner(Link(LineSettings(peer.path), rec)):
        rec.wait_state(LinkState.OPEN)
        peer.write(b"WHEELTEC C50X v2.1\r\n")
        # No frame follows: the link decides the open stray run once the line is idle.
        rec.wait(lambda r: any(e.kind == "stray" for t in r.traffic if hasattr(t, "batch")
                               for e in t.batch.events()), timeout=3)
    strays = [e for t in rec.traffic if hasattr(t, "batch") for e in t.batch.events()]
    assert b"".join(e.data for e in strays) == b"WHEELTEC C50X v2.1\r\n"


def test_a_command_is_streamed_at_the_rate_and_zero_ends_it(peer):
    rec = Recorder()
    link = Link(LineSettings(peer.path), rec, command_rate=20)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        frame = link.set_command(vx=0.1)
        assert frame == command(vx=100)
        got = peer.read_for(1.0)
        n = frames_in(got, command(vx=100))
        assert 14 <= n <= 26, n  # 20 per second; generous, the machine is shared
        assert len(got) == 11 * n  # nothing else on the wire
        link.stop_motion()
        after = peer.read_for(0.6)
        # A frame already on its way may precede it; then zero, repeated a few times, then
        # silence: nothing non-zero any more.
        late = after[:after.index(STOP_COMMAND)]
        assert late in (b"", command(vx=100))
        after = after[len(late):]
        assert after == STOP_COMMAND * (len(after) // 11)
        assert 2 <= len(after) // 11 <= 4
        assert peer.read_for(0.3) == b""


def test_in_recharge_mode_every_streamed_frame_keeps_the_mode_and_a_stop_is_mode_0(peer):
    rec = Recorder()
    link = Link(LineSettings(peer.path), rec, command_rate=50)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        link.set_command(vx=0.1, mode=1)
        peer.read_until(lambda b: b.count(command(vx=100, mode=1)) >= 3)
        link.stop_motion()  # the deadman's zero: no motion, recharge stays on
        zeros = peer.read_until(lambda b: b.count(command(mode=1)) >= 3)
        assert command(mode=0) not in zeros
        link.set_command(vz=0.2, mode=1)
        link.set_command(mode=1)  # a zero velocity set directly: its zeros keep the mode too
        peer.read_until(lambda b: b.count(command(mode=1)) >= 3)
        assert peer.read_for(0.15) == b""  # the zeros end: nothing streams at rest
        link.stop_motion(resend=True, mode=0)  # Stop: zero, and docking ends
        stop = peer.read_until(lambda b: b.count(STOP_COMMAND) >= 3)
        assert stop == STOP_COMMAND * 3
    wire = bytes(peer.received)
    frames = [wire[i:i + 11] for i in range(0, len(wire), 11)]
    assert all(f[1] == 1 for f in frames[:frames.index(STOP_COMMAND)])
    assert wire.endswith(STOP_COMMAND)  # and the close's own zero is plain too


def test_zero_is_the_last_frame_on_the_wire_after_close(peer):
    rec = Recorder()
    link = Link(LineSettings(peer.path), rec)
    runner = LinkRunner(link)
    with runner:
        rec.wait_state(LinkState.OPEN)
        link.set_command(vx=0.3, vz=0.5)
        peer.read_until(lambda b: command(vx=300, vz=500) in b)
    rest = peer.read_for(0.2)
    wire = peer.received
    assert wire.endswith(STOP_COMMAND), rest.hex(" ")
    assert rec.statuses[-1].state == LinkState.CLOSED


def test_zero_is_sent_on_close_even_if_nothing_was_driven(peer):
    rec = Recorder()
    with LinkRunner(Link(LineSettings(peer.path), rec)):
        rec.wait_state(LinkState.OPEN)
    assert peer.read_for(0.2) == STOP_COMMAND


def test_no_stop_frame_for_devices_that_are_not_a_chassis(peer):
    rec = Recorder()
    with LinkRunner(Link(LineSettings(peer.path), rec, zero_on_close=False)):
        rec.wait_state(LinkState.OPEN)
    assert peer.read_for(0.2) == b""


def test_the_preamble_puts_nine_zero_bytes_before_every_command_frame(peer):
    rec = Recorder()
    link = Link(LineSettings(peer.path), rec, preamble=True)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        link.set_command(vx=0.123)
        got = peer.read_until(lambda b: len(b) >= 60)
    unit = bytes(9) + command(vx=123)
    assert got[:60] == unit * 3


def test_raw_bytes_go_out_exactly_as_given_and_are_reported_as_sent(peer):
    rec = Recorder()
    link = Link(LineSettings(peer.path), rec, zero_on_close=False)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        link.send(b"\x7b\x00\x00\x00\x64\x00\x00\x00\x00\x1f\x7d")
        got = peer.read_until(lambda b: len(b) >= 11)
    assert got == bytes.fromhex("7B 00 00 00 64 00 00 00 00 1F 7D")
    assert [(s.kind, s.data) for s in rec.sent()] == [("raw", got)]


def test_a_value_no_chassis_can_take_is_refused_before_anything_is_sent(peer):
    rec = Recorder()
    link = Link(LineSettings(peer.path), rec, zero_on_close=False)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        with pytest.raises(ValueError):
            link.set_command(vx=4.0)
        with pytest.raises(ValueError):
            link.set_command(vx=float("nan"))
        assert peer.read_for(0.2) == b""


def test_pulling_the_cable_gives_lost_then_the_same_path_reconnects_with_zero(tmp_path):
    path = str(tmp_path / "wheeltec_controller")
    first = PtyPeer(link=path)
    rec = Recorder()
    link = Link(LineSettings(path), rec)
    second = None
    try:
        with LinkRunner(link):
            rec.wait_state(LinkState.OPEN)
            link.set_command(vx=0.2)
            first.read_until(lambda b: command(vx=200) in b)
            first.write(MANUAL_UPLINK)
            rec.wait(lambda r: len(r.frames()) == 1)
            first.close()  # the adapter is gone
            lost = rec.wait_state(LinkState.LOST)
            assert "went away" in lost.reason
            rec.wait_state(LinkState.RECONNECTING)
            time.sleep(0.3)
            second = PtyPeer(link=path)  # it comes back, under a new /dev/pts name
            with Streaming(second, MANUAL_UPLINK):  # and talks like a chassis
                rec.wait(lambda r: r.statuses[-1].state == LinkState.OPEN
                         and "reconnected" in r.statuses[-1].reason)
                # After a reconnect the chassis is told to stand still, not to resume.
                got = second.read_until(lambda b: STOP_COMMAND in b)
                assert command(vx=200) not in got
                rec.wait(lambda r: len(r.frames()) >= 2)
        gaps = [t for t in rec.traffic if isinstance(t, Gap)]
        assert len(gaps) == 1 and gaps[0].duration >= 0.3
        assert gaps[0].offset == 24
        assert rec.frames()[1].offset == 24
        assert second.received.endswith(STOP_COMMAND)
        assert command(vx=200) not in second.read_for(0.1)
    finally:
        first.close()
        if second:
            second.close()


def test_without_reconnect_a_lost_port_ends_the_loop(peer):
    rec = Recorder()
    runner = LinkRunner(Link(LineSettings(peer.path), rec, reconnect=False))
    with runner:
        rec.wait_state(LinkState.OPEN)
        peer.close_master()
        rec.wait_state(LinkState.CLOSED)
        runner.thread.join(2)
        assert not runner.thread.is_alive()
    assert [s.state for s in rec.statuses][-2:] == [LinkState.LOST, LinkState.CLOSED]


def test_a_missing_port_is_a_closed_state_with_a_plain_reason(tmp_path):
    rec = Recorder()
    link = Link(LineSettings(str(tmp_path / "ttyUSB9")), rec)
    status = link.run()
    assert status.state == LinkState.CLOSED and status.failure == "missing"
    assert "does not exist" in status.reason and "plugged" in status.reason


@pytest.mark.parametrize("code, reason, words", [
    (errno.EACCES, "permission", ("dialout", "usermod -aG dialout", "log out")),
    (errno.EBUSY, "busy", ("another program",)),
    (errno.ENOENT, "missing", ("does not exist",)),
])
def test_open_errors_are_said_in_plain_words(code, reason, words, monkeypatch):
    monkeypatch.setattr("sys.platform", "linux")
    import serial
    err = describe_open_error("/dev/ttyUSB0", serial.SerialException(code, os.strerror(code)))
    assert isinstance(err, PortOpenError) and err.reason == reason
    for w in words:
        assert w in str(err)


def test_modem_lines_on_a_pty_are_a_notice_not_a_failure(peer):
    rec = Recorder()
    link = Link(LineSettings(peer.path, dtr=True, rts=False), rec, zero_on_close=False)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        link.set_modem_line("rts", True)
        rec.wait(lambda r: r.notices)
        peer.write(MANUAL_UPLINK)
        rec.wait(lambda r: len(r.frames()) == 1)
    assert "no modem lines" in rec.notices[0]
    assert link.settings.rts is True  # a reconnect opens the port with RTS as the user left it
    assert rec.statuses[-1].state == LinkState.CLOSED


def test_loop_url_reads_back_what_is_sent():
    rec = Recorder()
    link = Link(LineSettings("loop://"), rec, zero_on_close=False)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        link.send(MANUAL_UPLINK * 3)
        rec.wait(lambda r: len(r.frames()) == 3)


def test_line_settings_are_applied_before_the_port_opens(peer):
    port = open_port(LineSettings(peer.path, baud=921600, parity="even", stop_bits=2, data_bits=7))
    try:
        assert (port.baudrate, port.parity, port.stopbits, port.bytesize) == (921600, "E", 2, 7)
    finally:
        port.close()


@pytest.mark.parametrize("kwargs", [dict(baud=0), dict(parity="x"), dict(data_bits=9),
                                    dict(stop_bits=3), dict(flow="dsr")])
def test_bad_line_settings_are_refused_with_the_choices(kwargs):
    with pytest.raises(ValueError):
        LineSettings("/dev/ttyUSB0", **kwargs)


def test_bytes_queued_just_before_close_go_out_before_the_final_zero(peer):
    rec = Recorder()
    link = Link(LineSettings(peer.path), rec)
    runner = LinkRunner(link)
    runner.thread.start()
    rec.wait_state(LinkState.OPEN)
    link.send(b"AT+RESET\r\n")
    runner.stop()  # close() right after: the loop may not have written it yet
    assert peer.read_for(0.2) == b"AT+RESET\r\n" + STOP_COMMAND


def test_a_longer_poll_is_granted_only_while_the_line_is_slow_enough_for_it():
    from assistant.link.core import POLL_S, READ_TARGET_BYTES
    link = Link(LineSettings("loop://"), Recorder())
    link.set_poll_interval(0.3)
    assert link._poll_wait() == POLL_S  # nothing read yet: the rate is not known
    now = 100.0
    link._arrival.update(now, 0)
    for i in range(1, 20):  # 100 frames/s, read every 0.3 s: 720 bytes a read
        link._arrival.update(now + 0.3 * i, 720)
    assert link._arrival.rate == pytest.approx(2400)
    assert link._poll_wait() == 0.3
    link._arrival.update(now + 0.3 * 20, READ_TARGET_BYTES * 4)  # the line speeds up
    assert link._poll_wait() == POLL_S  # believed at once
    link.set_poll_interval(0.05)
    assert link._poll_wait() == 0.05  # shorter than POLL_S is always granted
    link.set_poll_interval(0.3)
    link._arrival.update(now + 100, 720)  # after a silence the rate is unknown again
    assert link._poll_wait() == POLL_S


def test_a_slow_line_and_a_busy_one_on_a_pty_are_both_handed_over_at_the_asked_pace(peer):
    # (a pty is read as its bytes arrive: what gathers waits in the link, not in the kernel's
    # buffer, so the busy line too waits the asked pace; a polled port: the test above)
    import threading

    def feed(frames_per_tick: int, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            peer.write(uplink(vx=1) * frames_per_tick)
            time.sleep(0.01)

    counts = {}
    for name, per_tick in (("slow", 1), ("busy", 5)):  # about 100 and 500 frames/s
        rec = Recorder()
        link = Link(LineSettings(peer.path), rec)
        link.set_poll_interval(0.3)
        with LinkRunner(link):
            rec.wait_state(LinkState.OPEN)
            writer = threading.Thread(target=feed, args=(per_tick, 3.0))
            writer.start()
            writer.join()
            time.sleep(0.4)
        counts[name] = sum(1 for t in rec.traffic if isinstance(t, Received) and t.data)
        assert len(rec.frames()) > 0
    # 3 s: about 10 hand-overs at 0.3 s (30 at POLL_S)
    assert counts["slow"] <= 18, counts
    assert counts["busy"] <= 18, counts


def test_a_taker_that_is_behind_makes_the_link_leave_the_bytes_in_the_port(peer):
    class Behind(Recorder):
        full = True

        def saturated(self) -> bool:
            return self.full

    rec = Behind()
    link = Link(LineSettings(peer.path), rec, command_rate=20)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        link.set_command(vx=0.1)  # commands go out while nothing is read
        peer.write(MANUAL_UPLINK * 10)
        got = peer.read_until(lambda b: b.count(command(vx=100)) >= 3)
        assert got.count(command(vx=100)) >= 3 and rec.frames() == []
        rec.full = False  # caught up: everything that waited in the port arrives, whole
        rec.wait(lambda r: len(r.frames()) == 10)
        link.set_command()


def test_a_frame_cut_by_a_pause_of_the_taker_is_not_given_up_as_stray_bytes(peer):
    # Under a flood on a loaded machine the window falls behind, the link stops reading, and
    # the frame the last read cut in two waited in the parser while its rest waited in the
    # port.  Once the taker caught up, more than IDLE_FLUSH_S had passed since the last byte
    # was read, and the half frame was flushed as stray (2 frames of 100 000 lost as 48 stray
    # bytes): a pause in reading is no silence on the line.
    class Behind(Recorder):
        full = False

        def saturated(self) -> bool:
            return self.full

    from assistant.link import core
    rec = Behind()
    link = Link(LineSettings(peer.path), rec)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        peer.write(MANUAL_UPLINK + MANUAL_UPLINK[:12])  # one frame and half of the next
        rec.wait(lambda r: len(r.frames()) == 1)
        rec.full = True  # the taker falls behind
        time.sleep(0.1)  # the link has seen it (it looks every SATURATED_WAIT_S)
        peer.write(MANUAL_UPLINK[12:] + MANUAL_UPLINK)
        time.sleep(3 * core.IDLE_FLUSH_S)
        rec.full = False
        rec.wait(lambda r: len(r.frames()) == 3)
    strays = [e for t in rec.traffic if isinstance(t, Received) for e in t.batch.events()
              if getattr(e, "kind", "") == "stray"]
    assert strays == [] and len(rec.frames()) == 3
