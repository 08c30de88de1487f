"""Benchmark: the real window, decoding and annotating, fed from a pty.  Prints one JSON object.

    python bench/gui_ingest.py [--seconds 60] [--flood-seconds 10] [--phases slow,line,flood]

Phases, one after the other on the same window and port (idle at 1 frame/s and chassis at
the firmware's 20 Hz can be asked for too):
  slow   100 frames/s for --seconds
  line   480 frames/s (the 115200-baud line rate) for --seconds
  flood  as fast as the window drains, for --flood-seconds; every frame must be counted
  plots  100 frames/s for --seconds with the Plots tab shown (all four plots redrawing)
  flood_plots  the flood with the Plots tab shown (not in the default phases)
For each: ``cpu_percent`` (this process — the window, its link thread and its parser — as a
share of one core; the feeder is a separate process; ``cpu_percent_by_thread`` splits it),
``display_wakeups_per_s`` (how often the window's display clock woke), ``frames_per_s`` decoded, RSS at the
start and end in KiB, and ``max_stall_ms``: the worst lateness of a 10 ms timer on the GUI
thread (how long the window could not answer).  Run it offscreen or under Xvfb.
``--trace`` also times every event the application delivers (what it went to, the event's
type, or the timer's slot) and every garbage collection, and names what filled the worst
stall of each phase (``worst_stall``: the handlers and collections inside it, longest first,
and how the GUI thread spent it: on a CPU, runnable but waiting for one, or blocked).
The frames come from the simulated chassis driving about (``--stream random``: random
payloads, every field noise).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
import tty

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

FEEDER = r"""
import os, sys, time
fd, rate, seconds, path = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
stamps_path = sys.argv[5]
stamps = []  # (wall-clock time just after a write, frames written so far): the feeder's clock
data = open(path, 'rb').read()
n_frames, sent, pos = len(data) // 24, 0, 0
start = time.monotonic()
end = start + seconds
if rate > 0:
    tick = 0.005  # a burst every 5 ms, as a USB bridge delivers them
    while (now := time.monotonic()) < end:
        due = int((now - start) * rate) - sent
        if due > 0:
            chunk = b''.join(data[((pos + i) % n_frames) * 24:((pos + i) % n_frames + 1) * 24]
                             for i in range(due))
            os.write(fd, chunk)
            pos, sent = pos + due, sent + due
            stamps.append((time.time(), sent))
        time.sleep(tick)
else:
    block = data[:24 * 2048]
    while time.monotonic() < end:
        os.write(fd, block)  # blocks while the pty is full: the reader sets the pace
        sent += 2048
with open(stamps_path, 'w') as f:
    f.write(repr(stamps))
print(sent, flush=True)
"""


def stamp_errors(lines: list[tuple[int, float]], stamps: list[tuple[float, int]],
                 offset0: int) -> dict | None:
    """How far each pane line's time is from the moment the feeder wrote its frame (its own
    clock, just after the write): median, p99 and worst, in ms."""
    import bisect
    if not lines or not stamps:
        return None
    counts = [n for _, n in stamps]
    errors = []
    for offset, t in lines:
        k = (offset - offset0) // 24  # frames only: the k-th frame the feeder wrote
        i = bisect.bisect_right(counts, k)
        if 0 <= k and i < len(stamps):
            errors.append(abs(t - stamps[i][0]) * 1000)
    if not errors:
        return None
    errors.sort()
    return {"lines": len(errors), "median": round(errors[len(errors) // 2], 2),
            "p99": round(errors[int(0.99 * (len(errors) - 1))], 2), "max": round(errors[-1], 2)}


def chassis_stream(n: int) -> bytes:
    """n uplink frames as a chassis sends them while it drives about: the simulator's."""
    from assistant.protocol import encode_command
    from assistant.sim import Chassis, SimConfig
    chassis = Chassis(SimConfig(model="mec", rate=100.0, seed=3))
    out = bytearray()
    t = 0.0
    while len(out) < 24 * n:
        phase = int(t // 4) % 4  # forward, turn, strafe, stop: something to plot
        vx, vy, vz = ((0.3, 0, 0), (0.2, 0, 0.6), (0, 0.2, 0), (0, 0, 0))[phase]
        chassis.receive(encode_command(vx, vy, vz))
        t += 0.5
        out += chassis.advance_to(t)
    return bytes(out[:24 * n])


def rss_kib() -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


def thread_wait_s() -> dict[str, float]:
    """Seconds each thread of this process has been runnable but waiting for a CPU, by the
    same names as thread_cpu_s (Linux schedstat): a pane line's time is the link thread's
    stamp, late by as long as that thread waited for a CPU."""
    out: dict[str, float] = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/comm") as f:
                name = f.read().strip()
            with open(f"/proc/self/task/{tid}/schedstat") as f:
                wait = int(f.read().split()[1]) / 1e9
        except (OSError, ValueError, IndexError):
            continue
        key = "gui" if int(tid) == os.getpid() else ("link" if name.startswith("link") else "other")
        out[key] = out.get(key, 0.0) + wait
    return out


def thread_cpu_s() -> dict[str, float]:
    """CPU seconds of each thread of this process, by thread name (Linux /proc)."""
    tick = os.sysconf("SC_CLK_TCK")
    out: dict[str, float] = {}
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/comm") as f:
                name = f.read().strip()
            with open(f"/proc/self/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        key = "gui" if int(tid) == os.getpid() else ("link" if name.startswith("link") else "other")
        out[key] = out.get(key, 0.0) + (int(fields[11]) + int(fields[12])) / tick
    return out


class StallTracer:
    """Spans of work on the GUI thread: every top-level event delivery (through
    QApplication.notify) and every garbage collection, so the worst gap of the ping timer can
    be put down to what ran inside it."""

    MIN_S = 0.001  # shorter spans are not kept

    def __init__(self) -> None:
        self.spans: list[tuple[float, float, str]] = []
        self._depth = 0
        self._gc_start = 0.0
        self._names: dict[int, str] = {}
        self.parts: list[tuple[float, float, str]] = []  # see wrap
        self.event_sched: dict[tuple[float, float], tuple[float, float]] = {}

    def name_timer(self, timer, name: str) -> None:
        self._names[id(timer)] = name

    def gc_callback(self, phase: str, info: dict) -> None:
        now = time.perf_counter()
        if phase == "start":
            self._gc_start = now
        elif now - self._gc_start >= self.MIN_S:
            self.spans.append((self._gc_start, now,
                               f"gc gen{info['generation']} ({info['collected']} collected)"))

    def notify(self, base_notify, receiver, event) -> bool:
        if self._depth:
            return base_notify(receiver, event)
        self._depth += 1
        s0 = self._sched_now()
        t0 = time.perf_counter()
        try:
            return base_notify(receiver, event)
        finally:
            t1 = time.perf_counter()
            self._depth -= 1
            if t1 - t0 >= self.MIN_S:
                s1 = self._sched_now()
                label = self._label(receiver, event)
                self.spans.append((t0, t1, label))
                # how much of the event the GUI thread ran, and how long it waited for a CPU
                self.event_sched[(t0, t1)] = (s1[0] - s0[0], s1[1] - s0[1])

    _sched_fd: int | None = None

    def _sched_now(self) -> tuple[float, float]:
        """The GUI thread's (run, wait) seconds so far, from a schedstat file kept open (the
        first call is made on the GUI thread); zeros where there is none."""
        if self._sched_fd is None:
            try:
                self._sched_fd = os.open("/proc/thread-self/schedstat", os.O_RDONLY)
            except OSError:
                self._sched_fd = -1
        if self._sched_fd < 0:
            return 0.0, 0.0
        try:
            run, wait, _ = os.pread(self._sched_fd, 128, 0).split()
            return int(run) / 1e9, int(wait) / 1e9
        except (OSError, ValueError):
            return 0.0, 0.0

    def _label(self, receiver, event) -> str:
        try:
            name = self._names.get(id(receiver))
            if name is None:
                name = type(receiver).__name__
                if receiver.objectName():
                    name += f"#{receiver.objectName()}"
            return f"{name} {event.type().name}"
        except Exception:  # a receiver being deleted
            return "?"

    def explain(self, t0: float, t1: float) -> list[dict]:
        """What ran in [t0, t1]: the time of each kind of span inside it, longest first."""
        totals: dict[str, float] = {}
        for a, b, label in self.spans:
            overlap = min(b, t1) - max(a, t0)
            if overlap > 0:
                totals[label] = totals.get(label, 0.0) + overlap
        covered = sum(v for k, v in totals.items() if not k.startswith("gc "))
        out = [{"what": k, "ms": round(v * 1000, 1)}
               for k, v in sorted(totals.items(), key=lambda kv: -kv[1])[:6]]
        out.append({"what": "no event (the loop itself, the GIL, the link thread)",
                    "ms": round(max(0.0, (t1 - t0) - covered) * 1000, 1)})
        return out

    @staticmethod
    def sched() -> tuple[float, float]:
        """(seconds on a CPU, seconds runnable but waiting for one) of the calling thread so
        far (Linux schedstat; zeros elsewhere).  Over a stall, what is neither was spent
        blocked: waiting for the GIL, mostly."""
        try:
            with open("/proc/thread-self/schedstat") as f:
                run, wait, _ = f.read().split()
            return int(run) / 1e9, int(wait) / 1e9
        except (OSError, ValueError):
            return 0.0, 0.0

    @staticmethod
    def where(gap_s: float, before: tuple[float, float], after: tuple[float, float]) -> dict:
        """How the GUI thread spent a stall: running, waiting for a CPU, or blocked."""
        if before is None or after is None:
            return {}
        run, wait = after[0] - before[0], after[1] - before[1]
        return {"on_cpu_ms": round(run * 1000, 1), "waiting_for_a_cpu_ms": round(wait * 1000, 1),
                "blocked_ms": round(max(0.0, gap_s - run - wait) * 1000, 1)}

    def forget_before(self, t: float) -> None:
        self.spans = [s for s in self.spans if s[1] >= t]
        self.parts[:] = [s for s in self.parts if s[1] >= t]  # (the wrappers hold it)
        self.event_sched = {k: v for k, v in self.event_sched.items() if k[1] >= t}

    # -- what ran inside an event: the drain's pieces, each view's turn on the clock --------

    def wrap(self, obj, attr: str, label: str) -> None:
        """Time every call of ``obj.attr`` (an instance attribute shadows the method) as a
        part of the event it runs in.  Once per object and name."""
        fn = getattr(obj, attr)
        if getattr(fn, "_traced", False):
            return
        parts = self.parts

        def timed(*args, **kwargs):
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                t1 = time.perf_counter()
                if t1 - t0 >= 0.0005:
                    parts.append((t0, t1, label))
        timed._traced = True
        setattr(obj, attr, timed)

    def wrap_clock(self, clock) -> None:
        """Each view's turns on the display clock (views added later are wrapped when this
        is called again)."""
        for view in clock.views:
            self.wrap(view, "callback", f"turn {view.name}")

    def event_parts(self, a: float, b: float) -> list[dict]:
        """The parts that ran in the event [a, b], summed by label, longest first."""
        totals: dict[str, list] = {}
        collections = [s for s in self.spans if s[2].startswith("gc ")]
        for pa, pb, label in self.parts + collections:
            if pa >= a and pb <= b:
                t = totals.setdefault(label, [0.0, 0, 0.0])
                t[0] += pb - pa
                t[1] += 1
                t[2] = max(t[2], pb - pa)
        return [{"what": k, "ms": round(v[0] * 1000, 1), "calls": v[1],
                 "longest_ms": round(v[2] * 1000, 1)}
                for k, v in sorted(totals.items(), key=lambda kv: -kv[1][0])[:8]]

    def events(self, t0: float, t1: float, limit: int = 6) -> list[dict]:
        """The longest single events that overlap [t0, t1] (the whole phase, or a stall),
        each with what ran inside it."""
        inside = [s for s in self.spans if s[1] > t0 and s[0] < t1]
        inside.sort(key=lambda s: s[0] - s[1])
        out = []
        for a, b, label in inside[:limit]:
            run, wait = self.event_sched.get((a, b), (0.0, 0.0))
            out.append({"what": label, "ms": round((b - a) * 1000, 1), "at_s": round(a - t0, 3),
                        "on_cpu_ms": round(run * 1000, 1),
                        "waiting_for_a_cpu_ms": round(wait * 1000, 1),
                        "parts": self.event_parts(a, b)})
        return out

    def longest_on_cpu(self, t0: float, t1: float, limit: int = 4) -> list[dict]:
        """The events of [t0, t1] that ran longest on a CPU (the window's own long work, what
        other processes' load cannot lengthen), each with what ran inside it."""
        inside = [(self.event_sched.get((a, b), (0.0, 0.0))[0], a, b, label)
                  for a, b, label in self.spans if b > t0 and a < t1 and (a, b) in self.event_sched]
        inside.sort(reverse=True)
        return [{"what": label, "on_cpu_ms": round(run * 1000, 1), "ms": round((b - a) * 1000, 1),
                 "at_s": round(a - t0, 3), "parts": self.event_parts(a, b)[:4]}
                for run, a, b, label in inside[:limit]]


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--flood-seconds", type=float, default=10.0)
    ap.add_argument("--phases", default="slow,line,flood,plots")
    ap.add_argument("--trace", action="store_true",
                    help="time every event and garbage collection on the GUI thread and name "
                         "what filled each phase's worst stall")
    ap.add_argument("--stream", choices=("chassis", "random"), default="chassis",
                    help="frames from the simulated chassis driving about (default), or frames "
                         "with random payloads (every field noise: the parser's worst case)")
    args = ap.parse_args()

    from PySide6.QtCore import QElapsedTimer, QEventLoop, QSettings, Qt, QTimer
    from PySide6.QtWidgets import QApplication

    from assistant.app import settle_memory
    from assistant.link import LineSettings, LinkState
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow
    from streams import clean_uplink

    import tempfile
    tmp = tempfile.mkdtemp(prefix="gui_ingest_")
    stream_path = os.path.join(tmp, "stream.bin")
    with open(stream_path, "wb") as f:
        f.write(chassis_stream(20_000) if args.stream == "chassis" else clean_uplink(20_000).data)

    tracer = StallTracer() if args.trace else None
    if tracer is not None:
        import gc

        class TracingApplication(QApplication):
            def notify(self, receiver, event):  # noqa: N802 - Qt's name
                return tracer.notify(super().notify, receiver, event)

        gc.callbacks.append(tracer.gc_callback)
        app = TracingApplication([])  # noqa: F841 - kept alive as long as the window
    else:
        app = QApplication([])  # noqa: F841 - kept alive as long as the window
    settings = QSettings(os.path.join(tmp, "settings.ini"), QSettings.Format.IniFormat)
    watcher = PortWatcher(scan=lambda: [], interval_ms=1000)
    window = MainWindow(settings, watcher=watcher)
    window.resize(1200, 760)
    window.show()
    settle_memory()  # as the program does once its window is up
    watcher.start()
    def trace_pieces() -> None:
        """Name the timers and time the pieces of the drain and each view's turn (again
        before each phase: a page built since has views of its own)."""
        if tracer is None:
            return
        for name in ("_slice",):
            if hasattr(window, name):
                tracer.name_timer(getattr(window, name), f"window.{name}")
        if hasattr(window, "clock"):  # the display clock: every live view's turns
            tracer.name_timer(window.clock._timer, "window.clock")
            tracer.wrap_clock(window.clock)
        connection = getattr(window, "connection", None)
        if connection is None:
            return
        tracer.name_timer(connection._slice, "connection._slice")
        core, session = connection.core, connection.session
        tracer.wrap(core, "take", "take (the slice's reads)")
        tracer.wrap(session, "ingest", "session.ingest")
        tracer.wrap(session.log, "ingest", "log.ingest")
        tracer.wrap(session, "catch_up", "session.catch_up")
        if connection.pane is not None:
            tracer.wrap(connection.pane, "pull", "pane.pull")
            tracer.wrap(connection.pane.view, "append", "pane: rows appended")
        connection.drained[:] = [f for f in connection.drained]
        for i, follow in enumerate(connection.drained):
            holder = type("Holder", (), {})()
            holder.f = follow
            tracer.wrap(holder, "f", f"drained[{i}]")
            connection.drained[i] = holder.f
        for name in ("_listeners", "_ingest_listeners"):
            listeners = getattr(core, name, None)
            for i, listener in enumerate(listeners or ()):
                holder = type("Holder", (), {})()
                holder.f = listener
                tracer.wrap(holder, "f", f"on_ingest[{i}]")
                listeners[i] = holder.f

    trace_pieces()

    master, slave = os.openpty()
    tty.setraw(slave)
    window.open_port(LineSettings(os.ttyname(slave)), False)

    # the worst of the phase, for the tracer: its span and the GUI thread's schedstat over it
    worst_gap = {"ms": 0.0, "span": (0.0, 0.0), "sched": ((0.0, 0.0), (0.0, 0.0))}

    def run_for(seconds: float) -> float:
        """Spin the event loop; the worst lateness of a 10 ms timer, in ms."""
        loop = QEventLoop()
        clock = QElapsedTimer()
        clock.start()
        state = {"last": 0, "worst": 0.0, "last_pc": time.perf_counter(),
                 "sched": tracer.sched() if tracer is not None else None}

        def tick() -> None:
            now = clock.elapsed()
            late = now - state["last"] - 10
            state["worst"] = max(state["worst"], late)
            state["last"] = now
            pc = time.perf_counter()
            sched = tracer.sched() if tracer is not None else None
            if late > worst_gap["ms"]:
                worst_gap["ms"], worst_gap["span"] = late, (state["last_pc"], pc)
                worst_gap["sched"] = (state["sched"], sched)
            state["last_pc"], state["sched"] = pc, sched

        timer = QTimer(interval=10)
        timer.setTimerType(Qt.TimerType.PreciseTimer)
        timer.timeout.connect(tick)
        timer.start()
        QTimer.singleShot(int(seconds * 1000), loop.quit)
        loop.exec()
        timer.stop()
        return max(0.0, state["worst"])

    run_for(1.0)
    assert window.controller.status.state == LinkState.OPEN, window.controller.status
    results = {}
    phases = {"idle": (1.0, args.seconds), "chassis": (20.0, args.seconds),
              "plots": (100.0, args.seconds),
              "slow": (100.0, args.seconds), "line": (480.0, args.seconds),
              "flood": (0.0, args.flood_seconds), "flood_plots": (0.0, args.flood_seconds)}
    for name in args.phases.split(","):
        rate, seconds = phases[name]
        # "plots": the same 100 frames/s with the Plots tab shown, every plot redrawing;
        # "flood_plots": the flood with the plots shown
        window.tabs.setCurrentWidget(window.plots if name in ("plots", "flood_plots")
                                     else window.splitter)
        run_for(0.5)
        trace_pieces()
        worst_gap["ms"] = 0.0
        if tracer is not None:
            tracer.forget_before(time.perf_counter())
        frames0 = window.session.stats.frames
        bytes0 = window.session.stats.bytes_in
        clock = getattr(window, "clock", None)
        wakeups0 = clock.wakeups if clock is not None else 0
        rss0, cpu0, t0 = rss_kib(), cpu_s(), time.monotonic()
        t0_pc = time.perf_counter()
        threads0 = thread_cpu_s()
        waits0 = thread_wait_s()
        stamps_path = os.path.join(tmp, f"stamps-{name}.txt")
        # the pane's lines of this phase, read off the log as the window goes (the log keeps
        # the last 5000: read it twice a second)
        seen_lines: list[tuple[int, float]] = []
        seq = [window.session.log.next_seq]

        def collect() -> None:
            entries = window.session.log.entries_since(seq[0])
            if entries:
                seq[0] = entries[-1].seq + 1
                seen_lines.extend((e.offset, e.t) for e in entries if e.kind == "frame")

        collector = QTimer(interval=500)
        collector.timeout.connect(collect)
        collector.start()
        feeder = subprocess.Popen([sys.executable, "-c", FEEDER, str(master), str(rate),
                                   str(seconds), stream_path, stamps_path], pass_fds=[master],
                                  stdout=subprocess.PIPE, text=True)
        stall = run_for(seconds)
        # let the window drain what is still in flight (the flood leaves a full pty behind)
        sent = None
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            if feeder.poll() is not None and sent is None:
                sent = int(feeder.stdout.read().strip())
            if sent is not None and window.session.stats.frames - frames0 >= sent:
                break
            stall = max(stall, run_for(0.1))
        wall = time.monotonic() - t0
        cpu = cpu_s() - cpu0
        threads = {k: round(100 * (v - threads0.get(k, 0.0)) / wall, 2)
                   for k, v in thread_cpu_s().items()}
        waits = {k: round(1000 * (v - waits0.get(k, 0.0)) / wall, 1)
                 for k, v in thread_wait_s().items()}
        feeder.wait()
        frames = window.session.stats.frames - frames0
        collector.stop()
        collect()
        errors = None
        if rate > 0:
            import ast
            with open(stamps_path) as f:
                errors = stamp_errors(seen_lines, ast.literal_eval(f.read()), bytes0)
        results[name] = {
            "rate_asked": rate or "max",
            "seconds": round(wall, 2),
            "cpu_percent": round(100 * cpu / wall, 2),
            "cpu_percent_by_thread": threads,
            # ms a second each thread was runnable but had no CPU (the machine's load)
            "waiting_for_a_cpu_ms_per_s": waits,
            "frames_sent": sent,
            "frames_decoded": frames,
            "all_counted": frames == sent,
            "frames_per_s": round(frames / wall, 1),
            "mb_per_s": round((window.session.stats.bytes_in - bytes0) / wall / 1e6, 3),
            "rss_start_kib": rss0,
            "rss_end_kib": rss_kib(),
            "rss_growth_kib": rss_kib() - rss0,
            "max_stall_ms": round(stall, 1),
            # the display clock's wake-ups: every live view's turns (ui/display_clock.py)
            "display_wakeups_per_s": (round((clock.wakeups - wakeups0) / wall, 1)
                                      if clock is not None else None),
            # a pane line's time against the feeder's own clock at the write (target 10 ms)
            "line_time_error_ms": errors,
        }
        if tracer is not None:
            results[name]["worst_stall"] = {
                "ms": round(worst_gap["ms"], 1),
                "at_s": round(worst_gap["span"][1] - t0_pc, 2),
                "during": tracer.explain(*worst_gap["span"]),
                "events": tracer.events(*worst_gap["span"], limit=4),
                "gui_thread": tracer.where(worst_gap["span"][1] - worst_gap["span"][0],
                                           *worst_gap["sched"])}
            # the longest single events of the phase, whether or not the probe saw them
            t1_pc = time.perf_counter()
            results[name]["longest_events"] = tracer.events(t0_pc, t1_pc)
            results[name]["longest_on_cpu"] = tracer.longest_on_cpu(t0_pc, t1_pc)
    results["bad_checksum"] = window.session.stats.bad_checksum
    window.close()
    watcher.stop()
    os.close(master)
    os.close(slave)
    print(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
