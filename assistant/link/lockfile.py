"""UUCP lock files, ``LCK..<name>``: the one convention every serial tool on Linux shares
(CuteCom through QSerialPort's QLockFile, minicom, lockdev), and the only one that stops a
program run as root, which passes TIOCEXCL.  Ours is written and held as QLockFile holds its
own (Qt's format, the executable's name Qt compares, an flock kept for as long as the port is
open), so Qt neither takes it for stale nor deletes it; theirs is judged as Qt judges it.

What Qt (5.15 and 6) does, and so what this agrees with: QSerialPort::open takes
QLockFile("<dir>/LCK..<name>").tryLock(0) before it opens the device.  A lock file that exists
is "apparently stale" when its PID is gone, when the name on its second line is not the file
name of /proc/PID/exe, when it was written on another boot, or when it is older than 30 s
(staleLockTime); a stale one is deleted only under its flock, so a holder that keeps it
flocked keeps it.  Qt-free; fcntl (POSIX) is imported where it is used.
"""
from __future__ import annotations

import dataclasses
import errno
import os
import socket
import struct
import sys

import serial

# Where the lock files live, in the order QSerialPort (Qt 5.15 and 6, and so CuteCom) tries
# them: it locks in the first it can read that holds the file already or that it can write, so
# ours goes to that one too and a CuteCom of the same user finds it.  All are read.
LOCK_DIRS = ("/var/lock", "/etc/locks", "/var/spool/locks", "/var/spool/uucp", "/tmp",
             "/var/tmp", "/var/lock/lockdev", "/run/lock", "/run/lock/lockdev")
PROC = "/proc"
BUSY_ERRNOS = {errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK}  # "someone has it"
PID_T_MAX = 2 ** 31 - 1  # where the system cannot say its largest PID
MACHINE_ID_FILES = ("/etc/machine-id", "/var/lib/dbus/machine-id")  # QSysInfo's, both orders
BOOT_ID_FILE = "/proc/sys/kernel/random/boot_id"
COMM_LEN = 15  # /proc/PID/comm keeps this much of the program's name (TASK_COMM_LEN - 1)


@dataclasses.dataclass(frozen=True)
class Claim:
    """A lock file that claims a port: the PID in it (0 when only its flock says someone has
    it), where it is, and ``certain`` when it is flocked (its holder is surely there), else
    only the PID says so and the file may be one to delete."""
    pid: int
    path: str
    certain: bool = False

    @property
    def is_self(self) -> bool:
        return self.pid == os.getpid()


@dataclasses.dataclass(frozen=True)
class LockRecord:
    """What a lock file says.  QLockFile (Qt 5.10+) writes "PID\nprogram\nhost\nmachine
    id\nboot id\n", older Qt the first three lines; UUCP tools and lockdev "%10d\n" (minicom
    adds its name and user on that line); very old UUCP four binary bytes.  ``pid`` is None
    when it is unreadable or no process can have it (0, negative, beyond the largest PID)."""
    pid: int | None
    name: str = ""
    boot_id: str = ""


def _first_line(path: str) -> str:
    try:
        with open(path, encoding="ascii", errors="replace") as f:
            return f.readline().strip()
    except OSError:
        return ""


def pid_max() -> int:
    """The largest PID this system hands out (Linux says; elsewhere pid_t's range)."""
    text = _first_line(os.path.join(PROC, "sys", "kernel", "pid_max"))
    return int(text) if text.isdigit() and text.isascii() else PID_T_MAX


def _pid_of(word: str) -> int | None:
    if not (word.isascii() and word.isdigit()):
        return None
    pid = int(word)  # any length: a huge one is impossible, not an overflow
    return pid if 0 < pid <= pid_max() else None


def parse_lock(data: bytes) -> LockRecord:
    if len(data) == 4 and not data.strip().isdigit():  # the old binary UUCP form
        pid = struct.unpack("=i", data)[0]
        return LockRecord(pid if 0 < pid <= pid_max() else None)
    lines = data.decode("utf-8", errors="replace").split("\n")
    first = lines[0].split()
    if not first:
        return LockRecord(None)
    if len(first) > 1:  # minicom's "PID name user" on one line
        return LockRecord(_pid_of(first[0]), first[1])
    name = lines[1].strip() if len(lines) > 1 else ""
    boot_id = lines[4].strip() if len(lines) > 4 else ""
    return LockRecord(_pid_of(first[0]), name, boot_id)


def pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's, and alive
    except (OSError, OverflowError):
        return False
    return True


def executable_name(pid: int | None = None, proc: str = PROC) -> str | None:
    """The file name of the program a process runs, as QLockFile reads it back on Linux (the
    basename of /proc/PID/exe: ``python3.11`` for the assistant run by Python, ``cutecom``);
    None when that cannot be read (someone else's process, no /proc)."""
    try:
        target = os.readlink(os.path.join(proc, "self" if pid is None else str(pid), "exe"))
    except (OSError, ValueError):
        return None
    return os.path.basename(target) or None


def _names_of(pid: int, proc: str = PROC) -> list[str]:
    """Every name the process goes by: its executable's (what Qt compares), the start of it
    the kernel keeps in comm, its command's and its script's."""
    names = []
    exe = executable_name(pid, proc)
    if exe:
        names.append(exe)
    comm = _first_line(os.path.join(proc, str(pid), "comm"))
    if comm:
        names.append(comm)
    try:
        with open(os.path.join(proc, str(pid), "cmdline"), "rb") as f:
            argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
    except OSError:
        argv = []
    names += [os.path.basename(a) for a in argv[:2] if not a.startswith("-")]
    return names


def _pid_reused(record: LockRecord, proc: str = PROC) -> bool:
    """True when the lock's PID now runs a program other than the one the lock names: stale,
    as QLockFile judges it (it compares the name with /proc/PID/exe's).  Judged a little more
    carefully than Qt does: a name that is the process's command or script counts as the same
    program too, and a process whose names cannot be read is taken to be the one."""
    if not record.name or record.pid is None:
        return False  # a UUCP lock names no program: its PID alone claims the port
    names = _names_of(record.pid, proc)
    if not names:
        return False
    recorded = os.path.basename(record.name)
    return not any(recorded == n or (len(n) == COMM_LEN and recorded.startswith(n))
                   for n in names)


def _flock_busy(fd: int) -> bool:
    """True when some open file holds an flock on ``fd``'s file (QLockFile does, for as long
    as it holds the lock; so do we).  Takes and drops the lock at once when it is free."""
    import fcntl
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        return e.errno in BUSY_ERRNOS  # no flock on this file system: it cannot say
    fcntl.flock(fd, fcntl.LOCK_UN)
    return False


def _is_stale(record: LockRecord, proc: str = PROC) -> bool:
    """A lock that nobody flocks claims the port while its process lives and is the program
    it names (and the machine has not been rebooted since), as QLockFile and lockdev agree."""
    if record.pid is None or record.pid == os.getpid():
        return True  # unreadable or impossible; or ours from before (ours are flocked)
    if record.boot_id and _first_line(BOOT_ID_FILE) not in ("", record.boot_id):
        return True
    return not pid_alive(record.pid) or _pid_reused(record, proc)


def _claim(path: str) -> Claim | None:
    """Who a lock file at ``path`` claims the port for, or None (no file, or a stale one).
    A lock file something flocks is held whatever it says."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None  # none; or unreadable, which claims nothing (a QLockFile one is readable)
    try:
        busy = _flock_busy(fd)
        with os.fdopen(os.dup(fd), "rb") as f:
            record = parse_lock(f.read(512))
    finally:
        os.close(fd)
    if busy:
        return Claim(record.pid or 0, path, certain=True)
    if _is_stale(record):
        return None
    return Claim(record.pid, path)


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


def _lock_paths(device: str, lock_dirs: tuple[str, ...] | None) -> list[str]:
    """Every lock file a tool may keep for ``device``, each directory once (/var/lock is
    /run/lock on most systems)."""
    paths, seen = [], set()
    for directory in LOCK_DIRS if lock_dirs is None else lock_dirs:
        real = os.path.realpath(directory)
        if real in seen:
            continue
        seen.add(real)
        paths += [os.path.join(directory, name) for name in _lock_names(device)]
    return paths


def claim_of(device: str, lock_dirs: tuple[str, ...] | None = None) -> Claim | None:
    """The live claim (not this process's) a lock file makes on ``device``, if any."""
    for path in _lock_paths(device, lock_dirs):
        claim = _claim(path)
        if claim is not None and not claim.is_self:
            return claim
    return None


class PortLocked(serial.SerialException):
    """A lock file claims the port for a live program (or for an earlier open of ours)."""

    def __init__(self, device: str, claim: Claim) -> None:
        super().__init__(errno.EBUSY, f"could not open port {device}: locked by PID "
                                      f"{claim.pid} (lock file {claim.path})")
        self.claim = claim


def _lock_contents() -> bytes:
    """What QLockFile writes, so that Qt reads our lock back as one held by a live program:
    the program's name is the executable's file name Qt compares it with (python3.x for the
    assistant run by Python), then host name, machine id and boot id (Qt 5.10+)."""
    name = executable_name() or os.path.basename(sys.executable) or "python"
    machine = next((i for i in map(_first_line, MACHINE_ID_FILES) if i), "")
    return (f"{os.getpid()}\n{name}\n{socket.gethostname()}\n{machine}\n"
            f"{_first_line(BOOT_ID_FILE)}\n").encode("utf-8", errors="replace")


def _remove_stale(path: str) -> bool:
    """Delete a stale lock file the way QLockFile does: only while holding its flock, and
    only once it is judged stale again under it (so a live holder's is never removed).
    True when it is gone (or was already)."""
    import fcntl
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except FileNotFoundError:
        return True
    except OSError:
        return False
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            if e.errno in BUSY_ERRNOS:
                return False
        with os.fdopen(os.dup(fd), "rb") as f:
            record = parse_lock(f.read(512))
        try:
            if os.stat(path).st_ino != os.fstat(fd).st_ino:
                return False  # replaced meanwhile: judge the new one
        except FileNotFoundError:
            return True
        if not _is_stale(record):
            return False
        os.unlink(path)
        return True
    except OSError:
        return False
    finally:
        os.close(fd)


class LockFile:
    """Our own ``LCK..<name>`` while the port is open, kept as QLockFile keeps its own: in
    Qt's format (see _lock_contents) and flocked through an open descriptor until released,
    so QSerialPort (CuteCom), even as root where TIOCEXCL does not stop it, neither takes it
    for stale nor deletes it.  Best effort: no usable lock directory, no lock file."""

    def __init__(self, path: str, fd: int) -> None:
        self.path = path
        self._fd: int | None = fd

    @classmethod
    def take(cls, device: str, lock_dirs: tuple[str, ...] | None = None) -> "LockFile | None":
        """Ours, or None when none can be made; PortLocked when a live program's lock file
        claims ``device`` (stale ones are removed on the way, where we may)."""
        for path in _lock_paths(device, lock_dirs):
            claim = _claim(path)
            if claim is not None:
                raise PortLocked(device, claim)
            _remove_stale(path)
        name = _lock_names(device)[-1]  # the real device's name, as CuteCom would pick it
        for directory in LOCK_DIRS if lock_dirs is None else lock_dirs:
            path = os.path.join(directory, name)
            if not os.access(directory, os.R_OK):
                continue
            if not os.path.lexists(path) and not os.access(directory, os.W_OK):
                continue
            return cls._create(device, path)  # QSerialPort's choice: this one or none
        return None

    @classmethod
    def _create(cls, device: str, path: str) -> "LockFile | None":
        import fcntl
        for _ in range(2):
            try:
                fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                claim = _claim(path)
                if claim is not None:
                    raise PortLocked(device, claim) from None
                if not _remove_stale(path):
                    return None  # a stale one we may not delete: no lock file of ours
                continue
            except OSError:
                return None
            lock = cls(path, fd)
            try:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError as e:
                    if e.errno in BUSY_ERRNOS:
                        raise  # someone probes it this instant: make it again
                    # No flock on this file system: kept without, as QLockFile does.
                os.write(fd, _lock_contents())
                if os.stat(path).st_ino == os.fstat(fd).st_ino:
                    return lock
            except OSError:
                pass
            lock.release()  # half made (it goes), or replaced meanwhile: once more
        return None

    def release(self) -> None:
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            if os.stat(self.path).st_ino == os.fstat(fd).st_ino:
                os.unlink(self.path)  # still ours: nobody can have taken it while flocked
        except OSError:
            pass
        finally:
            os.close(fd)
