"""Linux: has brltty, the braille-display service, taken a chassis adapter?  On Ubuntu 22.04
its udev rules claim CH340 and CP210x bridges the moment they are plugged in: the kernel log
says ``usb 1-1: usbfs: interface 0 claimed by ch341 while 'brltty' sets config #1``, the port
appears and vanishes, and the interface is left bound to ``usbfs`` (brltty holds it) or to
nothing.  The evidence: the device's driver, brltty's process in /proc, the kernel log lines
(where this user may read them; without them the process still tells)."""
from __future__ import annotations

import os
import re
from dataclasses import dataclass

from ..protocol.fields import Text
from .findings import NOTE, PROBLEM, Finding
from .scene import Adapter, Scene

USBFS = "usbfs"  # the driver name of an interface a program claimed from user space
_CLAIMED = re.compile(r"usb (\S+): usbfs: interface \d+ claimed by (\S+) while 'brltty'")
REMOVE = Text("sudo apt remove brltty  (unless you use a braille display), then unplug and "
              "replug the chassis",
              "sudo apt remove brltty  （除非你在用盲文显示器），然后拔插一次底盘")


@dataclass(frozen=True)
class Evidence:
    pids: tuple[int, ...]  # brltty processes running now
    claimed: dict[str, str]  # USB socket -> the driver brltty took it from, per the kernel log
    log_readable: bool


def brltty_pids(proc: str) -> tuple[int, ...]:
    found = []
    try:
        entries = os.listdir(proc)
    except OSError:
        return ()
    for entry in entries:
        if not entry.isdigit():
            continue
        try:
            with open(os.path.join(proc, entry, "comm"), encoding="utf-8",
                      errors="replace") as f:
                name = f.read().strip()
        except OSError:
            continue
        if name == "brltty":
            found.append(int(entry))
    return tuple(sorted(found))


def gather(scene: Scene) -> Evidence:
    lines = scene.env.kernel_log()
    claimed: dict[str, str] = {}
    for line in lines or ():
        m = _CLAIMED.search(line)
        if m:
            claimed[m.group(1)] = m.group(2)
    return Evidence(brltty_pids(scene.env.proc), claimed, lines is not None)


def check(scene: Scene) -> list[Finding]:
    evidence = gather(scene)
    found = []
    for adapter in scene.adapters:
        finding = _adapter(adapter, evidence)
        if finding is not None:
            found.append(finding)
    if not found and evidence.pids and not scene.adapters:
        found.append(Finding(
            "brltty", NOTE,
            Text(f"brltty (the braille-display service, PID {evidence.pids[0]}) is running: on "
                 f"Ubuntu 22.04 it takes CH340 and CP2102 adapters as soon as they are plugged "
                 f"in, so the port appears and vanishes.",
                 f"brltty（盲文显示器服务，PID {evidence.pids[0]}）正在运行：在 Ubuntu 22.04 上"
                 f"它会在 CH340 和 CP2102 插入时立刻占用它们，串口出现后马上消失。"),
            REMOVE, facts=_facts(evidence)))
    return found


def _facts(evidence: Evidence) -> dict:
    return {"brltty_pids": list(evidence.pids), "claimed_in_kernel_log": evidence.claimed,
            "kernel_log_readable": evidence.log_readable}


def _adapter(adapter: Adapter, evidence: Evidence) -> Finding | None:
    device = adapter.device
    in_log = device.name in evidence.claimed
    where = f"{adapter.chip} ({adapter.ids}) on USB {device.name}"
    where_zh = f"USB {device.name} 上的 {adapter.chip}（{adapter.ids}）"
    who = f"brltty (PID {evidence.pids[0]})" if evidence.pids else "brltty"
    facts = dict(_facts(evidence), usb=device.name)
    if not device.ttys and (USBFS in device.drivers or not device.drivers) \
            and (in_log or evidence.pids):
        return Finding(
            "brltty", PROBLEM,
            Text(f"{who}, the braille-display service, has taken the {where}, so it has no "
                 f"serial port.",
                 f"盲文显示器服务 {who} 占用了{where_zh}，所以它没有串口。"),
            REMOVE, facts=facts)
    if not device.ttys and USBFS in device.drivers:
        return Finding(
            "brltty", PROBLEM,
            Text(f"A program holds the {where} through usbfs (not brltty, as far as can be "
                 f"seen), so no serial driver can take it.",
                 f"有程序通过 usbfs 占用了{where_zh}（看起来不是 brltty），所以串口驱动无法接管它。"),
            Text("Close programs that talk to USB devices directly (flashing tools, "
                 "virtual machines passing USB through), then unplug and replug the chassis.",
                 "关闭直接访问 USB 设备的程序（烧录工具、转发 USB 的虚拟机），然后拔插一次底盘。"),
            facts=facts)
    if in_log:
        return Finding(
            "brltty", NOTE if device.ttys else PROBLEM,
            Text(f"brltty took the {where} earlier (kernel log: claimed from "
                 f"{evidence.claimed[device.name]}): the port may vanish again.",
                 f"brltty 之前占用过{where_zh}（内核日志：从 {evidence.claimed[device.name]} "
                 f"手里抢走）：串口可能再次消失。"),
            REMOVE, facts=facts)
    return None
