"""Linux: is a chassis adapter on USB at all, which driver took it, which port it made, and
whether that port is one other tools miss (WCH's own drivers' names)."""
from __future__ import annotations

from ..link.sysfs import missed_by_pyserial, wch_driver_of
from ..protocol.fields import Text
from .brltty import USBFS
from .findings import NOTE, OK, PROBLEM, Finding
from .scene import MAINLINE_DRIVER, Adapter, Scene, chip_of, usb_id

KNOWN = ", ".join(f"{chip} {ids}" for chip, ids in (
    ("CH9102", "1a86:55d4"), ("CH343", "1a86:55d3"), ("CH340", "1a86:7523"),
    ("CP2102", "10c4:ea60")))


def check(scene: Scene) -> list[Finding]:
    if not scene.adapters:
        return [_none_found(scene)] + _other_serial(scene)
    found = []
    for adapter in scene.adapters:
        found += _adapter(scene, adapter)
    if scene.port and scene.tty_of_port() is not None:
        device, _ = scene.tty_of_port()
        if chip_of(device.vid, device.pid) is None:
            found.append(_not_a_chassis_adapter(scene.port, device))
    return found


def _none_found(scene: Scene) -> Finding:
    # Asked about a port that is there (a board's UART on ttyS0, ttyAMA0), this is by the way.
    level = NOTE if scene.port and _exists(scene, scene.port) else PROBLEM
    return Finding(
        "usb", level,
        Text(f"No chassis adapter is on USB: no device has the ID of a bridge WHEELTEC boards "
             f"use ({KNOWN}).",
             f"USB 上没有底盘的串口芯片：没有任何设备的 ID 属于 WHEELTEC 主板所用的芯片"
             f"（{KNOWN}）。"),
        Text("Switch the chassis on and connect it with a data cable: a charge-only cable "
             "carries no data (use the cable that came with the robot, or another USB socket). "
             "Then `lsusb` lists it.",
             "打开底盘电源，用数据线连接：只能充电的线没有数据线芯（换用机器人附带的线，"
             "或换一个 USB 口）。连好后 `lsusb` 能看到它。"),
        facts={"usb_devices": len(scene.usb)})


def _exists(scene: Scene, path: str) -> bool:
    try:
        scene.env.stat(path)
    except OSError:
        return False
    return True


def _other_serial(scene: Scene) -> list[Finding]:
    """USB serial ports that are not a chassis adapter: the board may carry another chip."""
    found = []
    for device in scene.usb:
        for tty in device.ttys:
            node = f"{scene.env.dev.rstrip('/')}/{tty.name}"
            what = " ".join(x for x in (device.manufacturer, device.product) if x) or "?"
            found.append(Finding(
                "usb", NOTE,
                Text(f"{node} is a USB serial port of another kind ({usb_id(device.vid, device.pid)}"
                     f" {what}): if it is the chassis, its board carries an unusual chip; try it.",
                     f"{node} 是另一种 USB 串口（{usb_id(device.vid, device.pid)} {what}）："
                     f"如果它就是底盘，说明主板用了不常见的芯片，可以试试它。"),
                port=node, facts={"vid": device.vid, "pid": device.pid, "driver": tty.driver}))
    return found


def _adapter(scene: Scene, adapter: Adapter) -> list[Finding]:
    device = adapter.device
    facts = {"chip": adapter.chip, "vid": device.vid, "pid": device.pid, "usb": device.name,
             "serial_number": device.serial_number, "drivers": list(device.drivers),
             "ttys": [t.name for t in device.ttys]}
    what = f"{adapter.chip} ({adapter.ids}" + (f", SN {device.serial_number}"
                                               if device.serial_number else "") + ")"
    if device.ttys:
        found = []
        for tty in device.ttys:
            node = adapter.node(tty, scene.env.dev)
            found.append(Finding(
                "usb", OK,
                Text(f"{what} on USB {device.name}: driver {tty.driver or '?'}, port {node}.",
                     f"{what} 在 USB {device.name}：驱动 {tty.driver or '?'}，串口 {node}。"),
                port=node, facts=dict(facts, driver=tty.driver)))
            if missed_by_pyserial(tty.name):
                found.append(_missed(node, tty.name))
        return found
    if USBFS in device.drivers:
        return []  # a program holds the device itself: brltty.py says which
    driver = MAINLINE_DRIVER[adapter.chip]
    return [Finding(
        "driver", PROBLEM,
        Text(f"{what} is on USB {device.name}, but no driver has taken it, so it has no port.",
             f"{what} 已接在 USB {device.name}，但没有驱动接管它，所以没有串口。"),
        Text(f"Load the driver: sudo modprobe {driver}  (then unplug and replug the chassis)",
             f"加载驱动：sudo modprobe {driver}  （然后拔插一次底盘）"),
        facts=dict(facts, driver=None))]


def _missed(node: str, name: str) -> Finding:
    package = wch_driver_of(name) or "an out-of-tree driver"
    return Finding(
        "listing", NOTE,
        Text(f"{node} comes from WCH's own driver ({package}): this program lists it, but "
             f"tools built on pyserial 3.5 and the vendor's older scripts do not look for "
             f"this name.",
             f"{node} 由 WCH 自己的驱动（{package}）生成：本程序能列出它，但基于 pyserial 3.5 "
             f"的工具和厂家较早的脚本不会查找这个名字。"),
        Text("In such a tool, type the path itself, or use /dev/wheeltec_controller (the udev "
             "rule below).",
             "在那些工具里直接输入这个路径，或者使用 /dev/wheeltec_controller（见下面的 udev 规则）。"),
        port=node, facts={"wch_driver": package})


def _not_a_chassis_adapter(port: str, device) -> Finding:
    ids = usb_id(device.vid, device.pid)
    what = " ".join(x for x in (device.manufacturer, device.product) if x)
    return Finding(
        "usb", NOTE,
        Text(f"{port} is a USB serial port ({ids} {what}) but not one of the chips WHEELTEC "
             f"boards use ({KNOWN}): is it the chassis?",
             f"{port} 是 USB 串口（{ids} {what}），但不是 WHEELTEC 主板所用的芯片（{KNOWN}）："
             f"它真的是底盘吗？"),
        port=None, facts={"vid": device.vid, "pid": device.pid})
