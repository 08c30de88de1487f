"""One program per port: a device path is opened so that no second program shares it (the
kernel would split the bytes between them), and when another program has it, which one.

On POSIX a tty path is opened with an flock (pyserial's ``exclusive``; two copies of the
assistant refuse each other), the UUCP lock file ``LCK..<name>`` that CuteCom, minicom and
QSerialPort keep is honoured and kept for them in turn, and a real serial device gets
TIOCEXCL (what CuteCom sets), so a later open by a tool that takes no lock fails with EBUSY.
Root passes TIOCEXCL, so against CuteCom run as root the lock file is all there is: ours is
written and held as QLockFile holds its own (its format, the executable's name Qt compares,
an flock for as long as the port is open), and theirs is judged as Qt judges it (stale when
its PID is gone, impossible or now runs another program; never while something flocks it).
Windows opens COM ports exclusively already.  The holder is found in ``/proc/locks``, the lock
file and ``/proc/*/fd`` (Linux); where none of them says, the message stays generic.
Qt-free; every POSIX-only name is imported where it is used.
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
TIOCGEXCL = 0x80045440  # Linux, _IOR('T', 0x40, int): is TIOCEXCL set on this tty?
PTY_SLAVE_MAJORS = range(136, 144)  # Unix98 pty slaves (Linux)
BUSY_ERRNOS = {errno.EBUSY, errno.EAGAIN, errno.EWOULDBLOCK}
PID_T_MAX = 2 ** 31 - 1  # where the system cannot say its largest PID
MACHINE_ID_FILES = ("/etc/machine-id", "/var/lib/dbus/machine-id")  # QSysInfo's, both orders
BOOT_ID_FILE = "/proc/sys/kernel/random/boot_id"
COMM_LEN = 15  # /proc/PID/comm keeps this much of the program's name (TASK_COMM_LEN - 1)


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


def read_lock(path: str) -> LockRecord | None:
    """The record in ``path``; None when there is no such file.  One that cannot be read
    claims nothing (an unreadable PID)."""
    try:
        with open(path, "rb") as f:
            return parse_lock(f.read(512))
    except FileNotFoundError:
        return None
    except OSError:
        return LockRecord(None)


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


def _names_of(pid: int, proc: str) -> list[str]:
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


def _pid_reused(record: LockRecord, proc: str) -> bool:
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


def _claim(path: str, proc: str = PROC) -> Holder | None:
    """The process a lock file at ``path`` claims the port for, or None (no file, or a stale
    one).  A lock file something flocks is held whatever it says."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except FileNotFoundError:
        return None
    except OSError:
        return None  # unreadable: it claims nothing (and a QLockFile one would be readable)
    try:
        busy = _flock_busy(fd)
        with os.fdopen(os.dup(fd), "rb") as f:
            record = parse_lock(f.read(512))
    finally:
        os.close(fd)
    if busy:
        pid = record.pid or _first_flock_owner(path, proc)
        if pid:
            return Holder(pid, program_name(pid, proc), path, certain=True)
        return Holder(0, "a program", path, certain=True)
    if _is_stale(record, proc):
        return None
    return Holder(record.pid, program_name(record.pid, proc), path)


def _first_flock_owner(path: str, proc: str) -> int | None:
    try:
        owners = _flock_owners(os.stat(path), proc)
    except OSError:
        return None
    return owners[0] if owners else None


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


def lock_file_holder(device: str, lock_dirs: tuple[str, ...] | None = None) -> Holder | None:
    """The live process (not this one) whose lock file claims ``device``, if any; a lock
    file whose process is gone, whose PID cannot be, or whose PID now runs another program
    is stale and claims nothing."""
    for path in _lock_paths(device, lock_dirs):
        holder = _claim(path)
        if holder is not None and not holder.is_self:
            return holder
    return None


class PortLocked(serial.SerialException):
    """A lock file claims the port for a live program (``holder``, its ``lock_file`` set)."""

    def __init__(self, device: str, holder: Holder) -> None:
        super().__init__(errno.EBUSY, f"could not open port {device}: locked by {holder} "
                                      f"(lock file {holder.lock_file})")
        self.holder = holder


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
            holder = _claim(path)
            if holder is not None:
                raise PortLocked(device, holder)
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
                holder = _claim(path)
                if holder is not None:
                    raise PortLocked(device, holder) from None
                if not _remove_stale(path):
                    return None  # a stale one we may not delete: no lock file of ours
                continue
            except OSError:
                return None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                os.write(fd, _lock_contents())
                if os.stat(path).st_ino == os.fstat(fd).st_ino:
                    return cls(path, fd)
            except OSError:
                pass
            os.close(fd)  # removed or replaced before it was ours: try once more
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
