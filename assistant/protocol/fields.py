"""The field tables: one declarative table per WHEELTEC frame type.

Everything that decodes, encodes, annotates, explains, plots or exports a field reads these
tables; there is no second list of field names anywhere.  Facts come from
``shared/docs/protocol.md`` (the firmware), not from the vendor manual where the two disagree.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Mapping

import struct

import numpy as np


@dataclass(frozen=True)
class Text:
    """A short string in English and Chinese."""

    en: str
    zh: str

    def get(self, lang: str = "en") -> str:
        return self.zh if lang.lower().startswith("zh") else self.en


# How each kind of field is laid out on the wire.  Multi-byte values are big-endian.
_KIND_DTYPE = {
    "const": "u1",  # a fixed byte: header or tail
    "bcc": "u1",  # the XOR checksum
    "u8": "u1",
    "i16": ">i2",
    "u16": ">u2",
    "u32": ">u4",
}
_KIND_STRUCT = {"const": "B", "bcc": "B", "u8": "B", "i16": "h", "u16": "H", "u32": "I"}
_KIND_SIZE = {"const": 1, "bcc": 1, "u8": 1, "i16": 2, "u16": 2, "u32": 4}
_KIND_RANGE = {
    "u8": (0, 0xFF),
    "i16": (-0x8000, 0x7FFF),
    "u16": (0, 0xFFFF),
    "u32": (0, 0xFFFFFFFF),
}


@dataclass(frozen=True)
class Field:
    """One field of a frame.

    ``si = raw / divisor``; a field with ``divisor == 1`` and no unit is an integer
    (a flag, a mode, a count) and stays one when decoded.
    """

    name: str  # JSON key, CSV column and plot channel name
    offset: int
    kind: str  # one of _KIND_DTYPE
    label: Text
    explain: Text
    divisor: float = 1
    unit: str = ""  # SI unit of the decoded value
    raw_unit: str = ""  # unit of the value on the wire
    group: str = ""  # colour/plot group: header, flag, velocity, accel, gyro, battery, ...
    value: int | None = None  # for "const" fields: the fixed byte
    meanings: Mapping[int, Text] = field(default_factory=dict)  # named raw values
    exported: bool = True  # appears in decode --json and in exports

    @property
    def size(self) -> int:
        return _KIND_SIZE[self.kind]

    @property
    def dtype(self) -> str:
        return _KIND_DTYPE[self.kind]

    @property
    def span(self) -> range:
        return range(self.offset, self.offset + self.size)

    @property
    def is_value(self) -> bool:
        """True for fields that carry data (not header, tail or checksum)."""
        return self.kind not in ("const", "bcc")

    @property
    def scaled(self) -> bool:
        return self.divisor != 1 or bool(self.unit)

    @property
    def raw_range(self) -> tuple[int, int]:
        return _KIND_RANGE.get(self.kind, (0, 0xFF))

    def si(self, raw: int) -> int | float:
        """The decoded value of a raw integer: SI units for scaled fields, else the integer."""
        if self.scaled:
            return raw / self.divisor
        return int(raw)

    def meaning(self, raw: int, lang: str = "en") -> str:
        text = self.meanings.get(int(raw))
        if text is None:
            text = self.meanings.get(-1)  # -1 stands for "any other value"
        return text.get(lang) if text else ""


@dataclass(frozen=True, repr=False)
class FrameSpec:
    """A frame type: fixed length, a header and a tail byte, a BCC just before the tail."""

    name: str  # "uplink", "recharge", "ultrasonic", "command"
    direction: str  # "up" (chassis -> PC) or "down" (PC -> chassis)
    length: int
    label: Text
    explain: Text
    fields: tuple[Field, ...]

    def __post_init__(self) -> None:
        # The tables are data; check them once at import so a typo can never ship.
        pos = 0
        for f in self.fields:
            if f.offset != pos:
                raise ValueError(f"{self.name}.{f.name}: offset {f.offset}, expected {pos}")
            pos += f.size
        if pos != self.length:
            raise ValueError(f"{self.name}: fields cover {pos} bytes, frame is {self.length}")
        first, bcc_field, last = self.fields[0], self.fields[-2], self.fields[-1]
        if first.kind != "const" or last.kind != "const" or bcc_field.kind != "bcc":
            raise ValueError(f"{self.name}: must be header ... bcc tail")
        names = [f.name for f in self.fields]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: duplicate field names")

    def __repr__(self) -> str:
        return f"<FrameSpec {self.name}>"

    @property
    def header(self) -> int:
        return self.fields[0].value  # type: ignore[return-value]

    @property
    def tail(self) -> int:
        return self.fields[-1].value  # type: ignore[return-value]

    @property
    def bcc_index(self) -> int:
        """Index of the BCC byte; it is the XOR of every byte before it, header included."""
        return self.length - 2

    @property
    def value_fields(self) -> tuple[Field, ...]:
        return tuple(f for f in self.fields if f.is_value)

    @property
    def exported_fields(self) -> tuple[Field, ...]:
        return tuple(f for f in self.fields if f.exported)

    @cached_property
    def dtype(self) -> np.dtype:
        """A numpy structured dtype whose itemsize is the frame length: a (k, length) uint8
        block viewed through it gives every field of k frames at once."""
        return np.dtype([(f.name, f.dtype) for f in self.fields])

    @cached_property
    def wire_struct(self) -> struct.Struct:
        """The whole frame as a compiled big-endian struct, one item per field in order."""
        return struct.Struct(">" + "".join(_KIND_STRUCT[f.kind] for f in self.fields))

    @cached_property
    def _by_name(self) -> dict[str, Field]:
        return {f.name: f for f in self.fields}

    def field(self, name: str) -> Field:
        f = self._by_name.get(name)
        if f is None:
            raise KeyError(f"{self.name} has no field {name!r}")
        return f


def _header(value: int) -> Field:
    return Field(
        "header", 0, "const", Text("header", "帧头"),
        Text(f"Frame start, always 0x{value:02X}.", f"帧头，固定为 0x{value:02X}。"),
        group="header", value=value, exported=False,
    )


def _bcc(offset: int) -> Field:
    return Field(
        "bcc", offset, "bcc", Text("BCC", "BCC 校验"),
        Text(f"Checksum: XOR of bytes 0–{offset - 1}, the header included.",
             f"校验位：第 0–{offset - 1} 字节（含帧头）的异或值。"),
        group="bcc",
    )


def _tail(offset: int, value: int) -> Field:
    return Field(
        "tail", offset, "const", Text("tail", "帧尾"),
        Text(f"Frame end, always 0x{value:02X}.", f"帧尾，固定为 0x{value:02X}。"),
        group="tail", value=value, exported=False,
    )


def _velocity(name: str, offset: int, axis: str, en: str, zh: str) -> Field:
    if axis == "z":
        return Field(
            name, offset, "i16", Text("Z velocity", "Z 轴速度"), Text(en, zh),
            divisor=1000, unit="rad/s", raw_unit="mrad/s", group="velocity",
        )
    return Field(
        name, offset, "i16", Text(f"{axis.upper()} velocity", f"{axis.upper()} 轴速度"),
        Text(en, zh), divisor=1000, unit="m/s", raw_unit="mm/s", group="velocity",
    )


# Accelerometer: ±2 g range, the firmware divides by 1671.84; the manual rounds it to 1672.
ACCEL_LSB_PER_MS2 = 1672
# Gyroscope: ±500 °/s range, the firmware multiplies by 0.00026644 (= 1 / 3753).
GYRO_LSB_PER_RADS = 3753

_AXIS_DIR = {
    "x": ("forward", "向前"),
    "y": ("left", "向左"),
    "z": ("up", "向上"),
}


def _accel(axis: str, offset: int) -> Field:
    d_en, d_zh = _AXIS_DIR[axis]
    extra_en = " Keeps gravity: about +9.8 (raw ≈ 16384) at rest." if axis == "z" else ""
    extra_zh = "含重力：静止时约 +9.8（原始值约 16384）。" if axis == "z" else ""
    return Field(
        f"a{axis}", offset, "i16",
        Text(f"accel {axis.upper()}", f"{axis.upper()} 轴加速度"),
        Text(f"Accelerometer, + = {d_en}; raw ÷ {ACCEL_LSB_PER_MS2} = m/s² (±2 g).{extra_en}",
             f"加速度计，正方向{d_zh}；原始值 ÷ {ACCEL_LSB_PER_MS2} = m/s²（量程 ±2 g）。{extra_zh}"),
        divisor=ACCEL_LSB_PER_MS2, unit="m/s²", raw_unit="LSB", group="accel",
    )


def _gyro(axis: str, offset: int) -> Field:
    extra_en = " Sent as 0 while flag_stop is set." if axis == "z" else ""
    extra_zh = "flag_stop 非零时固件发送 0。" if axis == "z" else ""
    sense_en = "+ = counter-clockwise seen from above (REP-103)" if axis == "z" else \
        "right-hand rule about the axis"
    sense_zh = "正方向为俯视逆时针（REP-103）" if axis == "z" else "绕该轴右手定则为正"
    return Field(
        f"g{axis}", offset, "i16",
        Text(f"gyro {axis.upper()}", f"{axis.upper()} 轴角速度"),
        Text(f"Gyroscope, {sense_en}; raw ÷ {GYRO_LSB_PER_RADS} = rad/s (±500 °/s).{extra_en}",
             f"陀螺仪，{sense_zh}；原始值 ÷ {GYRO_LSB_PER_RADS} = rad/s（量程 ±500 °/s）。{extra_zh}"),
        divisor=GYRO_LSB_PER_RADS, unit="rad/s", raw_unit="LSB", group="gyro",
    )


UPLINK = FrameSpec(
    "uplink", "up", 24,
    Text("uplink status frame", "上行状态帧"),
    Text("Chassis status: velocities, IMU and battery, sent at 20 Hz.",
         "底盘状态：速度、IMU 与电池电压，每秒 20 帧。"),
    (
        _header(0x7B),
        Field(
            "flag_stop", 1, "u8", Text("flag_stop", "停止标志 flag_stop"),
            Text("0 = motors enabled; non-zero = stopped (battery < 20 V, e-stop switch off, "
                 "failed self-check or a drive fault, by firmware). A state, not an ack.",
                 "0 = 电机使能；非零 = 停止（电池低于 20 V、急停开关关闭、自检失败或驱动故障，"
                 "视固件而定）。是状态，不是应答。"),
            group="flag",
            meanings={0: Text("motors enabled", "电机使能"),
                      -1: Text("stopped: motors disabled", "停止：电机失能")},
        ),
        _velocity("vx", 2, "x", "Measured forward speed (wheel encoders, forward kinematics); "
                  "+ = forward.", "测得的前进速度（编码器经运动学正解）；正为向前。"),
        _velocity("vy", 4, "y", "Measured sideways speed; + = left. Non-zero only on mecanum "
                  "and omni chassis.", "测得的横向速度；正为向左。仅麦轮、全向轮底盘非零。"),
        _velocity("vz", 6, "z", "Measured yaw rate; + = counter-clockwise seen from above "
                  "(REP-103, as the firmware does; the manual's §1.1 says clockwise).",
                  "测得的偏航角速度；俯视逆时针为正（REP-103，与固件一致；手册 1.1 节写作顺时针有误）。"),
        _accel("x", 8), _accel("y", 10), _accel("z", 12),
        _gyro("x", 14), _gyro("y", 16), _gyro("z", 18),
        Field(
            "battery", 20, "u16", Text("battery", "电池电压"),
            Text("Battery voltage in mV, unsigned (the firmware declares it signed). "
                 "6S: 20.0 V empty, 25.2 V full; motors stop below 20 V.",
                 "电池电压（mV，无符号；固件声明为有符号）。6S：20.0 V 为空，25.2 V 为满；低于 20 V 停机。"),
            divisor=1000, unit="V", raw_unit="mV", group="battery",
        ),
        _bcc(22),
        _tail(23, 0x7D),
    ),
)

RECHARGE = FrameSpec(
    "recharge", "up", 8,
    Text("auto-recharge frame", "自动回充帧"),
    Text("Charging state, sent after each status frame on chassis with a charging dock.",
         "充电状态，带回充装置的底盘在每个状态帧后发送。"),
    (
        _header(0x7C),
        Field(
            "charge_current", 1, "i16", Text("charging current", "充电电流"),
            Text("Current into the battery from the dock.", "充电桩流入电池的电流。"),
            divisor=1000, unit="A", raw_unit="mA", group="current",
        ),
        Field(
            "ir_receivers", 3, "u8", Text("IR receivers", "红外接收数"),
            Text("How many infrared receivers see the dock (0–4).",
                 "看到充电桩红外信号的接收头个数（0–4）。"),
            group="flag",
        ),
        Field(
            "charging", 4, "u8", Text("charging", "正在充电"),
            Text("1 while the battery is charging.", "正在充电时为 1。"), group="flag",
            meanings={0: Text("not charging", "未充电"), 1: Text("charging", "充电中")},
        ),
        Field(
            "recharge_mode", 5, "u8", Text("recharge mode", "回充模式"),
            Text("1 while the chassis is in auto-recharge mode.", "处于自动回充模式时为 1。"),
            group="flag",
            meanings={0: Text("off", "关闭"), 1: Text("on", "开启")},
        ),
        _bcc(6),
        _tail(7, 0x7F),
    ),
)


def _distance(i: int) -> Field:
    return Field(
        f"distance{i}", 1 + 2 * (i - 1), "i16",
        Text(f"ultrasonic {i}", f"超声波 {i}"),
        Text(f"Distance measured by ultrasonic sensor {i}.", f"第 {i} 路超声波测得的距离。"),
        divisor=1000, unit="m", raw_unit="mm", group="distance",
    )


ULTRASONIC = FrameSpec(
    "ultrasonic", "up", 19,
    Text("S-series ultrasonic frame", "S 系列超声波帧"),
    Text("Six ultrasonic distances and the self-check fault bits (S-series only).",
         "六路超声波距离与自检故障位（仅 S 系列）。"),
    (
        _header(0xFA),
        *(_distance(i) for i in range(1, 7)),
        Field(
            "faults", 13, "u32", Text("fault bits", "故障位"),
            Text("Self-check fault bits; 0 = no fault.", "自检故障位；0 = 无故障。"),
            group="flag", meanings={0: Text("no fault", "无故障"),
                                    -1: Text("fault reported", "有故障")},
        ),
        _bcc(17),
        _tail(18, 0xFC),
    ),
)

# What byte 1 of a command frame selects (protocol.md, "The mode byte in detail").
_MODE_MEANINGS: Mapping[int, Text] = {
    0: Text("velocity control", "速度控制"),
    1: Text("auto-recharge", "自动回充"),
    2: Text("auto-recharge", "自动回充"),
    3: Text("set IR-docking speeds", "设置红外对接速度"),
    4: Text("RGB light: bytes 3–5 are R, G, B", "RGB 灯：第 3–5 字节为 R、G、B"),
    0x0F: Text("buzzer, a debug feature", "蜂鸣器，调试功能"),
    -1: Text("unknown mode", "未知模式"),
}

COMMAND = FrameSpec(
    "command", "down", 11,
    Text("velocity command frame", "速度控制帧"),
    Text("Host → chassis target velocities. Most firmware keeps the last one for ever.",
         "上位机 → 底盘的目标速度。多数固件会一直执行最后一条。"),
    (
        _header(0x7B),
        Field(
            "mode", 1, "u8", Text("mode", "模式"),
            Text("\"Reserved\" in the manual. 0 = velocity control; 1/2 = auto-recharge; "
                 "3 = IR-docking speeds; 4 = RGB light (bytes 3–5 are R, G, B).",
                 "手册称“预留位”。0 = 速度控制；1/2 = 自动回充；3 = 设置红外对接速度；"
                 "4 = RGB 灯（第 3–5 字节为 R、G、B）。"),
            group="flag", meanings=_MODE_MEANINGS,
        ),
        Field(
            "flag", 2, "u8", Text("flag", "标志"),
            Text("\"Reserved\" in the manual. Ignored by C50X/C50C; on the S-series a "
                 "non-zero value turns its command watchdog off.",
                 "手册称“预留位”。C50X/C50C 忽略；S 系列非零时关闭其指令看门狗。"),
            group="flag",
        ),
        _velocity("vx", 3, "x", "Target forward speed; + = forward. Firmware clamps to 3.5 m/s "
                  "and ramps at about 2 m/s².", "目标前进速度；正为向前。固件限幅 3.5 m/s，"
                  "加速度约 2 m/s²。"),
        _velocity("vy", 5, "y", "Target sideways speed; + = left. Mecanum and omni only.",
                  "目标横向速度；正为向左。仅麦轮、全向轮。"),
        _velocity("vz", 7, "z", "Target yaw rate; + = counter-clockwise seen from above "
                  "(REP-103). Ackermann turns it into a steering angle.",
                  "目标偏航角速度；俯视逆时针为正（REP-103）。阿克曼底盘将其换算为转向角。"),
        Field(
            "bcc", 9, "bcc", Text("BCC", "BCC 校验"),
            Text("Checksum: XOR of bytes 0–8, the header included.",
                 "校验位：第 0–8 字节（含帧头）的异或值。"),
            group="bcc", exported=False,  # fully derived from the values a command carries
        ),
        _tail(10, 0x7D),
    ),
)


# -- the command frame by mode -----------------------------------------------------------------
# One frame type on the wire (COMMAND frames it: one spec per header byte), whose bytes 2-8 mean
# something else in each mode.  Each mode's meaning is a table of its own below, with COMMAND's
# header, length, BCC and tail; ``command_spec`` picks the one a frame's byte 1 selects, and
# everything that decodes a command asks it.  Modes 0-2 share COMMAND's columns, so a capture's
# commanded velocities stay one series whichever of them the stream was in.

def _command_mode(en: str, zh: str) -> Field:
    return Field("mode", 1, "u8", Text("mode", "模式"), Text(en, zh), group="flag",
                 meanings=_MODE_MEANINGS)


def _command_byte(name: str, offset: int, label: Text, en: str, zh: str,
                  exported: bool = True) -> Field:
    """A byte that carries nothing in its mode, or whose meaning is not known: shown raw."""
    return Field(name, offset, "u8", label, Text(en, zh), group="raw", exported=exported)


def _unused(offset: int, mode_en: str, mode_zh: str) -> Field:
    return _command_byte(
        f"byte{offset}", offset, Text(f"byte {offset} (unused)", f"第 {offset} 字节（未用）"),
        f"Not read by the firmware in {mode_en}; normally 0.",
        f"{mode_zh}下固件不读取此字节，通常为 0。", exported=False)


_COMMAND_FLAG = COMMAND.field("flag")
_COMMAND_BCC = COMMAND.field("bcc")
_COMMAND_TAIL = COMMAND.field("tail")

COMMAND_RECHARGE = FrameSpec(
    "command_recharge", "down", 11,
    Text("auto-recharge command frame", "自动回充控制帧"),
    Text("Mode 1 or 2 turns auto-recharge on and carries velocities like mode 0. Every frame "
         "streamed while docking must keep the mode: a mode-0 frame turns recharge off. Only "
         "byte 5 of the 0x7C frame confirms it.",
         "模式 1 或 2 开启自动回充，并像模式 0 一样携带速度。回充期间持续发送的每一帧都须保持该模式："
         "模式 0 的帧会关闭回充。只有 0x7C 帧第 5 字节才能确认回充已开启。"),
    (
        _header(0x7B),
        _command_mode("1 = auto-recharge on, the velocities drive until the dock's IR is seen; "
                      "2 = auto-recharge on, the velocities are ignored and the robot docks once "
                      "it sees the IR.",
                      "1 = 开启自动回充，看到充电桩红外信号前按所给速度行驶；2 = 开启自动回充，忽略所给速度，"
                      "看到红外信号后自行对接。"),
        _COMMAND_FLAG,
        _velocity("vx", 3, "x", "Target forward speed; + = forward. Drives in mode 1 until the "
                  "dock's IR is seen; ignored in mode 2.",
                  "目标前进速度；正为向前。模式 1 下在看到红外信号前生效；模式 2 下被忽略。"),
        _velocity("vy", 5, "y", "Target sideways speed; + = left (mecanum and omni only). As vx: "
                  "mode 1 only, until the IR is seen.",
                  "目标横向速度；正为向左（仅麦轮、全向轮）。与 vx 相同：仅模式 1、看到红外信号前生效。"),
        _velocity("vz", 7, "z", "Target yaw rate; + = counter-clockwise seen from above "
                  "(REP-103). As vx: mode 1 only, until the IR is seen.",
                  "目标偏航角速度；俯视逆时针为正（REP-103）。与 vx 相同：仅模式 1、看到红外信号前生效。"),
        _COMMAND_BCC,
        _COMMAND_TAIL,
    ),
)


def _docking(name: str, offset: int, axis: str, en: str, zh: str) -> Field:
    unit, raw_unit = ("rad/s", "mrad/s") if axis == "z" else ("m/s", "mm/s")
    return Field(
        name, offset, "i16",
        Text(f"docking {axis.upper()} speed", f"对接 {axis.upper()} 轴速度"), Text(en, zh),
        divisor=1000, unit=unit, raw_unit=raw_unit, group="velocity",
    )


COMMAND_DOCKING = FrameSpec(
    "command_docking", "down", 11,
    Text("docking-speed frame", "对接速度设置帧"),
    Text("Mode 3 sets the speeds the auto-recharge logic docks at (bytes 3–8 as X, Y, Z). "
         "Nothing moves, and auto-recharge stays as it is.",
         "模式 3 设置自动回充逻辑对接时使用的速度（第 3–8 字节为 X、Y、Z）。不会运动，"
         "自动回充状态保持不变。"),
    (
        _header(0x7B),
        _command_mode("3 = set the IR-docking speeds; no motion.",
                      "3 = 设置红外对接速度；不运动。"),
        _COMMAND_FLAG,
        _docking("dock_vx", 3, "x", "Forward speed the robot docks at; + = forward.",
                 "对接时的前进速度；正为向前。"),
        _docking("dock_vy", 5, "y", "Sideways speed the robot docks at; + = left (mecanum and "
                 "omni only).", "对接时的横向速度；正为向左（仅麦轮、全向轮）。"),
        _docking("dock_vz", 7, "z", "Yaw rate the robot docks at; + = counter-clockwise seen "
                 "from above (REP-103).", "对接时的偏航角速度；俯视逆时针为正（REP-103）。"),
        _COMMAND_BCC,
        _COMMAND_TAIL,
    ),
)


def _colour(name: str, offset: int, en: str, zh: str) -> Field:
    return Field(
        name, offset, "u8", Text(en, zh),
        Text(f"{en.capitalize()} brightness, 0–255; used when byte 2 is 1.",
             f"{zh}色亮度，0–255；第 2 字节为 1 时生效。"),
        group="colour",
    )


COMMAND_LIGHTS = FrameSpec(
    "command_lights", "down", 11,
    Text("S-series lights frame", "S 系列灯光帧"),
    Text("Mode 4 (S-series): byte 2 = 1 sets the RGB lights to R, G, B (bytes 3–5); byte 2 = 0 "
         "returns them to the firmware's own lighting. Motion is not changed.",
         "模式 4（S 系列）：第 2 字节为 1 时把 RGB 灯设为 R、G、B（第 3–5 字节）；为 0 时恢复固件"
         "自带的灯光。不改变运动。"),
    (
        _header(0x7B),
        _command_mode("4 = the S-series RGB lights.", "4 = S 系列 RGB 灯。"),
        Field(
            "flag", 2, "u8", Text("flag: set colour", "标志：设置颜色"),
            Text("1 = set the colour R, G, B; 0 = back to the firmware's default lighting.",
                 "1 = 设置颜色 R、G、B；0 = 恢复固件默认灯光。"),
            group="flag",
            meanings={0: Text("back to default", "恢复默认"), 1: Text("set colour", "设置颜色"),
                      -1: Text("neither 1 (set) nor 0 (default)",
                               "既非 1（设置）也非 0（默认）")},
        ),
        _colour("r", 3, "red", "红"),
        _colour("g", 4, "green", "绿"),
        _colour("b", 5, "blue", "蓝"),
        *(_unused(i, "mode 4", "模式 4 ") for i in (6, 7, 8)),
        _COMMAND_BCC,
        _COMMAND_TAIL,
    ),
)

BUZZER_TOGGLE = 0xF0  # byte 2 of a mode-0x0F frame that toggles the buzzer

COMMAND_BUZZER = FrameSpec(
    "command_buzzer", "down", 11,
    Text("S-series buzzer frame", "S 系列蜂鸣器帧"),
    Text("Mode 0x0F with byte 2 = 0xF0 toggles the buzzer (S-series; the firmware's source "
         "marks it a debug feature). Motion is not changed.",
         "模式 0x0F 且第 2 字节为 0xF0 时切换蜂鸣器（S 系列；固件源码标注为调试功能）。不改变运动。"),
    (
        _header(0x7B),
        _command_mode("0x0F = the S-series buzzer (a debug feature of the firmware).",
                      "0x0F = S 系列蜂鸣器（固件的调试功能）。"),
        Field(
            "buzzer", 2, "u8", Text("buzzer", "蜂鸣器"),
            Text("0xF0 toggles the buzzer: on if it was off, off if it was on.",
                 "0xF0 切换蜂鸣器：关则开，开则关。"),
            group="flag",
            meanings={BUZZER_TOGGLE: Text("toggle the buzzer", "切换蜂鸣器"),
                      -1: Text("not 0xF0: the buzzer is not toggled",
                               "不是 0xF0：蜂鸣器不切换")},
        ),
        *(_unused(i, "mode 0x0F", "模式 0x0F ") for i in range(3, 9)),
        _COMMAND_BCC,
        _COMMAND_TAIL,
    ),
)

COMMAND_RAW = FrameSpec(
    "command_raw", "down", 11,
    Text("command frame of an unknown mode", "未知模式的控制帧"),
    Text("Byte 1 is none of the modes the firmware is known to read (0–4, 0x0F), so bytes 2–8 "
         "are shown as they are, not as velocities.",
         "第 1 字节不是已知的固件模式（0–4、0x0F），因此第 2–8 字节按原样显示，不当作速度。"),
    (
        _header(0x7B),
        _command_mode("Not a mode the firmware is known to read (0 = velocity control, 1/2 = "
                      "auto-recharge, 3 = docking speeds, 4 = RGB lights, 0x0F = buzzer).",
                      "不是已知的固件模式（0 = 速度控制，1/2 = 自动回充，3 = 对接速度，4 = RGB 灯，"
                      "0x0F = 蜂鸣器）。"),
        *(_command_byte(f"byte{i}", i, Text(f"byte {i}", f"第 {i} 字节"),
                        "What this byte means in this mode is not known; shown raw.",
                        "此模式下该字节含义未知，按原始值显示。") for i in range(2, 9)),
        _COMMAND_BCC,
        _COMMAND_TAIL,
    ),
)

# Every table a command frame may be decoded with, COMMAND (mode 0) first.
COMMAND_VARIANTS: tuple[FrameSpec, ...] = (
    COMMAND, COMMAND_RECHARGE, COMMAND_DOCKING, COMMAND_LIGHTS, COMMAND_BUZZER, COMMAND_RAW)
_COMMAND_BY_MODE: dict[int, FrameSpec] = {
    0: COMMAND, 1: COMMAND_RECHARGE, 2: COMMAND_RECHARGE, 3: COMMAND_DOCKING,
    4: COMMAND_LIGHTS, 0x0F: COMMAND_BUZZER}


def _check_command_variants() -> None:
    # The tables are data; a variant that frames differently from COMMAND would decode bytes
    # the parser never framed that way.
    names = [v.name for v in COMMAND_VARIANTS]
    if len(set(names)) != len(names):
        raise ValueError("command variants need distinct names")
    for v in COMMAND_VARIANTS:
        if (v.direction, v.length, v.header, v.tail, v.bcc_index) != (
                COMMAND.direction, COMMAND.length, COMMAND.header, COMMAND.tail,
                COMMAND.bcc_index):
            raise ValueError(f"{v.name}: not framed like {COMMAND.name}")
        mode = v.fields[1]
        if (mode.name, mode.offset, mode.kind) != ("mode", 1, "u8"):
            raise ValueError(f"{v.name}: byte 1 must be the mode")
        if v.field("bcc").exported:
            raise ValueError(f"{v.name}: the BCC is derived, not exported")
    for mode, v in _COMMAND_BY_MODE.items():
        if v.fields[1].meaning(mode) == _MODE_MEANINGS[-1].en:
            raise ValueError(f"mode {mode} has a table but no name")


_check_command_variants()


def command_mode_spec(mode: int) -> FrameSpec:
    """The table of a command frame whose byte 1 is ``mode``; COMMAND_RAW for unknown ones."""
    return _COMMAND_BY_MODE.get(int(mode), COMMAND_RAW)


def command_spec(data: bytes | bytearray | memoryview) -> FrameSpec:
    """The table that says what a command frame's bytes 2-8 mean: the one of its mode (byte 1).
    Unknown modes (and data too short to hold a mode) get COMMAND_RAW: raw bytes, never
    velocities."""
    return command_mode_spec(data[1]) if len(data) > 1 else COMMAND_RAW


def decoding_spec(spec: FrameSpec, data: bytes | bytearray | memoryview) -> FrameSpec:
    """The table to decode a frame the parser framed as ``spec`` with: for a command, the one
    of its mode; every other frame type has one table."""
    return command_spec(data) if spec is COMMAND else spec


@dataclass(frozen=True)
class SummaryGroup:
    """Fields a user shows or hides together in a log line's summary: the field ``group``s
    it covers, and whether the compact default shows it."""

    key: str  # saved in the settings
    label: Text
    groups: tuple[str, ...]
    default: bool = True


# Every value field's group is in exactly one of these (a test checks it).
SUMMARY_GROUPS: tuple[SummaryGroup, ...] = (
    SummaryGroup("velocity", Text("velocity (vx, vy, vz)", "速度（vx、vy、vz）"), ("velocity",)),
    SummaryGroup("imu", Text("IMU (accel, gyro)", "IMU（加速度、角速度）"), ("accel", "gyro"),
                 default=False),
    SummaryGroup("battery", Text("battery", "电池电压"), ("battery",)),
    SummaryGroup("flag", Text("flags and modes", "标志与模式"), ("flag",)),
    SummaryGroup("other", Text("charging current, distances", "充电电流、超声波距离"),
                 ("current", "distance")),
    SummaryGroup("colour", Text("colour (R, G, B)", "颜色（R、G、B）"), ("colour",)),
    SummaryGroup("raw", Text("unused and unknown bytes", "未用及未知字节"), ("raw",),
                 default=False),
)


# What the chassis sends, and what the host sends.  Headers are distinct within each set,
# which the parser relies on (no two frame types can start at the same byte).
UPLINK_SPECS: tuple[FrameSpec, ...] = (UPLINK, RECHARGE, ULTRASONIC)
DOWNLINK_SPECS: tuple[FrameSpec, ...] = (COMMAND,)
ALL_SPECS: tuple[FrameSpec, ...] = UPLINK_SPECS + DOWNLINK_SPECS


def spec_by_name(name: str) -> FrameSpec:
    """A frame type, or one of the command frame's tables by mode (``command_lights``)."""
    for spec in ALL_SPECS + COMMAND_VARIANTS:
        if spec.name == name:
            return spec
    raise KeyError(f"no frame type {name!r}")
