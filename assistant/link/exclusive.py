"""One program per port: a device path is opened so that no second program shares it (the
kernel would split the bytes between them), and when another program has it, which one.

On POSIX a tty path is opened with an flock (pyserial's ``exclusive``; two copies of the
assistant refuse each other), the UUCP lock file ``LCK..<name>`` that CuteCom, minicom and
QSerialPort keep is honoured and kept for them in turn, and a real serial device gets
TIOCEXCL (what CuteCom sets), so a later open by a tool that takes no lock fails with EBUSY.
Windows opens COM ports exclusively already.  The holder is found in ``/proc/locks``, the lock
file and ``/proc/*/fd`` (Linux); where none of them says, the message stays generic.
Qt-free; every POSIX-only name is imported where it is used.
"""
from __future__ import annotations

import errno
import os
import socket
import struct
import sys
from dataclasses import dataclass

import serial

# Where the lock files live (QSerialPort and lockdev look in these, in this order); the first
# writable one gets ours.
LOCK_DIRS = ("/run/lock", "/var/lock", "/var/lock/lockdev", "/var/spool/locks",
             "/var/spool/uucp")
PROC = "/proc"
TIOCGEXCL = 0x80045440  # Linux, _IOR('T', 0x40, int): is TIOCEXCL set on this tty?
PTY_SLAVE_MAJORS = range(136, 144)  # Unix98 pty slaves (Linux)
BUSY_ERRNOS = {errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK}


@dataclass(frozen=True)
class Holder:
    """A process that has the port: its PID and the name a person knows it by."""
    pid: int
    name: str

    @property
    def is_self(self) -> bool:
        return self.pid == os.getpid()

    def __str__(self) -> str:
        return f"{self.name} (PID {self.pid})"


def _lock_names(device: str) -> list[str]:
    """``LCK..`` names a tool may have used for ``device``: QSerialPort and lockdev use the
    path without /dev/, slashes as underscores (``LCK..ttyUSB0``, ``LCK..pts_3``); the name
    as given and the device a symlink points to can differ."""
    names = []
    for path in (device, os.path.realpath(device)):
        name = path[5:] if path.startswith("/dev/") else os.path.basename(path)
        name = "LCK.." + name.replace("/", "_")
        if name not in names:
            names.append(name)
    return names


def _read_lock_pid(path: str) -> int | None:
    try:
        with open(path, "rb") as f:
            data = f.read(128)
    except OSError:
        return None
    if len(data) == 4 and not data.strip().isdigit():  # the old binary UUCP form
        return struct.unpack("=i", data)[0]
    words = data.split()
    try:
        return int(words[0]) if words else None
    except ValueError:
        return None


def pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's, and alive
    except OSError:
        return False
    return True


def lock_file_holder(device: str, lock_dirs: tuple[str, ...] | None = None) -> Holder | None:
    """The live process (not this one) whose UUCP lock file claims ``device``, if any; a lock
    file whose process is gone is stale and claims nothing."""
    for directory in LOCK_DIRS if lock_dirs is None else lock_dirs:
        for name in _lock_names(device):
            pid = _read_lock_pid(os.path.join(directory, name))
            if pid is not None and pid != os.getpid() and pid_alive(pid):
                return Holder(pid, program_name(pid))
    return None


class LockFile:
    """Our own ``LCK..<name>`` while the port is open (QLockFile's format, which UUCP tools read
    too: PID, program, host), so CuteCom is told the port is taken even when it runs as root,
    where TIOCEXCL does not stop it.  Best effort: no writable lock directory, no lock file."""

    def __init__(self, path: str) -> None:
        self.path = path

    @classmethod
    def take(cls, device: str, lock_dirs: tuple[str, ...] | None = None) -> "LockFile | None":
        name = _lock_names(device)[-1]  # the real device's name, as CuteCom would pick it
        for directory in LOCK_DIRS if lock_dirs is None else lock_dirs:
            if not os.path.isdir(directory) or not os.access(directory, os.W_OK):
                continue
            path = os.path.join(directory, name)
            for _ in range(2):
                try:
                    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
                except FileExistsError:
                    pid = _read_lock_pid(path)
                    if pid is not None and pid != os.getpid() and pid_alive(pid):
                        return None  # lock_file_holder was asked first; a race: leave it
                    try:
                        os.unlink(path)  # stale (its process is gone), or ours from before
                    except OSError:
                        return None
                    continue
                except OSError:
                    break
                with os.fdopen(fd, "w") as f:
                    f.write(f"{os.getpid()}\nwheeltec-assistant\n{socket.gethostname()}\n")
                return cls(path)
        return None

    def release(self) -> None:
        if _read_lock_pid(self.path) == os.getpid():
            try:
                os.unlink(self.path)
            except OSError:
                pass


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
    return [Holder(pid, program_name(pid, proc)) for pid in seen]


def _is_pty(fd: int, path: str) -> bool:
    try:
        rdev = os.fstat(fd).st_rdev
    except OSError:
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
        holder = lock_file_holder(device)
        if holder is not None:
            raise serial.SerialException(
                errno.EBUSY, f"could not open port {device}: locked by {holder} (a lock file)")
        self._exclusive = True
        try:
            super().open()
        except serial.SerialException as e:
            if e.errno in BUSY_ERRNOS or "exclusively lock" not in str(e):
                raise
            self._exclusive = None  # this device cannot be flocked: open it as it is
            super().open()
        try:
            if os.isatty(self.fd) and not _is_pty(self.fd, device):
                # Root opens a tty another program made exclusive: find that out and back off.
                if _tty_exclusive(self.fd):
                    raise serial.SerialException(
                        errno.EBUSY, f"could not open port {device}: another program holds it "
                                     "exclusively (TIOCEXCL)")
                self._tty_excl = _set_tty_exclusive(self.fd, True)
            self._lock_file = LockFile.take(device)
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
