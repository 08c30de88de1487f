"""Whether any program holds the simulator's pty open, from the kernel's open and close
notices on the slave (Linux inotify; nothing to import elsewhere).

The pty server keeps the slave open itself (so a client's close causes no EIO storm and the
raw settings stay), so the master never sees a hang-up: without this it cannot tell a client
that reads from none at all, and went on writing (and ``sim --record`` on recording) what
nobody heard until the pty's buffer filled, some 20 s later.
"""
from __future__ import annotations

import os
import struct
import sys

_IN_OPEN = 0x00000020
_IN_CLOSE_WRITE = 0x00000008
_IN_CLOSE_NOWRITE = 0x00000010
_IN_Q_OVERFLOW = 0x00004000
_IN_IGNORED = 0x00008000
_EVENT = struct.Struct("iIII")  # wd, mask, cookie, len (then len bytes of name)


class PtyClients:
    """Counts the opens of a pty slave by other programs (``fd`` goes into select; call
    ``update`` when it is readable).  ``present`` is None once the count is lost (an overflowed
    queue, a watch the kernel dropped): then nobody can say, and callers act as before."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.count = 0
        self.known = True

    @property
    def present(self) -> bool | None:
        return self.count > 0 if self.known else None

    def update(self) -> None:
        try:
            data = os.read(self.fd, 4096)
        except (BlockingIOError, InterruptedError):
            return
        pos = 0
        while pos + _EVENT.size <= len(data):
            _, mask, _, length = _EVENT.unpack_from(data, pos)
            pos += _EVENT.size + length
            if mask & (_IN_Q_OVERFLOW | _IN_IGNORED):
                self.known = False
            if mask & _IN_OPEN:
                self.count += 1
            if mask & (_IN_CLOSE_WRITE | _IN_CLOSE_NOWRITE):
                self.count = max(0, self.count - 1)

    def close(self) -> None:
        os.close(self.fd)


def watch(path: str) -> PtyClients | None:
    """A PtyClients for the pty at ``path``, made before anyone else can know the path (the
    opens before it are not counted); None where the system cannot say (not Linux)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        fd = libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        if fd < 0:
            return None
        mask = _IN_OPEN | _IN_CLOSE_WRITE | _IN_CLOSE_NOWRITE
        if libc.inotify_add_watch(fd, os.fsencode(path), mask) < 0:
            os.close(fd)
            return None
    except (OSError, AttributeError):
        return None
    return PtyClients(fd)
