"""Several chassis at once on the command line (issue 23.2): ``monitor PORT PORT ...`` over
two and four ptys, a pulled port, ``monitor --record`` of several ports into one capture,
``sim --count`` and ``verify`` of two ports.

The chassis here are the test's own pty peers writing a known number of distinct frames (each
frame's vx is its number), so that "every frame counted on every port" is exact, not a rate.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from wire import uplink

pytestmark = pytest.mark.skipif(os.name != "posix", reason="ptys are POSIX-only")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FRAMES = 120  # per port, at 100 frames/s


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": ROOT, "PYTHONUNBUFFERED": "1"}


class Monitor:
    """``monitor`` in a subprocess, its stdout lines (JSON) and stderr lines gathered."""

    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "assistant", "monitor", *args],
                                     cwd=ROOT, env=_env(), stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True, encoding="utf-8")
        self.lines: list[dict] = []
        self.errors: list[str] = []
        self.changed = threading.Condition()
        self._readers = [threading.Thread(target=self._read, args=(self.proc.stdout, True),
                                          daemon=True),
                         threading.Thread(target=self._read, args=(self.proc.stderr, False),
                                          daemon=True)]
        for t in self._readers:
            t.start()

    def _read(self, stream, is_out: bool) -> None:
        for line in stream:
            with self.changed:
                if is_out:
                    self.lines.append(json.loads(line))
                else:
                    self.errors.append(line.rstrip("\n"))
                self.changed.notify_all()

    def wait(self, predicate, timeout: float = 60.0, what: str = "") -> None:
        with self.changed:
            ok = self.changed.wait_for(predicate, timeout)
        assert ok, f"timed out waiting for {what}; stderr: {self.errors[-10:]}"

    def opened(self, device: str) -> bool:
        return any(line.endswith(f"open: {device} (115200 8N1)") for line in self.errors)

    def frames(self, port: str) -> list[dict]:
        return [o for o in self.lines if o.get("port") == port and o.get("kind") == "uplink"]

    def summary(self, port: str) -> dict:
        found = [o for o in self.lines if o.get("port") == port and o.get("kind") == "summary"]
        assert len(found) == 1, self.lines[-8:]
        return found[0]

    def interrupt(self) -> int:
        self.proc.send_signal(signal.SIGINT)
        return self.finish()

    @property
    def done(self) -> bool:
        return self.proc.poll() is not None

    def finish(self, timeout: float = 30.0) -> int:
        if self.proc.poll() is None and self.proc.returncode is None:
            try:
                self.proc.wait(0.5)
            except subprocess.TimeoutExpired:
                self.proc.send_signal(signal.SIGINT)  # a test that failed half-way
        try:
            code = self.proc.wait(timeout)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        for t in self._readers:
            t.join(5)
        self.proc.stdout.close()
        self.proc.stderr.close()
        return code


def _feed(peer, count: int, period: float = 0.01) -> threading.Thread:
    """Write ``count`` uplink frames to ``peer`` at 100 frames/s, frame k with vx = k mm/s."""
    def run() -> None:
        start = time.monotonic()
        for k in range(count):
            delay = start + k * period - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            peer.write(uplink(vx=k + 1))
    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


@pytest.fixture(autouse=True)
def no_exit_guards(monkeypatch):
    """The commands run in this process install no signal handlers (the subprocess ones do)."""
    import assistant.link
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


@pytest.fixture
def peers(request):
    from peers import PtyPeer
    made = [PtyPeer() for _ in range(request.param)]
    yield made
    for p in made:
        p.close()


@pytest.mark.parametrize("peers", [2, 4], indirect=True, ids=["two", "four"])
def test_monitor_counts_every_frame_on_every_port(peers, tmp_path):
    ports = [p.device for p in peers]
    record = tmp_path / "all.wtcap"
    mon = Monitor(*ports, "--json", "--no-stop-frame", "--record", str(record))
    try:
        mon.wait(lambda: all(mon.opened(d) for d in ports), what="every port open")
        feeders = [_feed(p, FRAMES) for p in peers]
        for f in feeders:
            f.join(30)
        mon.wait(lambda: all(len(mon.frames(d)) == FRAMES for d in ports), what="every frame")
        code = mon.interrupt()
    finally:
        mon.finish()
    assert code == 0, mon.errors
    for port in ports:
        # every frame, each once, in order: vx k/1000 m/s for k = 1..FRAMES
        assert [round(o["vx"] * 1000) for o in mon.frames(port)] == list(range(1, FRAMES + 1))
        summary = mon.summary(port)
        assert summary["frames"]["uplink"] == FRAMES
        assert summary["bad_checksum"] == 0 and summary["stray_bytes"] == 0
    # the one capture holds every stream: each port's bytes as its peer wrote them
    from assistant.capture import open_capture
    with open_capture(record) as cap:
        assert cap.header["version"] == "2.0"
        assert [s["port"] for s in cap.streams] == ports
    for i in range(len(peers)):
        with open_capture(record, i) as one:
            rx = b"".join(r.data for r in one.records() if r.kind == 1)
        assert rx == b"".join(uplink(vx=k + 1) for k in range(FRAMES))


@pytest.mark.parametrize("peers", [2, 4], indirect=True, ids=["two", "four"])
def test_a_pulled_port_leaves_the_others_counting(peers):
    from peers import Streaming
    ports = [p.device for p in peers]
    mon = Monitor(*ports, "--json", "--no-reconnect", "--no-stop-frame")
    streams = [Streaming(p, uplink(vx=7), period=0.01) for p in peers]
    try:
        mon.wait(lambda: all(mon.opened(d) for d in ports), what="every port open")
        for s in streams:
            s.start()
        mon.wait(lambda: all(len(mon.frames(d)) >= 20 for d in ports), what="frames on all")
        streams[0].stop()
        peers[0].close_master()  # the cable of the first chassis is pulled
        mon.wait(lambda: any(f"lost: {ports[0]}" in e for e in mon.errors), what="lost said")
        with mon.changed:
            before = [len(mon.frames(d)) for d in ports]
        # the others keep being read: 50 more frames each (half a second at 100 frames/s)
        mon.wait(lambda: all(len(mon.frames(d)) >= n + 50 for d, n in zip(ports[1:], before[1:])),
                 what="the others going on")
        code = mon.interrupt()
    finally:
        for s in streams:
            s.stop()
        mon.finish()
    assert code == 3, mon.errors  # a port went away: the worst of them
    for port in ports[1:]:
        assert mon.summary(port)["frames"]["uplink"] >= before[ports.index(port)] + 50
    # the pulled one: what it got before the cable went, nothing after
    assert mon.summary(ports[0])["frames"]["uplink"] == len(mon.frames(ports[0])) < before[0] + 5


def test_one_pulled_port_without_reconnecting_ends_with_status_3():
    """``monitor PORT --no-reconnect``: the port went away and was not waited for, so the
    exit status is 3 (it was 0: Link.run handed back the LOST status its shutdown then made
    CLOSED, and the lost check looked for CLOSED)."""
    from peers import PtyPeer, Streaming
    peer = PtyPeer()
    mon = Monitor(peer.device, "--json", "--no-reconnect", "--no-stop-frame")
    stream = Streaming(peer, uplink(vx=5), period=0.01)
    try:
        mon.wait(lambda: mon.opened(peer.device), what="the port open")
        stream.start()
        mon.wait(lambda: sum(o.get("kind") == "uplink" for o in mon.lines) >= 10,
                 what="frames")
        stream.stop()
        peer.close_master()  # the cable is pulled
        code = mon.proc.wait(30)  # it ends by itself: nothing to wait for
    finally:
        stream.stop()
        mon.finish()
        peer.close()
    assert code == 3, mon.errors
    assert any(f"lost: {peer.device}" in e for e in mon.errors), mon.errors
    assert [o for o in mon.lines if o.get("kind") == "summary"]  # the summary still printed


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 0), (signal.SIGTERM, 128 + 15)],
                         ids=["ctrl-c", "sigterm"])
@pytest.mark.parametrize("peers", [2], indirect=True)
def test_ctrl_c_closes_every_port_with_its_stop_frame(peers, sig, status):
    from peers import Streaming
    from wire import STOP_COMMAND
    ports = [p.device for p in peers]
    mon = Monitor(*ports, "--json")
    streams = [Streaming(p, uplink(vx=3), period=0.01) for p in peers]
    try:
        mon.wait(lambda: all(mon.opened(d) for d in ports), what="every port open")
        for s in streams:
            s.start()
        mon.wait(lambda: all(len(mon.frames(d)) >= 10 for d in ports), what="frames on all")
        mon.proc.send_signal(sig)
        code = mon.finish()
    finally:
        for s in streams:
            s.stop()
        mon.finish()
    assert code == status, mon.errors
    for peer in peers:  # the last bytes on each wire: the stop frame
        assert peer.read_for(0.3).endswith(STOP_COMMAND)
    assert all(mon.summary(d)["frames"]["uplink"] >= 10 for d in ports)


def test_text_lines_carry_a_short_port_tag():
    from cli_run import run_cli
    code, out, err = run_cli("monitor", "sim://diff?rate=50", "sim://mec?rate=50",
                             "--duration", "0.6")
    assert code == 0, err
    lines = out.splitlines()
    assert any(line.startswith("[sim_diff] ") and " uplink " in line for line in lines)
    assert any(line.startswith("[sim_mec] ") and " uplink " in line for line in lines)
    assert [line.split(" ", 1)[0] for line in lines if "summary:" in line] == \
        ["[sim_diff]", "[sim_mec]"]


def test_one_port_prints_as_before():
    """One port: no tag, no ``port`` field (scripts that read monitor's JSON keep working)."""
    from cli_run import run_cli
    code, out, err = run_cli("monitor", "sim://diff?rate=50", "--duration", "0.4", "--json")
    assert code == 0, err
    objs = [json.loads(line) for line in out.splitlines()]
    assert objs and all("port" not in o for o in objs)


def test_a_port_that_cannot_open_leaves_the_other_running():
    from cli_run import run_cli
    code, out, err = run_cli("monitor", "sim://diff?rate=50", "/dev/nonexistent-chassis",
                             "--duration", "0.6", "--no-reconnect")
    assert code == 3, err
    assert "[sim_diff] summary:" in out and "uplink" in out
    assert "/dev/nonexistent-chassis" in err


def test_monitor_of_several_ports_writes_each_ports_text_log_beside_the_one_named(tmp_path):
    from cli_run import run_cli
    log = tmp_path / "log.txt"
    code, out, err = run_cli("monitor", "sim://diff", "sim://mec?rate=50", "--log", str(log),
                             "--duration", "1.0", "--json", "--no-stop-frame")
    assert code == 0, err
    frames = {json.loads(line)["port"]: json.loads(line)["frames"]["uplink"]
              for line in out.splitlines() if json.loads(line)["kind"] == "summary"}
    assert not log.exists()  # the name given is the pattern of each port's own file
    for port, name in (("sim://diff", "sim_diff"), ("sim://mec?rate=50", "sim_mec")):
        lines = (tmp_path / f"log.{name}.txt").read_text(encoding="utf-8").splitlines()
        assert sum(" RX 7B " in line for line in lines) == frames[port] > 0, (port, lines[:3])


def test_monitor_of_several_ports_refuses_a_text_log_it_cannot_write_before_any_port_opens(
        tmp_path):
    from cli_run import run_cli
    code, _, err = run_cli("monitor", "sim://diff", "sim://mec",
                           "--log", str(tmp_path / "gone" / "log.txt"))
    assert code == 2 and "Traceback" not in err and "gone" in err
    assert "open" not in err.split("error:", 1)[0]  # refused before a link ran


def test_sim_count_serves_n_chassis_one_line_each():
    proc = subprocess.Popen([sys.executable, "-m", "assistant", "sim", "--pty", "--count", "3",
                             "--rate", "100"], cwd=ROOT, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        paths = [proc.stdout.readline().strip() for _ in range(3)]
        assert len(set(paths)) == 3 and all(p.startswith("/dev/") for p in paths), paths
        from cli_run import run_cli
        code, out, err = run_cli("monitor", *paths, "--duration", "1.0", "--json",
                                 "--no-stop-frame")
        assert code == 0, err
        counts = {}
        for line in out.splitlines():
            obj = json.loads(line)
            if obj["kind"] == "summary":
                counts[obj["port"]] = obj["frames"]["uplink"]
        assert set(counts) == set(paths) and all(n >= 50 for n in counts.values()), counts
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(20)
        proc.stdout.close()
        proc.stderr.close()
    assert proc.returncode == 0


def test_sim_count_is_checked():
    from cli_run import run_cli
    code, _, err = run_cli("sim", "--pty", "--count", "0")
    assert code == 2 and "--count" in err
    code, _, err = run_cli("sim", "--pty", "--count", "2", "--record", "x.wtcap")
    assert code == 2 and "--record" in err


def test_verify_of_two_ports_gives_two_reports_and_the_worst_status(tmp_path):
    from cli_run import run_cli
    good, flat = "sim://diff", "sim://mec?battery=19"
    code, out, err = run_cli("verify", good, flat, "--setup", "bench",
                             "--json", str(tmp_path / "r.json"))
    assert code == 1, (out, err)  # the flat battery fails; the good one passes
    assert out.count("== sim://") == 2
    blocks = {b.split(" ==\n", 1)[0]: b for b in out.split("== ")[1:]}
    assert " battery " in blocks[flat] and "FAIL" in blocks[flat]
    assert f"{good}: PASS (exit status 0)" in out
    assert f"{flat}: FAIL (exit status 1)" in out
    assert "2 ports: 1 passed; exit status 1" in out
    reports = {p: json.loads((tmp_path / f"r.{n}.json").read_text("utf-8"))
               for p, n in ((good, "sim_diff"), (flat, "sim_mec"))}
    assert reports[good]["verdict"] == "pass" and reports[flat]["verdict"] == "fail"
    # each run its own: its own port in its own report
    assert reports[good]["port"]["url"] == good and reports[flat]["port"]["url"] == flat


def test_verify_of_two_ports_takes_the_port_failure_as_worst(tmp_path):
    from cli_run import run_cli
    code, out, err = run_cli("verify", "sim://mec?battery=19", "/dev/nonexistent-chassis",
                             "--setup", "bench")
    assert code == 3, (out, err)
    assert "exit status 3, the worst of them" in out


def test_verify_of_two_ports_with_a_bad_url_says_it_in_one_line():
    from cli_run import run_cli
    code, out, err = run_cli("verify", "sim://diff", "sim://diff?nonsense=1", "--setup", "bench")
    assert code == 2, (out, err)
    assert "Traceback" not in err and "sim://diff?nonsense=1" in err
    assert "sim://diff: PASS (exit status 0)" in out


def test_ctrl_c_ends_every_verify_run_with_zero_on_each_wire():
    from pty_chassis import Chassis
    from wire import STOP_COMMAND
    with Chassis() as a, Chassis() as b:
        proc = subprocess.Popen([sys.executable, "-m", "assistant", "verify", a.path, b.path,
                                 "--setup", "stand", "--yes", "--model", "diff"], cwd=ROOT,
                                env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        try:
            # both are driving (a velocity frame that is not zero reached each) when Ctrl-C comes
            for c in (a, b):
                c.wait_sent(lambda sent: any(sent[i:i + 11] != STOP_COMMAND and sent[i] == 0x7B
                                             and any(sent[i + 3:i + 9])
                                             for i in range(0, max(0, len(sent) - 10))))
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
        for c in (a, b):
            c.wait_sent(lambda sent: sent.endswith(STOP_COMMAND), timeout=5)
    assert proc.returncode == 130, (out, err)
    assert out.count(": INCOMPLETE (exit status 130)") == 2
    assert "exit status 130, the worst of them" in out
