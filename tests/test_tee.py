"""The tee (issue 25.5): watch a chassis while another program drives it.  The chassis is the
simulator on a pty (``sim --pty``'s server, in a thread) or its URL; the clients are what
the vendor's ROS driver and the window would be: programs opening the tee's ptys or its
``socket://`` listener."""
from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time

import pytest

from assistant.exit_status import INTERRUPTED, PORT, SIGNALLED
from assistant.link import LineSettings
from assistant.link.core import PREAMBLE
from assistant.protocol import StreamParser, encode_command
from assistant.sim import SimConfig
from assistant.sim.serve import serve_pty
from assistant.tee import PtyEndpoint, TcpListener, Tee

posix = pytest.mark.skipif(os.name != "posix", reason="ptys are POSIX")
ZERO = encode_command(0.0, 0.0, 0.0)
FORWARD = encode_command(0.2, 0.0, 0.0)
TURN = encode_command(0.0, 0.0, 0.5)


class ServedChassis:
    """The simulated chassis on a pty, in a thread (optionally under a --link name that a
    second one can take over, as a replugged adapter comes back); ``received`` is every byte
    it was sent."""

    def __init__(self, link: str | None = None, config: SimConfig | None = None) -> None:
        self.received = bytearray()
        self.changed = threading.Condition()
        self._ready: list[str] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(
            target=serve_pty, args=(config or SimConfig(stand=True),),
            kwargs={"link": link, "on_ready": self._on_ready, "stop": self._stop,
                    "tap": self._tap}, daemon=True)
        self._thread.start()
        with self.changed:
            assert self.changed.wait_for(lambda: self._ready, 5)
        self.path = link or self._ready[0]

    def _on_ready(self, path: str) -> None:
        with self.changed:
            self._ready.append(path)
            self.changed.notify_all()

    def _tap(self, direction: str, data: bytes) -> None:
        if direction == "tx":
            with self.changed:
                self.received += data
                self.changed.notify_all()

    def wait_received(self, predicate, timeout: float = 10.0) -> None:
        with self.changed:
            assert self.changed.wait_for(lambda: predicate(bytes(self.received)), timeout), \
                bytes(self.received).hex(" ")

    def unplug(self) -> None:
        self._stop.set()
        self._thread.join(5)


def _open(path: str) -> int:
    import termios
    import tty
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    tty.setraw(fd, termios.TCSANOW)
    return fd


def _frames(fd_or_sock, seconds: float) -> int:
    """Uplink frames a client reads in ``seconds``."""
    parser = StreamParser()
    count = 0
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        r, _, _ = select.select([fd_or_sock], [], [], left)
        if r:
            data = fd_or_sock.recv(4096) if isinstance(fd_or_sock, socket.socket) \
                else os.read(fd_or_sock, 4096)
            count += parser.feed(data).frame_count
    return count


class RunningTee:
    """A Tee run in a thread (its ``run`` is the main loop), stopped and joined at the end."""

    def __init__(self, tee: Tee) -> None:
        self.tee = tee
        self.said: list[str] = []
        tee.say = self.said.append
        self.result = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run)

    def _run(self) -> None:
        try:
            self.result = self.tee.run()
        except BaseException as e:  # noqa: BLE001 - the test looks at it
            self.error = e

    def __enter__(self) -> "RunningTee":
        self._thread.start()
        assert self.tee.ready.wait(5)
        return self

    def wait_said(self, text: str, timeout: float = 5.0) -> None:
        end = time.monotonic() + timeout
        while not any(text in s for s in self.said):
            assert time.monotonic() < end, self.said
            time.sleep(0.01)

    def __exit__(self, *exc) -> None:
        self.tee.stop()
        self._thread.join(10)
        assert not self._thread.is_alive()


@posix
def test_two_readers_and_a_writer_on_ptys():
    """Every client gets the uplink; the first to write drives the chassis; the other's
    write is refused (dropped, counted, said once); stopping puts zero on the chassis last."""
    chassis = ServedChassis()
    try:
        ptys = [PtyEndpoint(), PtyEndpoint(), PtyEndpoint()]
        fds = []
        try:
            with RunningTee(Tee(LineSettings(chassis.path), ptys)) as running:
                writer, reader1, reader2 = fds = [_open(p.path) for p in ptys]
                running.wait_said(f"{ptys[2].path} opened")
                counts = [_frames(fd, 0.6) for fd in (writer, reader1, reader2)]
                assert all(n >= 5 for n in counts), counts  # 20 frames/s to each of them
                os.write(writer, FORWARD)
                chassis.wait_received(lambda b: FORWARD in b)
                os.write(reader1, TURN)
                os.write(reader1, TURN)
                running.wait_said(f"{ptys[1].path} is read-only")
                time.sleep(0.2)
                assert TURN not in chassis.received
                assert sum(f"{ptys[1].path} is read-only" in s for s in running.said) == 1
                assert _frames(reader2, 0.3) >= 2  # the readers are still served
        finally:  # closed after the stop: the writer is still there, driving, when it comes
            for fd in fds:
                os.close(fd)
        assert running.error is None and running.result.zero_sent
        assert running.result.refused == {ptys[1].path: 2 * len(TURN)}
        # (the chassis's thread takes what the pty holds in its own time)
        chassis.wait_received(lambda b: b.endswith(PREAMBLE + ZERO))
    finally:
        chassis.unplug()


@posix
def test_the_writer_leaving_while_driving_gets_zero_and_frees_the_role():
    chassis = ServedChassis()
    try:
        ptys = [PtyEndpoint(), PtyEndpoint()]
        with RunningTee(Tee(LineSettings(chassis.path), ptys)) as running:
            first = _open(ptys[0].path)
            running.wait_said(f"{ptys[0].path} opened")
            os.write(first, FORWARD)
            chassis.wait_received(lambda b: FORWARD in b)
            os.close(first)  # the ROS driver killed mid-drive
            chassis.wait_received(lambda b: b.endswith(PREAMBLE + ZERO))
            running.wait_said("left while driving: zero sent")
            second = _open(ptys[1].path)
            try:
                running.wait_said(f"{ptys[1].path} opened")
                os.write(second, TURN)  # the role is free again: the next writer drives
                chassis.wait_received(lambda b: b.endswith(TURN))
            finally:
                os.close(second)
    finally:
        chassis.unplug()


@posix
def test_a_named_writer_and_a_tcp_reader_against_the_simulator_url():
    """--writer picks the endpoint: a TCP client writing first is refused, the named pty
    drives; the TCP client still reads every frame."""
    ptys = [PtyEndpoint()]
    listener = TcpListener("127.0.0.1:0")
    tee = Tee(LineSettings("sim://diff"), ptys, [listener], writer=ptys[0].path)
    with RunningTee(tee) as running:
        host, port = listener.endpoint.rsplit(":", 1)
        client = socket.create_connection((host, int(port)), timeout=5)
        fd = _open(ptys[0].path)
        try:
            running.wait_said("connected")
            client.sendall(FORWARD)
            running.wait_said("is read-only")
            assert _frames(client, 0.5) >= 5
            os.write(fd, FORWARD)
            deadline = time.monotonic() + 5
            while tee.result.to_chassis < len(FORWARD):
                assert time.monotonic() < deadline
                time.sleep(0.01)
        finally:
            client.close()
            os.close(fd)
        running.wait_said("left while driving")  # before the stop: the count is fixed
    # the command, the zero when its writer left while driving, the zero at the stop
    assert running.result.to_chassis == len(FORWARD) + 2 * len(PREAMBLE + ZERO)
    assert running.result.zero_sent


# -- every way out, as a program ---------------------------------------------------------------

def _start_tee(chassis_path: str, tmp_path, *extra: str) -> subprocess.Popen:
    env = dict(os.environ, HOME=str(tmp_path), PYTHONPATH=os.getcwd())

    def defaults() -> None:
        for name in ("SIGINT", "SIGTERM", "SIGHUP"):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    return subprocess.Popen([sys.executable, "-m", "assistant", "tee", chassis_path, "--pty", "1",
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, preexec_fn=defaults)


def _drive_through(proc: subprocess.Popen, chassis: ServedChassis) -> int:
    """Open the tee's pty as the ROS driver would and drive forward; the client's fd."""
    path = proc.stdout.readline().strip()
    assert path, proc.stderr.read()
    fd = _open(path)
    deadline = time.monotonic() + 10
    while FORWARD not in chassis.received:  # the tee notices the opened pty within 20 ms
        assert time.monotonic() < deadline, "the command never reached the chassis"
        os.write(fd, FORWARD)
        time.sleep(0.05)
    return fd


@posix
@pytest.mark.parametrize("sig, status", [("SIGINT", INTERRUPTED), ("SIGTERM", SIGNALLED + 15),
                                         ("SIGHUP", SIGNALLED + 1)])
def test_every_signal_puts_zero_on_the_chassis_last(tmp_path, sig, status):
    chassis = ServedChassis()
    proc = _start_tee(chassis.path, tmp_path)
    fd = None
    try:
        fd = _drive_through(proc, chassis)
        proc.send_signal(getattr(signal, sig))
        _, err = proc.communicate(timeout=15)
        assert proc.returncode == status, err
        assert "zero sent to the chassis last" in err
        chassis.wait_received(lambda b: b.endswith(PREAMBLE + ZERO))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
        if fd is not None:
            os.close(fd)
        chassis.unplug()


@posix
def test_the_chassis_port_lost_and_back_gets_zero(tmp_path):
    """The adapter goes away while ROS drives (a pulled cable), comes back under its name
    (the udev link) within --reconnect-for: it is sent zero there, and the tee ends, status 3."""
    link = str(tmp_path / "wheeltec_controller")
    first = ServedChassis(link=link)
    proc = _start_tee(link, tmp_path, "--reconnect-for", "8")
    second = fd = None
    try:
        fd = _drive_through(proc, first)
        first.unplug()
        second = ServedChassis(link=link)
        _, err = proc.communicate(timeout=20)
        assert proc.returncode == PORT, err
        assert "it came back and was sent zero" in err
        second.wait_received(lambda b: b.endswith(PREAMBLE + ZERO))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
        if fd is not None:
            os.close(fd)
        first.unplug()
        if second is not None:
            second.unplug()


@posix
def test_the_chassis_port_lost_for_good_is_said(tmp_path):
    chassis = ServedChassis()
    proc = _start_tee(chassis.path, tmp_path, "--reconnect-for", "0.3")
    fd = None
    try:
        fd = _drive_through(proc, chassis)
        chassis.unplug()
        _, err = proc.communicate(timeout=20)
        assert proc.returncode == PORT, err
        assert "stop it by hand" in err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
        if fd is not None:
            os.close(fd)


def test_bad_input_is_one_line(tmp_path, capsys, monkeypatch):
    from assistant.cli import main
    assert main(["tee", "sim://diff"]) == 2
    assert "nothing to offer" in capsys.readouterr().err
    import assistant.tee.hub as hub
    made = []
    real_init = hub.Tee.__init__

    def keep(self, *a, **k):
        real_init(self, *a, **k)
        made.append(self)
    monkeypatch.setattr(hub.Tee, "__init__", keep)
    assert main(["tee", "sim://diff", "--tcp", "0", "--writer", "/tmp/nope"]) == 2
    assert "--writer '/tmp/nope' is none of the endpoints" in capsys.readouterr().err
    (tee,) = made  # made, then refused: nothing of it is left open
    assert tee._wake_r.fileno() == -1 and tee._wake_w.fileno() == -1
    # a port that does not open, in a program of its own (the exit guards start a thread):
    # the URL itself is bad input, a missing device the port's
    for port, status, words in (("sim://nope", 2, "sim://"),
                                (str(tmp_path / "missing"), PORT, "does not exist")):
        run = subprocess.run([sys.executable, "-m", "assistant", "tee", port, "--tcp", "0"],
                             capture_output=True, text=True, timeout=60,
                             env=dict(os.environ, PYTHONPATH=os.getcwd()))
        assert run.returncode == status and words in run.stderr, run.stderr
        assert run.stdout == ""  # nothing was offered
        assert "Traceback" not in run.stderr


def test_ptys_on_windows_are_refused_with_the_way_that_works(monkeypatch):
    import assistant.tee.cli as tee_cli
    from assistant.cli import build_parser
    args = build_parser().parse_args(["tee", "COM7", "--pty", "1"])
    monkeypatch.setattr(tee_cli.os, "name", "nt")
    with pytest.raises(ValueError, match="on Windows use --tcp"):
        tee_cli.run_tee(args, sys.stdout)


@posix
def test_record_keeps_what_the_writer_sent_and_the_chassis_answered(tmp_path):
    from assistant.capture.format import RX, TX, Capture
    from assistant.tee import TeeRecording
    path = str(tmp_path / "ros.wtcap")
    settings = LineSettings("sim://diff")
    ptys = [PtyEndpoint()]
    tee = Tee(settings, ptys, recording=TeeRecording(path, settings, print))
    with RunningTee(tee) as running:
        fd = _open(ptys[0].path)
        try:
            running.wait_said("opened")
            os.write(fd, FORWARD)
            _frames(fd, 0.4)
        finally:
            os.close(fd)
        running.wait_said("left while driving")
    with Capture(path) as cap:
        records = list(cap.records())
    sent = b"".join(r.data for r in records if r.kind == TX)
    heard = b"".join(r.data for r in records if r.kind == RX)
    assert sent == FORWARD + 2 * (PREAMBLE + ZERO)  # its writer left while driving, the stop
    assert StreamParser().feed(heard).frame_count >= 5


@posix
def test_the_vendor_link_leads_to_the_tee_while_it_runs_and_back_after(tmp_path):
    """tee /dev/wheeltec_controller --link /dev/wheeltec_controller: the ROS launch file's
    port name is kept; the chassis is opened where the link led, and the link is put back."""
    chassis = ServedChassis()
    link = tmp_path / "wheeltec_controller"
    os.symlink(chassis.path, link)
    proc = _start_tee(str(link), tmp_path, "--link", str(link), "--duration", "30")
    fd = None
    try:
        fd = _drive_through(proc, chassis)  # through the link: the tee's pty
        assert os.readlink(link) != chassis.path
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=15)
        assert proc.returncode == SIGNALLED + 15, err
        assert f"the chassis is opened as {os.path.realpath(chassis.path)}" in err
        assert os.readlink(link) == chassis.path
        chassis.wait_received(lambda b: b.endswith(PREAMBLE + ZERO))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=10)
        if fd is not None:
            os.close(fd)
        chassis.unplug()


def test_without_the_posix_only_modules_tcp_still_tees():
    """Windows has no fcntl, termios, tty, os.openpty nor select.poll: the tee imports, says
    ptys are POSIX with the way that works, and tees the simulator over TCP."""
    code = textwrap.dedent("""
        import os, select, socket, sys, threading, time
        import serial  # pyserial's own POSIX back end may have them; ours must not
        for name in ("fcntl", "termios", "tty", "pty"):
            sys.modules[name] = None
        for owner, name in ((os, "openpty"), (select, "poll")):
            if hasattr(owner, name):
                delattr(owner, name)
        import assistant.tee, assistant.tee.cli, assistant.link.held_lines
        from assistant.link import LineSettings
        from assistant.protocol import StreamParser
        from assistant.tee import EndpointError, PtyEndpoint, TcpListener, Tee
        from assistant import url_schemes
        url_schemes.register()  # sim:// (the command line registers it before a tee opens)
        os.name = "nt"
        try:
            PtyEndpoint()
        except EndpointError as e:
            assert "--tcp" in str(e), e
        listener = TcpListener("127.0.0.1:0")
        tee = Tee(LineSettings("sim://diff"), [], [listener], say=lambda text: None)
        thread = threading.Thread(target=tee.run)
        thread.start()
        assert tee.ready.wait(10)
        host, port = listener.endpoint.rsplit(":", 1)
        client = socket.create_connection((host, int(port)), timeout=5)
        parser, frames, end = StreamParser(), 0, time.monotonic() + 10
        while frames < 3 and time.monotonic() < end:
            frames += parser.feed(client.recv(4096)).frame_count
        client.close()
        tee.stop()
        thread.join(10)
        assert frames >= 3 and tee.result.zero_sent, (frames, tee.result)
        print("tees without them")
    """)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60, cwd=os.path.dirname(os.path.dirname(__file__)))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "tees without them"


def test_a_chassis_the_tee_restarted_is_said():
    """The tee's own open restarted the chassis (the simulator with a start-up silence and
    its boot gate): said on stderr, so the ROS user knows why the first 10 s do nothing."""
    listener = TcpListener("127.0.0.1:0")
    with RunningTee(Tee(LineSettings("sim://diff?boot=10&startup=0.8&timescale=4"), [],
                        [listener])) as running:
        running.wait_said("probably restarted as the port opened", timeout=10)
