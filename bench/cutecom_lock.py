"""Check, not a benchmark: does real CuteCom respect the port lock we hold, and do we respect
CuteCom's?  Prints one JSON object per combination.  Linux, run as root (it starts programs as
root and as an unprivileged user); needs cutecom, Xvfb and xdotool (apt).

    python bench/cutecom_lock.py [--user wtlock] [--ours-as same|other|both]
                                 [--user-python PY] [--screenshots DIR] [--only ours-first/root]

Combinations: who opens the pty first (``ours-first``: ``monitor PTY`` then CuteCom's Open;
``cutecom-first``: CuteCom's Open, then ``monitor PTY``, then CuteCom's Close and ``monitor``
again) times the user CuteCom runs as (root, or the unprivileged --user, made beforehand with
``useradd -m``).  ``monitor`` runs as CuteCom's user, the other one, or both (``--ours-as``);
as the user it needs an interpreter that user can run (--user-python: a copy of this one's
bin/python3.x and lib/ without site-packages when this one lives under /root; the venv's
site-packages are put on its path).  Each run gets a fresh pty pair whose far end this
script holds; it feeds the chassis frame of tests/wire.py at 50 Hz and drains the rest.

CuteCom 0.51 is configured through a private $XDG_CONFIG_HOME/CuteCom/CuteCom5.conf (as in
bench/side_by_side.py: the pty as its device, 115200 8N1, FlowControl=1 because on a pty it
takes the ENOTTY of the modem-line ioctls as fatal without RTS/CTS), opened with Alt+O and
closed with a click on its Open/Close button (xdotool).  Reported per run: whether CuteCom got
the port (it holds the pty in /proc/PID/fd) and its windows (an error dialog's title), what
``monitor`` said, its exit status and the frames it printed per second before / while / after
CuteCom's attempt, and the lock file (its lines, owner, and who flocks it) at each step.
Everything started here is stopped and removed at the end, on an error, or on Ctrl-C; a lock
file CuteCom leaves when it is killed is removed too.
"""
from __future__ import annotations

import argparse
import json
import os
import pwd
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import tty

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
USER_PYTHON: str | None = None  # --user-python
SHOTS: str | None = None  # --screenshots
HOLD_S = 0.0  # --hold
FRAME = bytes.fromhex("7B 00 00 9B 00 00 FF DF 00 60 00 0C 40 A8 FF FD 00 06 00 1E 5B 87 82 7D")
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


def holds(pid: int, path: str) -> bool:
    try:
        fds = os.listdir(f"/proc/{pid}/fd")
    except OSError:
        return False
    for fd in fds:
        try:
            if os.readlink(f"/proc/{pid}/fd/{fd}") == path:
                return True
        except OSError:
            pass
    return False


def lock_state(path: str) -> dict | None:
    try:
        st = os.stat(path)
        with open(path, "rb") as f:
            text = f.read(512).decode(errors="replace")
    except OSError:
        return None
    flocked = []
    with open("/proc/locks") as f:
        for line in f:
            parts = line.split()
            if len(parts) > 5 and parts[1] == "FLOCK" and parts[5].endswith(f":{st.st_ino}"):
                flocked.append(int(parts[4]))
    return {"lines": text.splitlines(), "owner": pwd.getpwuid(st.st_uid).pw_name,
            "flock_by": flocked}


class Pty:
    """A pty pair: the far end is fed chassis frames at 50 Hz and drained."""

    def __init__(self, user: pwd.struct_passwd | None) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)
        if user is not None:
            os.chown(self.path, user.pw_uid, -1)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._feed, daemon=True)
        self.thread.start()

    def _feed(self) -> None:
        import select
        next_t = time.monotonic()
        while not self.stop.is_set():
            r, _, _ = select.select([self.master], [], [], 0.005)
            if r:
                try:
                    os.read(self.master, 4096)
                except OSError:
                    pass
            if time.monotonic() >= next_t:
                try:
                    os.write(self.master, FRAME)
                except OSError:
                    pass
                next_t += 0.02

    def close(self) -> None:
        self.stop.set()
        self.thread.join(5)
        os.close(self.master)
        os.close(self.slave)


class Run:
    """One combination: everything it starts, stopped by close()."""

    def __init__(self, scratch: str, display: str) -> None:
        self.scratch, self.display = scratch, display
        self.procs: list[subprocess.Popen] = []

    def as_user(self, user: pwd.struct_passwd | None, argv: list[str]) -> list[str]:
        return argv if user is None else ["runuser", "-u", user.pw_name, "--"] + argv

    def python_as_user(self, user: pwd.struct_passwd | None, args: list[str]) -> list[str]:
        """``python -m assistant ARGS`` as ``user``: with --user-python when this interpreter
        lives where that user cannot run it (a pyenv build under /root), the venv's
        site-packages on its path."""
        if user is None:
            return [sys.executable, "-m", "assistant"] + args
        python = USER_PYTHON or sys.executable
        site = [p for p in sys.path if p.endswith("site-packages")]
        env = ["env", "PYTHONPATH=" + os.pathsep.join([ROOT] + site),
               "LD_LIBRARY_PATH=" + os.path.join(os.path.dirname(os.path.dirname(python)), "lib")]
        return self.as_user(user, env + [python, "-m", "assistant"] + args)

    def env(self, name: str, user: pwd.struct_passwd | None) -> dict:
        home = os.path.join(self.scratch, f"home-{name}")
        for sub in ("", ".config/CuteCom", ".cache", "run"):
            os.makedirs(os.path.join(home, sub), mode=0o700, exist_ok=True)
        if user is not None:
            for dirpath, dirnames, filenames in os.walk(home):
                for n in [dirpath] + [os.path.join(dirpath, x) for x in filenames]:
                    os.chown(n, user.pw_uid, user.pw_gid)
        env = {k: v for k, v in os.environ.items() if not k.startswith(("QT_", "XDG_"))}
        env.update(HOME=home, XDG_CONFIG_HOME=os.path.join(home, ".config"),
                   XDG_CACHE_HOME=os.path.join(home, ".cache"),
                   XDG_RUNTIME_DIR=os.path.join(home, "run"), DISPLAY=self.display,
                   QT_QPA_PLATFORM="xcb", LANG="C.UTF-8", PYTHONDONTWRITEBYTECODE="1")
        return env

    def popen(self, argv, **kw) -> subprocess.Popen:
        p = subprocess.Popen(argv, start_new_session=True, **kw)
        self.procs.append(p)
        return p

    def close(self) -> None:
        for p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    os.killpg(p.pid, signal.SIGKILL)
                    p.wait(5)


def real_pid(p: subprocess.Popen, exe: str) -> int:
    """The PID of the program itself (runuser forks it as a child)."""
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        todo = [p.pid]
        while todo:
            pid = todo.pop()
            try:
                if os.path.basename(os.readlink(f"/proc/{pid}/exe")).startswith(exe):
                    return pid
            except OSError:
                pass
            try:
                with open(f"/proc/{pid}/task/{pid}/children") as f:
                    todo += [int(c) for c in f.read().split()]
            except OSError:
                pass
        time.sleep(0.05)
    return p.pid


class Monitor:
    """``monitor PTY`` with its output lines stamped as they come."""

    def __init__(self, run: Run, user, device: str, duration: float) -> None:
        env = run.env("ours", user)
        self.p = run.popen(run.python_as_user(user, ["monitor", device,
                                                     "--duration", str(duration)]),
                           cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True)
        self.frames: list[float] = []
        self.err: list[str] = []
        self.opened = threading.Event()
        self.threads = [threading.Thread(target=self._out, daemon=True),
                        threading.Thread(target=self._err, daemon=True)]
        for t in self.threads:
            t.start()

    def _out(self) -> None:
        for line in self.p.stdout:
            if line.strip() and not line.startswith(("summary", "#")):
                self.frames.append(time.monotonic())

    def _err(self) -> None:
        for line in self.p.stderr:
            self.err.append(line.rstrip())
            if "open:" in line:
                self.opened.set()

    def rate(self, t0: float, t1: float) -> float:
        return round(sum(t0 <= t < t1 for t in self.frames) / max(t1 - t0, 1e-9), 1)

    def finish(self, timeout: float) -> int | None:
        try:
            rc = self.p.wait(timeout)
        except subprocess.TimeoutExpired:
            return None
        for t in self.threads:
            t.join(5)
        return rc


def find_window(display: str, pid: int, timeout: float) -> int | None:
    env = dict(os.environ, DISPLAY=display)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        out = subprocess.run(["xdotool", "search", "--onlyvisible", "--pid", str(pid)],
                             env=env, capture_output=True, text=True).stdout.split()
        if out:
            return int(out[0])
        time.sleep(0.2)
    return None


def window_names(display: str, pid: int) -> list[str]:
    env = dict(os.environ, DISPLAY=display)
    ids = subprocess.run(["xdotool", "search", "--onlyvisible", "--pid", str(pid)], env=env,
                         capture_output=True, text=True).stdout.split()
    names = []
    for w in ids:
        names.append(subprocess.run(["xdotool", "getwindowname", w], env=env,
                                    capture_output=True, text=True).stdout.strip())
    return names


def screenshot(display: str, name: str) -> str | None:
    if not SHOTS or shutil.which("import") is None:
        return None
    os.makedirs(SHOTS, exist_ok=True)
    path = os.path.join(SHOTS, f"{name}-{time.monotonic_ns()}.png")
    subprocess.run(["import", "-display", display, "-window", "root", path],
                   capture_output=True, timeout=30)
    return path if os.path.exists(path) else None


class CuteCom:
    def __init__(self, run: Run, user, device: str) -> None:
        self.run, self.device = run, device
        env = run.env("cutecom", user)
        conf = os.path.join(env["XDG_CONFIG_HOME"], "CuteCom", "CuteCom5.conf")
        with open(conf, "w", encoding="utf-8") as f:
            f.write(CUTECOM_CONF.format(device=device))
        if user is not None:
            os.chown(conf, user.pw_uid, user.pw_gid)
        self.p = run.popen(run.as_user(user, ["cutecom"]), env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.pid = real_pid(self.p, "cutecom")
        self.window = find_window(run.display, self.pid, 60)
        if self.window is None:
            raise RuntimeError("CuteCom: no window within 60 s")

    def press_open(self) -> None:
        env = dict(os.environ, DISPLAY=self.run.display)
        subprocess.run(["xdotool", "windowfocus", "--sync", str(self.window)], env=env,
                       timeout=10)
        subprocess.run(["xdotool", "key", "--window", str(self.window), "alt+o"], env=env,
                       timeout=10)

    def wait_holds(self, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if holds(self.pid, self.device):
                return True
            time.sleep(0.1)
        return False

    def press_close(self) -> bool:
        """Escape (an error dialog), then Alt+C (its Close button): True once CuteCom has let
        go of the pty, as a person closing it would (it clears TIOCEXCL and its lock file)."""
        env = dict(os.environ, DISPLAY=self.run.display)
        for w in subprocess.run(["xdotool", "search", "--onlyvisible", "--pid", str(self.pid)],
                                env=env, capture_output=True, text=True).stdout.split():
            if int(w) != self.window:  # a dialog: dismiss it
                subprocess.run(["xdotool", "key", "--window", w, "Escape"], env=env, timeout=10)
        time.sleep(0.3)
        subprocess.run(["xdotool", "windowfocus", "--sync", str(self.window)], env=env,
                       timeout=10)
        # Its Open/Close button, top left (Alt+C does not reach it): a click, as a person.
        subprocess.run(["xdotool", "mousemove", "--window", str(self.window), "50", "43",
                        "click", "1"], env=env, timeout=10)
        deadline = time.monotonic() + 3
        while holds(self.pid, self.device):
            if time.monotonic() > deadline:
                return False
            time.sleep(0.1)
        return True

    def stop(self) -> dict:
        """Close the port, then SIGTERM (a lock file QLockFile leaves behind then is removed
        here if it is CuteCom's, so the next run starts clean)."""
        was_open = holds(self.pid, self.device)
        closed = self.press_close() if was_open else None
        if self.p.poll() is None:
            os.killpg(self.p.pid, signal.SIGTERM)
            try:
                self.p.wait(5)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                self.p.wait(5)
        err = self.p.stderr.read()
        left = lock_state(lock_path(self.device))
        if left and left["lines"] and left["lines"][0] == str(self.pid):
            os.unlink(lock_path(self.device))
        return {"closed_with_its_button": closed, "stderr": [l for l in err.splitlines()
                           if "lock" in l.lower() or "permission" in l.lower()][-5:]}


def lock_path(device: str) -> str:
    return "/run/lock/LCK.." + device[len("/dev/"):].replace("/", "_")


def ours_first(run: Run, ours_user, cc_user) -> dict:
    pty = Pty(ours_user or cc_user)
    out: dict = {"device": pty.path}
    lock = lock_path(pty.path)
    out["lock_before"] = lock_state(lock)  # a leftover on a reused pty number would matter
    try:
        mon = Monitor(run, ours_user, pty.path, 40 + HOLD_S)
        if not mon.opened.wait(20):
            out["monitor"] = {"error": "did not open", "stderr": mon.err}
            return out
        cc = CuteCom(run, cc_user, pty.path)
        time.sleep(3 + HOLD_S)  # past Qt's 30 s staleLockTime, only our flock keeps the lock
        out["lock_age_s"] = round(time.time() - os.stat(lock).st_mtime, 1) \
            if os.path.exists(lock) else None
        out["lock_while_ours"] = lock_state(lock)
        t_press = time.monotonic()
        cc.press_open()
        got = cc.wait_holds(5)
        time.sleep(3)
        kept = holds(cc.pid, pty.path)
        out["cutecom"] = {"got_port": got, "still_holds_after_3s": kept,
                          "windows": window_names(run.display, cc.pid),
                          "screenshot": screenshot(run.display, "ours-first")}
        out["lock_after_cutecom_open"] = lock_state(lock)
        t_stop = time.monotonic()
        out["cutecom"].update(cc.stop())
        time.sleep(3)
        t_end = time.monotonic()
        out["monitor"] = {
            "frames_per_s_before": mon.rate(t_press - 3, t_press),
            "frames_per_s_with_cutecom": mon.rate(t_press + 0.5, t_stop),
            "frames_per_s_after_cutecom_closed": mon.rate(t_stop + 0.5, t_end),
            "stderr": [l for l in mon.err if "open:" not in l][:8]}
        out["lock_after_cutecom_closed"] = lock_state(lock)
        os.kill(real_pid(mon.p, "python"), signal.SIGINT)
        out["monitor"]["rc"] = mon.finish(15)
        out["lock_after_all"] = lock_state(lock)
    finally:
        run.close()
        pty.close()
    return out


def cutecom_first(run: Run, ours_user, cc_user) -> dict:
    pty = Pty(ours_user or cc_user)
    out: dict = {"device": pty.path}
    lock = lock_path(pty.path)
    out["lock_before"] = lock_state(lock)  # a leftover on a reused pty number would matter
    try:
        cc = CuteCom(run, cc_user, pty.path)
        time.sleep(2)
        cc.press_open()
        out["cutecom"] = {"got_port": cc.wait_holds(10)}
        time.sleep(1)
        out["cutecom"]["windows"] = window_names(run.display, cc.pid)
        out["lock_while_cutecom"] = lock_state(lock)
        mon = Monitor(run, ours_user, pty.path, 4)
        rc = mon.finish(30)
        out["monitor"] = {"rc": rc, "opened": mon.opened.is_set(),
                          "frames": len(mon.frames), "stderr": mon.err[:8]}
        out["cutecom"]["still_holds"] = holds(cc.pid, pty.path)
        out["cutecom"].update(cc.stop())
        again = Monitor(run, ours_user, pty.path, 3)  # CuteCom closed: the port is ours
        rc = again.finish(30)
        out["monitor_after_cutecom_closed"] = {"rc": rc, "opened": again.opened.is_set(),
                                               "frames": len(again.frames),
                                               "stderr": again.err[:4]}
        out["lock_after_all"] = lock_state(lock)
    finally:
        run.close()
        pty.close()
    return out


def start_xvfb(first: int) -> tuple[subprocess.Popen, str]:
    for n in range(first, first + 20):
        if os.path.exists(f"/tmp/.X{n}-lock") or os.path.exists(f"/tmp/.X11-unix/X{n}"):
            continue
        p = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "1280x1024x24", "-nolisten",
                              "tcp", "-ac", "-noreset"], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and p.poll() is None:
            if os.path.exists(f"/tmp/.X11-unix/X{n}"):
                time.sleep(0.2)
                return p, f":{n}"
            time.sleep(0.05)
        p.kill()
        p.wait()
    raise RuntimeError("no Xvfb display could be started")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--user", default="wtlock", help="the unprivileged user (must exist)")
    ap.add_argument("--display", type=int, default=93)
    ap.add_argument("--ours-as", choices=("same", "other", "both"), default="same",
                    help="monitor as CuteCom's user, as the other one, or both")
    ap.add_argument("--user-python", default=None,
                    help="an interpreter --user can run (a copy of this one's bin/ and lib/, "
                         "without site-packages), when this one is out of its reach")
    ap.add_argument("--screenshots", default=None, metavar="DIR",
                    help="save the screen after CuteCom's Open (ImageMagick's import)")
    ap.add_argument("--hold", type=float, default=0.0, metavar="S",
                    help="ours first: wait S more seconds before CuteCom's Open (35: our lock "
                         "is then older than QLockFile's 30 s staleLockTime)")
    ap.add_argument("--only", nargs="*", default=None,
                    help="e.g. ours-first/root cutecom-first/user")
    args = ap.parse_args()
    global USER_PYTHON
    USER_PYTHON = args.user_python
    global SHOTS, HOLD_S
    SHOTS = args.screenshots
    HOLD_S = args.hold
    if os.geteuid() != 0:
        print("error: run as root (CuteCom is started as root and as --user)", file=sys.stderr)
        return 2
    for tool in ("cutecom", "Xvfb", "xdotool", "runuser"):
        if shutil.which(tool) is None:
            print(f"error: {tool} is not installed", file=sys.stderr)
            return 2
    try:
        user = pwd.getpwnam(args.user)
    except KeyError:
        print(f"error: no user {args.user} (useradd -m {args.user})", file=sys.stderr)
        return 2
    xvfb, display = start_xvfb(args.display)
    try:
        for order, fn in (("ours-first", ours_first), ("cutecom-first", cutecom_first)):
            for cc_name in ("root", "user"):
                if args.only and f"{order}/{cc_name}" not in args.only:
                    continue
                cc_user = None if cc_name == "root" else user
                ours = {"same": [cc_user], "other": [user if cc_user is None else None],
                        "both": [cc_user, user if cc_user is None else None]}[args.ours_as]
                for ours_user in ours:
                    scratch = tempfile.mkdtemp(prefix="cutecom_lock.")
                    os.chmod(scratch, 0o755)
                    run = Run(scratch, display)
                    result = {"order": order, "cutecom_as": cc_name,
                              "ours_as": "root" if ours_user is None else "user"}
                    try:
                        result.update(fn(run, ours_user, cc_user))
                    except Exception as e:  # noqa: BLE001 - one run's failure is its result
                        result["error"] = f"{type(e).__name__}: {e}"
                    finally:
                        run.close()
                        shutil.rmtree(scratch, ignore_errors=True)
                    print(json.dumps(result), flush=True)
    finally:
        os.killpg(xvfb.pid, signal.SIGTERM)
        xvfb.wait(10)
    return 0


if __name__ == "__main__":
    sys.exit(main())
