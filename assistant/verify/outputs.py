"""The files ``verify`` writes (--json, --html, --junit, --capture), each checked before the
port is opened: a report that cannot be written is said before the first motion, not after a
run that cannot be kept.  Nothing here opens a FIFO or a device (opening a FIFO to write
blocks until someone reads it)."""
from __future__ import annotations

import errno
import os
import shutil
import stat
from typing import Iterable

# Less room than this where a report goes is a full disk: a report is tens of kB, the capture
# of a run about 100 kB.
MIN_FREE_BYTES = 1 << 20


class OutputPathError(ValueError):
    """An output path verify cannot write: one line (the command line exits with status 2)."""


def check_outputs(outputs: Iterable[tuple[str, str | None]],
                  inputs: Iterable[tuple[str, str | None]] = ()) -> None:
    """Raise OutputPathError for the first ``(option, path)`` of ``outputs`` that cannot be
    written: a missing folder, a folder, a FIFO, a device or a socket, no permission, a
    read-only disk, a full disk; two options naming one file; an output that is one of the
    ``inputs`` (the firmware file).  ``None`` is an option not given; the null device is
    accepted (the report is thrown away)."""
    seen: dict[tuple, str] = {}
    read = {_identity(path): option for option, path in inputs if path}
    for option, path in outputs:
        if path is None:
            continue
        if not path:
            raise OutputPathError(f"{option} needs a file name")
        if path == os.devnull:
            continue
        _check_one(option, path)
        key = _identity(path)
        if key in seen:
            raise OutputPathError(f"{seen[key]} and {option} name the same file {path!r}: "
                                  f"one would overwrite the other")
        if key in read:
            raise OutputPathError(f"{option} {path!r} is the {read[key]} file: writing the "
                                  f"report there would destroy it")
        seen[key] = option


def _check_one(option: str, path: str) -> None:
    try:
        mode = os.stat(path).st_mode  # follows a symlink: what would be written is its target
    except FileNotFoundError:
        mode = None
    except OSError as e:  # a file where a folder should be, no permission to look
        raise OutputPathError(f"{option} {path!r}: cannot write it: {_why(e)}") from None
    folder = os.path.dirname(os.path.realpath(path))
    if mode is None:
        if not os.path.isdir(folder):
            raise OutputPathError(f"{option} {path!r}: no folder {folder!r} to write it in")
    elif stat.S_ISDIR(mode):
        raise OutputPathError(f"{option} {path!r} is a folder")
    elif not stat.S_ISREG(mode):
        kind = ("a FIFO" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode)
                else "a device")
        raise OutputPathError(f"{option} {path!r} is {kind}, not a file: verify writes its "
                              f"reports to files")
    _try_to_open(option, path, created=mode is None)
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return  # nothing to tell: the write will say it
    if free < MIN_FREE_BYTES:
        raise OutputPathError(f"{option} {path!r}: the disk is full ({free // 1024} kB free "
                              f"in {folder!r})")


def _try_to_open(option: str, path: str, created: bool) -> None:
    """Open it for writing as the report will be (no truncation: an existing file is left as
    it is), so permission and a read-only disk are said now; a file made for the test goes
    again."""
    target = os.path.realpath(path)  # a dangling symlink: the file it would make
    flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(target, flags, 0o666)
    except OSError as e:
        raise OutputPathError(f"{option} {path!r}: cannot write it: {_why(e)}") from None
    os.close(fd)
    if created:
        try:
            os.unlink(target)
        except OSError:
            pass


def _identity(path: str) -> tuple:
    """The same file, however it is named (a link, a relative path)."""
    try:
        st = os.stat(path)
        return ("inode", st.st_dev, st.st_ino)
    except OSError:
        return ("path", os.path.normcase(os.path.realpath(path)))


def _why(e: OSError) -> str:
    if e.errno == errno.EROFS:
        return "the disk is read-only"
    return e.strerror or str(e)
