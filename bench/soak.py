"""Soak: the real window fed for a long time; prints one JSON line a minute and a summary.

    python bench/soak.py [--minutes 30]       # 8 hours: --minutes 480
    python bench/soak.py --minutes 2          # a quick check (warm-up scaled down)

The window (offscreen unless QT_QPA_PLATFORM says otherwise; under Xvfb with ``xvfb-run``)
is built as the program builds it, with its own port watcher, and opened with reconnecting
on a path (a symlink in a temporary directory).  A separate feeder process owns the pty
behind it and writes what the simulated chassis sends while it drives about.  Every minute
runs the same cycle:

  0 s   the feeder closes its pty and opens a new one, re-pointing the path: the window's
        link loses the port and takes the new one (the reconnect path, and a Gap in the log)
  0 s   480 frames/s (the 115200-baud line rate), in 5 ms bursts as a USB bridge delivers
 15 s   the Plots tab is shown (every plot redrawing)
 30 s   20 frames/s (the firmware's rate)
 45 s   the Traffic tab (the hex pane) is shown again

so the plots are shown half the time, at both rates.  At the end of each minute (the same
point of the cycle, just before the reconnect) it prints a JSON line: RSS and anonymous RSS
in KiB, open file descriptors, threads, objects the garbage collector tracks, frames decoded
in the minute, reconnects so far, and the worst lateness of a 10 ms GUI-thread timer with how
the GUI thread spent it (on a CPU, waiting for one, blocked: a shared machine starves it).  The
last line is the summary: the growth of each from the end of the warm-up (5 minutes, or a
quarter of a short run) to the end; for RSS also the growth between the medians of the first
and the last fifth of the samples after the warm-up, and the least-squares line through them
(its slope per hour and its rise over the span).  One sample swings by 2-4 MB with what the
allocator holds at that moment (the samples fall into two levels about 2 MB apart), so the
target is judged on the medians; then whether the targets hold (RSS growth < 1 MB, fds and
threads flat), and the worst stall with and without the time the GUI thread waited for a CPU.
"""
from __future__ import annotations

import argparse
import gc
import json
import os
import select
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

CYCLE_S = 60.0  # one cycle a minute (--cycle-seconds shortens it, to hunt a leak faster)
LINE_RATE = 480.0
CHASSIS_RATE = 20.0
PLOTS_FROM, PLOTS_TO = 0.25, 0.75  # of the cycle
SLOW_FROM = 0.5
RSS_TARGET_KIB = 1000  # 1 MB
BURST_S = 0.005  # the feeder writes a burst every 5 ms at 480 frames/s


# -- the feeder (a process of its own) -------------------------------------------------------

def feed(link_path: str, stream_path: str) -> int:
    """Own a pty behind ``link_path`` and write frames at the rate asked on stdin.

    Commands, one a line: ``rate <frames/s>``, ``reconnect`` (close the pty, open a new one,
    re-point the path), ``quit`` (print the counts as JSON and exit)."""
    import fcntl
    import tty

    data = open(stream_path, "rb").read()
    n_frames = len(data) // 24

    def new_pty() -> tuple[int, int]:
        master, slave = os.openpty()
        tty.setraw(slave)
        fcntl.fcntl(master, fcntl.F_SETFL, fcntl.fcntl(master, fcntl.F_GETFL) | os.O_NONBLOCK)
        tmp = link_path + ".new"
        if os.path.lexists(tmp):
            os.unlink(tmp)
        os.symlink(os.ttyname(slave), tmp)
        os.replace(tmp, link_path)  # the path points at the new pty in one step
        return master, slave

    master, slave = new_pty()
    print(link_path, flush=True)
    rate, pos, ptys = LINE_RATE, 0, 1
    sent_bytes, dropped = 0, 0
    out = bytearray()  # frames not yet taken by the pty (it is full, or nobody reads it)
    written = 0  # bytes written to this pty: where the next one stands in its frame
    owed = 0.0
    last = time.monotonic()
    tick = BURST_S
    commands = b""
    running = True
    while running:
        ready, _, _ = select.select([0], [], [], tick)
        if ready:
            got = os.read(0, 4096)
            commands += got if got else b"quit\n"
        while b"\n" in commands:
            line, commands = commands.split(b"\n", 1)
            cmd, *arg = line.decode().split() or [""]
            if cmd == "quit":
                running = False
                break
            if cmd == "rate":
                rate = float(arg[0])
                tick = BURST_S if rate >= 1 / BURST_S else 1.0 / rate
                owed = 0.0
            elif cmd == "reconnect":
                os.close(master)  # the window's read of the old pty now fails (hang-up)
                os.close(slave)
                master, slave = new_pty()
                ptys += 1
                dropped += len(out) // 24  # (a part frame is lost with the cable, as it is)
                out.clear()
                written = 0
        if not running:
            break
        now = time.monotonic()
        owed += (now - last) * rate
        last = now
        due = int(owed)
        owed -= due
        if due > 0:
            out += b"".join(data[((pos + i) % n_frames) * 24:((pos + i) % n_frames + 1) * 24]
                            for i in range(due))
            pos += due
        if out:
            try:
                n = os.write(master, out)
            except OSError:  # full (BlockingIOError), or nobody has it open
                n = 0
            del out[:n]
            written += n
            sent_bytes += n
            if len(out) > 24 * 512:  # nobody reads: keep the frame in progress, drop the rest
                head = -written % 24
                drop = (len(out) - head) // 24 * 24
                del out[head:head + drop]
                dropped += drop // 24
    os.close(master)
    os.close(slave)
    if os.path.lexists(link_path):
        os.unlink(link_path)
    try:
        print(json.dumps({"frames_sent": sent_bytes // 24, "frames_dropped": dropped,
                          "ptys": ptys}), flush=True)
    except BrokenPipeError:  # the window's side has gone (it failed): nobody to tell
        pass
    return 0


# -- measures ----------------------------------------------------------------------------------

def proc_status() -> dict[str, int]:
    out = {}
    with open("/proc/self/status") as f:
        for line in f:
            key, _, value = line.partition(":")
            if key in ("VmRSS", "RssAnon", "Threads"):
                out[key] = int(value.split()[0])
    return out


def open_fds() -> int:
    return len(os.listdir("/proc/self/fd")) - 1  # less the listing's own


def slope_per_hour(points: list[tuple[float, float]]) -> float | None:
    """Least-squares slope of (minute, value), per hour."""
    if len(points) < 2:
        return None
    n = len(points)
    mx = sum(p[0] for p in points) / n
    my = sum(p[1] for p in points) / n
    sxx = sum((p[0] - mx) ** 2 for p in points)
    if sxx == 0:
        return None
    return 60 * sum((p[0] - mx) * (p[1] - my) for p in points) / sxx


def warmup_minutes(minutes: int) -> int:
    """5 minutes, or a quarter of a short run (at least one)."""
    return min(5, max(1, minutes // 4))


# -- the soak ----------------------------------------------------------------------------------

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--minutes", type=int, default=30, help="how long (default 30; 8 h: 480)")
    ap.add_argument("--trace", action="store_true",
                    help="time every event and garbage collection on the GUI thread and add "
                         "what filled the minute's worst stall to its line (costs some CPU)")
    ap.add_argument("--cycle-seconds", type=float, default=CYCLE_S,
                    help="the length of one cycle, and of a 'minute' in the output (default 60; "
                         "shorter packs more reconnects and tab switches into a run)")
    ap.add_argument("--tracemalloc", type=int, default=0, metavar="N",
                    help="trace Python allocations (numpy's included) from the end of the warm-up "
                         "and print the N places whose memory grew most from a minute later to "
                         "the end, and the object types whose count grew most")
    ap.add_argument("--feeder", nargs=2, metavar=("LINK_PATH", "STREAM"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.feeder:
        return feed(*args.feeder)
    if args.minutes < 2:
        ap.error("--minutes must be at least 2 (one to warm up, one to measure)")
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

    from PySide6.QtCore import QElapsedTimer, QSettings, Qt, QTimer
    from PySide6.QtWidgets import QApplication

    from assistant.app import settle_memory
    from assistant.link import LineSettings, LinkState
    from assistant.ui.main_window import MainWindow
    from gui_ingest import StallTracer, chassis_stream

    tmp = tempfile.mkdtemp(prefix="soak_")
    stream_path = os.path.join(tmp, "stream.bin")
    with open(stream_path, "wb") as f:
        f.write(chassis_stream(20_000))
    link_path = os.path.join(tmp, "ttySOAK")
    feeder = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--feeder", link_path,
                               stream_path], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                              text=True, bufsize=1)
    assert feeder.stdout.readline().strip() == link_path

    def tell(line: str) -> None:
        feeder.stdin.write(line + "\n")
        feeder.stdin.flush()

    tracer = None
    if args.trace:
        tracer = StallTracer()

        class TracingApplication(QApplication):
            def notify(self, receiver, event):  # noqa: N802 - Qt's name
                return tracer.notify(super().notify, receiver, event)

        gc.callbacks.append(tracer.gc_callback)
        app = TracingApplication([])  # noqa: F841 - kept alive as long as the window
    else:
        app = QApplication([])  # noqa: F841 - kept alive as long as the window
    settings = QSettings(os.path.join(tmp, "settings.ini"), QSettings.Format.IniFormat)
    window = MainWindow(settings)  # with its own port watcher, as the program builds it
    window.resize(1200, 760)
    window.show()
    settle_memory()  # as the program does once its window is up

    opens = [0]

    def on_status(status) -> None:
        if status.state == LinkState.OPEN:
            opens[0] += 1

    window.controller.status_changed.connect(on_status)
    window.open_port(LineSettings(link_path), True)

    # The worst lateness of a 10 ms timer on the GUI thread, per minute.
    clock = QElapsedTimer()
    clock.start()
    sched = StallTracer.sched  # one small read per tick: how the worst stall was spent
    ping = {"last": 0, "worst": 0.0, "last_pc": time.perf_counter(), "span": (0.0, 0.0),
            "sched": sched(), "worst_sched": (None, None), "worst_own": 0.0}

    def on_ping() -> None:
        now = clock.elapsed()
        pc, at = time.perf_counter(), sched()
        late = now - ping["last"] - 10
        if late > ping["worst"]:
            ping["worst"], ping["span"] = late, (ping["last_pc"], pc)
            ping["worst_sched"] = (ping["sched"], at)
        # the lateness less the time the thread was runnable but not given a CPU
        own = late - 1000 * max(0.0, at[1] - ping["sched"][1])
        ping["worst_own"] = max(ping["worst_own"], own)
        ping["last"], ping["last_pc"], ping["sched"] = now, pc, at

    ping_timer = QTimer(interval=10)
    ping_timer.setTimerType(Qt.TimerType.PreciseTimer)
    ping_timer.timeout.connect(on_ping)
    ping_timer.start()

    warmup = warmup_minutes(args.minutes)
    cycle_s = args.cycle_seconds
    if args.tracemalloc:
        import tracemalloc
    snapshot = {}

    def type_counts() -> dict[str, int]:
        counts: dict[str, int] = {}
        for o in gc.get_objects():
            name = type(o).__qualname__
            counts[name] = counts.get(name, 0) + 1
        return counts
    samples: list[dict] = []
    state = {"minute": 0, "frames": 0}
    start = time.monotonic()
    start_pc = time.perf_counter()  # the tracer's clock

    def at(seconds: float, action) -> None:
        QTimer.singleShot(max(0, round((start + state["minute"] * cycle_s + seconds
                                        - time.monotonic()) * 1000)), action)

    def sample() -> None:
        minute = state["minute"] + 1
        frames = window.session.stats.frames  # (counts go on across reconnects)
        st = proc_status()
        row = {"minute": minute, "rss_kib": st["VmRSS"], "rss_anon_kib": st.get("RssAnon"),
               "fds": open_fds(), "threads": st["Threads"],
               "py_threads": threading.active_count(), "gc_objects": len(gc.get_objects()),
               "frames": frames - state["frames"], "log_lines": window.session.log.next_seq,
               "opens": opens[0], "max_stall_ms": round(max(0.0, ping["worst"]), 1),
               "max_stall_own_ms": round(max(0.0, ping["worst_own"]), 1),
               "link": window.controller.status.state.value
               if window.controller.status else None,
               "stall_gui_thread": StallTracer.where(ping["span"][1] - ping["span"][0],
                                                     *ping["worst_sched"])}
        if tracer is not None:
            at_s = ping["span"][1] - start_pc - state["minute"] * cycle_s
            row["worst_stall"] = {"at_s": round(at_s, 2), "during": tracer.explain(*ping["span"])}
            tracer.forget_before(time.perf_counter())
        state["frames"] = frames
        ping["worst"] = ping["worst_own"] = 0.0
        if args.tracemalloc and minute == warmup:
            tracemalloc.start(8)
        if args.tracemalloc and minute == warmup + 1:
            snapshot["warm"] = tracemalloc.take_snapshot()
            snapshot["warm_types"] = type_counts()
        samples.append(row)
        print(json.dumps(row), flush=True)
        state["minute"] = minute
        if minute >= args.minutes:
            app.quit()
        else:
            cycle(reconnect=True)

    def cycle(reconnect: bool) -> None:
        if reconnect:
            tell("reconnect")
        tell(f"rate {LINE_RATE:g}")
        at(PLOTS_FROM * cycle_s, lambda: window.tabs.setCurrentWidget(window.plots))
        at(SLOW_FROM * cycle_s, lambda: tell(f"rate {CHASSIS_RATE:g}"))
        at(PLOTS_TO * cycle_s, lambda: window.tabs.setCurrentWidget(window.splitter))
        at(cycle_s, sample)

    cycle(reconnect=False)
    app.exec()
    ping_timer.stop()
    if args.tracemalloc and "warm" in snapshot:
        snapshot["end"] = tracemalloc.take_snapshot()
        snapshot["end_types"] = type_counts()

    tell("quit")
    fed = json.loads(feeder.stdout.readline())
    feeder.wait(10)
    window.close()

    base = samples[warmup - 1]
    last = samples[-1]
    after = samples[warmup - 1:]
    growth = {k: last[k] - base[k] for k in ("rss_kib", "rss_anon_kib", "fds", "threads",
                                             "gc_objects")}
    slope = slope_per_hour([(s["minute"], s["rss_kib"]) for s in after])
    # One sample swings by 2-4 MB with what the allocator holds at that moment: the growth is
    # judged between the medians of the first and the last fifth after the warm-up.
    rise = None if slope is None else slope * (last["minute"] - base["minute"]) / 60
    k = max(1, len(after) // 5)
    median = (lambda xs: sorted(xs)[len(xs) // 2])
    median_growth = (median([s["rss_kib"] for s in after[-k:]])
                     - median([s["rss_kib"] for s in after[:k]]))
    summary = {
        "summary": True,
        "minutes": args.minutes,
        "warmup_minutes": warmup,
        "platform": os.environ.get("QT_QPA_PLATFORM"),
        "rss_start_kib": samples[0]["rss_kib"],
        "rss_after_warmup_kib": base["rss_kib"],
        "rss_end_kib": last["rss_kib"],
        "growth_after_warmup": growth,
        "rss_range_after_warmup_kib": max(s["rss_kib"] for s in after)
        - min(s["rss_kib"] for s in after),
        "rss_slope_kib_per_h": None if slope is None else round(slope, 1),
        "rss_fitted_rise_kib": None if rise is None else round(rise),
        f"rss_growth_median_of_{k}_kib": median_growth,
        "fds_after_warmup": sorted({s["fds"] for s in after}),
        "threads_after_warmup": sorted({s["threads"] for s in after}),
        "reconnects": opens[0] - 1,
        "frames_decoded": sum(s["frames"] for s in samples),
        "feeder": fed,
        "max_stall_ms": max(s["max_stall_ms"] for s in samples),
        "max_stall_ms_after_warmup": max(s["max_stall_ms"] for s in after),
        "max_stall_own_ms": max(s["max_stall_own_ms"] for s in samples),
        "rss_ok": median_growth < RSS_TARGET_KIB,
        "fds_flat": len({s["fds"] for s in after}) == 1,
        "threads_flat": len({s["threads"] for s in after}) == 1,
    }
    if args.tracemalloc and "warm" in snapshot:
        stats = snapshot["end"].compare_to(snapshot["warm"], "traceback")
        summary["tracemalloc_growth"] = [
            {"kib": round(st.size_diff / 1024, 1), "blocks": st.count_diff,
             "where": [f"{fr.filename.rsplit('/', 2)[-1]}:{fr.lineno}"
                       for fr in st.traceback[-4:]]}
            for st in stats[:args.tracemalloc]]
        before, after = snapshot["warm_types"], snapshot["end_types"]
        grew = sorted(((after.get(k, 0) - before.get(k, 0), k) for k in set(before) | set(after)),
                      reverse=True)
        summary["type_growth"] = {k: n for n, k in grew[:args.tracemalloc] if n > 0}
    print(json.dumps(summary), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
