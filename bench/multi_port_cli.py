"""CPU of ``monitor`` with 1, 2 and 4 ports at 100 frames/s each, in one run (issue 23: two
ports <= 2.1x one port's CPU, four <= 4.2x).

Each port is a pty whose master this script feeds with uplink frames (one writer thread for
all of them, every 10 ms, so each port gets 100 frames/s); ``monitor PORT ...`` runs as a
child printing its text lines to /dev/null.  Its CPU (user + system, from /proc/PID/stat) is
read over a window that starts after a warm-up, so the start-up's imports are not in it.
The configurations are run in turns (1, 2, 4, 1, 2, 4, ...) and the medians compared, so a
machine that gets busier during the run weighs on all of them alike.  Linux only.

    python bench/multi_port_cli.py [--seconds 8] [--rounds 3] [--json]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))

from streams import clean_uplink  # noqa: E402

RATE_HZ = 100
WARMUP_S = 2.0


def _cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class Feeder(threading.Thread):
    """Writes one uplink frame to every master every 1/RATE_HZ s until stopped."""

    def __init__(self, masters: list[int]) -> None:
        super().__init__(daemon=True)
        self.masters = masters
        self.stop = threading.Event()
        data = clean_uplink(RATE_HZ * 4).data
        self.frames = [data[i:i + 24] for i in range(0, len(data), 24)]

    def run(self) -> None:
        start = time.monotonic()
        k = 0
        while not self.stop.is_set():
            frame = self.frames[k % len(self.frames)]
            for fd in self.masters:
                try:
                    os.write(fd, frame)
                except BlockingIOError:
                    pass  # the reader is behind and the pty is full: a frame lost, as on a wire
            k += 1
            delay = start + k / RATE_HZ - time.monotonic()
            if delay > 0:
                self.stop.wait(delay)


def one_run(n: int, seconds: float) -> float:
    """CPU of monitor over ``seconds`` with ``n`` ports, as a share of one core."""
    import tty
    pairs = [os.openpty() for _ in range(n)]
    for master, slave in pairs:
        tty.setraw(master)
        tty.setraw(slave)
        os.set_blocking(master, False)
    devices = [os.ttyname(slave) for _, slave in pairs]
    feeder = Feeder([m for m, _ in pairs])
    feeder.start()
    env = {**os.environ, "PYTHONPATH": ROOT}
    proc = subprocess.Popen([sys.executable, "-m", "assistant", "monitor", *devices,
                             "--no-stop-frame", "--duration", str(WARMUP_S + seconds + 1)],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        time.sleep(WARMUP_S)
        c0, t0 = _cpu_s(proc.pid), time.monotonic()
        time.sleep(seconds)
        c1, t1 = _cpu_s(proc.pid), time.monotonic()
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        feeder.stop.set()
        feeder.join()
        for master, slave in pairs:
            os.close(master)
            os.close(slave)
    return (c1 - c0) / (t1 - t0)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=8.0, help="measured seconds per run")
    p.add_argument("--rounds", type=int, default=3, help="runs of each configuration")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    args = p.parse_args()
    if not sys.platform.startswith("linux"):
        print("multi_port_cli.py reads /proc: Linux only", file=sys.stderr)
        return 2
    counts = (1, 2, 4)
    runs: dict[int, list[float]] = {n: [] for n in counts}
    for _ in range(args.rounds):
        for n in counts:
            runs[n].append(one_run(n, args.seconds))
    median = {n: statistics.median(v) for n, v in runs.items()}
    ratios = {n: median[n] / median[1] for n in counts}
    targets = {2: 2.1, 4: 4.2}
    if args.json:
        print(json.dumps({"rate_hz_per_port": RATE_HZ, "cpu_core_share": runs,
                          "median": median, "ratio": ratios, "target": targets}))
        return 0
    print(f"monitor CPU at {RATE_HZ} frames/s per port ({args.rounds} rounds of "
          f"{args.seconds:g} s, medians; load {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs)")
    for n in counts:
        each = " ".join(f"{x * 100:.2f}" for x in runs[n])
        target = f"  (target <= {targets[n]:.1f}x: {'met' if ratios[n] <= targets[n] else 'NOT met'})" \
            if n in targets else ""
        print(f"  {n} port{'s' if n > 1 else ' '}: {median[n] * 100:6.2f} % of a core  "
              f"[{each}]  {ratios[n]:.2f}x one port{target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
