"""The scripted verification run: rest, boot gate, step responses, watchdog, with the checks
judged as each phase ends.  One thread runs ``Runner.run()`` (the command line's main thread,
or a worker of the window); ``abort()`` may be called from any other; the run always ends by
sending zero (``stop_motion(resend=True)``), whatever ends it.

The runner does not own the link: it drives a ``Commander`` (a ``Link`` is one) and reads the
``Evidence`` that whoever drains the link feeds.  Waits are in chassis seconds (the evidence's
clock), so a faster-than-real-time simulator is waited for at its own pace.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Protocol, Sequence

import numpy as np

from ..chassis_models import CHASSIS_MODELS
from ..messages import Both
from ..protocol import encode_command
from ..protocol.fields import Text
from .checks import (MOTION_SETUPS, PASS, SETUPS, Check, Measured, Result, Step, T,
                     catalogue, settle_band, settled_at)
from .evidence import Evidence

MODELS: tuple[str, ...] = CHASSIS_MODELS
LINEAR = 0.1  # m/s: the small speeds verify.md asks for
ANGULAR = 0.5  # rad/s
# Ackermann turns by steering: a yaw rate every wheelbase (0.32-0.59 m) reaches without the
# 30° lock or the larger boards' minimum radius (1.4 m) at 0.1 m/s.
AKM_TURN = 0.07
# During the boot gate: a command it must ignore.  Backwards, so that the self-test's forward
# drive is never mistaken for it being obeyed.
BOOT_PROBE = (-LINEAR, 0.0, 0.0)


def axes_for(model: str) -> list[tuple[str, tuple[float, float, float], tuple[float, float, float]]]:
    """The steps a model gets: (axis measured, + command, − command), each (vx, vy, vz)."""
    vx = ("vx", (LINEAR, 0.0, 0.0), (-LINEAR, 0.0, 0.0))
    vy = ("vy", (0.0, LINEAR, 0.0), (0.0, -LINEAR, 0.0))
    vz = ("vz", (0.0, 0.0, ANGULAR), (0.0, 0.0, -ANGULAR))
    if model == "akm":  # vx, then vx with a turn (a pure rotation does nothing on Ackermann)
        return [vx, ("vz", (LINEAR, 0.0, AKM_TURN), (LINEAR, 0.0, -AKM_TURN))]
    if model in ("mec", "omni"):
        return [vx, vy, vz]
    return [vx, vz]  # diff, 4wd, and an unknown model


class Commander(Protocol):
    """What the runner drives; ``assistant.link.Link`` is one (any thread may call these)."""

    def set_command(self, vx: float = 0.0, vy: float = 0.0, vz: float = 0.0) -> bytes: ...

    def stop_motion(self, resend: bool = False) -> None: ...

    def send(self, data: bytes) -> None: ...


class Operator(Protocol):
    """The person at the chassis, for the optional checks (imu.tilt, floor.distance).  Called
    in the runner's thread and may block it until answered."""

    def confirm(self, text: Text) -> bool: ...

    def ask_number(self, text: Text) -> float | None: ...


# -- what a run reports as it goes (in the runner's thread) ---------------------------------------

@dataclass(frozen=True)
class CheckStarted:
    id: str
    title: Text


@dataclass(frozen=True)
class CheckDone:
    result: Result
    revised: bool = False  # judged again over the whole run (the link checks)


@dataclass(frozen=True)
class Waiting:
    """A wait the operator sees: ``what`` for ``done_s`` of at most ``total_s`` chassis seconds."""
    what: Text
    done_s: float
    total_s: float
    finished: bool = False


@dataclass(frozen=True)
class Driving:
    axis: str
    command: tuple[float, float, float]


@dataclass(frozen=True)
class Finished:
    results: tuple[Result, ...]
    aborted: str = ""


Event = CheckStarted | CheckDone | Waiting | Driving | Finished


@dataclass(frozen=True)
class Plan:
    """What to run: the setup, the model (its axes), whether motion is confirmed, whether the
    boot gate is watched, and the timings (chassis seconds) and limit overrides."""

    setup: str
    model: str = "unknown"
    motion: bool = False  # the operator confirmed (wheels off the ground / floor clear)
    boot: bool = False  # "I am switching it on now"
    limits: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    rest_s: float = 2.5
    hold_s: float = 1.5  # each half of a step, at least (then until settled: motion.*.gain)
    settle_s: float = 0.8  # after the zero, at least (then until stopped: motion.stop)
    first_frame_s: float = 3.0
    boot_wait_s: float = 20.0
    selftest_watch_s: float = 2.6
    still_wait_s: float = 4.0
    quiet_s: float = 2.0  # no frame for this long: the uplink is gone

    def __post_init__(self) -> None:
        if self.setup not in SETUPS:
            raise ValueError(f"no setup {self.setup!r}; setups: {', '.join(SETUPS)}")
        if self.model not in MODELS + ("unknown",):
            raise ValueError(f"no model {self.model!r}; models: {', '.join(MODELS)}")

    def steps(self):
        return axes_for(self.model) if self.setup in MOTION_SETUPS else []

    def checks(self) -> list[Check]:
        axes = tuple(dict.fromkeys(a for a, _, _ in axes_for(self.model)))
        out = []
        for check in catalogue(axes):
            if not check.applies_to(self.setup):
                continue
            limits = self.limits.get(check.id)
            out.append(check.with_limits(**limits) if limits else check)
        return out


class Aborted(Exception):
    pass


class Runner:
    """One verification run.  ``run()`` in one thread; ``abort(reason)`` from any.

    ``on_event(event)`` is called in the runner's thread for every CheckStarted, CheckDone,
    Waiting (about 4 times a second during a wait longer than 1 s), Driving and, last,
    Finished; a window hands them to its GUI thread.
    """

    def __init__(self, commander: Commander, evidence: Evidence, plan: Plan, *,
                 on_event: Callable[[Event], None] | None = None,
                 operator: Operator | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 poll_s: float = 0.01) -> None:
        self.commander, self.evidence, self.plan = commander, evidence, plan
        self.on_event = on_event or (lambda event: None)
        self.operator = operator
        self._clock = clock
        self._poll_s = poll_s
        self._abort = threading.Event()
        self.abort_reason = ""
        self.lost = False  # the uplink went quiet during the run
        # The runner's last look at the uplink, and since when it has looked without a break:
        # a silence it did not watch (its thread, and the link's, starved on a loaded machine)
        # is no evidence that the link went away.
        self._last_look = -math.inf
        self._watched_from = -math.inf
        self.interrupted = False  # ended by Ctrl-C
        self.checks = plan.checks()
        self.measured = Measured(evidence, plan.setup, interactive=operator is not None)
        self.results: dict[str, Result] = {}

    # -- any thread ----------------------------------------------------------------------------

    def abort(self, reason: str = "stopped") -> None:
        """End the run at the next look (within ~10 ms); it sends zero on its way out.
        ``reason`` goes into the report as it is; a Both says it in Chinese too."""
        if not self._abort.is_set():
            self.abort_reason = reason
            self._abort.set()

    @property
    def aborted(self) -> bool:
        return self._abort.is_set()

    # -- the runner's thread -------------------------------------------------------------------

    def now(self) -> float:
        return self.evidence.now(self._clock())

    def run(self) -> list[Result]:
        m = self.measured
        try:
            try:
                self._run()
            except KeyboardInterrupt:  # Ctrl-C in the thread that runs it (the command line)
                self.interrupted = True
                self.abort(Both("interrupted (Ctrl-C)", "被中断（Ctrl-C）"))
            except Aborted:
                pass
            if self.aborted:
                m.aborted = self.abort_reason
                # cut short before its motion ended, or before it began: the motion checks say
                # the run was aborted, not "no motion in this setup"
                if m.motion in ("done", "running") or (
                        m.motion == "not planned" and self.plan.setup in MOTION_SETUPS):
                    m.motion = "aborted"
        finally:
            self.commander.stop_motion(resend=True)  # zero, on every way out
        if m.motion == "running":
            m.motion = "aborted"
        return self._finish()

    def _finish(self) -> list[Result]:
        final = []
        for check in self.checks:
            before = self.results.get(check.id)
            if before is None or check.id.startswith("link."):
                result = check.evaluate(self.measured)
                if before is None:
                    self._started(check)
                if before is None or before.verdict != result.verdict:
                    self.on_event(CheckDone(result, revised=before is not None))
                self.results[check.id] = result
            final.append(self.results[check.id])
        self.on_event(Finished(tuple(final), self.abort_reason if self.aborted else ""))
        return final

    def _check(self, check_id: str) -> Check | None:
        return next((c for c in self.checks if c.id == check_id), None)

    def _started(self, check: Check) -> None:
        self.on_event(CheckStarted(check.id, check.title))

    def _catch_up(self) -> None:
        """Until the evidence holds a frame from now on: whoever feeds it may hand the frames
        over late (the window drains its link at 10-20 Hz), and a check judged before they are
        in would miss the end of its window (a stop read as "never came below 0.01")."""
        t = self.now()
        deadline = time.monotonic() + self.plan.quiet_s / self.evidence.scale
        while not self._abort.is_set() and time.monotonic() < deadline:
            last = self.evidence.last_frame_t
            if last is not None and last >= t:
                return
            time.sleep(self._poll_s)

    def _judge(self, *ids: str) -> None:
        """Judge these checks now (those of the plan not judged yet) and report them."""
        if any(self._check(i) is not None and i not in self.results for i in ids):
            self._catch_up()
        for check_id in ids:
            check = self._check(check_id)
            if check is not None and check_id not in self.results:
                self._started(check)
                result = check.evaluate(self.measured)
                self.results[check_id] = result
                self.on_event(CheckDone(result))

    def _run(self) -> None:
        plan, m, ev = self.plan, self.measured, self.evidence
        if not self._wait_until(lambda: ev.frames >= 2, plan.first_frame_s,
                                T("waiting for the first status frames", "等待首批状态帧"),
                                need_frames=False):
            m.motion = "no frames"
            return  # the link checks fail and say why; everything else is n/a
        if plan.boot:
            self._watch_boot()
        self._judge("boot.gate")
        t0 = self.now()
        self._wait(plan.rest_s, T("at rest: link, battery, IMU", "静止：链路、电池、IMU"))
        m.rest = (t0, self.now())
        self._judge("link.rate", "link.bcc", "link.stray", "battery", "imu.gravity", "imu.gyro_bias")
        self._tilt()
        self._judge("imu.tilt")
        if plan.setup not in MOTION_SETUPS:
            return
        if not plan.motion:
            m.motion = "not confirmed"
            return
        self._motion()

    # -- phases --------------------------------------------------------------------------------

    def _limits(self, check_id: str) -> Mapping[str, float]:
        """A check's limits in this plan (the catalogue's defaults when it is not in it)."""
        check = self._check(check_id) or next(c for c in catalogue() if c.id == check_id)
        return check.limits

    def _watch_boot(self) -> None:
        """From power-on: a backwards probe command (when motion is allowed) that the gate must
        ignore, until the self-test drive starts, the probe is obeyed, or flag_stop rises to
        stay (a C50X whose self-test failed); then the self-test drive.  flag_stop is watched,
        never waited for: a good C50X keeps it 0."""
        plan, ev = self.plan, self.evidence
        L = self._limits("boot.gate")
        t_on = ev.first_frame_t
        probe = plan.motion and plan.setup in MOTION_SETUPS
        boot = {"t_on": t_on, "probe": probe, "obeyed": None, "selftest_start": None,
                "selftest_peak": 0.0, "flag_rise": None, "watched_s": plan.boot_wait_s}
        self.measured.boot = boot
        confirm = self._limits("motion.selftest")["flag_confirm_s"]

        def seen() -> bool:
            w = ev.window(t_on)
            if not len(w):
                return False
            # Backwards before any gate could have ended: the probe obeyed.  Any motion after
            # that (or forwards) is the self-test drive, going the right way or not.
            early = w.t - t_on < L["gate_min_s"]
            backward = np.nonzero(early & (w["vx"] < -L["probe_moving"]))[0]
            if probe and backward.size:
                boot["obeyed"] = float(w.t[backward[0]])
                return True
            moving = np.nonzero(w.speed() > L["selftest_moving"])[0]
            if moving.size:
                boot["selftest_start"] = float(w.t[moving[0]])
                return True
            flag = w["flag_stop"]
            zero = np.nonzero(flag == 0)[0]
            if zero.size and flag[-1]:
                rise = zero[0] + int(np.nonzero(flag[zero[0]:])[0][0])
                if (flag[rise:] != 0).all() and w.t[-1] - w.t[rise] >= confirm:
                    boot["flag_rise"] = float(w.t[rise])
                    return True
            return False
        if probe:
            self._drive("vx", BOOT_PROBE)
        try:
            self._wait_until(seen, plan.boot_wait_s,
                             T("boot gate: commands ignored, then the self-test drive",
                               "启动门限：指令被忽略，随后自检行驶"))
        finally:
            if probe:
                self.commander.stop_motion(resend=True)
                self.on_event(Driving("vx", (0.0, 0.0, 0.0)))
        if boot["selftest_start"] is not None:
            self._wait_to(boot["selftest_start"] + plan.selftest_watch_s,
                          T("self-test drive", "自检行驶"))
            w = self.evidence.window(boot["selftest_start"])
            boot["selftest_peak"] = float(w["vx"].max()) if len(w) else 0.0
            boot["selftest_low"] = float(w["vx"].min()) if len(w) else 0.0
        self._wait_still()

    def _tilt(self) -> None:
        op = self.operator
        if op is None or self._check("imu.tilt") is None:
            return
        if not op.confirm(T("imu.tilt (optional): lift the chassis's nose by about 20° and hold it "
                            "still, then confirm (or decline to skip).",
                            "imu.tilt（可选）：将车头抬起约 20° 并保持不动，然后确认（或拒绝以跳过）。")):
            return
        self._wait(0.5, T("tilted: settling", "倾斜：稳定中"))
        t0 = self.now()
        self._wait(1.0, T("tilted: measuring", "倾斜：测量中"))
        self.measured.tilt = {"t0": t0, "t1": self.now()}
        op.confirm(T("Put it back level and keep it still.", "请放平并保持静止。"))

    def _wait_still(self) -> None:
        """Until the chassis has reported no motion for 0.5 s (a self-test drive ends); no
        motion being motion.stop's ``still`` (the firmware's integer loop may leave a little)."""
        ev = self.evidence
        quiet = 0.5
        limit = self._limits("motion.stop")["still"]

        def still() -> bool:
            t = self.now()
            w = ev.window(t - quiet)
            return len(w) > 0 and w.t[-1] - ev.window(t - 5 * quiet).t[0] >= quiet \
                and float(w.speed().max()) <= limit
        self._wait_until(still, self.plan.still_wait_s, T("waiting for it to stand still", "等待底盘静止"))

    def _motion(self) -> None:
        plan, m, ev = self.plan, self.measured, self.evidence
        self.commander.stop_motion(resend=True)
        selftest = self._limits("motion.selftest")
        if ev.newest()["flag_stop"]:
            # C50X: the self-test failed, the e-stop or the battery.  Judged at once, once it has
            # read 1 for flag_confirm_s (one frame is not a state); not waited out.
            t0 = self.now()
            cleared = self._wait_until(lambda: not ev.newest()["flag_stop"],
                                       selftest["flag_confirm_s"],
                                       T("flag_stop is set", "flag_stop 置位"))
            if not cleared:
                m.motion, m.flag_wait_s = "flag_stop", self.now() - t0
                m.flag_seen = (t0, self.now())
                self._judge("motion.selftest")
                return
            self._wait_still()
        m.motion = "running"
        answer_s, moving = selftest["answer_s"], selftest["moving"]
        for i, (axis, plus, minus) in enumerate(plan.steps()):
            gain = self._limits(f"motion.{axis}.gain")
            step = Step(axis, plus, minus, t_plus=self.now())
            self._drive(axis, plus)
            step.t_plus = self._on_wire(plus, step.t_plus)
            if i == 0:
                def answered() -> bool:
                    w = ev.window(step.t_plus)
                    return len(w) > 0 and float(w.speed().max()) > moving
                if not self._wait_until(answered, answer_s,
                                        T("first command: does it move?", "第一条指令：是否运动？")):
                    self.commander.stop_motion(resend=True)
                    m.motion = "no answer"
                    self._judge("motion.selftest")
                    return
                w = ev.window(step.t_plus)
                m.answer_s = float(w.t[w.speed() > moving][0] - step.t_plus)
                m.motion = "done"
                self._judge("motion.selftest")
            step.judged_plus = self._hold(axis, step.t_plus, step.target, gain,
                                          T("{a} step +", "{a} 阶跃 +", a=axis))
            t = self.now()
            self._drive(axis, minus)
            step.t_minus = self._on_wire(minus, t)
            step.judged_minus = self._hold(axis, step.t_minus, step.target, gain,
                                           T("{a} step −", "{a} 阶跃 −", a=axis))
            t = self.now()
            self.commander.stop_motion()
            step.t_zero = self._on_wire((0.0, 0.0, 0.0), t)
            self.on_event(Driving(axis, (0.0, 0.0, 0.0)))
            self._wait_stopped(step.t_zero, T("{a}: stopping", "{a}：停止中", a=axis))
            step.t_end = self.now()
            m.steps.append(step)
            self._judge(f"motion.{axis}.sign", f"motion.{axis}.gain", f"motion.{axis}.rise")
        self._judge("motion.stop")
        if self._check("watchdog") is not None:
            self._watchdog()
        self._judge("stand.no_yaw", "motion.straight_yaw", "floor.yaw_vs_gyro")
        self._distance()
        self._judge("floor.distance")

    def _on_wire(self, command: tuple[float, float, float], since: float) -> float:
        """When ``command`` went out (its first write from ``since`` on, from the link's Sent
        items), in chassis seconds: the steps are timed from the wire, not from when the link
        was told (a busy host writes later).  ``since`` if no write of it shows within 0.3 s."""
        found: list[float] = []

        def written() -> bool:
            for t, values in self.evidence.commands[-64:]:  # chronological; a list append
                if t >= since and all(abs(a - b) < 5e-4 for a, b in zip(values, command)):
                    found.append(t)
                    return True
            return False
        self._wait_until(written, 0.3, T("command on the wire", "指令已发出"))
        return found[0] if found else since

    def _hold(self, axis: str, t0: float, target: float, limits: Mapping[str, float],
              what: Text) -> float | None:
        """One half of a step: at least plan.hold_s, then until ``axis`` has settled (as
        motion.*.gain judges it) or limits["max_hold_s"] have passed.  The newest frame's time
        when it judged the half settled (for the gain check to judge the same frames), or None."""
        band, flat_s = settle_band(limits, target), limits["flat_s"]
        judged: list[float] = []

        def settled() -> bool:
            now = self.now()
            if now - t0 < self.plan.hold_s:
                return False
            w = self.evidence.window(t0, now)
            if settled_at(w, axis, band, flat_s) is None:
                return False
            judged.append(float(w.t[-1]))
            return True
        self._wait_until(settled, max(self.plan.hold_s, limits["max_hold_s"]), what)
        return judged[0] if judged else None

    def _wait_stopped(self, t_zero: float, what: Text) -> None:
        """After a zero: at least plan.settle_s, then until |v| has been at most motion.stop's
        ``still`` for 0.3 s, or its ``clear_s`` (the parking check's) have passed."""
        L = self._limits("motion.stop")
        self._wait(self.plan.settle_s, what)

        def stopped() -> bool:
            w = self.evidence.window(self.now() - 0.3)
            return len(w) > 0 and float(w.speed().max()) <= L["still"]
        self._wait_until(stopped, t_zero + L["clear_s"] + 0.3 - self.now(), what)

    def _drive(self, axis: str, command: tuple[float, float, float]) -> None:
        self._raise_if_aborted()
        self.commander.set_command(*command)
        self.on_event(Driving(axis, command))

    def _watchdog(self) -> None:
        check = self._check("watchdog")
        self._wait(0.3, T("watchdog: zero stream ends", "看门狗：零速流结束"))
        t_sent = self.now()
        self._raise_if_aborted()
        # One command and then silence, no zero: does the firmware stop by itself?
        self.commander.send(encode_command(LINEAR, 0.0, 0.0))
        self.on_event(Driving("vx", (LINEAR, 0.0, 0.0)))
        try:
            self._wait(check.limits["window_s"] + 0.5,
                       T("watchdog: one command, then silence", "看门狗：一条指令后静默"))
        finally:
            self.commander.stop_motion(resend=True)
            self.on_event(Driving("vx", (0.0, 0.0, 0.0)))
        self.measured.watchdog = {"t_sent": t_sent, "t_end": self.now()}
        self._judge("watchdog")
        self._wait_still()

    def _distance(self) -> None:
        check, op = self._check("floor.distance"), self.operator
        if check is None or op is None:
            return
        speed, seconds = check.limits["speed"], check.limits["seconds"]
        if not op.confirm(T("floor.distance (optional): it will drive {d:.2f} m straight ahead. "
                            "Mark the start, keep the way clear, and confirm (or decline to skip).",
                            "floor.distance（可选）：底盘将直行 {d:.2f} m。请标记起点并保持前方畅通，然后确认（或拒绝以跳过）。",
                            d=speed * seconds)):
            return
        t0 = self.now()
        self._drive("vx", (speed, 0.0, 0.0))
        self._wait(seconds, T("driving straight for the distance", "直线行驶测距"))
        self.commander.stop_motion()
        self._wait(self.plan.settle_s, T("stopping", "停止中"))
        t1 = self.now()
        measured = op.ask_number(T("The distance it drove, in metres (empty to skip):",
                                   "行驶距离（米，留空跳过）："))
        if measured is not None and measured > 0:
            self.measured.distance = {"t0": t0, "t1": t1, "measured_m": float(measured)}

    # -- waiting -------------------------------------------------------------------------------

    def _raise_if_aborted(self) -> None:
        if self._abort.is_set():
            raise Aborted(self.abort_reason)

    def _wait(self, seconds: float, what: Text) -> None:
        self._wait_to(self.now() + seconds, what)

    def _wait_to(self, t_end: float, what: Text) -> None:
        self._wait_until(lambda: False, t_end - self.now(), what)

    def _wait_until(self, done: Callable[[], bool], seconds: float, what: Text,
                    need_frames: bool = True) -> bool:
        """Until ``done()`` or ``seconds`` of chassis time; False on the timeout.  Raises
        Aborted on abort() and when the uplink has been quiet for ``plan.quiet_s``."""
        start = self.now()
        end = start + seconds
        shown = seconds > 1.0
        next_show = -math.inf
        try:
            while True:
                self._raise_if_aborted()
                now = self.now()
                if now - self._last_look > self.plan.quiet_s / 2:
                    self._watched_from = now  # a break in watching: the silence counts from now
                self._last_look = now
                if need_frames:
                    last = self.evidence.last_frame_t
                    if last is not None and now - max(last, self._watched_from) > self.plan.quiet_s:
                        self.lost = True
                        quiet = now - last
                        self.abort(Both(f"no status frame for {quiet:.1f} s: the link went away",
                                        f"已有 {quiet:.1f} 秒没有状态帧：链路已中断"))
                        self._raise_if_aborted()
                if done():
                    return True
                if now >= end:
                    return False
                if shown and time.monotonic() >= next_show:
                    self.on_event(Waiting(what, now - start, seconds))
                    next_show = time.monotonic() + 0.25
                time.sleep(min(self._poll_s, max(0.0, (end - now) / self.evidence.scale)))
        finally:
            if shown:
                self.on_event(Waiting(what, min(self.now(), end) - start, seconds, finished=True))


INCOMPLETE = "incomplete"


def overall(results: Sequence[Result], aborted: str = "") -> str:
    """The run's verdict: incomplete if it was cut short (``aborted``, its reason: never a
    pass, whatever it judged before), else fail if any check failed, else pass (warnings
    allowed)."""
    if aborted:
        return INCOMPLETE
    return "fail" if any(r.verdict == "fail" for r in results) else PASS


def port_lost(reason: str | None) -> str:
    """Why a run was aborted when its port went away: the link's own words, which already
    say so ("the port went away (EIO)"), and never that twice."""
    reason = (reason or "").strip()
    if not reason:
        return "the port went away"
    return reason if reason.startswith("the port went away") else f"the port went away ({reason})"
