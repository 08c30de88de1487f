"""Windows: which COM ports there are, with their driver and VID/PID (pyserial's list, from
SetupAPI), which chassis chip has no COM port because its driver is missing (the Plug and Play
list), and the driver to install for the chip seen; nothing at all is a charge-only cable."""
from __future__ import annotations

from ..protocol.fields import Text
from .findings import OK, PROBLEM, Finding
from .scene import WINDOWS_DRIVER, Scene, chip_of, usb_id
from .usb import KNOWN

NO_DRIVER = 28  # CM_PROB_FAILED_INSTALL: "The drivers for this device are not installed."


def _driver_words(manufacturer: str | None) -> str:
    """Who made the driver a COM port runs on, as SetupAPI says (its manufacturer field)."""
    if not manufacturer:
        return "?"
    if manufacturer.lower().startswith("microsoft"):
        return "Microsoft usbser (built in)"
    return manufacturer


def check(scene: Scene) -> list[Finding]:
    env = scene.env
    ports = list(env.comports())
    found: list[Finding] = []
    chassis_ids = set()
    for p in ports:
        chip = chip_of(p.vid, p.pid) if p.vid is not None and p.pid is not None else None
        if chip is None:
            continue
        chassis_ids.add((p.vid, p.pid))
        driver = _driver_words(getattr(p, "manufacturer", None))
        found.append(Finding(
            "usb", OK,
            Text(f"{p.device}: {chip} ({usb_id(p.vid, p.pid)}), {p.description}; driver: {driver}.",
                 f"{p.device}：{chip}（{usb_id(p.vid, p.pid)}），{p.description}；驱动：{driver}。"),
            port=p.device, facts={"chip": chip, "vid": p.vid, "pid": p.pid,
                                  "description": p.description, "driver": driver,
                                  "hwid": getattr(p, "hwid", None)}))
    for d in env.pnp_devices():
        chip = chip_of(d.vid, d.pid)
        if chip is None or (d.vid, d.pid) in chassis_ids:
            continue
        chassis_ids.add((d.vid, d.pid))
        name, url = WINDOWS_DRIVER[chip]
        code = f" (Device Manager: code {d.problem})" if d.problem else ""
        code_zh = f"（设备管理器：代码 {d.problem}）" if d.problem else ""
        found.append(Finding(
            "driver", PROBLEM,
            Text(f"The chassis' {chip} ({usb_id(d.vid, d.pid)}, \"{d.name}\") is plugged in but "
                 f"has no COM port: its driver is not installed{code}.",
                 f"底盘的 {chip}（{usb_id(d.vid, d.pid)}，“{d.name}”）已经插上，但没有 COM 口："
                 f"没有安装它的驱动{code_zh}。"),
            Text(f"Install the {name} driver ({url}; WHEELTEC's download package carries it: "
                 f"Driver\\SETUP.EXE), then unplug and replug the chassis.",
                 f"安装 {name} 驱动（{url}；WHEELTEC 资料包里也有：Driver\\SETUP.EXE），"
                 f"然后拔插一次底盘。"),
            facts={"chip": chip, "vid": d.vid, "pid": d.pid, "name": d.name,
                   "problem": d.problem}))
    if scene.port:
        listed = {p.device.upper() for p in ports}
        if scene.port.upper() not in listed:
            found.append(Finding(
                "port", PROBLEM,
                Text(f"{scene.port} does not exist now.", f"{scene.port} 现在不存在。"),
                Text("Pick a port that exists: wheeltec-assistant ports",
                     "选择一个存在的串口：wheeltec-assistant ports"),
                port=scene.port))
    if not chassis_ids:
        listing = ", ".join(f"{p.device} ({p.description})" for p in ports)
        others, others_zh = listing or "none", listing or "无"
        found.append(Finding(
            "usb", PROBLEM,
            Text(f"Nothing plugged in looks like a chassis: no COM port or USB device has the ID "
                 f"of a bridge WHEELTEC boards use ({KNOWN}). COM ports: {others}.",
                 f"没有任何接入的设备像底盘：没有 COM 口或 USB 设备的 ID 属于 WHEELTEC 主板所用的芯片"
                 f"（{KNOWN}）。COM 口：{others_zh}。"),
            Text("Switch the chassis on and connect it with a data cable: a charge-only cable "
                 "carries no data (use the cable that came with the robot, or another USB "
                 "socket). Device Manager then shows it under Ports (COM & LPT), or with a "
                 "yellow mark when its driver is missing.",
                 "打开底盘电源，用数据线连接：只能充电的线没有数据线芯（换用机器人附带的线，"
                 "或换一个 USB 口）。连好后设备管理器的“端口 (COM 和 LPT)”下会出现它；"
                 "缺驱动时显示黄色感叹号。"),
            facts={"com_ports": [p.device for p in ports]}))
    return found
