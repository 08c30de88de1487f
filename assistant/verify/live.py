"""The verify checks on live telemetry, Qt-free: the ones that need no motion script, judged a
few times a second over the last few seconds of traffic, so a verdict recovers once its cause
has gone.  The window's health badges use it; so can anything else that watches a link.

    health = LiveHealth()              # window_s=8
    health.add(items)                  # the link's traffic, as it is drained (cheap: queued)
    health.take(items)                 # ...or taken in at once (the cost where it comes)
    results = health.evaluate(now)     # {badge id: Result}, in BADGES order

The checks are the verify catalogue's own objects (``checks.catalogue``), judging a
``Measured`` built from the sliding window: the *rest* span is the newest stretch with no
motion commanded (the battery, gravity and gyro bias are judged there; while driving, the
last verdict at rest is kept), and every command held long enough is a *step* of its axes,
one way only (the sign checks and ``floor.yaw_vs_gyro`` judge it).  Commands are the session's
own: the ``Sent`` items in the traffic.  Only ``flag_stop`` is a check of its own here.
"""
from __future__ import annotations

import bisect
import math
from collections import deque
from typing import Iterable, Mapping

import numpy as np

from ..protocol.fields import Text
from ..traffic import Traffic
from .checks import ALL, FAIL, INFO, NA, PASS, WARN, Check, Measured, Result, Step, T, catalogue
from .evidence import Evidence

AXES = ("vx", "vy", "vz")
REST_IDS = ("battery", "imu.gravity", "imu.gyro_bias")
SIGN_IDS = tuple(f"motion.{a}.sign" for a in AXES)
# The badges, in the order they are shown: "motion.sign" is the worst of the three axes'.
BADGES = ("link.rate", "link.bcc", "battery", "imu.gravity", "imu.gyro_bias", "flag_stop",
          "motion.sign", "floor.yaw_vs_gyro")
_RANK = {FAIL: 4, WARN: 3, PASS: 2, INFO: 1, NA: 0}


def _flag_stop(check: Check, m: Measured) -> Result:
    w = m.evidence.window()
    if not len(w):
        return check.na(T("No status frame in the last seconds.", "最近几秒没有状态帧。"))
    flag = int(w["flag_stop"][-1])
    if not flag:
        return check.result(PASS, 0, T("flag_stop is 0: the motors are enabled.",
                                       "flag_stop 为 0：电机已使能。"))
    commanded = any(any(v) for _t, v in m.evidence.commands)
    if commanded:
        return check.result(FAIL, flag, T(
            "flag_stop is 1 while motion is commanded: the motors are disabled and nothing moves "
            "(e-stop or enable switch off, battery below 20 V, or the boot gate).",
            "发送运动指令时 flag_stop 为 1：电机失能，底盘不会动（急停或使能开关关闭、电池低于 20 V，或启动门限）。"))
    return check.result(WARN, flag, T(
        "flag_stop is 1: the motors are disabled (boot gate, e-stop or enable switch off, or the "
        "battery below 20 V).", "flag_stop 为 1：电机失能（启动门限、急停或使能开关关闭，或电池低于 20 V）。"))


FLAG_STOP = Check("flag_stop", ALL, T("flag_stop", "flag_stop"),
                  T("The firmware's stop flag in every status frame: 1 means the motors are "
                    "disabled.", "每个状态帧中固件的停止标志：1 表示电机失能。"),
                  {}, _flag_stop, lambda _L: T("0", "0"), "")


# 8 s at 4800 frames/s, a 921600-baud line's most, with room to spare.
MAX_FRAMES = 40_000
# Reads queued between two judgements; in a flood only the newest are judged (the badges
# say what the chassis does now, and the GUI thread must not take seconds of reads at once).
MAX_PENDING = 256
# ...and at most this many of their bytes (2 s of a 921600-baud line): a pty flood's reads are
# 4-16 KB, and 256 of them were 40 000 frames and more to take in at one judgement, a stall of
# the window of 50-90 ms (bench/gui_ingest.py's flood).
MAX_PENDING_BYTES = 256 * 1024


class RecentEvidence(Evidence):
    """Evidence that forgets: ``trim(t0)`` drops the frames before t0, and the counts (frames,
    bad BCC, stray bytes) are those of the reads since then.  The command in force at t0 is
    kept, with the ones after it."""

    def __init__(self, scale: float = 1.0) -> None:
        super().__init__(scale)
        self._marks: deque[tuple[float, int, int, int, int]] = deque()  # (t, frames, bad, stray, bytes)

    def _add_read(self, item) -> None:
        with self._lock:  # a Condition over an RLock: the base class takes it again
            before = (self.frames, self.bad_checksum, self.stray_bytes, self.bytes)
            super()._add_read(item)
            self._marks.append((item.mono * self.scale, self.frames - before[0],
                                self.bad_checksum - before[1], self.stray_bytes - before[2],
                                self.bytes - before[3]))

    def trim(self, t0: float) -> None:
        with self._lock:
            t, v = self._all()
            lo = int(np.searchsorted(t, t0, "left"))
            # and never more than MAX_FRAMES: a flood on a pty (100 k frames/s) must not make
            # the window hold seconds of it (it held 90 MB and stalled while judging them)
            lo = max(lo, t.size - MAX_FRAMES)
            if lo:
                self._t, self._v, self._joined = [t[lo:]], [v[lo:]], None
                self.first_frame_t = float(t[lo]) if lo < t.size else None
            while self._marks and self._marks[0][0] < t0:
                self._marks.popleft()
            i = bisect.bisect_left([c[0] for c in self.commands], t0)
            if i > 1:
                del self.commands[:i - 1]

    def counts(self) -> dict[str, int]:
        with self._lock:
            sums = [sum(m[k] for m in self._marks) for k in range(1, 5)]
            return {"frames": sums[0], "bad_checksum": sums[1], "stray_bytes": max(0, sums[2]),
                    "stray_before_first_frame": self.stray_before, "bytes": sums[3],
                    "gaps": self.gaps}


def held_commands(commands: list[tuple[float, tuple[float, float, float]]],
                  now: float) -> list[tuple[float, float, tuple[float, float, float]]]:
    """The commands as (t0, t1, value) runs of one value: a stream repeats its frame, and a
    command is in force until the next one (the firmware latches it)."""
    runs: list[tuple[float, float, tuple[float, float, float]]] = []
    for t, value in commands:
        if runs and runs[-1][2] == value:
            continue
        if runs:
            runs[-1] = (runs[-1][0], t, runs[-1][2])
        runs.append((t, now, value))
    return runs


class LiveHealth:
    """The chosen checks over the last ``window_s`` seconds of traffic.  One thread."""

    def __init__(self, window_s: float = 8.0, *, scale: float = 1.0, setup: str = "floor",
                 min_hold_s: float = 1.0, settle_s: float = 1.0, min_rest_s: float = 1.0,
                 checks: Mapping[str, Check] | None = None, pending: int = MAX_PENDING) -> None:
        self.window_s, self.scale, self.setup = window_s, scale, setup
        self.min_hold_s, self.settle_s, self.min_rest_s = min_hold_s, settle_s, min_rest_s
        self.checks = dict(checks) if checks is not None else {
            c.id: c for c in [*catalogue(AXES), FLAG_STOP]
            if c.id in BADGES or c.id in SIGN_IDS}
        self._pending: deque[Traffic] = deque()
        self._pending_max = pending
        self._pending_bytes = 0
        self._held: dict[str, Result] = {}  # the rest checks' last verdicts at rest
        self.reset()

    def reset(self) -> None:
        """A new link: forget what the last one said."""
        self.evidence = RecentEvidence(self.scale)
        self._trimmed_at = 0  # the evidence's frame count at its last trim
        self._pending.clear()
        self._pending_bytes = 0
        self._held.clear()

    def add(self, items: Iterable[Traffic]) -> None:
        """Queue traffic; it is read at the next ``evaluate`` (so feeding costs next to nothing).
        Only the newest MAX_PENDING items, of MAX_PENDING_BYTES at most, are kept."""
        pending = self._pending
        for item in items:
            pending.append(item)
            self._pending_bytes += len(getattr(item, "data", b""))
        while len(pending) > 1 and (len(pending) > self._pending_max
                                    or self._pending_bytes > MAX_PENDING_BYTES):
            self._pending_bytes -= len(getattr(pending.popleft(), "data", b""))

    def take(self, items: Iterable[Traffic]) -> None:
        """Take traffic into the evidence now, so that ``evaluate`` only judges: the window's
        drain hands each slice's reads over as it goes (about 0.2 ms a 4 KB read), where a
        refresh taking 0.6 s of a flood's reads at once ran for 50-160 ms.  What has not been
        judged is held to MAX_FRAMES frames beyond what was (a refresh held up by a stall)."""
        ev = self.evidence
        for item in items:
            ev.add(item)
        if ev.frames - self._trimmed_at > MAX_FRAMES:
            ev.trim(-math.inf)  # the newest MAX_FRAMES frames only
            self._trimmed_at = ev.frames

    def _rest(self, runs, t0: float, now: float) -> tuple[float, float] | None:
        """The newest stretch in [t0, now] with no motion commanded (after settle_s)."""
        quiet_from = t0
        spans = []
        for a, b, value in runs:
            if any(value):
                if a - quiet_from >= self.min_rest_s:
                    spans.append((quiet_from, a))
                quiet_from = max(quiet_from, b + self.settle_s)
        if now - quiet_from >= self.min_rest_s:
            spans.append((quiet_from, now))
        return spans[-1] if spans else None

    def _steps(self, runs, t0: float) -> list[Step]:
        """The newest held command per axis as a one-way step (no − half)."""
        steps: dict[str, Step] = {}
        for a, b, value in reversed(runs):
            a = max(a, t0)
            if b - a < self.min_hold_s:
                continue
            for axis, v in zip(AXES, value):
                if v and axis not in steps:
                    steps[axis] = Step(axis, value, value, t_plus=a, t_minus=b, t_zero=b, t_end=b)
        return [steps[a] for a in AXES if a in steps]

    def evaluate(self, now: float) -> dict[str, Result]:
        """Every badge's verdict over the window ending at ``now`` (host monotonic seconds)."""
        ev = self.evidence
        while self._pending:
            ev.add(self._pending.popleft())
        self._pending_bytes = 0
        now *= self.scale
        t0 = now - self.window_s * self.scale
        ev.trim(t0)
        self._trimmed_at = ev.frames
        if not ev.counts()["bytes"] and not len(ev.window()):
            quiet = T("No traffic in the last {w:g} s.", "最近 {w:g} 秒没有数据。", w=self.window_s)
            return {bid: self._badge_check(bid).na(quiet) for bid in BADGES}
        runs = held_commands(ev.commands, now)
        rest = self._rest(runs, t0, now)
        steps = self._steps(runs, t0)
        m = Measured(ev, self.setup, rest=rest, steps=steps,
                     motion="done" if steps else "not planned")
        out: dict[str, Result] = {}
        for bid in BADGES:
            if bid == "motion.sign":
                out[bid] = self._sign(m)
                continue
            check = self.checks[bid]
            if bid in REST_IDS:
                if rest is None:
                    held = self._held.get(bid)
                    out[bid] = held if held is not None else check.na(T(
                        "Judged at rest: waiting for the chassis to stand still.",
                        "静止时判断：等待底盘停稳。"))
                    continue
                out[bid] = self._held[bid] = check.evaluate(m)
            elif bid == "floor.yaw_vs_gyro" and not steps:
                out[bid] = check.na(self._not_driven("vz"))
            else:
                out[bid] = check.evaluate(m)
        return out

    def _not_driven(self, axis: str) -> Text:
        return T("Judged while driving: {a} was not commanded for {h:g} s in the last {w:g} s.",
                 "行驶时判断：最近 {w:g} 秒内没有持续 {h:g} 秒的 {a} 指令。", a=axis,
                 h=self.min_hold_s, w=self.window_s)

    def _sign(self, m: Measured) -> Result:
        """The worst of the driven axes' sign checks, under the id "motion.sign"."""
        driven = {s.axis for s in m.steps}
        results = [self.checks[f"motion.{a}.sign"].evaluate(m) for a in AXES if a in driven]
        if not results:
            check = self.checks["motion.vz.sign"]
            return Result("motion.sign", NA, None, check.unit, check.limit,
                          self._not_driven("vx/vy/vz"))
        worst = max(results, key=lambda r: _RANK[r.verdict])
        return Result("motion.sign", worst.verdict, worst.value, worst.unit, worst.limit,
                      worst.why, {"axis": worst.id.split(".")[1], **worst.detail})

    def _badge_check(self, bid: str) -> Check:
        return self.checks["motion.vz.sign" if bid == "motion.sign" else bid]

    def title(self, bid: str, axis: str | None = None):
        """A badge's title and explanation (Text): the check's own."""
        if bid == "motion.sign":
            return (T("Sign", "方向"), T(
                "While driving: the reported velocity must have the commanded sign.",
                "行驶时：反馈速度必须与指令同号。"))
        check = self.checks[bid]
        return check.title, check.explain

    def limit(self, bid: str) -> str:
        return self._badge_check(bid).limit
