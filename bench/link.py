"""Benchmark of the link's command path, measured at the far end of a pty.  Prints one JSON object.

    python bench/link.py [--seconds 10] [--commands 200] [--rates 20,100] [--uplink-hz 20]
                         [--callers idle,busy] [--no-send-cli]

The link runs on a thread of this process (as in the window) on the slave side of a pty; the
far end, the master, is read by a separate process that stamps every read with
``time.monotonic()`` (one clock for all processes on Linux) and hands its stamps back at the
end.  Meanwhile it plays the chassis, writing an uplink frame at ``--uplink-hz`` so the link
reads and parses as it does in use.  For each command rate and each caller:

  latency_ms  from the moment ``Link.set_command`` is called with a new velocity to the moment
              its frame is read at the far end (``--commands`` of them, each a different
              velocity, set at random moments one to three periods apart): median, p99, max
  jitter_ms   a steady velocity streamed for ``--seconds``: how far each interval between
              frames at the far end is from the period (absolute error): median, p99, max

The caller is the thread that calls ``set_command``: ``idle`` sleeps between calls (``send``, a
quiet window); ``busy`` keeps the interpreter busy with Python code all the while (the window's
GUI thread in a flood), so the link thread must win the GIL to write.
``send_cli_100hz_jitter_ms`` is ``wheeltec-assistant send --rate 100`` (its own process)
measured the same way, and ``baseline_writer_jitter_ms`` the least any Python program can do
here, now: a process of its own that sleeps to each tick and writes the frame (measured in the
same run, so a noisy machine shows in it as much as in the link).  Each rate and caller also
has its own baselines, measured right after the link's figures with the same caller doing the
same in this process (its load on the machine, but no interpreter shared): ``baseline_jitter_ms``
(that writer) and ``baseline_latency_ms`` (a process that reads the clock and writes each
frame at the same random moments), and the link's p99 over each (target: at most 1.5).  Targets on the reference machine: p99 latency <= 5 ms, p99 jitter
<= 2 ms.  Linux only (a pty, one monotonic clock across processes).  The far end is an
ordinary process: its own wake-up delay is in every figure, as it would be in any program
reading the port, so a loaded machine shows in the tails (``load_avg_1m`` says how loaded).
"""
from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import threading
import time
import tty

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

# The far end: reads the master, stamps each read, cuts command frames (11 bytes, 0x7B .. BCC
# 0x7D) out of the stream and writes uplink frames; when its stdin closes it prints one JSON
# list of [stamp, frame hex] and exits.
FAR_END = r"""
import json, os, select, sys, time
fd, uplink_hz, uplink = int(sys.argv[1]), float(sys.argv[2]), bytes.fromhex(sys.argv[3])
os.set_blocking(fd, False)
buf, frames = bytearray(), []
period = 1.0 / uplink_hz if uplink_hz > 0 else None
next_up = time.monotonic()
print("ready", flush=True)
while True:
    timeout = None if period is None else max(0.0, next_up - time.monotonic())
    r, _, _ = select.select([fd, sys.stdin], [], [], timeout)
    now = time.monotonic()
    if fd in r:
        try:
            buf += os.read(fd, 65536)
        except (BlockingIOError, OSError):
            pass
        while True:
            start = buf.find(0x7B)
            if start < 0:
                buf.clear()
                break
            del buf[:start]
            if len(buf) < 11:
                break
            bcc = 0
            for b in buf[:9]:
                bcc ^= b
            if buf[10] == 0x7D and buf[9] == bcc:
                frames.append((now, bytes(buf[:11]).hex()))
                del buf[:11]
            else:
                del buf[:1]
    if sys.stdin in r:
        if not sys.stdin.readline():
            break
    if period is not None and now >= next_up:
        try:
            os.write(fd, uplink)
        except (BlockingIOError, OSError):
            pass
        next_up = max(next_up + period, now)
json.dump(frames, sys.stdout)
sys.stdout.flush()
"""


def percentile(values: list[float], q: float) -> float:
    """The q-th percentile (nearest rank) of values."""
    ordered = sorted(values)
    rank = max(0, min(len(ordered) - 1, round(q / 100 * len(ordered) + 0.5) - 1))
    return ordered[rank]


def figures(values_s: list[float]) -> dict:
    ms = [v * 1000 for v in values_s]
    return {"median": round(statistics.median(ms), 3), "p99": round(percentile(ms, 99), 3),
            "max": round(max(ms), 3), "n": len(ms)}


class FarEnd:
    """The master side of a fresh pty, read by a separate process."""

    def __init__(self, uplink_hz: float) -> None:
        from assistant.sim import Chassis, SimConfig
        self.master, self.slave = os.openpty()
        tty.setraw(self.master)
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        uplink = Chassis(SimConfig(model="diff", rate=20.0, seed=1)).advance_to(0.05)[:24]
        self.proc = subprocess.Popen(
            [sys.executable, "-c", FAR_END, str(self.master), str(uplink_hz), uplink.hex()],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, pass_fds=(self.master,))
        assert self.proc.stdout.readline().strip() == "ready"

    def finish(self) -> list[tuple[float, bytes]]:
        """Everything the far end read, [(monotonic stamp, frame)], and the pty closed."""
        out, _ = self.proc.communicate("", timeout=30)
        os.close(self.master)
        os.close(self.slave)
        return [(t, bytes.fromhex(h)) for t, h in json.loads(out)]


def run_link(path: str, rate: float, body) -> None:
    """Open a link on ``path`` at command rate ``rate`` in a thread, run ``body(link)``, close."""
    from assistant.link import LineSettings, Link
    link = Link(LineSettings(path), reconnect=False, command_rate=rate)
    thread = threading.Thread(target=link.run, name="link", daemon=True)
    thread.start()
    while link.status.state.value != "open":
        if not thread.is_alive():
            raise SystemExit(f"the link did not open {path}: {link.status.reason}")
        time.sleep(0.01)
    try:
        body(link)
    finally:
        link.close()
        thread.join(5)


def idle(seconds: float) -> None:
    time.sleep(seconds)


def busy(seconds: float) -> None:
    """Python code for ``seconds``, holding the GIL as a busy GUI thread does."""
    end = time.monotonic() + seconds
    n = 0
    while time.monotonic() < end:
        n += 1


def intervals_error(stamps: list[float], period: float) -> list[float]:
    return [abs((b - a) - period) for a, b in zip(stamps, stamps[1:])]


def jitter(rate: float, seconds: float, uplink_hz: float, wait=idle) -> dict:
    from assistant.protocol import encode_command
    far = FarEnd(uplink_hz)
    frame = encode_command(0.25, 0, 0)

    def body(link) -> None:
        link.set_command(0.25)
        wait(seconds)
        link.set_command(0)
        time.sleep(0.2)

    run_link(far.path, rate, body)
    stamps = [t for t, f in far.finish() if f == frame]
    return figures(intervals_error(stamps, 1.0 / rate))


def latency(rate: float, commands: int, uplink_hz: float, wait=idle, seed: int = 7) -> dict:
    """Each command a distinct velocity (mm/s steps), set at a random moment of the stream."""
    from assistant.protocol import encode_command
    rnd = random.Random(seed)
    far = FarEnd(uplink_hz)
    sets: list[tuple[float, bytes]] = []

    def body(link) -> None:
        link.set_command(0.001)
        time.sleep(0.2)
        for i in range(commands):
            vx = 0.002 + 0.001 * (i % 3000)
            # between one and three periods apart: sometimes just after a tick, sometimes
            # just before one, and the stream running between them
            wait(rnd.uniform(1.0, 3.0) / rate)
            t = time.monotonic()
            link.set_command(vx)
            sets.append((t, encode_command(vx, 0, 0)))
        time.sleep(0.2)
        link.set_command(0)
        time.sleep(0.2)

    run_link(far.path, rate, body)
    seen = far.finish()
    delays, missing = [], 0
    for t, frame in sets:
        first = next((s for s, f in seen if f == frame and s >= t), None)
        if first is None:
            missing += 1
        else:
            delays.append(first - t)
    result = figures(delays)
    result["missing"] = missing
    return result


BASELINE_WRITER = r"""
import os, sys, time
path, rate, seconds, frame = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), bytes.fromhex(sys.argv[4])
fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
tick = time.monotonic()
end = tick + seconds
while tick < end:
    left = tick - time.monotonic()
    if left > 0:
        time.sleep(left)
    os.write(fd, frame)
    tick = max(tick + 1.0 / rate, time.monotonic())
os.close(fd)
"""


def baseline_writer(rate: float, seconds: float, uplink_hz: float, wait=None) -> dict:
    """The plain writer's jitter; ``wait``: what this process does meanwhile (``busy`` puts
    the busy caller's load on the machine, a process apart: no interpreter is shared)."""
    from assistant.protocol import encode_command
    far = FarEnd(uplink_hz)
    frame = encode_command(0.25, 0, 0)
    writer = subprocess.Popen([sys.executable, "-c", BASELINE_WRITER, far.path, f"{rate:g}",
                               f"{seconds:g}", frame.hex()])
    if wait is not None:
        wait(seconds)
    if writer.wait() != 0:
        raise SystemExit("the baseline writer failed")
    stamps = [t for t, f in far.finish() if f == frame]
    return figures(intervals_error(stamps, 1.0 / rate))


# The least latency any program can have here: a process that, at random moments, reads the
# clock and writes the frame at once (the far end's wake-up and the pty are all there is).
BASELINE_SETTER = r"""
import json, os, random, sys, time
path, rate, seed, frames = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), sys.argv[4:]
rnd = random.Random(seed)
fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
sets = []
for frame in frames:
    time.sleep(rnd.uniform(1.0, 3.0) / rate)
    t = time.monotonic()
    os.write(fd, bytes.fromhex(frame))
    sets.append(t)
os.close(fd)
print(json.dumps(sets))
"""


def baseline_latency(rate: float, commands: int, uplink_hz: float, wait=None,
                     seed: int = 7) -> dict:
    """The plain setter's latency, the same distinct frames at the same random moments as
    ``latency``; ``wait`` as in baseline_writer (for about as long as the setter runs)."""
    from assistant.protocol import encode_command
    far = FarEnd(uplink_hz)
    frames = [encode_command(0.002 + 0.001 * (i % 3000), 0, 0) for i in range(commands)]
    setter = subprocess.Popen([sys.executable, "-c", BASELINE_SETTER, far.path, f"{rate:g}",
                               str(seed)] + [f.hex() for f in frames],
                              stdout=subprocess.PIPE, text=True)
    if wait is not None:
        wait(2.0 * commands / rate)
    out, _ = setter.communicate(timeout=60 + 4.0 * commands / rate)
    seen = far.finish()
    delays, missing = [], 0
    for t, frame in zip(json.loads(out), frames):
        first = next((s for s, f in seen if f == frame and s >= t), None)
        if first is None:
            missing += 1
        else:
            delays.append(first - t)
    result = figures(delays)
    result["missing"] = missing
    return result


def over(ours: dict, base: dict) -> float | None:
    """ours' p99 over the baseline's (the target: at most 1.5)."""
    return round(ours["p99"] / base["p99"], 2) if base["p99"] > 0 else None


def send_cli(rate: float, seconds: float, uplink_hz: float) -> dict:
    """``wheeltec-assistant send --rate`` in its own process, measured at the far end."""
    from assistant.protocol import encode_command
    far = FarEnd(uplink_hz)
    subprocess.run([sys.executable, "-m", "assistant", "send", far.path, "--vx", "0.25",
                    "--rate", f"{rate:g}", "--duration", f"{seconds:g}"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    frame = encode_command(0.25, 0, 0)
    stamps = [t for t, f in far.finish() if f == frame]
    result = figures(intervals_error(stamps, 1.0 / rate))
    result["frames"] = len(stamps)
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="each jitter run")
    ap.add_argument("--commands", type=int, default=200, help="commands per latency run")
    ap.add_argument("--rates", default="20,100", help="command rates, Hz, comma-separated")
    ap.add_argument("--uplink-hz", type=float, default=20.0,
                    help="uplink frames/s the far end sends meanwhile (0: none)")
    ap.add_argument("--callers", default="idle,busy",
                    help="what the thread calling set_command does between calls")
    ap.add_argument("--no-send-cli", action="store_true", help="skip the send --rate 100 run")
    args = ap.parse_args()
    if not sys.platform.startswith("linux"):
        raise SystemExit("bench/link.py needs a pty and one monotonic clock across processes "
                         "(Linux)")

    out: dict = {"targets_ms": {"latency_p99": 5.0, "jitter_p99": 2.0},
                 "uplink_hz": args.uplink_hz, "load_avg_1m": round(os.getloadavg()[0], 2)}
    runs = []
    for caller in args.callers.split(","):
        wait = {"idle": idle, "busy": busy}[caller]
        for rate in (float(r) for r in args.rates.split(",")):
            # each figure beside its baseline, measured right after it with the same caller
            # (a machine whose load changes shows in both)
            run = {"latency_ms": latency(rate, args.commands, args.uplink_hz, wait),
                   "baseline_latency_ms": baseline_latency(rate, args.commands,
                                                           args.uplink_hz, wait),
                   "jitter_ms": jitter(rate, args.seconds, args.uplink_hz, wait),
                   "baseline_jitter_ms": baseline_writer(rate, args.seconds, args.uplink_hz,
                                                         wait)}
            run["latency_p99_over_baseline"] = over(run["latency_ms"],
                                                    run["baseline_latency_ms"])
            run["jitter_p99_over_baseline"] = over(run["jitter_ms"], run["baseline_jitter_ms"])
            out[f"{rate:g}hz_{caller}_caller"] = run
            runs.append(run)
    out["baseline_writer_jitter_ms"] = {
        f"{rate:g}hz": baseline_writer(rate, args.seconds, args.uplink_hz)
        for rate in (float(r) for r in args.rates.split(","))}
    if not args.no_send_cli:
        out["send_cli_100hz_jitter_ms"] = send_cli(100.0, args.seconds, args.uplink_hz)
        runs.append({"jitter_ms": out["send_cli_100hz_jitter_ms"]})
    out["within_1_5x_of_baseline"] = all(
        (run[k] or 0) <= 1.5 for run in runs if "baseline_jitter_ms" in run
        for k in ("latency_p99_over_baseline", "jitter_p99_over_baseline"))
    out["meets_targets"] = all(
        run.get("latency_ms", {"p99": 0})["p99"] <= 5.0 and run["jitter_ms"]["p99"] <= 2.0
        for run in runs)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
