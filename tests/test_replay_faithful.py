"""A replay is the recording (issue 19, point 3): the port lost and back, and every write,
come out of ``replay://`` as the link reported them live, so ``monitor replay://`` prints what
``monitor`` printed (the same gaps, the same rate over the recorded clock)."""
from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest
from wire import MANUAL_UPLINK, STOP_COMMAND, VX02_VZ05_COMMAND

import assistant.link
from assistant.capture import RX, TX, CaptureWriter, make_header
from assistant.cli import _Reporter
from assistant.link import LineSettings, Link, LinkListener
from assistant.traffic import Gap, Received, Sent
from assistant.protocol import StreamParser
from cli_run import run_cli

posix_only = pytest.mark.skipif(os.name != "posix", reason="a pty is the port that is pulled")


@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


class Chassis(threading.Thread):
    """The far end of a pty plays a chassis: the manual's uplink frame at 20 Hz."""

    def __init__(self, peer) -> None:
        super().__init__(daemon=True)
        self.peer, self.stop = peer, threading.Event()

    def run(self) -> None:
        while not self.stop.wait(0.05):
            try:
                self.peer.write(MANUAL_UPLINK)
            except (OSError, TypeError):  # closed by the test
                return

    def __enter__(self):
        self.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.join()


class Lines(threading.Thread):
    """monitor --json's stdout, line by line, for the test to wait on."""

    def __init__(self, stream) -> None:
        super().__init__(daemon=True)
        self.stream, self.lines, self.cond = stream, [], threading.Condition()

    def run(self) -> None:
        for line in self.stream:
            with self.cond:
                self.lines.append(json.loads(line))
                self.cond.notify_all()

    def wait(self, predicate, timeout: float = 20.0) -> None:
        with self.cond:
            assert self.cond.wait_for(lambda: predicate(self.lines), timeout), self.lines[-3:]


def uplinks(lines) -> int:
    return sum(o.get("kind") == "uplink" for o in lines)


@posix_only
def test_a_cable_pulled_while_recording_replays_as_the_same_gap_and_rate(tmp_path):
    from peers import PtyPeer
    path, capture = str(tmp_path / "chassis"), str(tmp_path / "pulled.wtcap")
    first = PtyPeer(link=path)
    second = None
    proc = subprocess.Popen([sys.executable, "-m", "assistant", "monitor", path, "--json",
                             "--record", capture], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, PYTHONPATH=os.getcwd()))
    reader = Lines(proc.stdout)
    reader.start()
    try:
        with Chassis(first):
            reader.wait(lambda lines: uplinks(lines) >= 20)
        first.close()  # the cable is pulled
        time.sleep(0.3)  # (how long it stays out is only the gap's length)
        second = PtyPeer(link=path)  # and plugged in again
        with Chassis(second):
            reader.wait(lambda lines: any(o.get("kind") == "gap" for o in lines))
            before = uplinks(reader.lines)
            reader.wait(lambda lines: uplinks(lines) >= before + 20)
            proc.send_signal(signal.SIGINT)  # Ctrl-C: the summary, then the end
            proc.wait(20)
        reader.join(5)
        err = proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()
        first.close()
        if second is not None:
            second.close()
    live = reader.lines
    assert live[-1]["kind"] == "summary", err
    assert live[-1]["gaps"] == 1 and "reconnected" in err, err

    code, out, err = run_cli("monitor", f"replay://{capture}?speed=0", "--json")
    assert code == 0, err
    replayed = [json.loads(line) for line in out.splitlines()]
    summary = replayed[-1]
    assert summary["gaps"] == live[-1]["gaps"] == 1
    assert summary["rate_hz"] == pytest.approx(live[-1]["rate_hz"], rel=0.01)
    gaps = [[o for o in lines if o["kind"] == "gap"] for lines in (live, replayed)]
    assert [(g["offset"], g["duration"]) for g in gaps[1]] == \
        [(g["offset"], g["duration"]) for g in gaps[0]]
    assert abs(gaps[1][0]["t"] - gaps[0][0]["t"]) < 1e-3
    # and everything else monitor printed, in the same places (Ctrl-C may have come between
    # the recording of the last reads and their printing: those are the replay's last lines)
    strip = lambda lines: [{k: v for k, v in o.items() if k != "t"} for o in lines[:-1]]
    assert strip(replayed)[:len(live) - 1] == strip(live)
    assert {o["kind"] for o in strip(replayed)[len(live) - 1:]} <= {"uplink"}


def test_the_monitor_rate_is_the_same_for_reads_handed_over_together_or_one_by_one():
    """Live, the link hands several reads over at once; a replay gives each recorded read
    alone: the rate is counted from the read each frame came in, so both say the same."""
    reads = [(MANUAL_UPLINK, 10.0 + 0.05 * i + (0.004 if i % 3 else 0.0)) for i in range(40)]

    def rate(groups) -> float:
        reporter = _Reporter(io.StringIO(), as_json=True, show=False)
        parser = StreamParser()
        for group in groups:
            offset = parser.offset
            data = b"".join(d for d, _ in group)
            arrivals, end = [], offset
            for d, mono in group:
                end += len(d)
                arrivals.append((end, mono))
            reporter.on_traffic(Received(1000.0 + group[-1][1], group[-1][1], offset, data,
                                         parser.feed(data), tuple(arrivals)))
        return reporter.rate_hz()

    one_by_one = rate([[r] for r in reads])
    in_threes = rate([reads[i:i + 3] for i in range(0, len(reads), 3)])
    assert in_threes == pytest.approx(one_by_one, rel=1e-9)


def test_the_recording_keeps_the_gap_the_link_reported(tmp_path):
    """The link's Gap runs from before its own hand-over and close to the reopen; the states
    are reported a little inside it.  The "reconnected" event keeps the Gap's own length and
    time, so a replay (and decode) gives the gap monitor printed live."""
    from assistant.capture import EVENT, Capture, Recorder
    from assistant.link import LinkState, LinkStatus

    class FakeLink:
        settings = LineSettings("/dev/ttyFAKE")
        identity = None
        status = LinkStatus(LinkState.OPEN, "/dev/ttyFAKE")
        recorder = None

    link = FakeLink()
    path = str(tmp_path / "gap.wtcap")
    rec = Recorder(path, link=link)
    rec.status(link, LinkStatus(LinkState.OPEN, "/dev/ttyFAKE", reason="115200 8N1"))
    rec.status(link, LinkStatus(LinkState.LOST, "/dev/ttyFAKE", reason="unplugged"))
    before = time.monotonic_ns()
    rec.gap(link, Gap(t_lost=100.0, t_back=102.345678, offset=0))
    after = time.monotonic_ns()
    time.sleep(0.01)  # the status comes later than the Gap
    rec.status(link, LinkStatus(LinkState.OPEN, "/dev/ttyFAKE", reason="reconnected"))
    rec.close()
    with Capture(path) as cap:
        back = [r for r in cap.records() if r.kind == EVENT and r.event["event"] == "reconnected"]
    assert len(back) == 1 and back[0].event["gap_s"] == pytest.approx(2.345678, abs=1e-6)
    assert before <= back[0].mono_ns <= after


# -- the player gives the link what was recorded between the reads -------------------------------

def _session(path: str) -> None:
    """RX every 100 ms for 2 s; commands written at 0.25 s and 0.35 s; the port lost at 1.0 s
    with half a frame read just before, back at 1.3 s; zeros written after the last read."""
    w = CaptureWriter(path, make_header(port="x", mono_ns=10**9, wall_time=5000.0))
    base = 10**9
    ms = 1_000_000
    for i in range(20):
        t = base + i * 100 * ms
        if i == 10:
            w.write(RX, t - 50 * ms, MANUAL_UPLINK[:12])  # cut off by the pull
            w.event(t, "lost", reason="unplugged")
            w.event(t + 300 * ms, "reconnected", device="x", gap_s=0.3)
        w.write(RX, t + (300 * ms if 10 <= i else 0), MANUAL_UPLINK)
        if i in (2, 3):
            w.write(TX, t + 50 * ms, VX02_VZ05_COMMAND)
    for k in range(3):
        w.write(TX, base + 2_500 * ms + k * 50 * ms, STOP_COMMAND)
    w.event(base + 2_700 * ms, "close", reason="closed")
    w.close()


class Collect(LinkListener):
    def __init__(self) -> None:
        self.traffic = []

    def on_traffic(self, item) -> None:
        self.traffic.append(item)


@pytest.mark.parametrize("speed", ["0", "4"])
def test_a_replay_gives_the_writes_and_the_gap_in_their_places(tmp_path, speed):
    path = str(tmp_path / "s.wtcap")
    _session(path)
    got = Collect()
    Link(LineSettings(f"replay://{path}?speed={speed}"), got, zero_on_close=False).run(10)
    sent = [t for t in got.traffic if isinstance(t, Sent)]
    assert [(s.data, s.kind) for s in sent] == [(VX02_VZ05_COMMAND, "command")] * 2 \
        + [(STOP_COMMAND, "zero")] * 3  # the last three after the last read
    assert [round(s.t - 5000.0, 6) for s in sent] == [0.25, 0.35, 2.5, 2.55, 2.6]
    assert [round(s.mono, 6) for s in sent] == [1.25, 1.35, 3.5, 3.55, 3.6]
    gaps = [t for t in got.traffic if isinstance(t, Gap)]
    assert [(round(g.t_lost - 5000, 6), round(g.t_back - 5000, 6)) for g in gaps] == [(1.0, 1.3)]
    # in its place: after the frames read before the pull, before those read after it
    order = [type(t).__name__ for t in got.traffic if not isinstance(t, Received)
             or t.batch.frame_count or t.batch.stray]
    at = order.index("Gap")
    frames = [t for t in got.traffic if isinstance(t, Received) and t.batch.frame_count]
    assert sum(f.t < gaps[0].t_lost for f in frames) == 10
    assert gaps[0].offset == 10 * len(MANUAL_UPLINK) + 12
    assert order[at - 1] == "Received" and order.index("Sent") < at
    # the half frame read before the pull was decided at the pull, as the link did live
    strays = [t for t in got.traffic if isinstance(t, Received) and t.batch.stray]
    assert len(strays) == 1 and round(strays[0].t - 5000, 6) == 1.0
    assert strays[0].batch.stray[0].length == 12
    assert sum(f.batch.frame_count for f in frames) == 20  # none lost to the half frame


def test_a_capture_of_writes_alone_is_replayed_write_by_write(tmp_path):
    """No byte was ever read (a chassis that never answered): the writes still come, in
    order, each with its recorded time."""
    path = str(tmp_path / "quiet.wtcap")
    w = CaptureWriter(path, make_header(port="x", mono_ns=0, wall_time=100.0))
    for i in range(5000):
        w.write(TX, i * 1_000_000, VX02_VZ05_COMMAND)
    w.close()
    got = Collect()
    link = Link(LineSettings(f"replay://{path}?speed=0"), got, zero_on_close=False)
    link.run(20)
    sent = [t for t in got.traffic if isinstance(t, Sent)]
    assert len(sent) == 5000 and [round(s.mono, 6) for s in sent[:3]] == [0.0, 0.001, 0.002]
    assert all(a.mono < b.mono for a, b in zip(sent, sent[1:]))


def test_a_player_that_cannot_be_made_leaves_no_file_open(tmp_path, monkeypatch):
    # the scan's Capture is open when a later step of the Player's making fails: it is closed
    from assistant.capture import replay
    from assistant.capture.format import Capture
    opened: list = []
    real = Capture.__init__

    def track(self, *a, **k):
        real(self, *a, **k)
        opened.append(self)
    monkeypatch.setattr(Capture, "__init__", track)
    monkeypatch.setattr(replay.Player, "_seek_locked",
                        lambda self, t: (_ for _ in ()).throw(ValueError("seek broke")))
    path = str(tmp_path / "s.wtcap")
    _session(path)
    with pytest.raises(ValueError, match="seek broke"):
        replay.Player(path)
    assert opened and all(c._f.closed for c in opened)
