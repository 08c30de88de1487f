"""Linux: is a udev rule installed that gives this chip the name /dev/wheeltec_controller (the
one the vendor's ROS driver opens), does it apply to the port the chip has now, and is the
link there?  Never a problem: the port works without it; the finding says how to get it,
with the rule for the chip it sees (``udev-rule --chip``)."""
from __future__ import annotations

import fnmatch
import os
import re
from dataclasses import dataclass

from ..link.sysfs import UsbTty
from ..protocol.fields import Text
from .findings import NOTE, OK, Finding
from .scene import Adapter, Scene

LINK_NAME = "wheeltec_controller"
_KEY = re.compile(r'(ATTRS?|KERNEL|SUBSYSTEM)(?:\{(\w+)\})?\s*==\s*"([^"]*)"')
RELOAD = "sudo udevadm control --reload-rules && sudo udevadm trigger"


@dataclass(frozen=True)
class Rule:
    file: str
    line: str
    applies: bool  # to the port's kernel name, not only to the chip
    kernel: str | None  # its KERNEL=="..." match, if it has one


def rules_for(scene: Scene, vid: int, pid: int, tty: str) -> list[Rule]:
    """The installed rule lines that make /dev/wheeltec_controller for this chip."""
    found = []
    for directory in scene.env.rules_dirs:
        try:
            names = sorted(n for n in os.listdir(directory) if n.endswith(".rules"))
        except OSError:
            continue
        for name in names:
            path = os.path.join(directory, name)
            try:
                with open(path, encoding="utf-8", errors="replace") as f:
                    lines = f.read().splitlines()
            except OSError:
                continue
            for line in lines:
                if line.lstrip().startswith("#") or LINK_NAME not in line:
                    continue
                keys = {(k, a): v for k, a, v in _KEY.findall(line)}
                ids = (keys.get(("ATTRS", "idVendor")) or keys.get(("ATTR", "idVendor")),
                       keys.get(("ATTRS", "idProduct")) or keys.get(("ATTR", "idProduct")))
                if None in ids or (ids[0].lower(), ids[1].lower()) != (f"{vid:04x}", f"{pid:04x}"):
                    continue
                kernel = keys.get(("KERNEL", ""))
                applies = kernel is None or any(fnmatch.fnmatchcase(tty, p)
                                                for p in kernel.split("|"))
                found.append(Rule(path, line.strip(), applies, kernel))
    return found


def install_command(vid: int, pid: int) -> str:
    return (f"wheeltec-assistant udev-rule --chip {vid:04x}:{pid:04x} | sudo tee "
            f"/etc/udev/rules.d/99-wheeltec.rules && {RELOAD}")


def check(scene: Scene) -> list[Finding]:
    found = []
    for adapter in scene.adapters:
        for tty in adapter.device.ttys:
            found.append(_tty(scene, adapter, tty))
    return found


def _link_target(scene: Scene) -> str | None:
    link = scene.env.controller_link
    return os.path.basename(os.path.realpath(link)) if os.path.islink(link) else None


def _tty(scene: Scene, adapter: Adapter, tty: UsbTty) -> Finding:
    device = adapter.device
    rules = rules_for(scene, device.vid, device.pid, tty.name)
    applying = [r for r in rules if r.applies]
    link = scene.env.controller_link
    target = _link_target(scene)
    node = adapter.node(tty, scene.env.dev)
    facts = {"rules": [{"file": r.file, "applies": r.applies} for r in rules],
             "link": link, "link_target": target}
    install = install_command(device.vid, device.pid)
    if applying and target == tty.name:
        return Finding("udev", OK,
                       Text(f"{link} -> {tty.name} (udev rule in {applying[0].file}).",
                            f"{link} -> {tty.name}（udev 规则在 {applying[0].file}）。"),
                       port=node, facts=facts)
    if applying:
        return Finding(
            "udev", NOTE,
            Text(f"The udev rule in {applying[0].file} names this {adapter.chip}, but "
                 f"{link} does not point to {tty.name} yet.",
                 f"{applying[0].file} 里的 udev 规则包含这个 {adapter.chip}，但 {link} "
                 f"还没有指向 {tty.name}。"),
            Text(f"{RELOAD}  (or unplug and replug the chassis)",
                 f"{RELOAD}  （或拔插一次底盘）"),
            port=node, facts=facts)
    if rules:
        rule = rules[0]
        return Finding(
            "udev", NOTE,
            Text(f"The udev rule in {rule.file} matches this {adapter.chip} only as "
                 f"KERNEL==\"{rule.kernel}\", but its port is {tty.name}: {link} is not made.",
                 f"{rule.file} 里的 udev 规则只匹配 KERNEL==\"{rule.kernel}\"，而这个 "
                 f"{adapter.chip} 的串口是 {tty.name}：不会生成 {link}。"),
            Text(f"Install the rule that matches any port name: {install}",
                 f"安装不限串口名的规则：{install}"),
            port=node, facts=facts)
    return Finding(
        "udev", NOTE,
        Text(f"No udev rule gives this {adapter.chip} the stable name {link} (the name the "
             f"vendor's ROS driver opens); the port works without it as {node}.",
             f"没有 udev 规则给这个 {adapter.chip} 固定的名字 {link}（厂家 ROS 驱动打开的名字）；"
             f"没有它串口也能以 {node} 使用。"),
        Text(install, install), port=node, facts=facts)
