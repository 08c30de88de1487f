"""The one check of a path the program reads or writes a file at (a capture, an export, a
report), made before it is opened, so that no open waits for ever and no write destroys the
file being read.  Qt-free; no POSIX-only name is used unguarded (Windows has no FIFOs, no
sockets in the file system and no ``st_rdev``).

Reading (``check_input``)::

    st = check_input(path)              # a regular file: its os.stat_result
    check_input(path, fifo=True)        # a FIFO is fine too (decode --file reads raw bytes)
    check_input(path, null=True)        # the null device is fine too (read as empty)

refuses a missing file, a directory, a FIFO (opening one waits for a writer for ever), a
socket, a disk and any other device, each with ``PathError`` whose ``str()`` is one line
("cannot read 'x': it is a FIFO (a named pipe), not a file").  ``refusal(st, name, ...)`` is
the same judgement of a stat already made (standard input's ``os.fstat``), as text or None.

Writing (``check_output``, then ``AtomicFile`` or ``StagedFiles``)::

    target = check_output(path, inputs=[capture_path])   # the real file that will be written
    with StagedFiles() as stage:          # several files, kept together or not at all
        f = stage.open(path, inputs=[capture_path])      # a temporary beside it, opened "wb"
        f.write(...)
    # on leaving without an exception every temporary is renamed over its target
    # (os.replace); with one, every temporary is removed: a failed write leaves no file,
    # not even an empty one, and whatever the target held before is untouched

``check_output`` refuses a directory, a FIFO, a socket, a device (``null=True`` lets the
null device through, ``devices=True`` any character device such as /dev/stdout: both are
written in place, never replaced), a
folder that does not exist or cannot be written to, and any path that is one of ``inputs``
(the same file by (st_dev, st_ino): through symbolic and hard links too).
``same_file(a, b)`` is that last test on its own.  A file written in place (a recording,
which must keep every read it got when the program is killed) uses ``check_output`` alone.
"""
from __future__ import annotations

import os
import stat
from typing import BinaryIO, Iterable

__all__ = ["PathError", "AtomicFile", "StagedFiles", "check_input", "check_output",
           "describe", "is_null_device", "refusal", "same_file", "temporary_beside"]


class PathError(ValueError):
    """A path that cannot be used as asked; ``str()`` is one plain line naming it."""


def describe(st: os.stat_result, path: str | None = None) -> str:
    """What kind of thing a stat result is, in words: "a file", "a directory", "a FIFO (a
    named pipe)", "a socket", "a disk", "the null device", "a device".  ``path``: the name
    it was stat'ed by (Windows tells the null device by its name, see is_null_device)."""
    mode = st.st_mode
    if stat.S_ISREG(mode):
        return "a file"
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (a named pipe)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISBLK(mode):
        return "a disk"
    if stat.S_ISCHR(mode):
        return "the null device" if is_null_device(st, path) else "a device"
    return "not a regular file"


def is_null_device(st: os.stat_result, path: str | None = None) -> bool:
    """True for the null device: /dev/null by its device number where a stat has one
    (POSIX).  Windows' stat has no st_rdev, and of a character device it gives the mode
    alone (NUL and COM5 alike), so there ``path``, the name ``st`` came from, decides: the
    null device when Windows resolves it to the same full name as os.devnull (its
    GetFullPathName makes \\\\.\\nul of "nul", "NUL", "nul:"), never a serial port such as
    COM5.  No path (a standard stream's fstat): False there."""
    if not stat.S_ISCHR(st.st_mode):
        return False
    rdev = getattr(st, "st_rdev", None)  # not on Windows
    if rdev is None:
        return path is not None and _names_the_null_device(path)
    try:
        null = os.stat(os.devnull)
    except OSError:
        return False
    return stat.S_ISCHR(null.st_mode) and getattr(null, "st_rdev", None) == rdev


def _names_the_null_device(path: str) -> bool:
    """``path`` is os.devnull by the system's own full-path resolution (on Windows
    GetFullPathName, which knows the reserved device names; elsewhere a plain join)."""
    try:
        return (os.path.normcase(os.path.abspath(path))
                == os.path.normcase(os.path.abspath(os.devnull)))
    except (OSError, ValueError):  # a NUL character in it, a drive that is gone
        return False


def _reason(e: OSError) -> str:
    """The OS's words for ``e``, except for a missing file, said the same everywhere: Windows
    words it "The system cannot find the file specified" (or in the language of the
    system; "File not found" under Wine), Linux "No such file or directory"."""
    if isinstance(e, FileNotFoundError):
        return "No such file or directory"
    return e.strerror or str(e)


def _stat(path: str, verb: str) -> os.stat_result:
    try:
        return os.stat(path)
    except OSError as e:
        raise PathError(f"cannot {verb} '{path}': {_reason(e)}") from None
    except ValueError as e:  # a NUL in the path
        raise PathError(f"cannot {verb} '{path}': {e}") from None


def check_input(path: str | os.PathLike, what: str = "file", *, fifo: bool = False,
                null: bool = False) -> os.stat_result:
    """The stat of ``path`` when it is a file that can be read to its end; else PathError.
    ``what`` names what was expected in the message ("capture file")."""
    name = os.fspath(path)
    st = _stat(name, "read")
    problem = refusal(st, f"'{name}'", what, fifo=fifo, null=null, path=name)
    if problem:
        raise PathError(problem)
    return st


def refusal(st: os.stat_result, name: str, what: str = "file", *, fifo: bool = False,
            null: bool = False, socket: bool = False, terminal: bool = False,
            path: str | None = None) -> str | None:
    """Why what ``st`` describes cannot be read as ``what`` (one line naming it as ``name``,
    quoted already when it is a path), or None when it can: a regular file always; a FIFO,
    the null device, a socket, a terminal (a person typing) when allowed.  ``path``: the
    name ``st`` came from, when it came from one (see is_null_device)."""
    mode = st.st_mode
    null_device = is_null_device(st, path)
    if stat.S_ISREG(mode) or (fifo and stat.S_ISFIFO(mode)) or (null and null_device) \
            or (socket and stat.S_ISSOCK(mode)) or (terminal and stat.S_ISCHR(mode)):
        return None
    kind, expected = describe(st, path), _article(what)
    if stat.S_ISFIFO(mode):
        return (f"cannot read {name}: it is {kind}, not {expected}; opening it would wait "
                f"for a program to write to it (copy what it carries to a file first)")
    if stat.S_ISCHR(mode) and not null_device:
        return (f"cannot read {name}: it is {kind}, not {expected}, and its bytes would "
                f"never end (a serial port is decoded live: wheeltec-assistant monitor PORT)")
    return f"cannot read {name}: it is {kind}, not {expected}"


def check_output(path: str | os.PathLike, what: str = "file", *,
                 inputs: Iterable[str | os.PathLike] = (), null: bool = False,
                 devices: bool = False) -> str:
    """The path of the file that writing ``path`` will create or replace (symbolic links
    followed), when it can be written; else PathError.  ``inputs``: files being read, which
    the output must not be.  ``null``: the null device is written in place (what is written
    is thrown away); ``devices``: any character device is (/dev/stdout, a terminal; never
    for what could reach a serial port by mistake)."""
    name = os.fspath(path)
    if not name:
        raise PathError(f"no file name given for the {what}")
    for source in inputs:
        if same_file(name, source):
            raise PathError(f"cannot write '{name}': it is '{os.fspath(source)}', the file "
                            f"being read; choose another name for the {what}")
    try:
        st = os.stat(name)
    except FileNotFoundError:
        st = None
    except OSError as e:
        raise PathError(f"cannot write '{name}': {_reason(e)}") from None
    except ValueError as e:
        raise PathError(f"cannot write '{name}': {e}") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        if stat.S_ISCHR(st.st_mode) and (devices or (null and is_null_device(st, name))):
            return name
        raise PathError(f"cannot write '{name}': it is {describe(st, name)}, not a file; give the "
                        f"name of a file for the {what}")
    target = os.path.realpath(name)
    folder = os.path.dirname(target) or "."
    try:
        fst = os.stat(folder)
    except FileNotFoundError:
        raise PathError(f"cannot write '{name}': No such file or directory (the folder "
                        f"'{folder}' does not exist)") from None
    except OSError as e:
        raise PathError(f"cannot write '{name}': {_reason(e)}") from None
    if not stat.S_ISDIR(fst.st_mode):
        raise PathError(f"cannot write '{name}': '{folder}' is not a folder")
    if not os.access(folder, os.W_OK):
        raise PathError(f"cannot write '{name}': Permission denied (the folder '{folder}' "
                        f"cannot be written to)")
    return target


def same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    """True when both paths name one file (the same (st_dev, st_ino)); False when either
    does not exist or cannot be looked at."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):
        return False


def names_one_file(a: str, b: str) -> bool:
    """Both paths are one file: the same name once made absolute (a file not made yet too), or
    the same (st_dev, st_ino)."""
    return (os.path.normcase(os.path.abspath(a)) == os.path.normcase(os.path.abspath(b))
            or same_file(a, b))


def per_port(path: str, name: str, default_ext: str = "") -> str:
    """``report.json`` -> ``report.NAME.json``: the file of port ``name`` (a stream's name:
    ``ttyUSB1``) where one path was given for several ports.  Every command and the window
    name a port's own files so."""
    stem, ext = os.path.splitext(path)
    return f"{stem}.{name}{ext or default_ext}"


def _article(what: str) -> str:
    return what if what.split(" ", 1)[0] in ("a", "an", "the") else f"a {what}"


def temporary_beside(target: str) -> str:
    """A name for a temporary file in the folder of ``target`` (so that a rename over it
    stays on one file system), unlikely to be taken: ``.NAME.1a2b3c4d.tmp``."""
    import secrets  # here: it imports hashlib (OpenSSL), ~10 ms of every start of the window

    folder, base = os.path.split(target)
    return os.path.join(folder, f".{base}.{secrets.token_hex(4)}.tmp")


class AtomicFile:
    """One output written under a temporary name beside its target and renamed over it by
    ``commit()``; ``discard()`` removes the temporary.  The temporary is created with the
    mode a plain ``open`` would give (0o666 less the umask) or the target's when it exists.
    A device allowed by ``check_output(null=..., devices=...)`` is written in place."""

    def __init__(self, path: str | os.PathLike, what: str = "file", *,
                 inputs: Iterable[str | os.PathLike] = (), null: bool = False,
                 devices: bool = False) -> None:
        self.path = os.fspath(path)
        self.target = check_output(self.path, what, inputs=inputs, null=null, devices=devices)
        self.in_place = not os.path.isfile(self.target) and os.path.exists(self.target)
        self.temp = self.target if self.in_place else temporary_beside(self.target)
        flags = os.O_WRONLY | getattr(os, "O_BINARY", 0)
        flags |= os.O_TRUNC if self.in_place else os.O_CREAT | os.O_EXCL
        try:
            fd = os.open(self.temp, flags, 0o666)
        except OSError as e:
            raise PathError(f"cannot write '{self.path}': {e.strerror or e}") from None
        try:
            if not self.in_place and os.path.isfile(self.target):
                os.chmod(self.temp, stat.S_IMODE(os.stat(self.target).st_mode))
        except OSError:
            pass  # the umask's mode, then
        self.file: BinaryIO = os.fdopen(fd, "wb")
        self.done = False

    def commit(self) -> None:
        """Close the file and put it in place (an OSError of the close or the rename is
        raised, and the temporary is removed)."""
        if self.done:
            return
        self.done = True
        try:
            self.file.close()
            if not self.in_place:
                os.replace(self.temp, self.target)
        except BaseException:
            self._remove()
            raise

    def discard(self) -> None:
        if self.done:
            return
        self.done = True
        try:
            self.file.close()
        except OSError:
            pass
        self._remove()

    def _remove(self) -> None:
        if self.in_place:
            return
        try:
            os.remove(self.temp)
        except OSError:
            pass


class StagedFiles:
    """Outputs written together: each ``open`` gives a temporary beside its target; leaving
    the ``with`` block normally commits them all (one rename each, in the order opened), an
    exception discards them all."""

    def __init__(self) -> None:
        self.files: list[AtomicFile] = []

    def open(self, path: str | os.PathLike, what: str = "file", *,
             inputs: Iterable[str | os.PathLike] = (), null: bool = False,
             devices: bool = False) -> BinaryIO:
        staged = AtomicFile(path, what, inputs=inputs, null=null, devices=devices)
        self.files.append(staged)
        return staged.file

    def commit(self) -> None:
        try:
            for staged in self.files:
                staged.commit()
        except BaseException:
            self.discard()
            raise

    def discard(self) -> None:
        for staged in self.files:
            staged.discard()

    def __enter__(self) -> "StagedFiles":
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.commit()
        else:
            self.discard()


# -- a symlink that stands for a port (sim --pty --link, tee --link) -------------------------

def make_symlink(path: str, link: str, error: type[Exception] = PathError) -> None:
    """``link`` -> ``path``, made atomically (an old symlink there is replaced, never missing);
    ``error`` (one line) if ``link`` is something other than a symlink or cannot be made."""
    if os.path.lexists(link) and not os.path.islink(link):
        raise error(f"--link {link} exists and is not a symlink; refusing to replace it")
    temp = f"{link}.{os.getpid()}.tmp"
    try:
        os.symlink(path, temp)
        os.replace(temp, link)  # atomic: an old symlink is replaced, never missing
    except OSError as e:
        if os.path.islink(temp):
            os.unlink(temp)
        raise error(f"cannot create --link {link}: {e.strerror or e}") from None


def remove_symlink(path: str, link: str, previous: str | None = None) -> None:
    """Undo ``make_symlink``: ``link`` is removed (or made to lead to ``previous`` again, the
    target it had before), unless it leads elsewhere by now: someone else's, left alone."""
    try:
        if os.readlink(link) != path:
            return
        if previous is None:
            os.unlink(link)
            return
        temp = f"{link}.{os.getpid()}.tmp"
        os.symlink(previous, temp)
        os.replace(temp, link)  # the link it replaced, back as it was
    except OSError:
        pass
