"""The post-flash checks (shared/docs/verify.md): each a small object with its id, the setups it
applies to, its limits as named parameters with defaults, its title and explanation in English
and Chinese, and the rule that turns what the run measured into a verdict.

A check never drives the chassis: the runner (``runner.py``) does the scripted steps and leaves
a ``Measured`` record behind; ``check.evaluate(measured)`` reads it.  So the command line, the
window's guided check and a replayed capture all judge with the same objects.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping

import numpy as np

from ..messages import Both
from ..protocol.fields import Text
from .evidence import Evidence, Window

PASS, WARN, FAIL, NA, INFO = "pass", "warn", "fail", "n/a", "info"
VERDICTS: tuple[str, ...] = (PASS, WARN, FAIL, NA, INFO)
SETUPS: tuple[str, ...] = ("bench", "stand", "floor")
MOTION_SETUPS = ("stand", "floor")
# The firmware's compile-time uplink rates (RATE_xx_HZ) a host can meet.
FIRMWARE_RATES_HZ: tuple[float, ...] = (1.0, 5.0, 10.0, 20.0, 50.0, 100.0)
AXIS_UNITS = {"vx": "m/s", "vy": "m/s", "vz": "rad/s"}
# The units a result is given in that are words, not symbols: in Chinese as a Chinese reader
# writes them (the report and the command line keep the English).
UNIT_WORDS = {"bytes": "字节"}
GRAVITY = 9.81


def T(en: str, zh: str, **values) -> Text:
    """A sentence in both languages, its {placeholders} filled."""
    return Text(en.format(**values), zh.format(**values))


def unit_in(unit: str, lang: str) -> str:
    """A result's unit as the window shows it in ``lang``."""
    return UNIT_WORDS.get(unit, unit) if lang.lower().startswith("zh") else unit


@dataclass(frozen=True)
class Result:
    """What one check concluded: the verdict, the measured value (a number, a short text or
    None), its unit, the limit it was held to and one sentence of why, in both languages."""

    id: str
    verdict: str
    value: float | str | None
    unit: str
    limit: str  # the check's limit_text: a Both (English, with limit.get("zh") its Chinese)
    why: Text
    detail: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"no verdict {self.verdict!r}")


@dataclass
class Step:
    """One scripted step response: ``command`` (vx, vy, vz) for the + half, ``minus`` for the
    − half, then zero; the times (chassis s) each was set."""

    axis: str
    command: tuple[float, float, float]
    minus: tuple[float, float, float]
    t_plus: float
    t_minus: float = math.nan
    t_zero: float = math.nan
    t_end: float = math.nan
    # when the runner judged each half settled, ending it (None: it held to max_hold_s without):
    # motion.*.gain judges the frames the runner judged, so the two cannot disagree when a slow
    # motor's last creep lands a frame after the decision (the criterion sits on its edge there)
    judged_plus: float | None = None
    judged_minus: float | None = None

    @property
    def target(self) -> float:
        """The commanded value on the measured axis during the + half."""
        return self.command[("vx", "vy", "vz").index(self.axis)]


@dataclass
class Measured:
    """What a run did and saw, for the checks to judge.  ``motion`` says how far motion got:
    "not planned" (bench), "not confirmed", "flag_stop" (it stayed set), "no answer",
    "aborted" or "done"."""

    evidence: Evidence
    setup: str
    interactive: bool = False
    rest: tuple[float, float] | None = None
    # when watched from power-on: {"t_on", "probe", "obeyed", "selftest_start", "selftest_peak",
    # "selftest_low", "flag_rise", "watched_s"} (times in chassis seconds; see _boot)
    boot: dict | None = None
    motion: str = "not planned"
    answer_s: float | None = None  # how long the first motion command took to show
    flag_wait_s: float | None = None
    flag_seen: tuple[float, float] | None = None  # flag_stop read 1 from the start of motion
    steps: list[Step] = field(default_factory=list)
    watchdog: dict | None = None  # {"t_sent", "t_end"}
    tilt: dict | None = None  # {"t0", "t1"} of the tilted hold
    distance: dict | None = None  # {"t0", "t1", "measured_m"}
    aborted: str = ""

    def rest_window(self) -> Window | None:
        return self.evidence.window(*self.rest) if self.rest else None

    def gyro_rest(self) -> float:
        """Gyro Z's mean at rest (its bias), subtracted wherever a turn is judged."""
        w = self.rest_window()
        if w is None or not len(w):
            return 0.0
        moving = w["flag_stop"] == 0  # the firmware blanks gyro Z while stopped
        return float(np.mean(w["gz"][moving])) if moving.any() else 0.0


Evaluate = Callable[["Check", Measured], Result]


@dataclass(frozen=True)
class Check:
    """One check: its id, the setups it applies to, its limits (named parameters with their
    defaults; ``with_limits`` changes them), title and explanation in both languages."""

    id: str
    setups: tuple[str, ...]
    title: Text
    explain: Text
    limits: Mapping[str, float]
    rule: Evaluate
    limit_text: Callable[[Mapping[str, float]], Text]  # the limits said in both languages
    unit: str = ""
    optional: bool = False  # needs the operator (imu.tilt, floor.distance) or --boot
    info: bool = False  # reported, never a pass or a fail (watchdog)

    def applies_to(self, setup: str) -> bool:
        return setup in self.setups

    def with_limits(self, **limits: float) -> "Check":
        unknown = set(limits) - set(self.limits)
        if unknown:
            raise ValueError(f"{self.id} has no limit {', '.join(sorted(unknown))}")
        return replace(self, limits={**self.limits, **limits})

    @property
    def limit(self) -> Both:
        """The limits as a report says them (the English), with their Chinese (``get``)."""
        text = self.limit_text(self.limits)
        return Both(text.en, text.zh)

    def result(self, verdict: str, value: float | str | None, why: Text,
               **detail: object) -> Result:
        return Result(self.id, verdict, value, self.unit, self.limit, why, detail)

    def na(self, why: Text) -> Result:
        return self.result(NA, None, why)

    def evaluate(self, m: Measured) -> Result:
        if not self.applies_to(m.setup):
            return self.na(T("Not part of the {setup} setup.", "不属于 {setup} 检查。", setup=m.setup))
        return self.rule(self, m)


# What a stand run cannot see, said in its report: the body cannot turn on a stand.
STAND_REMARK = T(
    "On a stand the body cannot turn: a wheel whose motor and encoder are both reversed (a "
    "mirrored harness) passes every stand check, since the speed loop closes around it and "
    "the reported speeds are right (the boot self-test cannot see it either); only "
    "motion.straight_yaw on the floor shows it.",
    "架空时车身无法转动：电机和编码器同时接反（线束镜像）的车轮能通过所有架空检查，因为速度环围绕它闭环、"
    "反馈速度正常（上电自检也发现不了）；只有地面上的 motion.straight_yaw 能发现。")

NO_FRAMES = T("Not measured: no status frame arrived (see link.rate).",
              "未测量：没有收到状态帧（见 link.rate）。")


def median(values) -> float:
    """np.median of a 1-D series (NaN if any value is NaN, as np.median), without np.median:
    its first call imports numpy.ma (~140 ms here, for its NaN check), and in the window that
    import fell on the GUI thread at the health badges' first battery reading, a stall."""
    a = np.asarray(values, dtype=float).ravel()
    n = len(a)
    if n == 0 or np.isnan(a).any():
        return math.nan
    lo, hi = (n - 1) // 2, n // 2
    part = np.partition(a, (lo, hi))
    return float((part[lo] + part[hi]) / 2)


def _aborted(m: Measured) -> Text:
    why = m.aborted or "stop"  # a Both says it in Chinese too
    return Text(f"Not measured: the run was aborted ({why}).",
                f"未测量：检查被中止（{why.get('zh') if isinstance(why, Both) else why}）。")


def _no_rest(m: Measured) -> Text:
    """Why a rest check has no rest window: the run was cut short first, or no frames."""
    return _aborted(m) if m.aborted else NO_FRAMES


def _verdict_of_motion(check: Check, m: Measured) -> Result | None:
    """n/a for a motion check when motion did not happen, with the reason."""
    reasons = {
        "not planned": T("No motion in this setup.", "此设置不做运动检查。"),
        "not confirmed": T("Motion was not confirmed (no --yes and no answer to the prompt), "
                           "so nothing was driven.", "未确认运动（没有 --yes，提示也未确认），未驱动底盘。"),
        "flag_stop": T("flag_stop was 1 from the start of motion: the motors were disabled and "
                       "nothing was driven (see motion.selftest).",
                       "运动开始时 flag_stop 即为 1：电机失能，未驱动底盘（见 motion.selftest）。"),
        "no answer": T("Not measured: the chassis answered no command (see motion.selftest).",
                       "未测量：底盘对指令无任何响应（见 motion.selftest）。"),
        "no frames": NO_FRAMES,
        "aborted": _aborted(m),
    }
    if m.motion != "done":
        return check.na(reasons.get(m.motion, reasons["aborted"]))
    return None


# -- link ----------------------------------------------------------------------------------------

def _rate(check: Check, m: Measured) -> Result:
    w = m.evidence.window()
    if len(w) < check.limits["min_frames"]:
        return check.result(FAIL, float(len(w)), T(
            "Only {n} status frames arrived: the uplink is not streaming (wrong port, baud rate "
            "or a board that does not run).", "只收到 {n} 个状态帧：上行未在发送（端口、波特率不对，或主板未运行）。",
            n=len(w)))
    # The period the chassis keeps: the slope of a line through (frame number, time).  A late
    # read's frames are noise to the fit, not a change of rate; a frame lost to a bad BCC
    # (link.bcc's to judge) shifts the numbers by one, ~1 % at a 1 % loss.
    # (In closed form about the means: polyfit's general solver cost half the live health
    # badges' judging, twice a second.)
    n = np.arange(len(w), dtype=float)
    dn, dt = n - n.mean(), w.t - w.t.mean()
    spread = float(dn @ dn)
    slope = float(dn @ dt) / spread if spread else 0.0
    rate = 1.0 / slope if slope > 0 else math.inf
    nearest = min(FIRMWARE_RATES_HZ, key=lambda r: abs(rate - r) / r)
    off = (rate - nearest) / nearest
    tol, stock = check.limits["tolerance"], check.limits["stock_hz"]
    if abs(off) > tol:
        return check.result(FAIL, round(rate, 3), T(
            "{rate:.2f} frames/s is {off:+.0%} off the nearest firmware rate {near:g} Hz: the "
            "board's clock or its rate setting is wrong.",
            "{rate:.2f} 帧/秒，与最接近的固件速率 {near:g} Hz 相差 {off:+.0%}：主板时钟或速率设置有误。",
            rate=rate, off=off, near=nearest), nearest_hz=nearest)
    if nearest != stock:
        return check.result(WARN, round(rate, 3), T(
            "{rate:.2f} frames/s is the firmware's RATE_{near:g}_HZ, not the stock {stock:g} Hz: "
            "was it built so on purpose?", "{rate:.2f} 帧/秒 是固件的 RATE_{near:g}_HZ，不是出厂的 {stock:g} Hz：是否有意如此编译？",
            rate=rate, near=nearest, stock=stock), nearest_hz=nearest)
    return check.result(PASS, round(rate, 3), T(
        "{rate:.2f} frames/s, within {tol:.0%} of the stock {stock:g} Hz.",
        "{rate:.2f} 帧/秒，与出厂 {stock:g} Hz 相差在 {tol:.0%} 以内。", rate=rate, tol=tol, stock=stock),
        nearest_hz=nearest)


def _bcc(check: Check, m: Measured) -> Result:
    c = m.evidence.counts()
    good, bad = c["frames"], c["bad_checksum"]
    if good + bad == 0:
        return check.result(FAIL, None, T("No frame candidates at all.", "完全没有帧候选。"))
    share = good / (good + bad)
    if share < check.limits["min_good"]:
        return check.result(FAIL, round(share * 100, 3), T(
            "{bad} of {n} candidates had a bad BCC ({share:.2%} good): noise on the line, a loose "
            "ground or the wrong baud rate.", "{n} 个候选中 {bad} 个校验错误（正确率 {share:.2%}）：线路噪声、地线松动或波特率不对。",
            bad=bad, n=good + bad, share=share), good=good, bad=bad)
    return check.result(PASS, round(share * 100, 3), T(
        "{bad} bad BCC in {n} candidates ({share:.2%} good).", "{n} 个候选中 {bad} 个校验错误（正确率 {share:.2%}）。",
        bad=bad, n=good + bad, share=share), good=good, bad=bad)


def _stray(check: Check, m: Measured) -> Result:
    c = m.evidence.counts()
    n = c["stray_bytes"]
    if n > check.limits["max_bytes"]:
        return check.result(WARN, n, T(
            "{n} stray bytes after the first good frame: noise, printf output or a broken frame "
            "in the stream.", "首个正确帧之后有 {n} 个杂散字节：噪声、printf 输出或残缺帧。", n=n),
            before_first_frame=c["stray_before_first_frame"])
    return check.result(PASS, n, T("No stray byte after the first good frame ({b} before it).",
                                   "首个正确帧之后没有杂散字节（之前 {b} 个）。",
                                   b=c["stray_before_first_frame"]))


# -- boot -----------------------------------------------------------------------------------------

def _boot(check: Check, m: Measured) -> Result:
    """The boot gate from power-on: commands ignored (a small backwards probe, when motion is
    allowed, must not move it), then the self-test drive forwards at 8-12 s.  flag_stop is not
    required to be anything: C50X keeps it 0 through a good gate (Turn_Off()), older firmware
    1; a C50X whose self-test fails raises it to 1 for good instead of driving."""
    b = m.boot
    if b is None:
        return check.na(T("Not watched from power-on (run with --boot and switch the chassis on "
                          "when told).", "未从上电开始观察（使用 --boot，并在提示时给底盘上电）。"))
    L = check.limits
    lo, hi, t_on = L["gate_min_s"], L["gate_max_s"], b["t_on"]
    w = m.evidence.window(t_on)
    flags = w["flag_stop"] if len(w) else np.zeros(0)
    if b.get("obeyed") is not None:
        g = b["obeyed"] - t_on
        return check.result(FAIL, round(g, 2), T(
            "It moved backwards for the probe command {g:.1f} s after the first frame, before any "
            "self-test drive: commands were not being ignored, so it was already on (not a "
            "power-on) or its firmware has no boot gate.",
            "首帧后 {g:.1f} 秒、自检行驶之前，底盘按探测指令后退：指令未被忽略，说明底盘早已上电（并非刚上电），"
            "或其固件没有启动门限。", g=g))
    start = b.get("selftest_start")
    if start is None:
        wait = b.get("watched_s", 0.0)
        if b.get("flag_rise") is not None:
            g = b["flag_rise"] - t_on
            return check.result(FAIL, round(g, 2), T(
                "flag_stop rose to 1 {g:.1f} s after the first frame and no self-test drive "
                "followed: the C50X's boot self-test failed (wiring order, direction, a wrong "
                "model, an encoder or overload) and keeps the motors off until power-off, or the "
                "e-stop was pressed.",
                "首帧后 {g:.1f} 秒 flag_stop 变为 1，且没有自检行驶：C50X 启动自检失败（接线顺序、方向、车型错误、"
                "编码器或过载），电机在断电前一直关闭；或按下了急停。", g=g))
        if flags.size and flags.all():
            return check.result(FAIL, None, T(
                "flag_stop stayed 1 from the first frame and nothing drove within {w:g} s: the "
                "battery is below 20 V, the e-stop or enable switch is off, or a self-test failed "
                "(C50X keeps it 1 after one).",
                "flag_stop 从首帧起一直为 1，{w:g} 秒内没有任何行驶：电池低于 20 V、急停或使能开关关闭，"
                "或自检已失败（C50X 失败后保持为 1）。", w=wait))
        return check.result(FAIL, None, T(
            "No self-test drive within {w:g} s of the first frame and flag_stop 0: older "
            "firmware's boot self-test failed (it leaves flag_stop 0 with the motors off), the "
            "e-stop skipped it, or the chassis was already on.",
            "首帧后 {w:g} 秒内没有自检行驶且 flag_stop 为 0：旧版固件启动自检失败（flag_stop 保持 0，电机关闭），"
            "急停跳过了自检，或底盘早已上电。", w=wait))
    gate_s = start - t_on
    peak = b.get("selftest_peak", 0.0)
    speeds = (L["selftest_speed"], L["selftest_speed_c50c"])
    seen = any(abs(peak - s) <= L["selftest_tolerance"] * s for s in speeds)
    before = flags[w.t < start] if flags.size else flags
    flag_note = (T("flag_stop 0 throughout (C50X)", "flag_stop 始终为 0（C50X）")
                 if not before.any() else
                 T("flag_stop 1 through the gate (older firmware)", "启动门限内 flag_stop 为 1（旧版固件）"))
    probe = (T("a −0.1 m/s probe command was ignored", "−0.1 m/s 的探测指令被忽略")
             if b.get("probe") else T("no probe command: no motion allowed",
                                      "未发送探测指令：不允许运动"))
    args = dict(g=gate_s, lo=lo, hi=hi, p=peak, f=flag_note.en, fz=flag_note.zh, pr=probe.en,
                pz=probe.zh)
    detail = {"selftest_peak": round(peak, 4), "probe": bool(b.get("probe"))}
    if not lo <= gate_s <= hi:
        return check.result(FAIL, round(gate_s, 2), T(
            "The self-test drive began {g:.1f} s after the first frame, outside {lo:g}–{hi:g} s: "
            "not the firmware's boot gate (was it switched on when told?).",
            "自检行驶在首帧后 {g:.1f} 秒开始，不在 {lo:g}–{hi:g} 秒内：不是固件的启动门限（是否按提示上电？）。",
            **args), **detail)
    low = b.get("selftest_low", 0.0)
    if low < -L["probe_moving"]:
        return check.result(FAIL, round(gate_s, 2), T(
            "The gate ended after {g:.1f} s but the self-test drive went the wrong way (vx down to "
            "{low:+.3f} m/s, up to {p:+.3f}): a motor wired backwards or the wrong car model; the "
            "self-test fails that and the motors stay off (see motion.selftest).",
            "启动门限在 {g:.1f} 秒后结束，但自检行驶方向错误（vx 低至 {low:+.3f} m/s，最高 {p:+.3f}）：电机接反或车型选错；"
            "自检因此失败，电机保持关闭（见 motion.selftest）。", low=low, **args), **detail)
    if not seen:
        return check.result(FAIL, round(gate_s, 2), T(
            "The gate ended after {g:.1f} s but the self-test drive peaked at {p:.3f} m/s, not "
            "≈ 0.2 (C50X) or 0.1 (C50C): cut short (a failed self-test) or not the self-test.",
            "启动门限在 {g:.1f} 秒后结束，但自检行驶峰值为 {p:.3f} m/s，不是约 0.2（C50X）或 0.1（C50C）："
            "被中途切断（自检失败）或并非自检。", **args), **detail)
    return check.result(PASS, round(gate_s, 2), Text(
        "Commands were ignored for {g:.1f} s ({pr}), then the self-test drove at {p:.2f} m/s; "
        "{f}.".format(**args),
        "启动后 {g:.1f} 秒内指令被忽略（{pz}），随后自检以 {p:.2f} m/s 行驶；{fz}。".format(**args)),
        **detail)


# -- at rest --------------------------------------------------------------------------------------

def _battery(check: Check, m: Measured) -> Result:
    w = m.rest_window()
    if w is None:
        return check.na(_no_rest(m))
    if not len(w):
        return check.result(FAIL, None, T("No status frame to read the battery from.", "没有可读取电池电压的状态帧。"))
    volts = median(w["battery"])
    L = check.limits
    if volts < L["pack_12v_below"]:  # a 12 V (3S) pack
        pack, warn, low, high = "12 V", L["warn_below_12v"], L["fail_below_12v"], L["fail_above_12v"]
    else:
        pack, warn, low, high = "6S", L["warn_below"], L["fail_below"], L["fail_above"]
    args = dict(v=volts, pack=pack, warn=warn, low=low, high=high)
    if volts < low:
        return check.result(FAIL, round(volts, 3), T(
            "{v:.2f} V on a {pack} pack is below {low:g} V: flat, and the firmware stops the motors.",
            "{pack} 电池 {v:.2f} V，低于 {low:g} V：电量耗尽，固件会停机。", **args), pack=pack)
    if volts > high:
        return check.result(FAIL, round(volts, 3), T(
            "{v:.2f} V is above {high:g} V, more than a {pack} pack holds: a wrong pack or a bad reading.",
            "{v:.2f} V 高于 {high:g} V，超出 {pack} 电池的范围：电池不对或读数错误。", **args), pack=pack)
    if volts < warn:
        return check.result(WARN, round(volts, 3), T(
            "{v:.2f} V on a {pack} pack is below {warn:g} V: charge it before a long test.",
            "{pack} 电池 {v:.2f} V，低于 {warn:g} V：长时间测试前请充电。", **args), pack=pack)
    return check.result(PASS, round(volts, 3), T("{v:.2f} V, a healthy {pack} pack.",
                                                 "{v:.2f} V，{pack} 电池正常。", **args), pack=pack)


def _gravity(check: Check, m: Measured) -> Result:
    w = m.rest_window()
    if w is None:
        return check.na(_no_rest(m))
    if not len(w):
        return check.result(FAIL, None, T("No status frame at rest.", "静止时没有状态帧。"))
    a = np.array([np.mean(w[c]) for c in ("ax", "ay", "az")])
    norm = float(np.linalg.norm(a))
    angle = math.degrees(math.acos(max(-1.0, min(1.0, a[2] / norm)))) if norm else 180.0
    L = check.limits
    args = dict(n=norm, ang=angle, g=L["gravity"], tol=L["tolerance"], max=L["max_angle_deg"])
    if abs(norm - L["gravity"]) > L["tolerance"]:
        return check.result(FAIL, round(norm, 3), T(
            "|a| = {n:.2f} m/s² at rest, not {g:g} ± {tol:g}: the accelerometer's scale or range is wrong.",
            "静止时 |a| = {n:.2f} m/s²，不在 {g:g} ± {tol:g} 内：加速度计量程或比例有误。", **args),
            angle_deg=round(angle, 2))
    if angle > L["max_angle_deg"]:
        return check.result(FAIL, round(norm, 3), T(
            "Gravity is {ang:.0f}° off +Z: the IMU's axes are remapped wrongly, or the chassis was "
            "moved or tilted since power-on.", "重力偏离 +Z {ang:.0f}°：IMU 轴映射错误，或上电后底盘被移动或倾斜。",
            **args), angle_deg=round(angle, 2))
    return check.result(PASS, round(norm, 3), T(
        "|a| = {n:.2f} m/s², {ang:.1f}° from +Z.", "|a| = {n:.2f} m/s²，偏离 +Z {ang:.1f}°。", **args),
        angle_deg=round(angle, 2))


def _gyro_bias(check: Check, m: Measured) -> Result:
    w = m.rest_window()
    if w is None:
        return check.na(_no_rest(m))
    if not len(w):
        return check.result(FAIL, None, T("No status frame at rest.", "静止时没有状态帧。"))
    bias = {c: float(np.mean(w[c])) for c in ("gx", "gy", "gz")}
    axis, worst = max(bias.items(), key=lambda kv: abs(kv[1]))
    limit = check.limits["max_bias"]
    detail = {k: round(v, 5) for k, v in bias.items()}
    if abs(worst) > limit:
        return check.result(FAIL, round(worst, 4), T(
            "{axis} reads {b:+.3f} rad/s at rest (limit {lim:g}): the chassis moved during the "
            "boot calibration, or the gyro drifts.", "静止时 {axis} 读数 {b:+.3f} rad/s（限值 {lim:g}）：上电校准时底盘在动，或陀螺仪漂移。",
            axis=axis, b=worst, lim=limit), **detail)
    return check.result(PASS, round(worst, 4), T(
        "At most {b:.4f} rad/s ({axis}) at rest.", "静止时最大 {b:.4f} rad/s（{axis}）。",
        b=abs(worst), axis=axis), **detail)


def _tilt(check: Check, m: Measured) -> Result:
    if m.tilt is None:
        return check.na(T("Optional: the operator tilts the chassis; not done in this run "
                          "(non-interactive, or skipped).", "可选：需操作员倾斜底盘；本次未做（非交互或已跳过）。"))
    rest, held = m.rest_window(), m.evidence.window(m.tilt["t0"], m.tilt["t1"])
    if rest is None or not len(rest) or not len(held):
        return check.result(FAIL, None, T("No frames while tilted.", "倾斜时没有状态帧。"))
    dx = float(np.mean(held["ax"]) - np.mean(rest["ax"]))
    dy = float(np.mean(held["ay"]) - np.mean(rest["ay"]))
    want, tol = check.limits["expected"], check.limits["tolerance"]
    if abs(dx - want) <= tol * want:
        return check.result(PASS, round(dx, 3), T(
            "Nose up: X rose by {dx:.2f} m/s² (≈ {w:g} expected), Y by {dy:+.2f}.",
            "车头抬起：X 增加 {dx:.2f} m/s²（预期约 {w:g}），Y 变化 {dy:+.2f}。", dx=dx, dy=dy, w=want), dy=round(dy, 3))
    if abs(dy) > abs(dx):
        hint = T("Y changed instead: X and Y are swapped.", "变化的是 Y：X 与 Y 轴互换。")
    elif dx < 0:
        hint = T("X moved the wrong way: X is inverted.", "X 变化方向相反：X 轴反向。")
    else:
        hint = T("The change is not the one a 20° tilt gives.", "变化量与 20° 倾斜不符。")
    head = T("Nose up: X changed by {dx:+.2f} m/s², Y by {dy:+.2f}, expected X +{w:g} ± {t:.0%}. ",
             "车头抬起：X 变化 {dx:+.2f} m/s²，Y 变化 {dy:+.2f}，预期 X +{w:g} ± {t:.0%}。",
             dx=dx, dy=dy, w=want, t=tol)
    return check.result(FAIL, round(dx, 3), Text(head.en + hint.en, head.zh + hint.zh),
                        dy=round(dy, 3))


# -- motion ---------------------------------------------------------------------------------------

def _halves(m: Measured, step: Step, axis: str) -> tuple[float, float]:
    """The steady value of ``axis`` in each half of a step: the mean of its last half."""
    def steady(t0: float, t1: float) -> float:
        w = m.evidence.window(t0 + (t1 - t0) / 2, t1)
        return float(np.mean(w[axis])) if len(w) else math.nan
    return steady(step.t_plus, step.t_minus), steady(step.t_minus, step.t_zero)


def settled_at(w: Window, axis: str, band: float, flat_s: float) -> float | None:
    """The earliest time from which ``axis``, to the end of ``w`` (one half of a step), is
    flat: a straight line through it changes by at most ``band`` over it, the frames scatter
    about that line by at most ``band`` (standard deviation), and it lasts flat_s or more.
    None if there is no such stretch.  To the end: a plateau before a late command took effect
    is not the steady state; a line, not max − min: the reported vz of a two-wheel chassis
    carries its encoders' noise over its track, which a band this narrow would never hold."""
    t, v = w.t, w[axis]
    if t.size < 3:
        return None
    x = t - t[0]  # shifted: the sums of squares of monotonic seconds would cancel

    def suffix(a: np.ndarray) -> np.ndarray:
        return np.cumsum(a[::-1])[::-1]
    n = np.arange(t.size, 0, -1, dtype=float)
    mx, mv = suffix(x) / n, suffix(v) / n
    var_x = np.maximum(suffix(x * x) / n - mx * mx, 0.0)
    cov = suffix(x * v) / n - mx * mv
    var_v = np.maximum(suffix(v * v) / n - mv * mv, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(var_x > 0, cov / var_x, 0.0)
        scatter = np.sqrt(np.maximum(var_v - np.where(var_x > 0, cov * cov / var_x, 0.0), 0.0))
    length = t[-1] - t
    ok = (length >= flat_s) & (np.abs(slope) * length <= band) & (scatter <= band) & (n >= 3)
    found = np.nonzero(ok)[0]
    return float(t[found[0]]) if found.size else None


def settle_band(limits: Mapping[str, float], target: float) -> float:
    """How flat a settled response is: flat × |command|, never finer than flat_floor."""
    return max(limits["flat"] * abs(target), limits["flat_floor"])


def _settled(m: Measured, step: Step, axis: str, limits: Mapping[str, float]
             ) -> list[tuple[float, float | None]]:
    """Each half's steady value: the mean from the time it settled to the half's end, with that
    time; the mean of its last flat_s when it never settled (and None)."""
    band, flat_s = settle_band(limits, step.target), limits["flat_s"]
    out = []
    for t0, t1, judged in ((step.t_plus, step.t_minus, step.judged_plus),
                           (step.t_minus, step.t_zero, step.judged_minus)):
        w = m.evidence.window(t0, t1)
        # settled by the runner's own judgement where it made one (the frames up to and at
        # it), else over the whole half: the frames the next command's write lags behind add
        # nothing to "did it settle" (the steady value below still takes them in)
        at = settled_at(m.evidence.window(t0, math.nextafter(judged, math.inf))
                        if judged is not None and t0 <= judged < t1 else w, axis, band, flat_s)
        tail = w[axis][w.t >= (at if at is not None else t1 - flat_s)]
        out.append((float(np.mean(tail)) if tail.size else math.nan, at))
    return out


def _step_of(m: Measured, axis: str) -> Step | None:
    return next((s for s in m.steps if s.axis == axis), None)


def _axis_step(check: Check, m: Measured) -> tuple[str, Step | None, Result | None]:
    """A motion.<axis>.* check's axis and step, or the verdict that ends it before it judges
    anything (no motion run, no step of that axis on this model, the motors cut)."""
    axis = check.id.split(".")[1]
    if (na := _verdict_of_motion(check, m)) is not None:
        return axis, None, na
    step = _step_of(m, axis)
    if step is None:
        return axis, None, check.na(T("This model has no {a} step.", "该车型没有 {a} 阶跃。",
                                      a=axis))
    return axis, step, _cut(check, m, step)


def _cut(check: Check, m: Measured, step: Step) -> Result | None:
    """n/a when flag_stop rose during the step: the motors were cut, nothing to judge."""
    w = m.evidence.window(step.t_plus, step.t_zero)
    if len(w) and (w["flag_stop"] != 0).any():
        return check.na(T("flag_stop rose during the {a} step: the firmware cut the motors (the "
                          "battery sagged below 20 V under load, or the e-stop); see battery.",
                          "{a} 阶跃期间 flag_stop 置位：固件切断了电机（负载下电池电压跌破 20 V，或急停）；见 battery。",
                          a=step.axis))
    return None


def _sign(check: Check, m: Measured) -> Result:
    axis, step, early = _axis_step(check, m)
    if early is not None:
        return early
    plus, minus = _halves(m, step, axis)
    cmd = step.target
    floor = check.limits["min_response"] * abs(cmd)
    unit = AXIS_UNITS[axis]
    args = dict(a=axis, p=plus, n=minus, c=abs(cmd), u=unit)
    detail = {"plus": round(plus, 4), "minus": round(minus, 4), "command": cmd}
    if math.isnan(minus) and not math.isnan(plus):
        # A step one way only (the live health checks: a command the operator held)
        detail.pop("minus")
        if abs(plus) < floor:
            return check.result(FAIL, round(plus, 4), T(
                "{a} reported {p:+.3f} {u} for {c:+g}: no response on this axis (a wheel pair "
                "turning against the other, or the axis not driven).",
                "指令 {c:+g} 时 {a} 反馈 {p:+.3f} {u}：该轴无响应（一侧车轮反转，或该轴未被驱动）。",
                **{**args, "c": cmd}), **detail)
        if plus * cmd > 0:
            return check.result(PASS, round(plus, 4), T(
                "{a} followed {c:+g} with {p:+.3f} {u}.", "{a} 对 {c:+g} 反馈 {p:+.3f} {u}。",
                **{**args, "c": cmd}), **detail)
        return check.result(FAIL, round(plus, 4), T(
            "{a} reported {p:+.3f} for {c:+g} {u}: the sign is reversed (wheel wiring, or the "
            "uplink's sign of {a}).", "指令 {c:+g} {u} 时 {a} 反馈 {p:+.3f}：符号相反（车轮接线，或上行 {a} 的符号）。",
            **{**args, "c": cmd}), **detail)
    if not (abs(plus) >= floor and abs(minus) >= floor):
        return check.result(FAIL, round(plus, 4), T(
            "{a} reported {p:+.3f} / {n:+.3f} {u} for ±{c:g}: no response on this axis (a wheel "
            "pair turning against the other, or the axis not driven).",
            "指令 ±{c:g} 时 {a} 反馈 {p:+.3f} / {n:+.3f} {u}：该轴无响应（一侧车轮反转，或该轴未被驱动）。",
            **args), **detail)
    if plus * cmd > 0 and minus * cmd < 0:
        return check.result(PASS, round(plus, 4), T(
            "{a} followed +{c:g} with {p:+.3f} and −{c:g} with {n:+.3f} {u}.",
            "{a} 对 +{c:g} 反馈 {p:+.3f}，对 −{c:g} 反馈 {n:+.3f} {u}。", **args), **detail)
    if plus * cmd < 0 and minus * cmd > 0:
        return check.result(FAIL, round(plus, 4), T(
            "{a} reported {p:+.3f} for +{c:g} {u}: the sign is reversed (wheel wiring, or the "
            "uplink's sign of {a}).", "指令 +{c:g} {u} 时 {a} 反馈 {p:+.3f}：符号相反（车轮接线，或上行 {a} 的符号）。",
            **args), **detail)
    runaway = check.limits["runaway"] * abs(cmd)
    if abs(plus) > runaway and abs(minus) > runaway:
        return check.result(FAIL, round(plus, 4), T(
            "{a} ran away to {p:+.3f} / {n:+.3f} {u} for ±{c:g}: a motor wired backwards while its "
            "encoder sees it, so the speed loop drives it ever harder, to full speed (the C50X's "
            "self-test stops such a chassis at power-on: watch it with --boot).",
            "指令 ±{c:g} 时 {a} 失控至 {p:+.3f} / {n:+.3f} {u}：电机接反而编码器如实反映，速度环越纠越大直至全速"
            "（C50X 的上电自检会停住这样的底盘：请用 --boot 观察）。", **args), **detail)
    return check.result(FAIL, round(plus, 4), T(
        "{a} reported {p:+.3f} / {n:+.3f} for ±{c:g} {u}: the same sign both ways.",
        "指令 ±{c:g} {u} 时 {a} 反馈 {p:+.3f} / {n:+.3f}：两个方向符号相同。", **args), **detail)


def _gain(check: Check, m: Measured) -> Result:
    """Steady reported over commanded, each half measured once it has settled (flat within
    2 % for 0.5 s), not at a fixed time: a motor that the firmware's loop brings up slowly
    has the right gain, only a slow rise."""
    axis, step, early = _axis_step(check, m)
    if early is not None:
        return early
    (plus, t_p), (minus, t_m) = _settled(m, step, axis, check.limits)
    gain = (abs(plus) + abs(minus)) / (2 * abs(step.target))
    L = check.limits
    lo, hi = L["min"], L["max"]
    args = dict(a=axis, g=gain, lo=lo, hi=hi, f=L["flat"], s=L["flat_s"])
    detail = {"settled_s": [None if t is None else round(t - t0, 3)
                            for t, t0 in ((t_p, step.t_plus), (t_m, step.t_minus))]}
    if not lo <= gain <= hi:
        return check.result(FAIL, round(gain, 3), T(
            "{a} reached {g:.2f} × the command, outside {lo:g}–{hi:g}: the speed loop, the encoder "
            "scale or the wheel diameter is wrong.", "{a} 达到指令的 {g:.2f} 倍，不在 {lo:g}–{hi:g} 内：速度环、编码器比例或轮径有误。",
            **args), **detail)
    if t_p is None or t_m is None:
        return check.result(WARN, round(gain, 3), T(
            "{a} came to {g:.3f} × the command but never held within {f:.0%} for {s:g} s: a "
            "noisy or oscillating speed loop (the gain is from the last {s:g} s).",
            "{a} 达到指令的 {g:.3f} 倍，但从未在 {f:.0%} 内保持 {s:g} 秒：速度环噪声大或振荡（增益取自最后 {s:g} 秒）。",
            **args), **detail)
    return check.result(PASS, round(gain, 3), T("{a} settled at {g:.3f} × the command.",
                                                "{a} 稳定在指令的 {g:.3f} 倍。", **args), **detail)


def _rise(check: Check, m: Measured) -> Result:
    axis, step, early = _axis_step(check, m)
    if early is not None:
        return early
    plus, _ = _halves(m, step, axis)
    if not abs(plus) >= 0.3 * abs(step.target):
        return check.na(T("No steady response on {a} to time (see motion.{a}.sign).",
                          "{a} 无稳定响应，无法计时（见 motion.{a}.sign）。", a=axis))
    w = m.evidence.window(step.t_plus, step.t_minus)
    v = w[axis] * math.copysign(1.0, plus)
    goal = check.limits["fraction"] * abs(plus)
    above = np.nonzero(v >= goal)[0]
    if not above.size:
        return check.result(FAIL, None, T("{a} never reached 90 % of its steady value.",
                                          "{a} 始终未达到稳态值的 90 %。", a=axis))
    i = int(above[0])
    t = float(w.t[i])
    if i > 0 and v[i] > v[i - 1]:  # between the two frames, where it crossed
        t = float(w.t[i - 1] + (goal - v[i - 1]) / (v[i] - v[i - 1]) * (w.t[i] - w.t[i - 1]))
    rise = max(0.0, t - step.t_plus)
    limit = check.limits["max_s"]
    args = dict(a=axis, r=rise, lim=limit)
    if rise > limit:
        return check.result(FAIL, round(rise, 3), T(
            "{a} took {r:.2f} s to reach 90 %, more than {lim:g} s: the ramp or the speed loop is "
            "too slow (the firmware ramps at about 2 m/s²).",
            "{a} 用了 {r:.2f} 秒达到 90 %，超过 {lim:g} 秒：加速斜坡或速度环太慢（固件约 2 m/s²）。", **args))
    return check.result(PASS, round(rise, 3), T("{a} reached 90 % in {r:.2f} s.",
                                                "{a} 在 {r:.2f} 秒内达到 90 %。", **args))


def _stop_time(w: Window, t_zero: float, still: float) -> float:
    """Seconds from the zero command to the frame from which the speed stays at or under
    ``still``; inf when it does not by the window's end."""
    if not len(w):
        return math.inf
    above = np.nonzero(w.speed() > still)[0]
    if not above.size:
        return max(0.0, float(w.t[0] - t_zero))
    if above[-1] == len(w) - 1:
        return math.inf
    return float(w.t[above[-1] + 1] - t_zero)


def _stop(check: Check, m: Measured) -> Result:
    """Zero reached after each step.  The C50X's speed PI works on integers: a small speed error
    moves nothing, so a wheel can keep turning slowly until the parking check clears it about
    5 s after the targets reached 0.  Up to ``still`` that is a stop; a residue under
    ``residue`` that is gone within ``clear_s`` is a warning, not a failure."""
    if (na := _verdict_of_motion(check, m)) is not None:
        return na
    L = check.limits
    still, limit, residue, clear = L["still"], L["max_s"], L["residue"], L["clear_s"]
    times, left = {}, {}
    for step in m.steps:
        w = m.evidence.window(step.t_zero, step.t_end)
        times[step.axis] = _stop_time(w, step.t_zero, still)
        late = w.speed()[w.t - step.t_zero >= limit] if len(w) else np.zeros(0)
        left[step.axis] = float(late.max()) if late.size else 0.0
    if not times:
        return check.na(T("No step was driven.", "未执行阶跃。"))
    axis, worst = max(times.items(), key=lambda kv: kv[1])
    detail = {k: (round(v, 3) if math.isfinite(v) else None) for k, v in times.items()}
    detail["residue"] = {k: round(v, 4) for k, v in left.items()}
    args = dict(a=axis, t=worst, lim=limit, s=still, r=left[axis], res=residue, c=clear,
                most=max(left.values()))
    if worst <= limit:
        return check.result(PASS, round(worst, 3), T(
            "Down to |v| ≤ {s:g} within {t:.2f} s of zero (slowest: {a}); at most {most:.3f} left "
            "after {lim:g} s (the firmware's integer speed loop).",
            "零速指令后 {t:.2f} 秒内降到 |v| ≤ {s:g}（最慢：{a}）；{lim:g} 秒后最多残留 {most:.3f}（固件的整数速度环）。",
            **args), **detail)
    if math.isfinite(worst) and worst <= clear and left[axis] < residue:
        return check.result(WARN, round(worst, 3), T(
            "After the zero command of the {a} step {r:.3f} stayed above {s:g} until {t:.1f} s: "
            "the C50X's integer speed loop leaves a residue that its parking check clears within "
            "about 5 s. Under {res:g} and gone within {c:g} s, so not a failure.",
            "{a} 阶跃的零速指令之后，{r:.3f} 的残留速度高于 {s:g} 持续到 {t:.1f} 秒：C50X 的整数速度环会留下残留，"
            "其驻车检测约 5 秒内清除。低于 {res:g} 且在 {c:g} 秒内消失，不算失败。", **args), **detail)
    if not math.isfinite(worst):
        return check.result(FAIL, None, T(
            "After the zero command of the {a} step it did not stay at |v| ≤ {s:g} ({r:.3f} "
            "left): it keeps driving.",
            "{a} 阶跃的零速指令之后速度未能保持在 |v| ≤ {s:g}（残留 {r:.3f}）：底盘仍在行驶。", **args), **detail)
    return check.result(FAIL, round(worst, 3), T(
        "It took {t:.2f} s to come down to |v| ≤ {s:g} after zero ({a} step), more than {lim:g} s "
        "({r:.3f} was left after {lim:g} s).",
        "零速指令后用了 {t:.2f} 秒才降到 |v| ≤ {s:g}（{a} 阶跃），超过 {lim:g} 秒（{lim:g} 秒后残留 {r:.3f}）。",
        **args), **detail)


def _selftest(check: Check, m: Measured) -> Result:
    """Do the motors answer?  flag_stop 1 from the start of motion fails at once: on C50X it is
    the self-test, the e-stop or the battery, and the battery reading says whether it is the
    battery.  flag_stop 0 with nothing moving for a command is older firmware's failed
    self-test (it leaves the flag 0), an enable switch, or a run inside the boot gate."""
    if m.motion in ("not planned", "not confirmed", "aborted", "no frames", "running") \
            and m.answer_s is None:
        return _verdict_of_motion(check, m)
    L = check.limits
    limit = L["answer_s"]
    if m.motion == "flag_stop":
        w = m.evidence.window(*m.flag_seen) if m.flag_seen else m.rest_window()
        volts = median(w["battery"]) if w is not None and len(w) else math.nan
        args = dict(v=volts, cut=L["low_battery"], s=m.flag_wait_s or 0.0)
        if volts < L["low_battery"]:
            return check.result(FAIL, None, T(
                "flag_stop is 1 from the start of motion and the battery reads {v:.2f} V, under "
                "the firmware's {cut:g} V cut-off: the motors are off until it is charged.",
                "运动开始时 flag_stop 即为 1，电池读数 {v:.2f} V，低于固件的 {cut:g} V 截止电压：充电前电机保持关闭。",
                **args), battery_v=round(volts, 3))
        return check.result(FAIL, None, T(
            "flag_stop is 1 from the start of motion with the battery at {v:.2f} V (not the "
            "{cut:g} V cut-off): on C50X the boot self-test failed (wiring order, direction, a "
            "wrong model, an encoder or overload) or the e-stop / enable switch is off. "
            "Power-cycle it and watch with --boot (older firmware also sets it through its boot "
            "gate: if it was switched on under ~10 s ago, run again).",
            "运动开始时 flag_stop 即为 1，电池 {v:.2f} V（并非低于 {cut:g} V）：C50X 启动自检失败（接线顺序、方向、"
            "车型错误、编码器或过载），或急停/使能开关关闭。请重新上电并使用 --boot 观察（旧版固件在启动门限内"
            "也会置位：若上电不足约 10 秒，请重新运行）。", **args), battery_v=round(volts, 3))
    if m.motion == "no answer":
        return check.result(FAIL, None, T(
            "flag_stop is 0 but nothing moved within {lim:g} s of a command: the boot self-test "
            "disabled the motors (older firmware leaves flag_stop 0: wiring order, direction, a "
            "wrong model, encoders), the enable switch is off, or it is still inside the boot "
            "gate. Power-cycle it and watch with --boot.",
            "flag_stop 为 0，但指令后 {lim:g} 秒内没有任何运动：启动自检已关闭电机（旧版固件 flag_stop 保持 0：接线顺序、"
            "方向、车型错误、编码器），使能开关关闭，或仍处于启动门限内。请重新上电并使用 --boot 观察。", lim=limit))
    return check.result(PASS, round(m.answer_s, 3), T(
        "The first command showed in the reported velocity after {a:.2f} s.",
        "第一条指令在 {a:.2f} 秒后反映在反馈速度中。", a=m.answer_s))


def _segments(m: Measured) -> list[tuple[str, float, float]]:
    """Every half of every step as (axis, t0, t1), the steady part only."""
    out = []
    for s in m.steps:
        for t0, t1 in ((s.t_plus, s.t_minus), (s.t_minus, s.t_zero)):
            out.append((s.axis, t0 + (t1 - t0) / 2, t1))
    return out


def _no_yaw(check: Check, m: Measured) -> Result:
    if (na := _verdict_of_motion(check, m)) is not None:
        return na
    bias = m.gyro_rest()
    worst, where = 0.0, ""
    for axis, t0, t1 in _segments(m):
        w = m.evidence.window(t0, t1)
        if len(w):
            yaw = float(np.mean(w["gz"])) - bias
            if abs(yaw) >= abs(worst):
                worst, where = yaw, axis
    limit = check.limits["max_yaw"]
    args = dict(y=worst, a=where, lim=limit)
    if abs(worst) > limit:
        return check.result(FAIL, round(worst, 4), T(
            "The gyro felt the body turn at {y:+.3f} rad/s during the {a} step: the wheels are on "
            "the ground, not on a stand.", "{a} 阶跃时陀螺仪测得车身以 {y:+.3f} rad/s 转动：车轮着地，未架空。", **args))
    return check.result(PASS, round(worst, 4), T(
        "The body did not turn (at most {y:+.3f} rad/s): the wheels are off the ground.",
        "车身未转动（最大 {y:+.3f} rad/s）：车轮已架空。", **args))


def _straight_turn(m: Measured) -> tuple[float, float, float]:
    """The largest body turn the gyro felt during the vx steps (less its bias at rest), the
    reported vz over the same stretch, and the vx command of that half."""
    bias = m.gyro_rest()
    worst, vz, command = 0.0, 0.0, 0.0
    for axis, t0, t1 in _segments(m):
        step = _step_of(m, axis)
        if axis != "vx" or step is None or any(step.command[1:]):
            continue  # (Ackermann's second step is vx with a turn)
        w = m.evidence.window(t0, t1)
        if len(w):
            yaw = float(np.mean(w["gz"])) - bias
            if abs(yaw) >= abs(worst):
                worst, vz = yaw, float(np.mean(w["vz"]))
                command = step.command[0] if t1 <= step.t_minus else step.minus[0]
    return worst, vz, command


def _straight_yaw(check: Check, m: Measured) -> Result:
    """On the floor a straight drive does not turn the body.  A wheel whose motor and encoder
    are both reversed (a mirrored harness) is invisible to the reported speeds (the speed loop
    closes around it) and to the self-test; only the gyro sees the body turn."""
    if (na := _verdict_of_motion(check, m)) is not None:
        return na
    if _step_of(m, "vx") is None:
        return check.na(T("No vx step was driven.", "未执行 vx 阶跃。"))
    yaw, vz, command = _straight_turn(m)
    limit = check.limits["max_yaw"]
    args = dict(y=yaw, vz=vz, c=command, lim=limit)
    if abs(yaw) > limit:
        return check.result(FAIL, round(yaw, 4), T(
            "Told to go straight (vx {c:+g}), the body turned at {y:+.3f} rad/s on the gyro while "
            "the reported vz was {vz:+.3f}: a wheel's motor and its encoder are both reversed (a "
            "mirrored harness). The speed loop closes around it, so the reported speeds look "
            "right and the self-test cannot see it; swap that wheel's motor and encoder leads.",
            "直行（vx {c:+g}）时陀螺仪测得车身以 {y:+.3f} rad/s 转动，而反馈 vz 为 {vz:+.3f}：某个车轮的电机和编码器"
            "同时接反（线束镜像）。速度环围绕它闭环，反馈速度看似正常，自检也发现不了；请对调该轮电机和编码器的接线。",
            **args), reported_vz=round(vz, 4))
    return check.result(PASS, round(yaw, 4), T(
        "Driving straight, the body held its heading (gyro {y:+.3f} rad/s).",
        "直行时车身保持航向（陀螺仪 {y:+.3f} rad/s）。", **args), reported_vz=round(vz, 4))


def _yaw_vs_gyro(check: Check, m: Measured) -> Result:
    if (na := _verdict_of_motion(check, m)) is not None:
        return na
    bias = m.gyro_rest()
    ratios = []
    for axis, t0, t1 in _segments(m):
        w = m.evidence.window(t0, t1)
        if not len(w):
            continue
        vz = float(np.mean(w["vz"]))
        if abs(vz) >= check.limits["min_turn"]:
            ratios.append((float(np.mean(w["gz"]) - bias) / vz, axis, vz))
    if not ratios:
        return check.na(T("No turn was reported to compare the gyro with.", "没有可与陀螺仪比较的转动反馈。"))
    lo, hi = check.limits["min"], check.limits["max"]
    ratio, axis, vz = max(ratios, key=lambda r: abs(r[0] - 1.0))
    args = dict(r=ratio, a=axis, lo=lo, hi=hi)
    detail = {"ratios": [round(r[0], 3) for r in ratios]}
    if not lo <= ratio <= hi:
        straight, _, _ = _straight_turn(m)
        if abs(straight) > check.limits["straight_yaw"]:
            # the body also turned while driving straight: not the model's scale
            return check.result(FAIL, round(ratio, 3), T(
                "The gyro turned {r:.2f} × the reported yaw rate ({a} step), and the body turned "
                "while driving straight too: a wheel's motor and encoder are reversed together "
                "(see motion.straight_yaw), not the model or wheelbase.",
                "陀螺仪转速为反馈偏航角速度的 {r:.2f} 倍（{a} 阶跃），且直行时车身也在转动：某个车轮的电机和编码器同时接反"
                "（见 motion.straight_yaw），而不是车型或轴距。", **args), **detail)
        return check.result(FAIL, round(ratio, 3), T(
            "The gyro turned {r:.2f} × the reported yaw rate ({a} step), outside {lo:g}–{hi:g}: the "
            "firmware's model or wheelbase is wrong (it scales command and feedback alike), or the "
            "IMU's Z axis is remapped or inverted.",
            "陀螺仪转速为反馈偏航角速度的 {r:.2f} 倍（{a} 阶跃），不在 {lo:g}–{hi:g} 内：固件车型或轴距设置错误"
            "（指令与反馈同比例缩放），或 IMU 的 Z 轴映射错误或反向。", **args), **detail)
    return check.result(PASS, round(ratio, 3), T(
        "The gyro agrees with the reported yaw rate: {r:.3f} ×.", "陀螺仪与反馈偏航角速度一致：{r:.3f} 倍。",
        **args), **detail)


def _distance(check: Check, m: Measured) -> Result:
    if m.distance is None:
        return check.na(T("Optional: the operator measures a drive on the floor; not done in this "
                          "run (non-interactive, or skipped).", "可选：需操作员测量地面行驶距离；本次未做（非交互或已跳过）。"))
    d = m.distance
    w = m.evidence.window(d["t0"], d["t1"])
    reported = float(np.trapezoid(w["vx"], w.t)) if len(w) > 1 else 0.0
    measured = float(d["measured_m"])
    off = reported / measured - 1.0 if measured > 0 else math.inf
    tol = check.limits["tolerance"]
    args = dict(r=reported, mm=measured, off=off, tol=tol)
    if abs(off) > tol:
        return check.result(FAIL, round(reported, 3), T(
            "The encoders say {r:.3f} m, the tape {mm:.3f} m ({off:+.0%}): the wheel diameter or "
            "encoder resolution of the selected model is wrong.",
            "编码器 {r:.3f} m，卷尺 {mm:.3f} m（{off:+.0%}）：所选车型的轮径或编码器分辨率有误。", **args),
            measured_m=measured)
    return check.result(PASS, round(reported, 3), T(
        "The encoders say {r:.3f} m, the tape {mm:.3f} m ({off:+.1%}).",
        "编码器 {r:.3f} m，卷尺 {mm:.3f} m（{off:+.1%}）。", **args), measured_m=measured)


def _watchdog(check: Check, m: Measured) -> Result:
    if (na := _verdict_of_motion(check, m)) is not None:
        return na
    wd = m.watchdog
    if wd is None:
        return check.na(T("Not run.", "未执行。"))
    w = m.evidence.window(wd["t_sent"], wd["t_end"])
    moving = np.nonzero(w.speed() > check.limits["moving"])[0]
    if not moving.size:
        return check.na(T("The single command did not set it moving; nothing to time.",
                          "单条指令未使底盘运动，无法计时。"))
    after = np.nonzero(w.speed()[moving[0]:] < check.limits["still"])[0]
    window = check.limits["window_s"]
    if after.size:
        stopped = float(w.t[moving[0] + after[0]] - wd["t_sent"])
        if stopped <= window + 0.5:
            return check.result(INFO, round(stopped, 2), T(
                "It stopped by itself {s:.2f} s after the last command: the firmware has a command watchdog.",
                "最后一条指令后 {s:.2f} 秒自行停止：固件带有指令看门狗。", s=stopped), watchdog=True)
    return check.result(INFO, "none", T(
        "It kept driving for {w:g} s after the last command (no watchdog, as on most firmware); "
        "the tool then sent zero. A host must always send zero itself.",
        "最后一条指令后持续行驶 {w:g} 秒（无看门狗，大多数固件如此）；随后本工具发送了零速。上位机必须自己发送零速。",
        w=window), watchdog=False)


# -- the catalogue --------------------------------------------------------------------------------

ALL = SETUPS
MOTION = MOTION_SETUPS


def _fmt(en: str, zh: str | None = None) -> Callable[[Mapping[str, float]], Text]:
    """A limit's words in both languages (``zh`` omitted: the same symbols in both)."""
    return lambda limits: T(en, en if zh is None else zh, **limits)


def _axis_checks(axis: str) -> list[Check]:
    u = AXIS_UNITS[axis]
    name = {"vx": ("forward", "前进"), "vy": ("sideways", "横移"), "vz": ("yaw", "偏航")}[axis]
    return [
        Check(f"motion.{axis}.sign", MOTION,
              T("{a} sign", "{a} 方向", a=axis),
              T("Step +v then −v on {e} ({a}); the reported {a} must have the commanded sign.",
                "{z}（{a}）先 +v 后 −v 阶跃；反馈的 {a} 必须与指令同号。", e=name[0], z=name[1], a=axis),
              {"min_response": 0.3,
               # both halves beyond this many times the command: the loop is running away
               "runaway": 5.0}, _sign, _fmt("commanded sign, |v| ≥ {min_response:g} × command",
                                    "与指令同号，|v| ≥ {min_response:g} × 指令"), u),
        Check(f"motion.{axis}.gain", MOTION,
              T("{a} gain", "{a} 增益", a=axis),
              T("Steady reported {a} over commanded, both directions, measured once the response "
                "has settled (flat within 2 % for 0.5 s; each half is held up to 5 s for it).",
                "稳态反馈 {a} 与指令之比（两个方向），在响应稳定后测量（2 % 内保持 0.5 秒；每半段最长保持 5 秒）。", a=axis),
              {"min": 0.9, "max": 1.1,
               # settled: from then on to the end of the half (flat_s at least) a line through
               # the frames changes by at most flat × |command| and they scatter about it by no
               # more; the C50X's integer PI leaves a steady error of up to 1/300 m/s per wheel
               # (3 % of 0.1 m/s) and a slow motor takes longer to get there, not elsewhere
               "flat": 0.02, "flat_s": 0.5,
               "flat_floor": 0.003,  # three counts of the uplink's 0.001: its own jitter
               "max_hold_s": 5.0},  # the longest the runner holds a half waiting for it
              _gain, _fmt("{min:g}–{max:g}"), "×"),
        Check(f"motion.{axis}.rise", MOTION,
              T("{a} rise time", "{a} 上升时间", a=axis),
              T("Time from the + step to 90 % of its steady value (the firmware ramps at about 2 m/s²).",
                "从 + 阶跃到达到稳态值 90 % 的时间（固件加速约 2 m/s²）。"),
              {"max_s": 1.0, "fraction": 0.9}, _rise, _fmt("≤ {max_s:g} s"), "s"),
    ]


def catalogue(axes: tuple[str, ...] = ("vx", "vy", "vz")) -> list[Check]:
    """Every check, in the order a run reports them; motion checks for ``axes`` only."""
    checks = [
        Check("link.rate", ALL, T("Uplink rate", "上行帧率"),
              T("Status frames per second against the nearest firmware rate (RATE_1/5/10/20/50/100_HZ).",
                "每秒状态帧数，与最接近的固件速率（RATE_1/5/10/20/50/100_HZ）比较。"),
              {"tolerance": 0.05, "stock_hz": 20.0, "min_frames": 5}, _rate,
              _fmt("±{tolerance:.0%} of a firmware rate ({stock_hz:g} Hz stock)",
                   "固件速率 ±{tolerance:.0%}（出厂 {stock_hz:g} Hz）"), "Hz"),
        Check("link.bcc", ALL, T("Checksums", "校验"),
              T("The share of frame candidates whose BCC is right.", "BCC 正确的帧候选所占比例。"),
              {"min_good": 0.999}, _bcc,
              lambda L: T("≥ {p:g} %", "≥ {p:g} %", p=L["min_good"] * 100), "%"),
        Check("link.stray", ALL, T("Stray bytes", "杂散字节"),
              T("Bytes that belong to no frame, after the first good frame (a boot banner before it is normal).",
                "首个正确帧之后不属于任何帧的字节（之前的启动信息属正常）。"),
              {"max_bytes": 0}, _stray,
              _fmt("{max_bytes:g} (warn on any)", "{max_bytes:g}（有即警告）"), "bytes"),
        Check("boot.gate", ALL, T("Boot gate and self-test", "启动门限与自检"),
              T("Watched from power-on: commands are ignored for about 10 s (a small backwards "
                "probe must not move it, when motion is allowed), then the self-test drives "
                "forwards at ~0.2 m/s. flag_stop is not required: a good C50X keeps it 0 through "
                "the gate, older firmware 1; a C50X whose self-test fails raises it to 1.",
                "从上电开始观察：约 10 秒内指令被忽略（允许运动时，一个小的后退探测指令不应使其运动），随后自检以约 "
                "0.2 m/s 前进。不要求 flag_stop 为何值：正常的 C50X 在门限内保持 0，旧版固件为 1；C50X 自检失败则变为 1。"),
              {"gate_min_s": 8.0,  # C50C's gate is 7.5 s, C50X's 10 s (CONTROL_DELAY ticks)
               "gate_max_s": 12.0,
               "selftest_speed": 0.2,  # C50X drives Drive_Motor(0.2) for 2 s
               "selftest_speed_c50c": 0.1,  # C50C: 0.1 m/s
               "selftest_tolerance": 0.25,
               # the self-test has begun: half of the slower (C50C) self-test speed
               "selftest_moving": 0.05,
               # the probe (vx -0.1) was obeyed: past the encoders' noise, under the self-test's
               "probe_moving": 0.02}, _boot,
              _fmt("{gate_min_s:g}–{gate_max_s:g} s; self-test vx ≈ {selftest_speed:g} m/s",
                   "{gate_min_s:g}–{gate_max_s:g} s；自检 vx ≈ {selftest_speed:g} m/s"), "s",
              optional=True),
        Check("battery", ALL, T("Battery", "电池"),
              T("The pack's voltage at rest and the pack it implies (6S: 20.0–25.2 V; 12 V packs: 10–12.5 V).",
                "静止时的电池电压及其对应的电池类型（6S：20.0–25.2 V；12 V 电池：10–12.5 V）。"),
              {"warn_below": 21.0, "fail_below": 20.0, "fail_above": 25.5, "pack_12v_below": 15.0,
               "warn_below_12v": 10.5, "fail_below_12v": 10.0, "fail_above_12v": 12.8}, _battery,
              _fmt("6S: warn < {warn_below:g} V, fail < {fail_below:g} or > {fail_above:g} V",
                   "6S：低于 {warn_below:g} V 警告，低于 {fail_below:g} V 或高于 {fail_above:g} V 失败"), "V"),
        Check("imu.gravity", ALL, T("Gravity at rest", "静止重力"),
              T("The accelerometer at rest: |a| ≈ 9.81 m/s², on +Z.", "静止时加速度计：|a| ≈ 9.81 m/s²，指向 +Z。"),
              {"gravity": GRAVITY, "tolerance": 0.5, "max_angle_deg": 10.0}, _gravity,
              _fmt("{gravity:g} ± {tolerance:g} m/s², within {max_angle_deg:g}° of +Z",
                   "{gravity:g} ± {tolerance:g} m/s²，与 +Z 相差不超过 {max_angle_deg:g}°"), "m/s²"),
        Check("imu.gyro_bias", ALL, T("Gyro at rest", "静止陀螺仪"),
              T("Each gyro axis at rest (the firmware calibrates it at power-on).",
                "静止时各轴陀螺仪读数（固件在上电时校准）。"),
              {"max_bias": 0.02}, _gyro_bias,
              _fmt("each axis ≤ {max_bias:g} rad/s", "各轴 ≤ {max_bias:g} rad/s"), "rad/s"),
        Check("imu.tilt", ALL, T("Tilt (operator)", "倾斜（操作员）"),
              T("The operator lifts the nose by about 20°: X must rise by about 3.35 m/s² (this checks the axis mapping).",
                "操作员将车头抬起约 20°：X 应增加约 3.35 m/s²（检验轴映射）。"),
              {"expected": 3.35, "tolerance": 0.30}, _tilt,
              _fmt("X +{expected:g} m/s² ± {tolerance:.0%}, right sign",
                   "X +{expected:g} m/s² ± {tolerance:.0%}，方向正确"), "m/s²", optional=True),
    ]
    for axis in axes:
        checks += _axis_checks(axis)
    checks += [
        Check("motion.stop", MOTION, T("Stopping", "停止"),
              T("Time from the zero command to |v| ≤ 0.02 for good, after each step. The C50X's "
                "integer speed loop can leave 0.01–0.02 until its parking check clears it (~5 s): "
                "a residue under 0.03 gone within 6 s is a warning, not a failure.",
                "每次阶跃后从零速指令到 |v| 持续 ≤ 0.02 的时间。C50X 的整数速度环可能残留 0.01–0.02，直到驻车检测将其清除"
                "（约 5 秒）：低于 0.03 且 6 秒内消失的残留只是警告，不算失败。"),
              {"max_s": 0.5,
               "still": 0.02,  # the integer PI's residue on the reported |v| (m/s or rad/s)
               "residue": 0.03,  # a larger one than that, still cleared, is a warning
               "clear_s": 6.0},  # the parking check's 5 s after the targets reach 0, and its walk
              _stop, _fmt("|v| ≤ {still:g} within {max_s:g} s (warn: < {residue:g} gone by {clear_s:g} s)",
                            "{max_s:g} 秒内 |v| ≤ {still:g}（警告：低于 {residue:g} 且 {clear_s:g} 秒内消失）"),
              "s"),
        Check("motion.selftest", MOTION, T("Motors answer", "电机响应"),
              T("flag_stop 1 from the start of motion fails at once (C50X: self-test failed, e-stop or "
                "battery; the battery reading says which); with flag_stop 0 the first command must show "
                "within 2 s, or older firmware's self-test disabled the motors or the enable switch is off.",
                "运动开始时 flag_stop 即为 1 则立即判为失败（C50X：自检失败、急停或电池；由电池读数判断是哪一种）；flag_stop 为 0 "
                "时第一条指令须在 2 秒内体现，否则是旧版固件自检关闭了电机或使能开关关闭。"),
              {"answer_s": 2.0, "moving": 0.02,
               "low_battery": 20.0,  # the firmware's cut-off: under it the battery is the cause
               "flag_confirm_s": 0.5},  # flag_stop read this long is a state, not one frame
              _selftest, _fmt("an answer within {answer_s:g} s; flag_stop 1 fails at once",
                              "{answer_s:g} 秒内响应；flag_stop 为 1 立即失败"), "s"),
        Check("stand.no_yaw", ("stand",), T("Wheels off the ground", "车轮架空"),
              T("Gyro Z during the steps, less its bias at rest: ≈ 0 proves the wheels are off the ground.",
                "阶跃期间陀螺仪 Z（减去静止偏置）：≈ 0 证明车轮已架空。"),
              {"max_yaw": 0.05}, _no_yaw, _fmt("|gz| ≤ {max_yaw:g} rad/s"), "rad/s"),
        Check("motion.straight_yaw", ("floor",), T("Straight drive", "直线行驶"),
              T("Gyro Z during the vx steps on the floor, less its bias at rest: ≈ 0. A wheel whose "
                "motor and encoder are both reversed reports right (the speed loop closes around it) "
                "and passes the self-test and a stand run; only the body turning shows it.",
                "地面上 vx 阶跃期间的陀螺仪 Z（减去静止偏置）：≈ 0。电机和编码器同时接反的车轮反馈正常（速度环围绕它闭环），"
                "能通过自检和架空测试；只有车身转动能暴露它。"),
              # a good chassis holds its heading to a few hundredths of a rad/s at 0.1 m/s; a
              # wheel reversed with its encoder turns it by about 2 v / W (0.5 rad/s on a diff)
              {"max_yaw": 0.05}, _straight_yaw, _fmt("|gz| ≤ {max_yaw:g} rad/s"), "rad/s"),
        Check("floor.yaw_vs_gyro", ("floor",), T("Gyro vs reported yaw", "陀螺仪与反馈偏航"),
              T("Gyro Z over the reported vz while turning: a wrong model or wheelbase scales command "
                "and feedback alike, and only the gyro shows it.",
                "转动时陀螺仪 Z 与反馈 vz 之比：车型或轴距错误时指令与反馈同比例缩放，只有陀螺仪能发现。"),
              {"min": 0.9, "max": 1.1, "min_turn": 0.05,
               # a straight drive that turns more than this names the reversed wheel instead
               "straight_yaw": 0.05}, _yaw_vs_gyro, _fmt("{min:g}–{max:g}"), "×"),
        Check("floor.distance", ("floor",), T("Distance (operator)", "距离（操作员）"),
              T("Integrated vx of a straight drive against the distance the operator measured.",
                "直线行驶积分的 vx 与操作员测量的距离比较。"),
              {"tolerance": 0.10, "speed": 0.1, "seconds": 5.0}, _distance,
              _fmt("±{tolerance:.0%}"), "m", optional=True),
        Check("watchdog", ("stand",), T("Command watchdog", "指令看门狗"),
              T("Commands stop without a zero: does the chassis stop by itself within 1.5 s? Information "
                "only: most firmware has none, and the tool then sends zero.",
                "指令中断且不发零速：底盘是否在 1.5 秒内自行停止？仅供参考：大多数固件没有看门狗，本工具随后发送零速。"),
              {"window_s": 1.5, "moving": 0.02, "still": 0.01}, _watchdog,
              _fmt("info (stops within {window_s:g} s?)",
                                 "仅供参考（{window_s:g} 秒内是否自行停止？）"), "s", info=True),
    ]
    return checks
