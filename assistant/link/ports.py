"""Which serial ports this machine has, which of them look like a WHEELTEC chassis, and how to
find the same device again after it is unplugged.  Qt-free: the CLI's ``ports`` command and the
window's port picker (polled off the GUI thread) share it.

pyserial's list is completed on Linux from sysfs (``sysfs.py``): the ports of WCH's own
drivers (``/dev/ttyCH343USB0`` for a CH9102 under ch343ser) are USB ports pyserial never shows.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

from serial.tools import list_ports

from . import sysfs as _sysfs

# The USB-serial bridges WHEELTEC boards carry (protocol.md).
CHASSIS_ADAPTERS: dict[tuple[int, int], str] = {
    (0x1A86, 0x55D4): "CH9102",
    (0x1A86, 0x55D3): "CH343",
    (0x1A86, 0x7523): "CH340",
    (0x10C4, 0xEA60): "CP2102",
}
# The name the vendor's udev rule gives the controller.
CONTROLLER_LINK = "/dev/wheeltec_controller"


@dataclass(frozen=True)
class UsbIdentity:
    """What identifies one USB adapter across replugs, whatever name the OS gives it."""
    vid: int
    pid: int
    serial_number: str | None = None
    location: str | None = None

    def matches(self, other: "UsbIdentity") -> bool:
        if (self.vid, self.pid) != (other.vid, other.pid):
            return False
        if self.serial_number and other.serial_number:
            return self.serial_number == other.serial_number
        # Many CH340s carry no serial number: the USB socket they sit in is the next best thing.
        if self.location and other.location:
            return self.location == other.location
        return True

    def __str__(self) -> str:
        text = f"{self.vid:04x}:{self.pid:04x}"
        if self.serial_number:
            text += f" SN {self.serial_number}"
        return text


@dataclass(frozen=True)
class PortInfo:
    """One port as the picker lists it."""
    device: str
    description: str = ""
    usb: UsbIdentity | None = None
    manufacturer: str | None = None
    link_target: str | None = None  # for a symlink such as /dev/wheeltec_controller

    @property
    def adapter(self) -> str | None:
        """The chip name when this is one of the bridges WHEELTEC boards use."""
        return CHASSIS_ADAPTERS.get((self.usb.vid, self.usb.pid)) if self.usb else None

    @property
    def likely_chassis(self) -> bool:
        return self.adapter is not None or self.device == CONTROLLER_LINK

    def label(self) -> str:
        """One line for a list: device, what it is, and why it looks like a chassis."""
        parts = [self.device]
        if self.link_target:
            parts.append(f"-> {self.link_target}")
        if self.description and self.description not in ("n/a", os.path.basename(self.device)):
            parts.append(f"- {self.description}")
        if self.usb:
            parts.append(f"[{self.usb}]")
        if self.likely_chassis:
            parts.append(f"(likely chassis: {self.adapter or 'vendor udev link'})")
        return " ".join(parts)


def _from_pyserial(p) -> PortInfo:
    usb = None
    if p.vid is not None and p.pid is not None:
        usb = UsbIdentity(p.vid, p.pid, p.serial_number or None, p.location or None)
    return PortInfo(p.device, p.description or "", usb, p.manufacturer)


def _from_sysfs(device: _sysfs.UsbDevice, tty: _sysfs.UsbTty, dev: str) -> PortInfo:
    # The socket as pyserial words it: the device, or its interface when it has several.
    location = tty.interface if len(device.interfaces) > 1 else device.name
    usb = UsbIdentity(device.vid, device.pid, device.serial_number, location)
    return PortInfo(os.path.join(dev, tty.name), device.product or tty.name, usb,
                    device.manufacturer)


def missed_ports(sysfs: str = _sysfs.SYSFS, dev: str = "/dev") -> list[PortInfo]:
    """The USB serial ports pyserial's Linux list misses (``ttyCH343USB0``, ``ttyCH9344USB0``,
    ``ttyCH341USB0``, ...), each with its USB identity; only those with a device node."""
    found = []
    for device in _sysfs.usb_devices(sysfs):
        for tty in device.ttys:
            if _sysfs.missed_by_pyserial(tty.name) and os.path.exists(os.path.join(dev, tty.name)):
                found.append(_from_sysfs(device, tty, dev))
    return found


def list_ports(comports: Callable[[], Iterable] = list_ports.comports, *,
               sysfs: str | None = _sysfs.SYSFS, dev: str = "/dev") -> list[PortInfo]:
    """Every serial port, likely chassis first, then by name.  The vendor's udev link is listed
    as its own entry carrying the adapter's identity.  ``sysfs``: where to look for the ports
    pyserial misses (Linux; None: nowhere).  May take seconds on Windows: never call it on the
    GUI thread."""
    found = [_from_pyserial(p) for p in comports()]
    if sysfs is not None and sys.platform.startswith("linux"):
        listed = {p.device for p in found}
        found += [p for p in missed_ports(sysfs, dev) if p.device not in listed]
    if sys.platform != "win32" and os.path.islink(CONTROLLER_LINK):
        target = os.path.realpath(CONTROLLER_LINK)
        under = next((p for p in found if os.path.realpath(p.device) == target), None)
        found.append(PortInfo(CONTROLLER_LINK, under.description if under else "",
                              under.usb if under else None,
                              under.manufacturer if under else None, target))
    return sorted(found, key=lambda p: (not p.likely_chassis, p.device != CONTROLLER_LINK,
                                        _natural(p.device)))


def is_chassis_port(device: str, sysfs: str = _sysfs.SYSFS) -> bool:
    """True when ``device`` is a chassis adapter by its VID/PID (or the vendor's udev link),
    told without listing every port: on Linux from the tty's own sysfs entry (a file read
    or two, fine on any thread); elsewhere on POSIX from pyserial's list.  False for URLs and
    on Windows (where nothing asks: opening is the same either way, see ``held_lines``)."""
    if "://" in device or sys.platform == "win32":
        return False
    if device == CONTROLLER_LINK:
        return True
    real = os.path.realpath(device)
    if os.path.islink(CONTROLLER_LINK) and os.path.realpath(CONTROLLER_LINK) == real:
        return True
    if sys.platform.startswith("linux"):
        entry = os.path.join(sysfs, "class", "tty", os.path.basename(real), "device")
        if not os.path.exists(entry):
            return False  # a pty, a virtual tty
        root = os.path.realpath(sysfs)
        under = _sysfs._usb_ancestor(os.path.realpath(entry), root)
        if under is None:
            return False
        vid, pid = _sysfs._hex(under[0], "idVendor"), _sysfs._hex(under[0], "idProduct")
        return (vid, pid) in CHASSIS_ADAPTERS
    try:
        ports = list_ports(sysfs=None)
    except Exception:  # noqa: BLE001 - the list is a nicety; the port still opens
        return False
    usb = identity_of(device, ports)
    return usb is not None and (usb.vid, usb.pid) in CHASSIS_ADAPTERS


def _natural(name: str) -> tuple:
    """ttyUSB2 before ttyUSB10, COM3 before COM12."""
    head = name.rstrip("0123456789")
    tail = name[len(head):]
    return (head, int(tail) if tail else -1)


def identity_of(device: str, ports: Sequence[PortInfo]) -> UsbIdentity | None:
    """The USB identity of ``device`` (a path or a symlink to one), if it is a listed adapter."""
    real = os.path.realpath(device) if sys.platform != "win32" else device
    for p in ports:
        if p.usb and (p.device == device or os.path.realpath(p.device) == real):
            return p.usb
    return None


def find_again(identity: UsbIdentity, ports: Sequence[PortInfo]) -> str | None:
    """The device path the same adapter has now (ttyUSB0 may have come back as ttyUSB1)."""
    for p in ports:
        if p.usb and p.link_target is None and identity.matches(p.usb):
            return p.device
    return None
