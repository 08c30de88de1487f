"""Opening a tty without resetting the board behind it: DTR and RTS are put to their held
state as the very first thing after the open, and closing leaves them there (HUPCL cleared).

Why it is needed (protocol.md, "Link"; Serial Studio #324): WHEELTEC boards with one-click
flashing wire DTR and RTS to the microcontroller's reset and boot pins, so a line that moves
as the port opens can restart the chassis, whose boot gate then ignores commands for ~10 s.

What pyserial 3.5 does on POSIX, and why that is not enough: ``.dtr``/``.rts`` set on an
unopened ``serial.Serial`` are only remembered; ``open()`` calls ``os.open()``, then
``_reconfigure_port()`` (flock, then tcsetattr with the baud rate and framing: on a USB
bridge a few control transfers), and only then TIOCMBIS/TIOCMBIC for DTR and RTS.  Linux
itself raises DTR *and* RTS inside ``open()`` (tty_port_block_til_ready, whenever the saved
baud rate is not B0), and lowers both at the last close while HUPCL is set (the default).  So
with pyserial alone RTS is on from the open until after the line settings, and every close
drops DTR, so the next open gives DTR a rising edge: the classic auto-reset.

Here, on POSIX: the lines are set (RTS cleared first) before the line settings, and HUPCL is
cleared, so a close leaves DTR and RTS held and the next open (ours or the ROS driver's) finds
DTR already on.  What no program can avoid on Linux is the kernel raising RTS inside
``open()`` for the instant until the first ioctl; a board that resets on that is caught by the
restart watch (``restart_watch``), which says so.  Windows: pyserial's ``open()`` puts DTR and
RTS in the DCB of the first SetCommState, before anything is read or written; there is no
HUPCL there, the driver decides what a close does.
Qt-free; fcntl and termios are imported where they are used (POSIX only).
"""
from __future__ import annotations

import errno
import struct

import serial

# The ioctl errors of a tty that has no modem lines (a pty) or cannot have them set.
NO_MODEM_LINES = (errno.ENOTTY, errno.EINVAL)


def hold_modem_lines(fd: int, dtr: bool | None, rts: bool | None) -> bool:
    """Put DTR and RTS of ``fd`` to ``dtr``/``rts`` (None: leave that line alone): the lines
    to clear first (one TIOCMBIC), then the lines to set (one TIOCMBIS), so a line that must
    be off is off as soon as the kernel allows.  False when the tty has no modem lines (a
    pty)."""
    import fcntl
    import termios
    clear = (termios.TIOCM_DTR if dtr is False else 0) | (termios.TIOCM_RTS if rts is False else 0)
    raise_ = (termios.TIOCM_DTR if dtr else 0) | (termios.TIOCM_RTS if rts else 0)
    try:
        if clear:
            fcntl.ioctl(fd, termios.TIOCMBIC, struct.pack("I", clear))
        if raise_:
            fcntl.ioctl(fd, termios.TIOCMBIS, struct.pack("I", raise_))
    except OSError as e:
        if e.errno in NO_MODEM_LINES:
            return False
        raise
    return True


def keep_lines_on_close(fd: int) -> None:
    """Clear HUPCL, so the last close leaves DTR and RTS as they are (like ``stty -hupcl``).
    The setting stays with the device until it is unplugged, for every program that opens it:
    which is the point (the ROS driver opening it next makes no DTR edge either)."""
    import termios
    attrs = termios.tcgetattr(fd)
    if attrs[2] & termios.HUPCL:
        attrs[2] &= ~termios.HUPCL
        termios.tcsetattr(fd, termios.TCSANOW, attrs)


class HeldLinesMixin:
    """For a POSIX ``serial.Serial`` (subclass): ``open()`` holds DTR and RTS as set on the
    unopened port from the first moment it can, and the close keeps them held.  Mix in first:
    ``class Port(HeldLinesMixin, serial.Serial)``."""

    hold_lines = True
    has_modem_lines: bool | None = None  # known after open: False on a pty

    def _reconfigure_port(self, force_update: bool = False) -> None:
        if self.hold_lines and not self.is_open and self.fd is not None:
            # Called by open() right after os.open(): before pyserial's tcsetattr (the baud
            # rate, a few USB control transfers) and its own DTR/RTS ioctls, which come after.
            if self._exclusive:
                self._lock_first()  # never touch the lines of a port another program holds
            # (a line that hardware flow control drives is left to it, as pyserial leaves it)
            self.has_modem_lines = hold_modem_lines(
                self.fd, None if self._dsrdtr else self._dtr_state,
                None if self._rtscts else self._rts_state)
            keep_lines_on_close(self.fd)
        super()._reconfigure_port(force_update)

    def _lock_first(self) -> None:
        import fcntl
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as msg:  # worded as pyserial words it (ClaimedSerial reads it)
            raise serial.SerialException(
                msg.errno, f"Could not exclusively lock port {self._port}: {msg}") from None


def add_reset_options(parser) -> None:
    """``--no-reset`` / ``--reset-on-open`` for a command that opens a port (argparse); the
    choice lands in ``args.open_without_reset`` (None: automatic)."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--no-reset", dest="open_without_reset", action="store_const",
                       const=True, default=None,
                       help="open without resetting the board: hold DTR and RTS from the first "
                            "moment and keep them through the close (default for the USB "
                            "bridges WHEELTEC boards use)")
    group.add_argument("--reset-on-open", dest="open_without_reset", action="store_const",
                       const=False,
                       help="open as plain serial tools do (the OS raises DTR and RTS on open "
                            "and drops them on close: a board wired for one-click flashing "
                            "restarts)")
