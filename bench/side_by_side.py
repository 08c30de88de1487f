"""Benchmark: our window beside CuteCom on the same stream, A B A B.  Prints one JSON object.

    python bench/side_by_side.py [--seconds 30] [--repeats 2] [--rates 100,480] [--display 91]
                                 [--also DIR ...] [--no-cutecom]

For each repeat and each rate, our window (``python -m assistant --port <pty>``) and then
CuteCom each get a fresh pty and are fed the same chassis stream (bench/gui_ingest.py's
FEEDER and chassis_stream) by a separate feeder process for --seconds.  Both run under one
private Xvfb, each with a private HOME / XDG_CONFIG_HOME (the user's config is untouched).

CuteCom 0.51 keeps its sessions in $XDG_CONFIG_HOME/CuteCom/CuteCom5.conf: a session is
written there with the pty as its device, 115200 8N1 and FlowControl=1 (RTS/CTS: without it
CuteCom takes the ENOTTY of the modem-line ioctls on a pty as fatal and closes the port), then
xdotool presses Alt+X (its "Hex output" box, which is not stored) and Alt+O (Open).  The port
counts as open when the program holds the pty (/proc/PID/fd); it must still hold it at the end.

Per window: CPU of the program (utime+stime of its process tree from /proc/PID/stat, as % of
one core), RSS start/end (VmRSS), the worst GUI stall (``_NET_WM_PING`` round trips to the
window every ~20 ms: the answer comes from its GUI thread's event loop, the same probe for
both programs), and whether it kept up: bytes still unread in the pty when the feed stops and
how long its CPU stays busy after (``catch_up_s``: a view that has fallen behind keeps
working).  Per rate: the ratio ours/CuteCom of each A B pair, its median and spread.
``--also DIR`` measures another checkout of the assistant (a ``git worktree add`` of the
commit before a change, say) in the same rounds, right after ours: an A/B of a change on the
same loaded machine, each run beside the same CuteCom run.
Everything started here (Xvfb, both programs, feeders, ptys, the temp dir, CuteCom's lock
file) is stopped and removed at the end, on an error, or on Ctrl-C.
"""
from __future__ import annotations

import argparse
import ctypes
import ctypes.util
import fcntl
import json
import os
import select
import shutil
import signal
import statistics
import struct
import subprocess
import sys
import tempfile
import termios
import threading
import time
import tty

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
sys.path.insert(0, HERE)

TICK = os.sysconf("SC_CLK_TCK")
FRAME = 24


# ---------------------------------------------------------------- /proc

def _children() -> dict[int, list[int]]:
    kids: dict[int, list[int]] = {}
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            kids.setdefault(ppid, []).append(int(name))
    return kids


def tree(pid: int) -> list[int]:
    kids, out, todo = _children(), [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo.extend(kids.get(p, []))
    return out


def cpu_s(pid: int) -> float:
    """utime + stime of pid and its descendants, in seconds."""
    total = 0
    for p in tree(pid):
        try:
            with open(f"/proc/{p}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += int(fields[11]) + int(fields[12])
        except (OSError, IndexError, ValueError):
            pass
    return total / TICK


def thread_cpu_s(pid: int) -> dict[str, float]:
    """utime + stime of each thread of pid, in seconds, by kind: "gui" (the main thread),
    "link" (our link thread), "port watcher", else "other"."""
    out: dict[str, float] = {}
    try:
        tids = os.listdir(f"/proc/{pid}/task")
    except OSError:
        return out
    for tid in tids:
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as f:
                name = f.read().strip()
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        key = ("gui" if int(tid) == pid else "link" if name.startswith("link")
               else "port watcher" if name == "port watcher" else "other")
        out[key] = out.get(key, 0.0) + (int(fields[11]) + int(fields[12])) / TICK
    return out


def rss_kib(pid: int) -> int:
    total = 0
    for p in tree(pid):
        try:
            with open(f"/proc/{p}/status") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        total += int(line.split()[1])
        except OSError:
            pass
    return total


def holds(pid: int, path: str) -> bool:
    for p in tree(pid):
        try:
            for fd in os.listdir(f"/proc/{p}/fd"):
                try:
                    if os.readlink(f"/proc/{p}/fd/{fd}") == path:
                        return True
                except OSError:
                    pass
        except OSError:
            pass
    return False


def unread_bytes(slave_fd: int) -> int:
    """Bytes waiting in the pty for its reader (FIONREAD on the slave side)."""
    try:
        return struct.unpack("i", fcntl.ioctl(slave_fd, termios.FIONREAD, b"\0" * 4))[0]
    except OSError:
        return -1


# ---------------------------------------------------------------- X11: window lookup, ping

class _XClient(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("serial", ctypes.c_ulong), ("send_event", ctypes.c_int),
                ("display", ctypes.c_void_p), ("window", ctypes.c_ulong),
                ("message_type", ctypes.c_ulong), ("format", ctypes.c_int),
                ("data", ctypes.c_long * 5)]


class _XEvent(ctypes.Union):
    _fields_ = [("type", ctypes.c_int), ("xclient", _XClient), ("pad", ctypes.c_long * 24)]


CLIENT_MESSAGE = 33
STRUCTURE_NOTIFY = 1 << 17
SUBSTRUCTURE_NOTIFY = 1 << 19
SUBSTRUCTURE_REDIRECT = 1 << 20


class Pinger(threading.Thread):
    """_NET_WM_PING the window every ~20 ms (``interval``); the round trips (ms).  A Qt window
    answers from its GUI thread, so a round trip is how long the window could not answer."""

    def __init__(self, display: str, window: int, interval: float = 0.02) -> None:
        super().__init__(daemon=True)
        self.display, self.window = display, window
        self.interval = interval
        self.rtts: list[float] = []
        self.error: str | None = None
        self._halt = threading.Event()

    def stop(self) -> None:
        self._halt.set()
        self.join(5)

    def run(self) -> None:
        x = ctypes.CDLL(ctypes.util.find_library("X11") or "libX11.so.6")
        x.XOpenDisplay.restype = ctypes.c_void_p
        x.XOpenDisplay.argtypes = [ctypes.c_char_p]
        x.XDefaultRootWindow.restype = ctypes.c_ulong
        x.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
        x.XInternAtom.restype = ctypes.c_ulong
        x.XInternAtom.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int]
        x.XSelectInput.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_long]
        x.XSendEvent.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_long,
                                 ctypes.c_void_p]
        x.XFlush.argtypes = x.XPending.argtypes = x.XConnectionNumber.argtypes = \
            x.XCloseDisplay.argtypes = [ctypes.c_void_p]
        x.XNextEvent.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
        x.XEventsQueued.argtypes = [ctypes.c_void_p, ctypes.c_int]
        dpy = x.XOpenDisplay(self.display.encode())
        if not dpy:
            self.error = "cannot open the display"
            return
        try:
            root = x.XDefaultRootWindow(dpy)
            protocols = x.XInternAtom(dpy, b"WM_PROTOCOLS", 0)
            ping = x.XInternAtom(dpy, b"_NET_WM_PING", 0)
            x.XSelectInput(dpy, root, STRUCTURE_NOTIFY | SUBSTRUCTURE_NOTIFY)
            conn = x.XConnectionNumber(dpy)
            seq, sent_at = 0, None
            ev = _XEvent()
            while not self._halt.is_set():
                now = time.perf_counter()
                if sent_at is None:
                    seq += 1
                    out = _XEvent()
                    out.xclient.type = CLIENT_MESSAGE
                    out.xclient.window = self.window
                    out.xclient.message_type = protocols
                    out.xclient.format = 32
                    out.xclient.data[0] = ping
                    out.xclient.data[1] = seq
                    out.xclient.data[2] = self.window
                    x.XSendEvent(dpy, self.window, 0, 0, ctypes.byref(out))
                    x.XFlush(dpy)
                    sent_at = now
                if not x.XEventsQueued(dpy, 0):  # nothing already read off the socket
                    select.select([conn], [], [], self.interval)
                while x.XPending(dpy):
                    x.XNextEvent(dpy, ctypes.byref(ev))
                    c = ev.xclient
                    if (ev.type == CLIENT_MESSAGE and c.message_type == protocols
                            and c.data[0] == ping and c.data[1] == seq and sent_at is not None):
                        self.rtts.append((time.perf_counter() - sent_at) * 1000)
                        sent_at = None
                if sent_at is not None and time.perf_counter() - sent_at < self.interval:
                    continue
                if sent_at is None:
                    time.sleep(max(0.0, self.interval - (time.perf_counter() - now)))
            if sent_at is not None:  # unanswered at the end: count how long so far
                self.rtts.append((time.perf_counter() - sent_at) * 1000)
        finally:
            x.XCloseDisplay(dpy)

    def summary(self) -> dict:
        if self.error or not self.rtts:
            return {"error": self.error or "no answer to _NET_WM_PING"}
        r = sorted(self.rtts)
        return {"pings": len(r), "median_ms": round(r[len(r) // 2], 1),
                "p99_ms": round(r[int(0.99 * (len(r) - 1))], 1), "max_ms": round(r[-1], 1)}


def find_window(display: str, pid: int, timeout: float) -> int | None:
    deadline = time.monotonic() + timeout
    env = dict(os.environ, DISPLAY=display)
    while time.monotonic() < deadline:
        for p in tree(pid):
            out = subprocess.run(["xdotool", "search", "--onlyvisible", "--pid", str(p)],
                                 env=env, capture_output=True, text=True).stdout.split()
            if out:
                return int(out[0])
        time.sleep(0.2)
    return None


# ---------------------------------------------------------------- processes

class Runner:
    """Everything started here, stopped in reverse order by close()."""

    def __init__(self, scratch: str) -> None:
        self.scratch = scratch
        self.procs: list[subprocess.Popen] = []
        self.fds: list[int] = []
        self.locks: list[tuple[str, int]] = []  # CuteCom's lock files: (path, its pid)

    def popen(self, args, **kw) -> subprocess.Popen:
        p = subprocess.Popen(args, start_new_session=True, **kw)
        self.procs.append(p)
        return p

    def stop(self, p: subprocess.Popen, grace: float = 5.0) -> None:
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            try:
                p.wait(grace)
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait(5)
        else:  # its group may still hold children
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        for f in (p.stdout, p.stderr):
            if f:
                f.close()
        if p in self.procs:
            self.procs.remove(p)
        for path, pid in list(self.locks):
            if pid == p.pid:
                self.drop_lock(path, pid)

    def drop_lock(self, path: str, pid: int) -> None:
        try:
            with open(path) as f:
                if f.readline().strip() == str(pid):
                    os.unlink(path)
        except OSError:
            pass
        if (path, pid) in self.locks:
            self.locks.remove((path, pid))

    def openpty(self) -> tuple[int, int, str]:
        master, slave = os.openpty()
        tty.setraw(slave)
        self.fds += [master, slave]
        return master, slave, os.ttyname(slave)

    def close_fd(self, fd: int) -> None:
        if fd in self.fds:
            self.fds.remove(fd)
            os.close(fd)

    def close(self) -> None:
        for p in reversed(list(self.procs)):
            self.stop(p, grace=3.0)
        for path, pid in list(self.locks):
            self.drop_lock(path, pid)
        for fd in list(self.fds):
            self.close_fd(fd)
        shutil.rmtree(self.scratch, ignore_errors=True)


def start_xvfb(run: Runner, first: int) -> str:
    for n in range(first, first + 20):
        if os.path.exists(f"/tmp/.X{n}-lock") or os.path.exists(f"/tmp/.X11-unix/X{n}"):
            continue
        p = run.popen(["Xvfb", f":{n}", "-screen", "0", "1920x1080x24", "-nolisten", "tcp",
                       "-noreset"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and p.poll() is None:
            if os.path.exists(f"/tmp/.X11-unix/X{n}"):
                time.sleep(0.2)
                return f":{n}"
            time.sleep(0.05)
        run.stop(p)
    raise RuntimeError("no Xvfb display could be started")


def private_env(run: Runner, name: str, display: str) -> dict:
    home = os.path.join(run.scratch, f"home-{name}")
    config = os.path.join(home, ".config")
    os.makedirs(config, exist_ok=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("QT_", "XDG_"))}
    env.update(HOME=home, XDG_CONFIG_HOME=config, XDG_CACHE_HOME=os.path.join(home, ".cache"),
               XDG_DATA_HOME=os.path.join(home, ".local", "share"),
               XDG_RUNTIME_DIR=os.path.join(home, "run"), DISPLAY=display,
               QT_QPA_PLATFORM="xcb", LANG="C.UTF-8")
    os.makedirs(env["XDG_RUNTIME_DIR"], mode=0o700, exist_ok=True)
    return env


CUTECOM_CONF = """[CuteCom]
session=Default
[sessions]
1\\BaudRate=115200
1\\DataBits=8
1\\Device={device}
1\\FlowControl=1
1\\OpenMode=3
1\\Parity=0
1\\StopBits=1
1\\autoReconnect=false
1\\name=Default
1\\showCtrlCharacters=false
1\\showTimestamp=false
size=1
"""


def launch_ours(run: Runner, display: str, device: str, root: str = ROOT) -> subprocess.Popen:
    env = private_env(run, "ours", display)
    env["PYTHONPATH"] = root  # the checkout asked for, whatever the caller's path says
    return run.popen([sys.executable, "-m", "assistant", "--port", device], cwd=root, env=env,
                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def launch_cutecom(run: Runner, display: str, device: str) -> subprocess.Popen:
    env = private_env(run, "cutecom", display)
    conf_dir = os.path.join(env["XDG_CONFIG_HOME"], "CuteCom")
    os.makedirs(conf_dir, exist_ok=True)
    with open(os.path.join(conf_dir, "CuteCom5.conf"), "w") as f:
        f.write(CUTECOM_CONF.format(device=device))
    p = run.popen(["cutecom"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    run.locks.append((f"/run/lock/LCK..{device[len('/dev/'):].replace('/', '_')}", p.pid))
    return p


def open_cutecom(display: str, window: int) -> None:
    env = dict(os.environ, DISPLAY=display)
    subprocess.run(["xdotool", "windowfocus", "--sync", str(window)], env=env, timeout=10)
    subprocess.run(["xdotool", "key", "--window", str(window), "alt+x"], env=env, timeout=10)
    time.sleep(0.3)
    subprocess.run(["xdotool", "key", "--window", str(window), "alt+o"], env=env, timeout=10)


def window_run(run: Runner, which: str, display: str, rate: float, seconds: float,
               stream_path: str, settle: float, root: str = ROOT, ping_ms: float = 20) -> dict:
    """``which``: "cutecom", or one of our checkouts ("ours", or "ours@..." from ``root``)."""
    from gui_ingest import FEEDER
    master, slave, device = run.openpty()
    t_launch = time.monotonic()
    if which == "cutecom":
        prog = launch_cutecom(run, display, device)
    else:
        prog = launch_ours(run, display, device, root)
    feeder = None
    try:
        win = find_window(display, prog.pid, 60)
        if win is None:
            raise RuntimeError(f"{which}: no window within 60 s")
        if which == "cutecom":
            open_cutecom(display, win)
        deadline = time.monotonic() + 30
        while not holds(prog.pid, device):
            if time.monotonic() > deadline or prog.poll() is not None:
                raise RuntimeError(f"{which} did not open {device}" +
                                   (f" (it exited: {prog.returncode})" if prog.poll() is not None
                                    else ""))
            time.sleep(0.1)
        opened_s = time.monotonic() - t_launch
        time.sleep(settle)
        if not holds(prog.pid, device):
            raise RuntimeError(f"{which} closed {device} again right after opening it")
        pinger = Pinger(display, win, ping_ms / 1000) if ping_ms > 0 else None
        if pinger is not None:
            pinger.start()
        rss0, cpu0, t0 = rss_kib(prog.pid), cpu_s(prog.pid), time.monotonic()
        threads0 = thread_cpu_s(prog.pid)
        feeder = run.popen([sys.executable, "-c", FEEDER, str(master), str(rate), str(seconds),
                            stream_path, os.path.join(run.scratch, "stamps.txt")],
                           pass_fds=[master], stdout=subprocess.PIPE, text=True)
        sent = int(feeder.communicate(timeout=seconds + 30)[0].strip())
        cpu1, t1 = cpu_s(prog.pid), time.monotonic()
        threads1 = thread_cpu_s(prog.pid)
        rss1, backlog = rss_kib(prog.pid), unread_bytes(slave)
        run.stop(feeder)
        feeder = None
        # catch-up: how long the program stays busy (> 5 % of a core over 0.25 s) after the feed
        catch_up, last, t_last = None, cpu1, t1
        while time.monotonic() - t1 < 15:
            time.sleep(0.25)
            c, t = cpu_s(prog.pid), time.monotonic()
            if (c - last) / (t - t_last) < 0.05:
                catch_up = round(t_last - t1, 2)
                break
            last, t_last = c, t
        if pinger is not None:
            pinger.stop()
        still_open = holds(prog.pid, device)
        wall = t1 - t0
        return {"cpu_percent": round(100 * (cpu1 - cpu0) / wall, 2),
                "cpu_percent_by_thread": {k: round(100 * (v - threads0.get(k, 0.0)) / wall, 2)
                                          for k, v in threads1.items()},
                "seconds": round(wall, 2),
                "frames_sent": sent,
                "frames_per_s_sent": round(sent / wall, 1),
                "rss_start_kib": rss0, "rss_end_kib": rss1, "rss_growth_kib": rss1 - rss0,
                "gui_ping": pinger.summary() if pinger is not None else {"error": "no probe"},
                "unread_at_end_bytes": backlog,
                "catch_up_s": catch_up if catch_up is not None else ">15",
                "port_still_open": still_open,
                "launch_to_open_s": round(opened_s, 2)}
    finally:
        if feeder is not None:
            run.stop(feeder)
        err = b""
        if prog.poll() is not None and prog.stderr:
            err = prog.stderr.read()[-400:]
        run.stop(prog)
        run.close_fd(master)
        run.close_fd(slave)
        if err:
            sys.stderr.write(f"{which} stderr: {err.decode(errors='replace')}\n")


def spread(values: list[float]) -> dict:
    if not values:
        return {}
    return {"median": round(statistics.median(values), 3), "min": round(min(values), 3),
            "max": round(max(values), 3), "values": [round(v, 3) for v in values]}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=30.0, help="per window (default 30)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--rates", default="100,480", help="frames/s, comma-separated (20 too)")
    ap.add_argument("--display", type=int, default=91, help="first Xvfb display number to try")
    ap.add_argument("--settle", type=float, default=3.0,
                    help="seconds between the port opening and the feed")
    ap.add_argument("--also", action="append", default=[], metavar="DIR",
                    help="another checkout of the assistant, measured in the same rounds "
                         "right after ours (repeatable): an A/B of a change")
    ap.add_argument("--no-cutecom", action="store_true", help="our window(s) only")
    ap.add_argument("--ping-ms", type=float, default=20,
                    help="the stall probe's interval (default 20 ms; 0: no probe, to see what "
                         "the probe itself costs each window)")
    args = ap.parse_args()
    rates = [float(r) for r in args.rates.split(",")]
    # ours first, then each other checkout, then CuteCom: (name, checkout)
    programs = [("ours", ROOT)] + [(f"ours@{os.path.basename(os.path.abspath(d))}",
                                    os.path.abspath(d)) for d in args.also]
    if not args.no_cutecom:
        programs.append(("cutecom", ""))

    scratch = tempfile.mkdtemp(prefix=f"sbs-{os.getpid()}-", dir="/tmp")
    run = Runner(scratch)

    def on_signal(signum, frame):
        raise KeyboardInterrupt(signum)

    signal.signal(signal.SIGINT, on_signal)  # also when started in the background (ignored)
    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGHUP, on_signal)
    result: dict = {"seconds_per_window": args.seconds, "repeats": args.repeats,
                    "order": "per repeat, per rate: " + ", then ".join(n for n, _ in programs)
                             + " (A B A B)",
                    "cpu": "utime+stime of the process tree over the feed, % of one core"}
    try:
        from gui_ingest import chassis_stream
        stream_path = os.path.join(scratch, "stream.bin")
        with open(stream_path, "wb") as f:
            f.write(chassis_stream(20_000))
        display = start_xvfb(run, args.display)
        result["display"] = display
        if shutil.which("cutecom") is None:
            cutecom_error = "cutecom is not installed (apt-get install cutecom)"
        else:
            cutecom_error = None
            ver = subprocess.run(["dpkg-query", "-W", "-f", "${Version}", "cutecom"],
                                 capture_output=True, text=True).stdout.strip()
            result["cutecom_version"] = ver or "?"
        if args.no_cutecom:
            cutecom_error = "not asked for (--no-cutecom)"
        windows: dict[str, dict[str, list[dict]]] = {name: {} for name, _ in programs}
        windows.setdefault("cutecom", {})
        for rep in range(args.repeats):
            for rate in rates:
                key = f"{rate:g}"
                for which, root in programs:
                    if which == "cutecom" and cutecom_error:
                        continue
                    try:
                        r = window_run(run, which, display, rate, args.seconds, stream_path,
                                       args.settle, root or ROOT, args.ping_ms)
                    except RuntimeError as e:
                        if which == "cutecom":
                            cutecom_error = str(e)
                            continue
                        raise
                    r["repeat"] = rep
                    windows[which].setdefault(key, []).append(r)
                    print(f"[{which} {key}/s rep {rep}] cpu {r['cpu_percent']} % "
                          f"{r['cpu_percent_by_thread']} "
                          f"ping max {r['gui_ping'].get('max_ms')} ms", file=sys.stderr)
        per_rate = {}
        for rate in rates:
            key = f"{rate:g}"
            cc = windows["cutecom"].get(key, [])
            entry = {}
            for name, _ in programs:
                if name == "cutecom":
                    continue
                ours = windows[name].get(key, [])
                entry[name] = {"cpu_percent": spread([w["cpu_percent"] for w in ours]),
                               "max_ping_ms": spread([w["gui_ping"].get("max_ms", -1)
                                                      for w in ours]),
                               "windows": ours}
                if cc:
                    # each of our runs over the CuteCom run of the same round
                    ratios = [a["cpu_percent"] / b["cpu_percent"] for a, b in zip(ours, cc)
                              if b["cpu_percent"] > 0]
                    suffix = "" if name == "ours" else "_" + name
                    entry["cpu_ratio_ours_over_cutecom" + suffix] = spread(ratios)
                    if name == "ours":
                        entry["target_at_most_half"] = bool(ratios) and max(ratios) <= 0.5
            if cc:
                entry["cutecom"] = {"cpu_percent": spread([w["cpu_percent"] for w in cc]),
                                    "max_ping_ms": spread([w["gui_ping"].get("max_ms", -1)
                                                           for w in cc]),
                                    "windows": cc}
            per_rate[key] = entry
        result["rates"] = per_rate
        if args.also:
            result["checkouts"] = {name: root for name, root in programs if root}
        if cutecom_error:
            result["cutecom"] = {"error": cutecom_error}
        else:
            result["cutecom"] = {"configured": "CuteCom5.conf session Default: Device=<pty>, "
                                 "115200 8N1, FlowControl=1 (RTS/CTS); Alt+X hex output, "
                                 "Alt+O open (xdotool)"}
    except KeyboardInterrupt:
        result["interrupted"] = True
    finally:
        run.close()
    print(json.dumps(result, indent=1))
    return 0 if not result.get("interrupted") else 130


if __name__ == "__main__":
    sys.exit(main())
