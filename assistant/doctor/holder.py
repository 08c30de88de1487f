"""POSIX: does another program have the port open?  The same holders the link's refusal names
(``link/exclusive.py``: flock, UUCP lock file, /proc/*/fd), with the next step: close it."""
from __future__ import annotations

from ..protocol.fields import Text
from .findings import NOTE, PROBLEM, Finding
from .scene import Scene

# What a ROS chassis driver's process is called (ROS 1 nodes and ROS 2 launch).
ROS_NAMES = ("wheeltec_robot", "turn_on_wheeltec", "roslaunch", "ros2", "rosmaster")


def check(scene: Scene) -> list[Finding]:
    found = []
    for node in scene.candidates():
        try:
            scene.env.stat(node)
        except OSError:
            continue  # permission.py reports a missing node
        try:
            holders = scene.env.holders_of(node)
        except Exception:  # noqa: BLE001 - naming the holder is a nicety, never a crash
            continue
        others = [h for h in holders if h.pid != scene.env.self_pid]
        if others:
            found.append(_held(node, others))
        elif holders:
            found.append(Finding(
                "holder", NOTE,
                Text(f"{node} is open in this program.", f"{node} 已在本程序中打开。"),
                port=node, facts={"holders": [{"pid": h.pid, "name": h.name} for h in holders]}))
    return found


def _held(node: str, holders) -> Finding:
    first = holders[0]
    names = ", ".join(str(h) for h in holders[:3])
    ros = any(any(r in h.name for r in ROS_NAMES) for h in holders)
    if ros:
        fix = Text(f"Stop the ROS launch (Ctrl-C in its terminal), or: kill {first.pid}",
                   f"停止 ROS 的 launch（在它的终端按 Ctrl-C），或者：kill {first.pid}")
    else:
        fix = Text(f"Close {first.name}, or end it: kill {first.pid}",
                   f"关闭 {first.name}，或结束它：kill {first.pid}")
    return Finding(
        "holder", PROBLEM,
        Text(f"{node} is in use by {names}: a serial port takes one program at a time.",
             f"{node} 正被 {names} 使用：一个串口同一时间只能给一个程序用。"),
        fix, port=node,
        facts={"holders": [{"pid": h.pid, "name": h.name} for h in holders]})
