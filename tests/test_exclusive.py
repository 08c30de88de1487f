"""One program per port: a second program (another copy of the assistant, CuteCom, a script)
is refused the port and told who has it, in plain words; a single open still works."""
from __future__ import annotations

import errno
import io
import json
import os
import shutil
import socket
import subprocess
import sys
import textwrap
import time

import pytest
from peers import LinkRunner, Recorder
from wire import MANUAL_UPLINK

import assistant.link
from assistant.cli import main
from assistant.link import LineSettings, Link, LinkState, PortOpenError
from assistant.link import exclusive, lockfile
from assistant.link.line import open_port

pytestmark = pytest.mark.skipif(os.name != "posix", reason="pty pairs and flock are POSIX")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc is Linux's")


@pytest.fixture(autouse=True)
def private_lock_dir(tmp_path, monkeypatch):
    """Lock files go to a directory of the test's own, never the machine's /run/lock."""
    locks = tmp_path / "lock"
    locks.mkdir()
    monkeypatch.setattr(lockfile, "LOCK_DIRS", (str(locks),))
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)
    return locks


class Holder:
    """Another program holding the port: a script of its own, in a process of its own."""

    def __init__(self, tmp_path, body: str, name: str = "chassis_tool.py") -> None:
        script = tmp_path / name
        script.write_text(textwrap.dedent(body) + "\nprint('held', flush=True)\n"
                          "import sys; sys.stdin.read()\n", encoding="utf-8")
        # The script imports this worktree's assistant even where it is not installed.
        path = os.pathsep.join(filter(None, [ROOT, os.environ.get("PYTHONPATH")]))
        self.proc = subprocess.Popen([sys.executable, str(script)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True,
                                     env=dict(os.environ, PYTHONPATH=path))
        assert self.proc.stdout.readline().strip() == "held"
        self.pid = self.proc.pid

    def release(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(10)
        self.proc.stdout.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def assistant_holding(tmp_path, path: str, lock_dir) -> Holder:
    return Holder(tmp_path, f"""
        from assistant.link import lockfile
        lockfile.LOCK_DIRS = ({str(lock_dir)!r},)
        from assistant.link.line import LineSettings, open_port
        port = open_port(LineSettings({path!r}))
    """)


def cutecom_like_holding(tmp_path, path: str, lock_dir) -> Holder:
    """What CuteCom (QSerialPort) does: a LCK..<name> file with its PID, TIOCEXCL on the tty,
    and no flock."""
    name = "LCK.." + os.path.realpath(path)[5:].replace("/", "_")
    return Holder(tmp_path, f"""
        import fcntl, os, termios
        fd = os.open({path!r}, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        fcntl.ioctl(fd, termios.TIOCEXCL)
        with open(os.path.join({str(lock_dir)!r}, {name!r}), "w") as f:
            f.write(f"{{os.getpid()}}\\ncutecom\\nlocalhost\\n")
    """, name="cutecom")


@linux_only
def test_a_port_another_program_holds_is_refused_naming_the_program_and_the_fix(
        peer, tmp_path, private_lock_dir):
    with assistant_holding(tmp_path, peer.path, private_lock_dir) as holder:
        rec = Recorder()
        status = Link(LineSettings(peer.path), rec).run(1)
        assert status.state == LinkState.CLOSED and status.failure == "busy"
        assert f"chassis_tool.py (PID {holder.pid})" in status.reason
        assert f"close chassis_tool.py (PID {holder.pid}) or pick another port" in status.reason
        assert not any(s.state == LinkState.OPEN for s in rec.statuses)
    # Once that program has gone, the port is ours.
    rec = Recorder()
    with LinkRunner(Link(LineSettings(peer.path), rec)):
        rec.wait_state(LinkState.OPEN)
        peer.write(MANUAL_UPLINK)
        rec.wait(lambda r: len(r.frames()) == 1)


def test_a_single_open_works_and_a_second_one_in_the_same_program_is_refused(peer):
    first = open_port(LineSettings(peer.path))
    try:
        with pytest.raises(PortOpenError) as refused:
            open_port(LineSettings(peer.path))
        assert refused.value.reason == "busy"
        if sys.platform.startswith("linux"):
            assert "already open in this program" in str(refused.value)
            assert f"PID {os.getpid()}" in str(refused.value)
        peer.write(MANUAL_UPLINK)
        time.sleep(0.05)
        assert first.read(100) == MANUAL_UPLINK  # the one that has it gets every byte
    finally:
        first.close()
    open_port(LineSettings(peer.path)).close()  # closing gave it back


@linux_only
def test_a_port_cutecom_holds_is_refused_even_as_root_and_named(peer, tmp_path, private_lock_dir):
    with cutecom_like_holding(tmp_path, peer.path, private_lock_dir) as holder:
        with pytest.raises(PortOpenError) as refused:
            open_port(LineSettings(peer.path))
        assert refused.value.reason == "busy"
        assert f"cutecom (PID {holder.pid})" in str(refused.value)
        assert "or pick another port" in str(refused.value)
    # CuteCom gone, its lock file left behind: a dead PID claims nothing.
    assert os.listdir(private_lock_dir)
    open_port(LineSettings(peer.path)).close()


def lock_name(path: str) -> str:
    return "LCK.." + os.path.realpath(path)[5:].replace("/", "_")


# Qt's own judgement of a lock file, in a process of its own as CuteCom's QSerialPort makes it:
# QLockFile(path).tryLock(0) (QSerialPort::open does exactly this), optionally after making
# the file older than Qt's 30 s staleLockTime (past it Qt takes any lock for stale, and only
# the owner's flock keeps it from deleting the file).
QT_VIEW = """
import json, os, sys, time
from PySide6.QtCore import QLockFile
path, age = sys.argv[1], float(sys.argv[2])
if age and os.path.exists(path):
    os.utime(path, (time.time() - age, time.time() - age))
info = QLockFile(path).getLockInfo()
lock = QLockFile(path)
took = lock.tryLock(0)
print(json.dumps({"took": took, "error": lock.error().name,
                  "info": list(info) if isinstance(info, tuple) else None}))
lock.unlock()
"""


def qt_view(path, age: float = 0.0) -> dict:
    pytest.importorskip("PySide6.QtCore")
    out = subprocess.run([sys.executable, "-c", QT_VIEW, str(path), str(age)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def qt_holding(tmp_path, path: str, lock_dir) -> Holder:
    """What CuteCom does on Open, through Qt itself: QSerialPort's QLockFile on LCK..<name>
    (held, flocked, Qt's own format), then the tty opened O_NOCTTY with TIOCEXCL."""
    lock = os.path.join(str(lock_dir), lock_name(path))
    return Holder(tmp_path, f"""
        import fcntl, os, termios
        from PySide6.QtCore import QLockFile
        lock = QLockFile({lock!r})
        assert lock.tryLock(0), lock.error()
        fd = os.open({path!r}, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        fcntl.ioctl(fd, termios.TIOCEXCL)
    """, name="cutecom")


@linux_only
def test_our_lock_file_is_what_qt_writes_and_qt_takes_it_for_held_while_the_port_is_open(
        peer, private_lock_dir):
    """Ours first, CuteCom second: QSerialPort's QLockFile must find our lock held, fresh and
    when older than its 30 s staleLockTime, and get the port once we close it."""
    port = open_port(LineSettings(peer.path))
    lock = private_lock_dir / lock_name(peer.path)
    try:
        lines = lock.read_text(encoding="utf-8").splitlines()
        exe = os.path.basename(os.readlink("/proc/self/exe"))
        assert lines[:3] == [str(os.getpid()), exe, socket.gethostname()]  # as QLockFile
        fresh = qt_view(lock)
        assert not fresh["took"] and fresh["error"] == "LockFailedError"
        assert fresh["info"] == [os.getpid(), socket.gethostname(), exe]
        aged = qt_view(lock, age=3600)  # Qt calls it stale now; our flock keeps it
        assert not aged["took"] and lock.exists()
        assert lock.read_text(encoding="utf-8").splitlines()[0] == str(os.getpid())
        with pytest.raises(PortOpenError):  # a second open here leaves the first's lock be
            open_port(LineSettings(peer.path))
        assert not qt_view(lock)["took"]
    finally:
        port.close()
    assert not lock.exists()
    assert qt_view(lock)["took"]


@linux_only
def test_a_port_qt_holds_is_refused_naming_the_holder_and_its_lock_file(
        peer, tmp_path, private_lock_dir):
    """CuteCom first, ours second: a real QLockFile (as QSerialPort keeps it) refuses us, by
    name, with the lock file's path; once it is released the port is ours."""
    pytest.importorskip("PySide6.QtCore")
    lock = private_lock_dir / lock_name(peer.path)
    with qt_holding(tmp_path, peer.path, private_lock_dir) as holder:
        os.utime(lock, (time.time() - 3600,) * 2)  # age does not make a held lock stale
        with pytest.raises(PortOpenError) as refused:
            open_port(LineSettings(peer.path))
        err = str(refused.value)
        assert refused.value.reason == "busy"
        assert f"cutecom (PID {holder.pid})" in err and str(lock) in err
        assert "or pick another port" in err
        assert lock.read_text().splitlines()[0] == str(holder.pid)  # theirs, untouched
    open_port(LineSettings(peer.path)).close()


@pytest.mark.parametrize("pid", ["99999999999999999999", "0", "-7", "12ab", "", "\x00\x01",
                                 "pid_max+1"])
def test_a_lock_file_with_an_impossible_pid_is_stale_and_the_port_opens(
        peer, private_lock_dir, pid):
    if pid == "pid_max+1":
        with open("/proc/sys/kernel/pid_max") if os.path.exists("/proc/sys/kernel/pid_max") \
                else io.StringIO(str(2 ** 31 - 1)) as f:
            pid = str(int(f.read()) + 1)
    lock = private_lock_dir / lock_name(peer.path)
    lock.write_bytes(f"{pid}\nminicom\nvm\n".encode())
    port = open_port(LineSettings(peer.path))
    try:
        assert lock.read_text().splitlines()[0] == str(os.getpid())  # replaced by ours
    finally:
        port.close()


@linux_only
def test_a_lock_whose_pid_now_runs_another_program_is_stale_as_qt_judges_it(
        peer, tmp_path, private_lock_dir):
    """A stale CuteCom lock whose PID now belongs to an unrelated live program: Qt takes the
    port (the name is not the process's executable), and so do we."""
    lock = private_lock_dir / lock_name(peer.path)
    with Holder(tmp_path, "pass", name="process_api.py") as unrelated:
        stale = f"{unrelated.pid}\ncutecom\n{socket.gethostname()}\n"
        lock.write_text(stale, encoding="utf-8")
        assert qt_view(lock)["took"]  # Qt's verdict: stale (it removed the file and locked)
        lock.write_text(stale, encoding="utf-8")
        port = open_port(LineSettings(peer.path))
        try:
            assert lock.read_text().splitlines()[0] == str(os.getpid())
        finally:
            port.close()


@linux_only
def test_a_live_pid_in_a_lock_naming_no_program_refuses_and_names_the_lock_file(
        peer, tmp_path, private_lock_dir):
    """A UUCP lock ("%10d\\n", no program named) of a live process claims the port; the
    message says which file, so a person can delete it when that process is not the holder."""
    lock = private_lock_dir / lock_name(peer.path)
    with Holder(tmp_path, "pass", name="process_api.py") as unrelated:
        lock.write_text(f"{unrelated.pid:>10}\n", encoding="ascii")
        with pytest.raises(PortOpenError) as refused:
            open_port(LineSettings(peer.path))
        err = str(refused.value)
        assert f"process_api.py (PID {unrelated.pid})" in err
        assert f"in the lock file {lock}" in err and f"delete {lock}" in err
    open_port(LineSettings(peer.path)).close()  # its process gone: stale


def test_a_stale_lock_file_of_ours_or_of_a_dead_program_does_not_block(peer, private_lock_dir):
    name = "LCK.." + os.path.realpath(peer.path)[5:].replace("/", "_")
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    (private_lock_dir / name).write_text(f"{dead:>10}\n")  # the UUCP ASCII form
    port = open_port(LineSettings(peer.path))
    port.close()


def test_a_device_that_cannot_be_flocked_still_opens(peer, monkeypatch, private_lock_dir):
    import serial.serialposix

    def no_flock(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(serial.serialposix.fcntl, "flock", no_flock)  # fcntl's, for all
    port = open_port(LineSettings(peer.path))
    lock = private_lock_dir / lock_name(peer.path)
    try:
        peer.write(MANUAL_UPLINK)
        time.sleep(0.05)
        assert port.read(100) == MANUAL_UPLINK
        # Nor its lock file: kept without the flock, as QLockFile keeps one there.
        assert lock.read_text().splitlines()[0] == str(os.getpid())
    finally:
        port.close()
    assert not lock.exists()


def test_urls_are_not_locked_and_open_twice():
    first = open_port(LineSettings("sim://diff"))
    second = open_port(LineSettings("sim://diff"))
    first.close()
    second.close()


@linux_only
def test_two_copies_of_the_assistant_do_not_share_a_port(peer, tmp_path, private_lock_dir):
    """The real command line, twice: the second `monitor` exits 3 and names the first."""
    exe = shutil.which("wheeltec-assistant", path=os.path.dirname(sys.executable))
    argv = [exe] if exe else [sys.executable, "-m", "assistant"]
    env = dict(os.environ)
    first = subprocess.Popen(argv + ["monitor", peer.path, "--duration", "20"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert "open:" in first.stderr.readline()
        second = subprocess.run(argv + ["monitor", peer.path, "--duration", "2"],
                                capture_output=True, text=True, timeout=30, env=env)
        assert second.returncode == 3
        err = second.stderr
        assert "Traceback" not in err
        name = "wheeltec-assistant" if exe else "python"
        assert f"error: {peer.path} is in use by" in err
        assert f"(PID {first.pid})" in err and name in err
        assert "or pick another port" in err
    finally:
        first.terminate()
        first.wait(10)
        first.stderr.close()


@linux_only
def test_monitor_on_a_held_port_says_who_holds_it_and_fails(peer, tmp_path, private_lock_dir,
                                                            capsys):
    with assistant_holding(tmp_path, peer.path, private_lock_dir) as holder:
        assert main(["monitor", peer.path, "--duration", "1"], out=io.StringIO()) == 3
    err = capsys.readouterr().err
    assert f"is in use by chassis_tool.py (PID {holder.pid})" in err
    assert "Traceback" not in err


@linux_only
def test_tiocexcl_is_read_back_and_cleared_on_close(peer):
    import fcntl
    import termios
    fd = os.open(peer.path, os.O_RDWR | os.O_NOCTTY)
    try:
        assert not exclusive._tty_exclusive(fd)
        fcntl.ioctl(fd, termios.TIOCEXCL)
        assert exclusive._tty_exclusive(fd)
        assert exclusive._set_tty_exclusive(fd, False)
        assert not exclusive._tty_exclusive(fd)
    finally:
        os.close(fd)


def test_the_lock_file_holder_and_program_name_come_from_the_lock_file_and_proc(
        tmp_path, private_lock_dir):
    with Holder(tmp_path, "pass", name="minicom") as holder:
        (private_lock_dir / "LCK..ttyUSB7").write_text(f"{holder.pid}\n")
        found = exclusive.lock_file_holder("/dev/ttyUSB7")
        assert found is not None and found.pid == holder.pid
        if sys.platform.startswith("linux"):
            assert found.name == "minicom"
        assert exclusive.lock_file_holder("/dev/ttyUSB8") is None


@linux_only
def test_a_busy_tty_with_no_lock_is_blamed_on_the_processes_that_have_it_open(peer, tmp_path):
    """EBUSY from a tty a program made exclusive (TIOCEXCL stops anyone but root) with no lock
    file: the holder is found among the processes with the device open (/proc/*/fd)."""
    import serial
    with Holder(tmp_path, f"""
        import os
        fd = os.open({peer.path!r}, os.O_RDWR | os.O_NOCTTY)
    """, name="screen") as holder:
        names = [(h.pid, h.name) for h in exclusive.holders_of(peer.path)]
        assert (holder.pid, "screen") in names
        assert names[-1][0] == os.getpid()  # this process (the pty's far end) is named last
        err = assistant.link.describe_open_error(
            peer.path, serial.SerialException(errno.EBUSY, "Device or resource busy"))
        assert err.reason == "busy" and f"screen (PID {holder.pid})" in str(err)
