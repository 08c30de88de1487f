"""A fake Linux sysfs and /dev under a temporary directory, laid out as the kernel lays them
out for a USB serial adapter: the device under its controller, its interface with a
``driver`` link, the tty under the interface (cdc_acm, WCH's drivers) or under a usb-serial
port (ch341, cp210x), ``class/tty/NAME/device`` pointing back, and ``bus/usb/devices``; and
a whole fake machine around it for the port doctor."""
from __future__ import annotations

import os
import pathlib
import stat

from assistant.doctor import Environment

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


DIALOUT, ALICE = 20, 1000  # the group a port belongs to, and the user (and her own group)


class Machine:
    """A fake Linux machine for the port doctor: its sysfs, /dev, /proc and udev rules, who
    the user is and which groups she has now (``session``) and at her next login (``login``),
    and the kernel log (None: unreadable).  A node's owner, group and mode are made up by
    ``own`` (the test cannot chown), as ``stat`` reports them."""

    def __init__(self, tmp_path):
        self.tmp = tmp_path
        self.sysfs = FakeSysfs(tmp_path)
        self.proc = tmp_path / "proc"
        self.proc.mkdir()
        self.rules = tmp_path / "rules.d"
        self.rules.mkdir()
        (tmp_path / "lock").mkdir()
        self.nodes: dict[str, tuple[int, int, int]] = {}  # name -> (uid, gid, mode)
        self.session, self.login = {ALICE, DIALOUT}, {ALICE, DIALOUT}
        self.log: list[str] | None = []

    def node(self, name: str) -> str:
        return str(self.sysfs.dev / name)

    def own(self, name: str, uid: int = 0, gid: int = DIALOUT, mode: int = 0o660) -> None:
        self.nodes[name] = (uid, gid, mode)

    def process(self, pid: int, comm: str, argv: list[str] = (), holding: str | None = None):
        d = self.proc / str(pid)
        (d / "fd").mkdir(parents=True)
        (d / "comm").write_text(comm + "\n", encoding="utf-8")
        (d / "cmdline").write_bytes(b"\0".join(a.encode() for a in (argv or [comm])) + b"\0")
        if holding:
            os.symlink(os.path.realpath(holding), d / "fd" / "5")

    def stat(self, path: str) -> os.stat_result:
        st = os.stat(path)
        uid, gid, mode = self.nodes.get(os.path.basename(os.path.realpath(path)),
                                        (0, DIALOUT, 0o660))
        fields = list(st)
        fields[0], fields[4], fields[5] = stat.S_IFCHR | mode, uid, gid
        return os.stat_result(fields)

    def env(self, **over) -> Environment:
        values = dict(platform="linux", sysfs=str(self.sysfs.root), proc=str(self.proc),
                      dev=str(self.sysfs.dev), rules_dirs=(str(self.rules),),
                      controller_link=str(self.sysfs.dev / "wheeltec_controller"),
                      lock_dirs=(str(self.tmp / "lock"),), uid=ALICE, user="alice",
                      session_groups=frozenset(self.session), login_groups=frozenset(self.login),
                      group_name={DIALOUT: "dialout", ALICE: "alice", 0: "root"}.get,
                      stat=self.stat, kernel_log=lambda: self.log, self_pid=os.getpid())
        values.update(over)
        return Environment(**values)
