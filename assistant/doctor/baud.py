"""The baud finder: garbled bytes are most often a wrong baud rate.  It listens to the port at
each standard rate (115200, the chassis' default, first) for frames the stream parser accepts
(header, length, tail and BCC all right) and names the rate they come at.  It never sends a
byte: the port is opened once and only its rate changes, so no command, zero frame or
preamble reaches the chassis, and the lines are held as the link holds them.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Callable

from ..protocol import StreamParser
from ..protocol.fields import Text
from .findings import NOTE, OK, PROBLEM, Finding, Report

# 115200 first: what the chassis speaks unless its firmware was changed.
STANDARD_BAUDS = (115200, 9600, 19200, 38400, 57600, 230400, 460800, 921600)
DEFAULT_BAUD = 115200
LISTEN_S = 1.0  # per rate at most: a chassis sends 10-100 frames a second
ENOUGH_FRAMES = 3  # valid frames that settle a rate (garble never makes one: BCC and tail)
SETTLE_S = 0.05  # after a rate change, what was on its way at the old rate is dropped


@dataclass(frozen=True)
class Heard:
    """What one rate brought."""
    baud: int
    bytes: int
    frames: int
    bad_checksum: int
    seconds: float


@dataclass(frozen=True)
class BaudScan:
    port: str
    heard: tuple[Heard, ...]

    @property
    def fits(self) -> int | None:
        """The rate at which the chassis' frames came, if one did."""
        best = max(self.heard, key=lambda h: h.frames, default=None)
        return best.baud if best is not None and best.frames >= ENOUGH_FRAMES else None

    @property
    def silent(self) -> bool:
        return not any(h.bytes for h in self.heard)

    def to_json(self) -> dict:
        return {"port": self.port, "fits": self.fits,
                "heard": [vars(h) for h in self.heard]}


def listen(port, rates=STANDARD_BAUDS, listen_s: float = LISTEN_S,
           clock: Callable[[], float] = time.monotonic) -> tuple[Heard, ...]:
    """On an open pyserial port: at each rate, read for up to ``listen_s`` (less once
    ENOUGH_FRAMES valid frames came) and count what the parser makes of it.  Reads only."""
    heard = []
    for baud in rates:
        port.baudrate = baud
        time.sleep(SETTLE_S)
        port.reset_input_buffer()
        parser = StreamParser()
        start = clock()
        while clock() - start < listen_s and sum(parser.frames.values()) < ENOUGH_FRAMES:
            data = port.read(max(1, port.in_waiting))
            if data:
                parser.feed(data)
        parser.flush()
        heard.append(Heard(baud, parser.bytes_in, sum(parser.frames.values()),
                           sum(parser.bad_checksum.values()), round(clock() - start, 3)))
        if heard[-1].frames >= ENOUGH_FRAMES:
            break  # found: the rates after it are not listened to
    return tuple(heard)


def find_baud(url: str, rates=STANDARD_BAUDS, listen_s: float | None = None) -> BaudScan:
    """Open ``url`` (as the link does: exclusively, DTR and RTS held) and listen at each
    rate (``listen_s`` each at most, default LISTEN_S); PortOpenError when it cannot be
    opened."""
    from ..link.line import LineSettings, open_port
    port = open_port(LineSettings(url, baud=rates[0]))
    try:
        return BaudScan(url, listen(port, rates, LISTEN_S if listen_s is None else listen_s))
    finally:
        port.close()


def verdict(scan: BaudScan) -> Finding:
    port, fits = scan.port, scan.fits
    facts = scan.to_json()
    if fits == DEFAULT_BAUD:
        h = next(h for h in scan.heard if h.baud == fits)
        return Finding("baud", OK,
                       Text(f"{port} speaks at {fits} baud: {h.frames} valid frames in "
                            f"{h.seconds:.1f} s.",
                            f"{port} 的波特率是 {fits}：{h.seconds:.1f} 秒内收到 {h.frames} 个有效帧。"),
                       port=port, facts=facts)
    if fits is not None:
        return Finding(
            "baud", NOTE,
            Text(f"{port} speaks at {fits} baud, not the chassis' usual {DEFAULT_BAUD}: at any "
                 f"other rate its bytes look garbled.",
                 f"{port} 的波特率是 {fits}，不是底盘通常的 {DEFAULT_BAUD}：用别的波特率收到的"
                 f"字节都像乱码。"),
            Text(f"Set the baud rate to {fits}: in the window's port bar, or --baud {fits} on "
                 f"the command line.",
                 f"把波特率设为 {fits}：在窗口的串口栏里设置，或在命令行加 --baud {fits}。"),
            port=port, facts=facts)
    each = max((h.seconds for h in scan.heard), default=0.0)
    if scan.silent:
        return Finding(
            "baud", PROBLEM,
            Text(f"{port} said nothing at any standard rate ({each:.1f} s each): the chassis "
                 f"is off, or this is not its port.",
                 f"{port} 在所有标准波特率下（每个 {each:.1f} 秒）都没有数据：底盘没开机，或者这"
                 f"不是底盘的串口。"),
            Text("Switch the chassis on (power switch on, battery charged) and check it is this "
                 "port: wheeltec-assistant doctor",
                 "打开底盘电源（电源开关打开，电池有电），并确认是这个串口：wheeltec-assistant doctor"),
            port=port, facts=facts)
    return Finding(
        "baud", PROBLEM,
        Text(f"{port} sends bytes, but no valid chassis frame at any standard rate "
             f"({', '.join(str(b) for b in STANDARD_BAUDS)}).",
             f"{port} 有数据，但在所有标准波特率（{', '.join(str(b) for b in STANDARD_BAUDS)}）"
             f"下都没有有效的底盘数据帧。"),
        Text("This is probably not the chassis' port (a lidar, a GPS and a debug console also "
             "use USB serial): try the other ports, or check the line is 8N1.",
             "这可能不是底盘的串口（雷达、GPS、调试串口也用 USB 串口）：试试其他串口，"
             "或检查串口格式是否为 8N1。"),
        port=port, facts=facts)


def with_baud(report: Report, port: str,
              scan: Callable[[str], BaudScan] = find_baud) -> Report:
    """The report with the baud finder's verdict on ``port`` added."""
    from ..link.line import PortOpenError
    try:
        finding = verdict(scan(port))
    except PortOpenError as e:
        finding = Finding("baud", PROBLEM,
                          Text(f"The baud rate could not be looked for: {e}",
                               f"无法查找波特率：{e}"), port=port)
    findings = report.findings + (finding,)
    usable = report.usable if finding.level != PROBLEM else tuple(
        p for p in report.usable if p != port)
    return replace(report, findings=findings, usable=usable)


def not_looked_for(report: Report, port: str) -> Report:
    """The report with a word that the baud rate was not looked for: the port cannot be
    opened (the findings above say why)."""
    finding = Finding("baud", NOTE,
                      Text(f"The baud rate of {port} was not looked for: the port cannot be "
                           f"opened yet (see above).",
                           f"没有查找 {port} 的波特率：这个串口现在还打不开（原因见上）。"),
                      port=port)
    return replace(report, findings=report.findings + (finding,))
