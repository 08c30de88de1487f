"""Benchmark of start-up: from launch to a visible window, and to the first frame on screen.
Prints one JSON object.

    python bench/startup.py [--runs 5] [--port sim://diff] [--no-cutecom] [--no-bytecode-cache]

Each run launches ``python -m assistant --port sim://diff`` (what ``wheeltec-assistant`` runs,
from this checkout) on a private Xvfb display and measures, on this process's monotonic clock
(one clock for all processes on Linux):

  visible_s      launch -> the window mapped on the display, seen from outside: this process
                 is an X client listening for MapNotify on the root window (no window manager
                 runs, so a top-level window's map is its first moment on screen)
  first_frame_s  launch -> the first uplink frame painted in the hex pane, as the window
                 reports it: with WHEELTEC_STARTUP_PROBE=<file> set, it appends
                 ``first_frame <monotonic>`` once the pane's first paint that holds a frame row
                 has been flushed (assistant/app.py); the window is then closed (SIGTERM)

CuteCom, when it is installed, is launched the same way in the same runs, alternating with the
assistant, and timed to its window mapped.  One unmeasured launch of each comes first (disk
cache); all runs share one settings directory, as a user's do, so only the warm-up is a first
start.  The assistant runs with Python's bytecode cache, as an installed program does (it
is kept in the bench's temporary directory, PYTHONPYCACHEPREFIX, filled by the warm-up); with
``--no-bytecode-cache`` (or PYTHONDONTWRITEBYTECODE=1 and an editable checkout) every launch
compiles every module of the project again, about 0.1-0.15 s more.  Figures are the median (and the spread) of
``--runs``.  Targets: visible <= 0.6 s, first frame <= 1.0 s.  Linux with Xvfb.
"""
from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import json
import os
import select
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROBE_ENV = "WHEELTEC_STARTUP_PROBE"
SUBSTRUCTURE_NOTIFY_MASK = 1 << 19
MAP_NOTIFY = 19


def start_xvfb() -> tuple[subprocess.Popen, str]:
    """A private Xvfb; returns it and its display name once it accepts clients."""
    r, w = os.pipe()
    proc = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", "1600x1000x24",
                             "-nolisten", "tcp"], pass_fds=(w,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    number = b""
    while not number.endswith(b"\n"):
        chunk = os.read(r, 16)
        if not chunk:
            raise SystemExit("Xvfb did not start")
        number += chunk
    os.close(r)
    return proc, ":" + number.decode().strip()


class MapWatcher:
    """An X client that stamps the moment a top-level window is mapped (ctypes on libX11)."""

    def __init__(self, display: str) -> None:
        self.x = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
        self.x.XOpenDisplay.restype = ctypes.c_void_p
        self.x.XOpenDisplay.argtypes = [ctypes.c_char_p]
        self.x.XDefaultRootWindow.restype = ctypes.c_ulong
        self.x.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
        self.x.XSelectInput.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_long]
        for name in ("XFlush", "XPending", "XConnectionNumber", "XCloseDisplay"):
            getattr(self.x, name).argtypes = [ctypes.c_void_p]
        self.x.XNextEvent.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        self.dpy = self.x.XOpenDisplay(display.encode())
        if not self.dpy:
            raise SystemExit(f"cannot open display {display}")
        self.x.XSelectInput(self.dpy, self.x.XDefaultRootWindow(self.dpy),
                            SUBSTRUCTURE_NOTIFY_MASK)
        self.x.XFlush(self.dpy)
        self.fd = self.x.XConnectionNumber(self.dpy)
        self.event = (ctypes.c_long * 24)()

    def _next_map(self) -> bool:
        """Handle one pending event; True if it mapped a window that is not override-redirect
        (not a tooltip or a menu)."""
        self.x.XNextEvent(self.dpy, self.event)
        raw = bytes(self.event)
        kind = int.from_bytes(raw[0:4], sys.byteorder)
        override_redirect = int.from_bytes(raw[48:52], sys.byteorder)
        return kind == MAP_NOTIFY and not override_redirect

    def drain(self) -> None:
        while self.x.XPending(self.dpy):
            self._next_map()

    def wait_map(self, timeout: float) -> float | None:
        end = time.monotonic() + timeout
        while True:
            while self.x.XPending(self.dpy):
                if self._next_map():
                    return time.monotonic()
            left = end - time.monotonic()
            if left <= 0:
                return None
            select.select([self.fd], [], [], left)


def probe_time(path: str, event: str, timeout: float) -> float | None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            with open(path) as f:
                for line in f:
                    name, _, t = line.partition(" ")
                    if name == event:
                        return float(t)
        except FileNotFoundError:
            pass
        time.sleep(0.01)
    return None


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def launch_assistant(watcher: MapWatcher, env: dict, port: str, work: str) -> dict:
    probe = os.path.join(work, "probe.txt")
    if os.path.exists(probe):
        os.unlink(probe)
    watcher.drain()
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "assistant", "--port", port], cwd=ROOT,
                            env={**env, PROBE_ENV: probe},
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        mapped = watcher.wait_map(15)
        frame = probe_time(probe, "first_frame", 15)
    finally:
        stop(proc)
    return {"visible_s": None if mapped is None else mapped - t0,
            "first_frame_s": None if frame is None else frame - t0}


def launch_cutecom(watcher: MapWatcher, env: dict) -> dict:
    watcher.drain()
    t0 = time.monotonic()
    proc = subprocess.Popen(["cutecom"], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        mapped = watcher.wait_map(15)
    finally:
        stop(proc)
    return {"visible_s": None if mapped is None else mapped - t0}


def summary(values: list[float | None]) -> dict:
    got = [v for v in values if v is not None]
    if not got:
        return {"median": None, "failed": len(values)}
    return {"median": round(statistics.median(got), 3), "min": round(min(got), 3),
            "max": round(max(got), 3), "runs": [None if v is None else round(v, 3)
                                                for v in values]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--port", default="sim://diff")
    ap.add_argument("--no-cutecom", action="store_true")
    ap.add_argument("--no-bytecode-cache", action="store_true",
                    help="compile every module at every launch (PYTHONDONTWRITEBYTECODE=1)")
    args = ap.parse_args()
    if shutil.which("Xvfb") is None:
        raise SystemExit("bench/startup.py needs Xvfb")
    cutecom = not args.no_cutecom and shutil.which("cutecom") is not None

    xvfb, display = start_xvfb()
    work = tempfile.mkdtemp(prefix="startup_")
    env = {k: v for k, v in os.environ.items()
           if k not in ("QT_QPA_PLATFORM", "WAYLAND_DISPLAY", "PYTHONDONTWRITEBYTECODE",
                        "PYTHONPYCACHEPREFIX")}
    if args.no_bytecode_cache:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    else:
        env["PYTHONPYCACHEPREFIX"] = os.path.join(work, "pycache")
    env.update(DISPLAY=display, QT_QPA_PLATFORM="xcb",
               XDG_CONFIG_HOME=os.path.join(work, "config"),
               XDG_STATE_HOME=os.path.join(work, "state"),
               XDG_CACHE_HOME=os.path.join(work, "cache"),
               XDG_DATA_HOME=os.path.join(work, "data"))
    try:
        watcher = MapWatcher(display)
        mine: list[dict] = []
        theirs: list[dict] = []
        for i in range(args.runs + 1):  # the first of each is the warm-up
            mine.append(launch_assistant(watcher, env, args.port, work))
            if cutecom:
                theirs.append(launch_cutecom(watcher, env))
    finally:
        xvfb.terminate()
        xvfb.wait()
        shutil.rmtree(work, ignore_errors=True)

    mine, theirs = mine[1:], theirs[1:]
    out = {
        "targets_s": {"visible": 0.6, "first_frame": 1.0},
        "runs": args.runs,
        "port": args.port,
        "bytecode_cache": not args.no_bytecode_cache,
        "load_avg_1m": round(os.getloadavg()[0], 2),
        "assistant": {"visible_s": summary([r["visible_s"] for r in mine]),
                      "first_frame_s": summary([r["first_frame_s"] for r in mine])},
        "cutecom": {"visible_s": summary([r["visible_s"] for r in theirs])} if cutecom else None,
    }
    vis, first = out["assistant"]["visible_s"]["median"], out["assistant"]["first_frame_s"]["median"]
    out["meets_targets"] = vis is not None and first is not None and vis <= 0.6 and first <= 1.0
    print(json.dumps(out))


if __name__ == "__main__":
    main()
