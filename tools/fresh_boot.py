"""Run the test suite as on a machine booted a moment ago: CLOCK_MONOTONIC and CLOCK_BOOTTIME
start near 1 s, for pytest and every process it starts (the window, ``send``, the simulator),
in C code and Qt as well as in Python.  A test that builds stamps back from ``time.monotonic()``
(``now - 1200``) or treats a small monotonic time as "never" fails here as it would on a new CI
machine.

    python tools/fresh_boot.py                 the whole suite in one run
    python tools/fresh_boot.py --per-file      each test file in a run of its own, each
                                               starting at ~1 s (stronger, ~2 min slower)
    python tools/fresh_boot.py -- -k capture   what follows -- goes to pytest

Linux only (a time namespace: ``unshare -T``, util-linux 2.36 or newer, kernel 5.6 or newer).
As root it needs nothing more; as a user, unprivileged user namespaces (``unshare -U -r``).
"""
from __future__ import annotations

import argparse
import glob
import math
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
START_S = 1  # where the clocks stand when pytest starts


def namespace_prefix() -> list[str]:
    """``unshare`` with the offsets that put both clocks at ~START_S now (taken just before
    each run: the offsets are fixed, the clocks go on)."""
    offsets = []
    for name, clock in (("monotonic", time.CLOCK_MONOTONIC), ("boottime", time.CLOCK_BOOTTIME)):
        offsets.append(f"--{name}=-{max(0, math.floor(time.clock_gettime(clock)) - START_S)}")
    user = [] if os.geteuid() == 0 else ["-U", "-r"]
    return ["unshare", *user, "-T", *offsets]


def check() -> str | None:
    """Why this machine cannot run it, or None."""
    if not sys.platform.startswith("linux"):
        return "a time namespace is Linux's (unshare -T)"
    if shutil.which("unshare") is None:
        return "unshare (util-linux) is not installed"
    probe = subprocess.run([*namespace_prefix(), sys.executable, "-c",
                            "import time; print(time.monotonic())"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        return f"unshare -T failed: {probe.stderr.strip() or probe.returncode}"
    if float(probe.stdout) > START_S + 5:
        return f"the clock inside stood at {float(probe.stdout):.1f} s, not near {START_S} s"
    return None


def run(pytest_args: list[str]) -> int:
    env = dict(os.environ, QT_QPA_PLATFORM=os.environ.get("QT_QPA_PLATFORM", "offscreen"))
    return subprocess.run([*namespace_prefix(), sys.executable, "-m", "pytest", *pytest_args],
                          cwd=ROOT, env=env).returncode


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--per-file", action="store_true",
                        help="each test file in a run of its own, each starting at ~1 s")
    parser.add_argument("pytest_args", nargs="*", help="after --: passed to pytest")
    args = parser.parse_args(argv)
    why = check()
    if why is not None:
        print(f"fresh_boot: cannot run: {why}", file=sys.stderr)
        return 2
    if not args.per_file:
        return run(args.pytest_args)
    failed = []
    for path in sorted(glob.glob(os.path.join(ROOT, "tests", "test_*.py"))):
        name = os.path.relpath(path, ROOT)
        print(f"fresh_boot: {name}", flush=True)
        code = run(["-q", "-p", "no:cacheprovider", *args.pytest_args, name])
        if code not in (0, 5):  # 5: nothing collected (everything deselected)
            failed.append(f"{name} (exit {code})")
    print("fresh_boot: " + ("all files passed" if not failed
                            else "failed: " + ", ".join(failed)), flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
