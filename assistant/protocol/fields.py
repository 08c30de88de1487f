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
            group="flag",
            meanings={
                0: Text("velocity control", "速度控制"),
                1: Text("auto-recharge", "自动回充"),
                2: Text("auto-recharge", "自动回充"),
                3: Text("set IR-docking speeds", "设置红外对接速度"),
                4: Text("RGB light: bytes 3–5 are R, G, B", "RGB 灯：第 3–5 字节为 R、G、B"),
                -1: Text("unknown mode", "未知模式"),
            },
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
)


# What the chassis sends, and what the host sends.  Headers are distinct within each set,
# which the parser relies on (no two frame types can start at the same byte).
UPLINK_SPECS: tuple[FrameSpec, ...] = (UPLINK, RECHARGE, ULTRASONIC)
DOWNLINK_SPECS: tuple[FrameSpec, ...] = (COMMAND,)
ALL_SPECS: tuple[FrameSpec, ...] = UPLINK_SPECS + DOWNLINK_SPECS


def spec_by_name(name: str) -> FrameSpec:
    for spec in ALL_SPECS:
        if spec.name == name:
            return spec
    raise KeyError(f"no frame type {name!r}")
