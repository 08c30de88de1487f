"""What every check of one run shares: the environment, the port asked about, and the chassis
adapters sysfs shows (read once), with the chip each one is and the drivers that serve it."""
from __future__ import annotations

import os
from dataclasses import dataclass

from ..link.ports import CHASSIS_ADAPTERS
from ..link.sysfs import UsbDevice, UsbTty, usb_devices
from .environment import Environment

# The Linux driver that gives each chip its port without anything installed.
MAINLINE_DRIVER = {"CH9102": "cdc_acm", "CH343": "cdc_acm", "CH340": "ch341", "CP2102": "cp210x"}
# The Windows driver to install for each chip, and where it comes from.
WINDOWS_DRIVER = {
    "CH9102": ("WCH CH343SER", "https://www.wch-ic.com/downloads/CH343SER_EXE.html"),
    "CH343": ("WCH CH343SER", "https://www.wch-ic.com/downloads/CH343SER_EXE.html"),
    "CH340": ("WCH CH341SER", "https://www.wch-ic.com/downloads/CH341SER_EXE.html"),
    "CP2102": ("Silicon Labs CP210x VCP",
               "https://www.silabs.com/developers/usb-to-uart-bridge-vcp-drivers"),
}


def chip_of(vid: int, pid: int) -> str | None:
    return CHASSIS_ADAPTERS.get((vid, pid))


def usb_id(vid: int, pid: int) -> str:
    return f"{vid:04x}:{pid:04x}"


@dataclass(frozen=True)
class Adapter:
    """A USB device with the IDs of a bridge WHEELTEC boards carry."""
    device: UsbDevice
    chip: str

    @property
    def ids(self) -> str:
        return usb_id(self.device.vid, self.device.pid)

    @property
    def socket(self) -> str:
        return self.device.name

    def node(self, tty: UsbTty, dev: str) -> str:
        return os.path.join(dev, tty.name)


@dataclass(frozen=True)
class Scene:
    env: Environment
    port: str | None
    adapters: tuple[Adapter, ...]
    usb: tuple[UsbDevice, ...]  # every USB device, for what is not a chassis adapter

    @classmethod
    def look(cls, env: Environment, port: str | None) -> "Scene":
        devices = tuple(usb_devices(env.sysfs)) if env.platform.startswith("linux") else ()
        adapters = tuple(Adapter(d, chip) for d in devices
                         if (chip := chip_of(d.vid, d.pid)) is not None)
        return cls(env, port, adapters, devices)

    def candidates(self) -> list[str]:
        """The ports whose usability decides the exit status: the one asked about, else the
        device nodes of every chassis adapter's ttys."""
        if self.port:
            return [self.port]
        return [a.node(t, self.env.dev) for a in self.adapters for t in a.device.ttys]

    def tty_of_port(self) -> tuple[UsbDevice, UsbTty] | None:
        """The USB device and tty behind the port asked about (a symlink is followed)."""
        if not self.port:
            return None
        name = os.path.basename(os.path.realpath(self.port))
        for device in self.usb:
            for tty in device.ttys:
                if tty.name == name:
                    return device, tty
        return None
