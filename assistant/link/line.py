"""Line settings, opening a port by URL with them, and saying in plain words why it failed.

Everything is opened through pyserial, so a device path, a COM port, ``sim://``,
``socket://`` and ``loop://`` go through the same code; a device path on POSIX is opened so
that no other program shares it (``exclusive.py``).  ``sim://`` and ``replay://`` open once the
program's entry point has registered them (``assistant/url_schemes.py``).
"""
from __future__ import annotations

import errno
import os
import sys
from dataclasses import dataclass, replace

import serial

from ..messages import QT_TRANSLATE_NOOP, Message
from .exclusive import BUSY_ERRNOS, ClaimedSerial, holders_of
from .held_lines import HeldLinesMixin
from .ports import is_chassis_port
from .urls import url_problem

COMMON_BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)
MAX_BAUD = 100_000_000
PARITIES = {"none": serial.PARITY_NONE, "even": serial.PARITY_EVEN, "odd": serial.PARITY_ODD,
            "mark": serial.PARITY_MARK, "space": serial.PARITY_SPACE}
FLOW_CONTROLS = ("none", "rtscts", "xonxoff")
# How long one read may block: short enough that a stop request, a queued write or the next
# command of the stream is never late by more than this.
READ_TIMEOUT_S = 0.05  # until the link switches the port to polling


@dataclass(frozen=True)
class LineSettings:
    """How to open a port.  DTR on and RTS off are what the vendor's newest ROS driver holds
    (boards with one-click flashing wire these lines to reset and boot); they are set on open
    and changed only when the user asks."""
    url: str
    baud: int = 115200
    data_bits: int = 8
    parity: str = "none"
    stop_bits: float = 1
    flow: str = "none"
    dtr: bool = True
    rts: bool = False
    # Open without a reset (held_lines): DTR and RTS held from the first moment of the open
    # and kept through the close.  None: on for chassis adapters (by VID/PID), off for other
    # ports, which get pyserial's plain open (the OS's own line changes: an Arduino-style
    # board restarts, as its users expect).
    open_without_reset: bool | None = None

    def __post_init__(self) -> None:
        if not self.url.strip():
            raise ValueError("no port given")
        if self.baud <= 0:
            raise ValueError(f"baud rate must be positive, got {self.baud}")
        if self.baud > MAX_BAUD:  # pyserial would raise OverflowError from 2**31 on
            raise ValueError(f"baud rate {self.baud} is beyond any serial port (at most "
                             f"{MAX_BAUD}; USB bridges top out near 12000000)")
        if self.data_bits not in (5, 6, 7, 8):
            raise ValueError(f"data bits must be 5, 6, 7 or 8, got {self.data_bits}")
        if self.parity not in PARITIES:
            raise ValueError(f"parity must be one of {', '.join(PARITIES)}, got {self.parity!r}")
        if self.stop_bits not in (1, 1.5, 2):
            raise ValueError(f"stop bits must be 1, 1.5 or 2, got {self.stop_bits}")
        if self.flow not in FLOW_CONTROLS:
            raise ValueError(f"flow control must be one of {', '.join(FLOW_CONTROLS)}, "
                             f"got {self.flow!r}")

    def with_url(self, url: str) -> "LineSettings":
        return replace(self, url=url)

    def holds_lines(self) -> bool:
        """Whether this port is opened without a reset (the automatic choice resolved)."""
        if self.open_without_reset is not None:
            return self.open_without_reset
        return is_chassis_port(self.url)

    def describe(self) -> str:
        stop = {1: "1", 1.5: "1.5", 2: "2"}[self.stop_bits]
        return f"{self.baud} {self.data_bits}{PARITIES[self.parity]}{stop}"


class HeldClaimedSerial(HeldLinesMixin, ClaimedSerial):
    """A POSIX device opened so no other program shares it and without a reset."""


def _say(template: str, **args: object) -> Message:
    return Message("link", template, **args)


class PortOpenError(Exception):
    """A port could not be opened; ``str()`` says why in plain words and how to fix it, and
    ``message`` is the same as a translatable Message."""

    def __init__(self, message: Message, *, reason: str) -> None:
        super().__init__(message)
        self.message = message
        self.reason = reason  # missing | busy | permission | settings | url | other


def open_port(settings: LineSettings) -> serial.SerialBase:
    """Open ``settings.url`` with every line setting given to pyserial before the port opens,
    or raise PortOpenError.  A POSIX device opened without a reset (``holds_lines``) has DTR
    and RTS put to their state right after the open, before the line settings, and keeps
    them through the close (``held_lines`` says what the OS does anyway)."""
    try:
        if os.name == "posix" and "://" not in settings.url:
            # a device path: opened so no other program shares it
            port = HeldClaimedSerial() if settings.holds_lines() else ClaimedSerial()
            port.port = settings.url
        else:  # a URL, or a COM port (Windows opens those exclusively itself)
            port = serial.serial_for_url(settings.url, do_not_open=True)
        port.baudrate = settings.baud
        port.bytesize = settings.data_bits
        port.parity = PARITIES[settings.parity]
        port.stopbits = settings.stop_bits
        port.rtscts = settings.flow == "rtscts"
        port.xonxoff = settings.flow == "xonxoff"
        port.dtr = settings.dtr
        port.rts = settings.rts
        port.timeout = READ_TIMEOUT_S
        port.write_timeout = 1.0
        port.open()
    except (serial.SerialException, OSError, ValueError,
            LookupError, TypeError, ArithmeticError) as e:  # a URL handler's own slips
        raise describe_open_error(settings.url, e) from e
    return port


def describe_open_error(url: str, error: BaseException) -> PortOpenError:
    """Turn what pyserial and the OS say into a message a person can act on."""
    code = getattr(error, "errno", None)
    text = str(error)
    lowered = text.lower()
    problem = url_problem(url, error)
    if problem is not None:  # the URL itself, whatever error it happened to raise
        return PortOpenError(_say(QT_TRANSLATE_NOOP("link", "could not open {url}: {error}"),
                                  url=url, error=problem), reason="url")
    if code == errno.ENOENT or "no such file" in lowered or "filenotfounderror" in lowered \
            or "cannot find the file" in lowered:
        return PortOpenError(_say(QT_TRANSLATE_NOOP(
            "link", "{url} does not exist: is the cable plugged in and the board powered? "
                    "(pick the port again from the list)"), url=url), reason="missing")
    if code in BUSY_ERRNOS or "busy" in lowered or "exclusively lock" in lowered:
        held = _held_by(url)
        if held is not None:
            return held
        return PortOpenError(_say(QT_TRANSLATE_NOOP(
            "link", "{url} is busy: another program (a ROS driver, another serial tool) has it "
                    "open; close that program first"), url=url), reason="busy")
    if code in (errno.EACCES, errno.EPERM) or "permission denied" in lowered \
            or "access is denied" in lowered:
        if sys.platform == "win32":
            # Windows says "access denied" when another program holds the COM port.
            return PortOpenError(_say(QT_TRANSLATE_NOOP(
                "link", "{url} is in use by another program (Windows: access denied); close "
                        "that program first"), url=url), reason="busy")
        return PortOpenError(_say(QT_TRANSLATE_NOOP(
            "link", "permission denied on {url}: your user is not in the 'dialout' group. Fix: "
                    "sudo usermod -aG dialout {user} , then log out and back in"),
            url=url, user=_user()), reason="permission")
    if isinstance(error, ValueError) or "invalid" in lowered or "not supported" in lowered:
        return PortOpenError(_say(QT_TRANSLATE_NOOP(
            "link", "{url} refused the line settings: {error}"), url=url, error=text),
            reason="settings")
    return PortOpenError(_say(QT_TRANSLATE_NOOP("link", "could not open {url}: {error}"),
                              url=url, error=text), reason="other")


def _held_by(url: str) -> PortOpenError | None:
    """The busy message naming who holds ``url``, when that can be found."""
    if "://" in url:
        return None
    try:
        holders = holders_of(url)
    except Exception:  # noqa: BLE001 - naming the holder is a nicety; the refusal stands
        return None
    others = [h for h in holders if not h.is_self]
    if others:
        names = ", ".join(str(h) for h in others[:3])
        locked = next((h for h in others if h.lock_file), None)
        if locked is not None and not locked.certain:
            # Only the PID in a lock file says so, and such a file can outlive its program
            # (its PID taken by another): say which file, and when to delete it.
            return PortOpenError(_say(QT_TRANSLATE_NOOP(
                "link", "{url} is claimed by {holders} in the lock file {lock}: close {holders} "
                        "or pick another port; if {holders} is not using the port, delete "
                        "{lock}"), url=url, holders=names, lock=locked.lock_file),
                reason="busy")
        if locked is not None:
            return PortOpenError(_say(QT_TRANSLATE_NOOP(
                "link", "{url} is in use by {holders} (lock file {lock}): close {holders} or "
                        "pick another port"), url=url, holders=names, lock=locked.lock_file),
                reason="busy")
        return PortOpenError(_say(QT_TRANSLATE_NOOP(
            "link", "{url} is in use by {holders}: close {holders} or pick another port"),
            url=url, holders=names), reason="busy")
    if holders:
        return PortOpenError(_say(QT_TRANSLATE_NOOP(
            "link", "{url} is already open in this program ({holder}): close it there or pick "
                    "another port"), url=url, holder=str(holders[0])), reason="busy")
    return None


def _user() -> str:
    return os.environ.get("USER") or os.environ.get("USERNAME") or "$USER"


def set_modem_line(port: serial.SerialBase, line: str, on: bool) -> str | None:
    """Set DTR or RTS on an open port; a message instead of an exception when the port has no
    modem lines (a pty, a socket), which is not an error worth closing the port for."""
    try:
        setattr(port, line, on)
    except (OSError, serial.SerialException, ValueError) as e:
        if getattr(e, "errno", None) in (errno.ENOTTY, errno.EINVAL) or "ioctl" in str(e):
            return _say(QT_TRANSLATE_NOOP("link", "this port has no modem lines ({line} not set)"),
                        line=line.upper())
        return _say(QT_TRANSLATE_NOOP("link", "could not set {line}: {error}"),
                    line=line.upper(), error=str(e))
    return None
