"""What Linux's sysfs says about USB serial adapters: each USB device with its identity, the
driver bound to each of its interfaces, and the ttys it made.  Qt-free, and every function
takes the sysfs root, so tests hand it a fake tree.

The port list needs it because pyserial 3.5 globs only ``ttyUSB*``, ``ttyACM*`` and a few
other names: WCH's own drivers name their ports ``ttyCH343USB*`` (ch343ser: CH343, CH9102),
``ttyCH9344USB*`` (ch9344ser; ``ttyWCHUSB*`` before its 2021 rename) and ``ttyCH341USB*``
(ch341ser: CH340, CH341), and such a port never reaches pyserial's list.  The port doctor
needs it for what has no tty at all: a chassis adapter with no driver, or one brltty took.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

SYSFS = "/sys"
# The tty names pyserial 3.5's Linux comports() looks for (list_ports_linux.py).
PYSERIAL_GLOBS = ("ttyS", "ttyUSB", "ttyXRUSB", "ttyACM", "ttyAMA", "rfcomm", "ttyAP")
# The names WCH's out-of-tree Linux drivers give their ports, and the driver behind each.
WCH_TTY_NAMES = {"ttyCH343USB": "ch343ser", "ttyCH9344USB": "ch9344ser",
                 "ttyWCHUSB": "ch9344ser", "ttyCH341USB": "ch341ser"}


@dataclass(frozen=True)
class UsbTty:
    """A tty the kernel made for a USB adapter."""
    name: str  # ttyACM0, ttyCH343USB0
    interface: str  # the USB interface it belongs to, 1-1.2:1.0
    driver: str | None  # bound to that interface: cdc_acm, ch341, cp210x, usb_ch343


@dataclass(frozen=True)
class UsbDevice:
    """One USB device as sysfs describes it."""
    path: str  # its sysfs directory
    name: str  # the kernel's name for it, which is also its socket: 1-1.2
    vid: int
    pid: int
    serial_number: str | None
    manufacturer: str | None
    product: str | None
    interfaces: tuple[tuple[str, str | None], ...]  # (1-1.2:1.0, bound driver or None)
    ttys: tuple[UsbTty, ...]

    @property
    def drivers(self) -> tuple[str, ...]:
        return tuple(d for _, d in self.interfaces if d)


def _read(directory: str, name: str) -> str | None:
    try:
        with open(os.path.join(directory, name), encoding="utf-8", errors="replace") as f:
            text = f.read().strip()
    except OSError:
        return None
    return text or None


def _hex(directory: str, name: str) -> int | None:
    text = _read(directory, name)
    try:
        return int(text, 16) if text else None
    except ValueError:
        return None


def _driver(directory: str) -> str | None:
    """The driver bound to a sysfs device (its ``driver`` link names it), or None."""
    link = os.path.join(directory, "driver")
    if not os.path.islink(link):
        return None
    return os.path.basename(os.readlink(link)) or None


def _is_usb_device(directory: str) -> bool:
    return os.path.isfile(os.path.join(directory, "idVendor")) \
        and os.path.isfile(os.path.join(directory, "idProduct"))


def _usb_ancestor(directory: str, root: str) -> tuple[str, str] | None:
    """The USB device ``directory`` sits under, and the interface between the two."""
    child = None
    while directory.startswith(root) and directory != root:
        if _is_usb_device(directory):
            return (directory, child) if child else None
        child = directory
        directory = os.path.dirname(directory)
    return None


def usb_ttys(sysfs: str = SYSFS) -> dict[str, list[UsbTty]]:
    """Every tty with a USB device behind it, by that device's sysfs directory."""
    found: dict[str, list[UsbTty]] = {}
    classes = os.path.join(sysfs, "class", "tty")
    try:
        names = sorted(os.listdir(classes))
    except OSError:
        return found
    root = os.path.realpath(sysfs)
    for name in names:
        device = os.path.join(classes, name, "device")
        if not os.path.exists(device):
            continue  # a virtual tty (tty0, ptmx, console)
        under = _usb_ancestor(os.path.realpath(device), root)
        if under is None:
            continue
        usb, interface = under
        found.setdefault(usb, []).append(
            UsbTty(name, os.path.basename(interface), _driver(interface)))
    return found


def usb_devices(sysfs: str = SYSFS) -> list[UsbDevice]:
    """Every USB device (hubs included), with its interfaces' drivers and its ttys."""
    bus = os.path.join(sysfs, "bus", "usb", "devices")
    try:
        entries = sorted(os.listdir(bus))
    except OSError:
        return []
    ttys = usb_ttys(sysfs)
    devices = []
    for entry in entries:
        path = os.path.realpath(os.path.join(bus, entry))
        if ":" in entry or not _is_usb_device(path):
            continue  # an interface (1-1:1.0), listed under its device
        vid, pid = _hex(path, "idVendor"), _hex(path, "idProduct")
        if vid is None or pid is None:
            continue
        try:
            children = sorted(os.listdir(path))
        except OSError:
            children = []
        interfaces = tuple((c, _driver(os.path.join(path, c))) for c in children
                           if c.startswith(entry + ":"))
        devices.append(UsbDevice(path, entry, vid, pid, _read(path, "serial"),
                                 _read(path, "manufacturer"), _read(path, "product"),
                                 interfaces, tuple(ttys.get(path, ()))))
    return devices


def missed_by_pyserial(name: str) -> bool:
    """True for a tty name pyserial 3.5's Linux list never shows."""
    return not name.startswith(PYSERIAL_GLOBS)


def wch_driver_of(name: str) -> str | None:
    """The WCH driver package that makes ttys of this name (ch343ser ...), if one does."""
    head = name.rstrip("0123456789")
    return WCH_TTY_NAMES.get(head)
