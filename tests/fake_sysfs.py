"""A fake Linux sysfs and /dev under a temporary directory, laid out as the kernel lays them
out for a USB serial adapter: the device under its controller, its interface with a
``driver`` link, the tty under the interface (cdc_acm, WCH's drivers) or under a usb-serial
port (ch341, cp210x), ``class/tty/NAME/device`` pointing back, and ``bus/usb/devices``."""
from __future__ import annotations

import os
import pathlib

# Drivers that make their ttys through usb-serial (ttyUSB0 under the interface, then tty/).
USB_SERIAL_DRIVERS = ("ch341", "cp210x", "ftdi_sio", "pl2303")


class FakeSysfs:
    def __init__(self, root: pathlib.Path) -> None:
        self.root = root / "sys"
        self.dev = root / "dev"
        self.dev.mkdir(parents=True)
        self.hub = self.root / "devices" / "pci0000:00" / "0000:00:14.0" / "usb1"
        self._write(self.hub, idVendor="1d6b", idProduct="0002", product="xHCI Host Controller")
        (self.root / "class" / "tty").mkdir(parents=True)
        self._bus_link("usb1", self.hub)
        # a virtual tty with no device behind it, as /sys/class/tty/tty0 is
        (self.root / "devices" / "virtual" / "tty" / "tty0").mkdir(parents=True)
        os.symlink(self.root / "devices" / "virtual" / "tty" / "tty0",
                   self.root / "class" / "tty" / "tty0")

    @staticmethod
    def _write(directory: pathlib.Path, **files: str | None) -> None:
        directory.mkdir(parents=True, exist_ok=True)
        for name, text in files.items():
            if text is not None:
                (directory / name).write_text(text + "\n", encoding="utf-8")

    def _bus_link(self, name: str, target: pathlib.Path) -> None:
        bus = self.root / "bus" / "usb" / "devices"
        bus.mkdir(parents=True, exist_ok=True)
        os.symlink(os.path.relpath(target, bus), bus / name)

    def add_adapter(self, vid: int, pid: int, *, socket: str = "1-1", driver: str | None = None,
                    tty: str | None = None, serial: str | None = None,
                    manufacturer: str | None = "wch.cn", product: str | None = "USB Serial",
                    node: bool = True) -> pathlib.Path:
        """A USB device at ``socket``; ``driver`` bound to its interface (None: no driver;
        "usbfs": a program such as brltty claimed it); ``tty`` the port that driver made."""
        device = self.hub / socket
        self._write(device, idVendor=f"{vid:04x}", idProduct=f"{pid:04x}", serial=serial,
                    manufacturer=manufacturer, product=product, bNumInterfaces=" 1")
        self._bus_link(socket, device)
        interface = device / f"{socket}:1.0"
        self._write(interface, bInterfaceNumber="00")
        self._bus_link(f"{socket}:1.0", interface)
        if driver is not None:
            drivers = self.root / "bus" / "usb" / "drivers" / driver
            drivers.mkdir(parents=True, exist_ok=True)
            os.symlink(os.path.relpath(drivers, interface), interface / "driver")
        if tty is not None:
            parent = interface / tty if driver in USB_SERIAL_DRIVERS else interface
            parent.mkdir(exist_ok=True)
            tty_dir = parent / "tty" / tty
            self._write(tty_dir, dev="188:0")
            os.symlink(os.path.relpath(parent, tty_dir), tty_dir / "device")
            os.symlink(os.path.relpath(tty_dir, self.root / "class" / "tty"),
                       self.root / "class" / "tty" / tty)
            if node:
                (self.dev / tty).write_bytes(b"")
        return device
