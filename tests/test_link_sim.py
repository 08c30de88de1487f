"""The link against the simulated chassis: what a person sees with no robot attached, and
the firmware's receiver trap reproduced end to end."""
from __future__ import annotations

import pytest
from peers import LinkRunner, Recorder

from assistant.link import LineSettings, Link, LinkState


def reported(rec: Recorder, name: str = "vx") -> list[float]:
    return [f.values()[name] for f in rec.frames()]


def test_the_simulator_streams_frames_at_its_rate():
    rec = Recorder()
    with LinkRunner(Link(LineSettings("sim://diff?rate=50"), rec)):
        rec.wait_state(LinkState.OPEN)
        rec.wait(lambda r: len(r.frames()) >= 25, timeout=5)
    first = rec.frames()[0].values()
    assert first["flag_stop"] == 0 and first["vx"] == 0
    assert first["az"] == pytest.approx(9.8, abs=0.1)  # gravity on Z at rest


def test_a_command_changes_the_reported_velocity_through_the_ramp():
    rec = Recorder()
    link = Link(LineSettings("sim://mec"), rec)
    with LinkRunner(link):
        rec.wait_state(LinkState.OPEN)
        link.set_command(vx=0.3, vy=-0.1)
        rec.wait(lambda r: any(abs(v - 0.3) < 0.005 for v in reported(r)), timeout=5)
        vx = reported(rec)
        # About 2 m/s²: 0.3 m/s takes ~0.15 s, so at 20 Hz some frames sit on the way up.
        assert any(0.02 < v < 0.28 for v in vx)
        rec.wait(lambda r: any(abs(v + 0.1) < 0.005 for v in reported(r, "vy")), timeout=5)
        link.stop_motion()
        n = len(rec.frames())
        rec.wait(lambda r: len(r.frames()) > n and abs(reported(r)[-1]) < 0.003, timeout=5)


def test_the_receiver_locks_out_of_phase_and_the_preamble_cures_it():
    # 0x7B and six other bytes start a window in the firmware's receiver that ends four bytes
    # into the first command; vx = 123 mm/s puts a 0x7B at byte 4, so every later window
    # starts there and every command is dropped, however long they keep coming.
    for preamble, moves in ((False, False), (True, True)):
        rec = Recorder()
        link = Link(LineSettings("sim://diff"), rec, preamble=preamble)
        with LinkRunner(link):
            rec.wait_state(LinkState.OPEN)
            link.send(b"\x7b\x01\x02\x03\x04\x05\x06")
            link.set_command(vx=0.123)
            n = len(rec.frames())
            rec.wait(lambda r, n=n: len(r.frames()) >= n + 20, timeout=5)  # a full second
            vx = reported(rec)[n:]
        assert (max(vx) == pytest.approx(0.123, abs=0.002)) is moves, (preamble, vx)
