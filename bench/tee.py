"""Benchmark of the tee's added latency.  Prints one JSON object.

    python bench/tee.py [--samples 1000] [--readers 1]

The chassis is the master side of a pty that this process holds; ``wheeltec-assistant tee``
runs as a process of its own (as in use) on the slave side and offers ``--readers`` ptys,
which this process opens as the clients (the first one is the writer).  One sample at a time,
a few ms apart so that nothing queues:

  chassis_to_client_ms  a 24-byte status frame written at the chassis end until the whole
                        frame has been read by the first client (every client gets it)
  client_to_chassis_ms  an 11-byte command written by the writer until the whole frame has
                        been read at the chassis end
  baseline_up_ms,       the same frames over a bare pty pair, one hop each way (master to
  baseline_down_ms      slave, slave to master): the hop between the chassis end and the tee,
                        which a program that opened the chassis port itself has too
  *_added_ms            tee minus the baseline of its direction, percentile by percentile
                        (p50, p99): the tee's own work and its second pty hop

The target (issue 25): at most 2 ms added at p99.  One clock (time.monotonic) in one process
measures both ends.  Linux (ptys).  ``load_avg_1m`` says how loaded the machine was: the tee
is an ordinary process, so its wake-up delay on a busy machine is in the tails.
"""
from __future__ import annotations

import argparse
import json
import os
import random
import select
import statistics
import subprocess
import sys
import time
import tty

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from assistant.protocol import UPLINK, encode, encode_command  # noqa: E402


def _frame(i: int) -> bytes:
    values = {f.name: 0 for f in UPLINK.fields if f.name not in ("header", "bcc", "tail")}
    values.update(vx=(i % 2000) / 1000, battery=24.0)
    return encode(UPLINK, values)


def _read_exactly(fd: int, n: int, timeout: float = 2.0) -> float:
    """Read ``n`` bytes from ``fd``; the monotonic time the last of them was read."""
    got = 0
    end = time.monotonic() + timeout
    while got < n:
        left = end - time.monotonic()
        if left <= 0:
            raise TimeoutError(f"read {got} of {n} bytes")
        r, _, _ = select.select([fd], [], [], left)
        if r:
            got += len(os.read(fd, n - got))
    return time.monotonic()


def _drain(fd: int) -> None:
    while select.select([fd], [], [], 0)[0]:
        if not os.read(fd, 65536):
            return


def _pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(q * (len(ordered) - 1))))]


def _summary(ms: list[float]) -> dict:
    return {"p50": round(statistics.median(ms), 3), "p99": round(_pct(ms, 0.99), 3),
            "max": round(max(ms), 3)}


def _one_way(write_fd: int, read_fd: int, frames: list[bytes]) -> list[float]:
    out = []
    for data in frames:
        time.sleep(random.uniform(0.002, 0.006))
        t0 = time.monotonic()
        os.write(write_fd, data)
        out.append((_read_exactly(read_fd, len(data)) - t0) * 1000)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--readers", type=int, default=1, help="client ptys (the first writes)")
    args = ap.parse_args()
    if not sys.platform.startswith("linux"):
        print(json.dumps({"error": "Linux only (ptys)"}))
        return 1
    up = [_frame(i) for i in range(args.samples)]
    down = [encode_command((i % 100) / 1000, 0, 0) for i in range(args.samples)]

    # the baseline: one bare pty hop
    m, s = os.openpty()
    tty.setraw(m)
    tty.setraw(s)
    baseline_up = _one_way(m, s, up)
    baseline_down = _one_way(s, m, down)
    os.close(m)
    os.close(s)

    chassis, slave = os.openpty()
    tty.setraw(chassis)
    tty.setraw(slave)
    env = dict(os.environ, PYTHONPATH=ROOT)
    proc = subprocess.Popen([sys.executable, "-m", "assistant", "tee", os.ttyname(slave),
                             "--pty", str(args.readers), "--reset-on-open"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    clients = []
    try:
        paths = [proc.stdout.readline().strip() for _ in range(args.readers)]
        for path in paths:
            fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
            tty.setraw(fd)
            clients.append(fd)
        time.sleep(0.3)  # the tee sees the clients (it looks every 20 ms)
        os.write(clients[0], encode_command(0, 0, 0))  # the first client is the writer
        _read_exactly(chassis, 11)
        for fd in clients:
            _drain(fd)
        to_client = _one_way(chassis, clients[0], up)
        for fd in clients[1:]:
            _drain(fd)
        to_chassis = _one_way(clients[0], chassis, down)
    finally:
        for fd in clients:
            os.close(fd)
        proc.terminate()
        try:
            proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
        os.close(chassis)
        os.close(slave)
    result = {
        "samples": args.samples, "readers": args.readers,
        "baseline_up_ms": _summary(baseline_up), "baseline_down_ms": _summary(baseline_down),
        "chassis_to_client_ms": _summary(to_client),
        "client_to_chassis_ms": _summary(to_chassis),
    }
    for key, base in (("chassis_to_client_ms", "baseline_up_ms"),
                      ("client_to_chassis_ms", "baseline_down_ms")):
        result[key.replace("_ms", "_added_ms")] = {
            q: round(result[key][q] - result[base][q], 3) for q in ("p50", "p99")}
    result["target_added_p99_ms"] = 2.0
    result["load_avg_1m"] = round(os.getloadavg()[0], 2)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
