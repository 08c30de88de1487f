"""The port doctor: "why is there no port / why can't I open it?" answered in one run.

Each module checks one cause from an injectable ``Environment`` (sysfs, /proc, /dev, the
user's groups, the kernel log, pyserial's COM port list) and returns findings in English and
Chinese, each with the one command or click that fixes it; ``examine`` runs the ones that apply
to this platform.  The command line (``doctor/cli.py``) and the window's dialog only render the
report.  Qt-free.
"""
from __future__ import annotations

from . import brltty, holder, permission, udev, usb, windows
from .environment import Environment, system
from .findings import NOTE, OK, PROBLEM, Finding, Report
from .scene import Scene

# In the order a person should read them: is it there, is it taken, may I open it, extras.
LINUX_CHECKS = (usb.check, brltty.check, permission.check, holder.check, udev.check)


def examine(env: Environment | None = None, port: str | None = None) -> Report:
    """Look at every cause that applies to ``env``'s platform; ``port``: the one port the
    user asks about (its usability then decides the exit status)."""
    env = env if env is not None else system()
    scene = Scene.look(env, port)
    findings: list[Finding] = []
    if env.platform.startswith("linux"):
        for check in LINUX_CHECKS:
            findings += check(scene)
        candidates = scene.candidates()
    elif env.platform == "win32":
        findings += windows.check(scene)
        candidates = [port] if port else [f.port for f in findings
                                          if f.cause == "usb" and f.level == OK]
    else:  # macOS and the rest: the causes above are Linux's and Windows'
        findings += _elsewhere(scene)
        candidates = [port] if port else [f.port for f in findings if f.level == OK]
    blocked = {f.port for f in findings if f.level == PROBLEM}
    usable = tuple(c for c in candidates if c not in blocked)
    return Report(env.platform, tuple(findings), usable, port)


def _elsewhere(scene: Scene) -> list[Finding]:
    from ..link.ports import list_ports
    from ..protocol.fields import Text
    found = []
    for p in list_ports(scene.env.comports):
        if p.likely_chassis:
            found.append(Finding("usb", OK, Text(f"{p.label()}.", f"{p.label()}。"),
                                 port=p.device))
    if not found:
        found.append(Finding(
            "usb", PROBLEM,
            Text("No port looks like a chassis (this platform's causes are not checked; "
                 "the doctor knows Linux and Windows).",
                 "没有像底盘的串口（本平台的原因不会被检查；诊断只支持 Linux 和 Windows）。"),
            Text("Check the cable (a charge-only cable carries no data) and the chip's driver.",
                 "检查数据线（只能充电的线没有数据线芯）和芯片驱动。")))
    return found


__all__ = ["Environment", "Finding", "NOTE", "OK", "PROBLEM", "Report", "examine", "system"]
