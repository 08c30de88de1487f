"""One program per port: a device path is opened so that no second program shares it (the
kernel would split the bytes between them), and when another program has it, which one.

On POSIX a tty path is opened with an flock (pyserial's ``exclusive``; two copies of the
assistant refuse each other), the UUCP lock file ``LCK..<name>`` that CuteCom, minicom and
QSerialPort keep is honoured and kept for them in turn, and a real serial device gets
TIOCEXCL (what CuteCom sets), so a later open by a tool that takes no lock fails with EBUSY.
Root passes TIOCEXCL, so against CuteCom run as root the lock file is all there is: it is
written and judged as Qt does (``lockfile``), and taken before the device is opened.
Windows opens COM ports exclusively already.  The holder is found in ``/proc/locks``, the lock
file and ``/proc/*/fd`` (Linux); where none of them says, the message stays generic.
Qt-free; every POSIX-only name is imported where it is used.
"""
from __future__ import annotations

import dataclasses
import errno
import os
import struct
import sys

import serial

from . import lockfile
from .lockfile import BUSY_ERRNOS, LockFile

PROC = "/proc"
TIOCGEXCL = 0x80045440  # Linux, _IOR('T', 0x40, int): is TIOCEXCL set on this tty?
PTY_SLAVE_MAJORS = range(136, 144)  # Unix98 pty slaves (Linux)


@dataclasses.dataclass(frozen=True)
class Holder:
    """A process that has the port: its PID, the name a person knows it by and, when a lock
    file is how it was found, that file; ``certain`` when more than the PID written in it says
    so (the file or the device is flocked by it), else the file may be a stale one to delete."""
    pid: int
    name: str
    lock_file: str | None = None
    certain: bool = False

    @property
    def is_self(self) -> bool:
        return self.pid == os.getpid()

    def __str__(self) -> str:
        return f"{self.name} (PID {self.pid})" if self.pid > 0 else self.name


def lock_file_holder(device: str, lock_dirs: tuple[str, ...] | None = None) -> Holder | None:
    """The live process (not this one) whose lock file claims ``device``, if any; a lock
    file whose process is gone, whose PID cannot be, or whose PID now runs another program
    is stale and claims nothing (``lockfile``)."""
    claim = lockfile.claim_of(device, lock_dirs)
    if claim is None:
        return None
    name = program_name(claim.pid) if claim.pid > 0 else "a program"
    return Holder(claim.pid, name, claim.path, claim.certain)


def program_name(pid: int, proc: str = PROC) -> str:
    """What a person calls the process: ``cutecom``, ``wheeltec-assistant``, ``python3
    script.py``; ``PID n`` alone when it cannot be read."""
    try:
        with open(os.path.join(proc, str(pid), "cmdline"), "rb") as f:
            argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
    except OSError:
        argv = []
    if argv:
        exe = os.path.basename(argv[0])
        if exe.startswith("python") and len(argv) > 1:
            if argv[1] == "-m" and len(argv) > 2:
                return f"{exe} -m {argv[2]}"
            if not argv[1].startswith("-"):
                return os.path.basename(argv[1])
        return exe
    try:
        with open(os.path.join(proc, str(pid), "comm"), encoding="utf-8",
                  errors="replace") as f:
            return f.read().strip() or f"PID {pid}"
    except OSError:
        return "a program"


def _flock_owners(st: os.stat_result, proc: str) -> list[int]:
    """PIDs holding an flock on the file ``st`` describes, from /proc/locks."""
    want = (os.major(st.st_dev), os.minor(st.st_dev), st.st_ino)
    pids = []
    try:
        with open(os.path.join(proc, "locks"), encoding="ascii", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError:
        return []
    for line in lines:
        parts = line.split()
        if len(parts) < 6 or parts[1] == "->" or parts[1] != "FLOCK":
            continue
        try:
            major, minor, inode = parts[5].split(":")
            key = (int(major, 16), int(minor, 16), int(inode))
            pid = int(parts[4])
        except ValueError:
            continue
        if key == want and pid not in pids:
            pids.append(pid)
    return pids


def _fd_holders(real: str, proc: str) -> list[int]:
    """PIDs with a file descriptor open on ``real``, from /proc/*/fd (only the processes we
    may look into: all of them as root, our own user's otherwise)."""
    pids = []
    try:
        entries = os.listdir(proc)
    except OSError:
        return []
    for entry in entries:
        if not entry.isdigit():
            continue
        fd_dir = os.path.join(proc, entry, "fd")
        try:
            fds = os.listdir(fd_dir)
        except OSError:
            continue
        for fd in fds:
            try:
                if os.readlink(os.path.join(fd_dir, fd)) == real:
                    pids.append(int(entry))
                    break
            except OSError:
                continue
    return pids


def holders_of(device: str, *, proc: str = PROC,
               lock_dirs: tuple[str, ...] | None = None) -> list[Holder]:
    """Who has ``device``: the owners of its flock and of a UUCP lock file (they are who
    refused us); when there are none, every process with it open (a pty's server holds its
    slave too, and is not to be blamed while a claimant is known).  Others first."""
    if os.name != "posix":
        return []
    real = os.path.realpath(device)
    try:
        st = os.stat(real)
    except OSError:
        st = None
    pids = _flock_owners(st, proc) if st is not None and os.path.isdir(proc) else []
    locked = lock_file_holder(device, lock_dirs)
    if locked is not None:
        pids.append(locked.pid)
    if not pids and os.path.isdir(proc):
        pids = _fd_holders(real, proc)
    seen: list[int] = []
    for pid in pids:
        if pid not in seen:
            seen.append(pid)
    seen.sort(key=lambda pid: pid == os.getpid())  # stable: others first, in the order found
    if locked is not None and locked.pid in pids[:-1]:  # it flocks the device too
        locked = dataclasses.replace(locked, certain=True)
    return [locked if locked is not None and pid == locked.pid  # it knows its lock file
            else Holder(pid, program_name(pid, proc)) for pid in seen]


def _is_pty(fd: int, path: str) -> bool:
    try:
        rdev = os.fstat(fd).st_rdev
    except (OSError, AttributeError):  # (Windows' stat has no st_rdev)
        return False
    if sys.platform.startswith("linux"):
        return os.major(rdev) in PTY_SLAVE_MAJORS
    return os.path.realpath(path).startswith(("/dev/pts/", "/dev/ttys", "/dev/ttyp"))


def _tty_exclusive(fd: int) -> bool:
    """True when TIOCEXCL is set on the tty (Linux 3.8+ can say; elsewhere False)."""
    if not sys.platform.startswith("linux"):
        return False
    import fcntl
    try:
        out = fcntl.ioctl(fd, TIOCGEXCL, struct.pack("i", 0))
    except OSError:
        return False
    return struct.unpack("i", out)[0] != 0


def _set_tty_exclusive(fd: int, on: bool) -> bool:
    import fcntl
    import termios
    request = getattr(termios, "TIOCEXCL" if on else "TIOCNXCL", None)
    if request is None:
        return False
    try:
        fcntl.ioctl(fd, request)
    except OSError:
        return False
    return True


class ClaimedSerial(serial.Serial):
    """``serial.Serial`` on POSIX, opened so that no other program shares the port: refused
    (SerialException with EBUSY or EAGAIN) when another program holds it; a device that cannot
    be locked (flock unsupported) still opens.  Use only where ``os.name == "posix"``."""

    _lock_file: LockFile | None = None
    _tty_excl = False

    def open(self) -> None:
        device = self.portstr
        # The lock file first, as QSerialPort takes it: PortLocked names who has the port.
        lock = LockFile.take(device)
        try:
            self._exclusive = True
            try:
                super().open()
            except serial.SerialException as e:
                if e.errno in BUSY_ERRNOS or "exclusively lock" not in str(e):
                    raise
                self._exclusive = None  # this device cannot be flocked: open it as it is
                super().open()
        except BaseException:
            if lock is not None:
                lock.release()
            raise
        self._lock_file = lock
        try:
            if os.isatty(self.fd) and not _is_pty(self.fd, device):
                # Root opens a tty another program made exclusive: find that out and back off.
                if _tty_exclusive(self.fd):
                    raise serial.SerialException(
                        errno.EBUSY, f"could not open port {device}: another program holds it "
                                     "exclusively (TIOCEXCL)")
                self._tty_excl = _set_tty_exclusive(self.fd, True)
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        if self._tty_excl and self.fd is not None:
            _set_tty_exclusive(self.fd, False)  # the flag outlives us on a tty others hold
        self._tty_excl = False
        lock, self._lock_file = self._lock_file, None
        if lock is not None:
            lock.release()
        super().close()
