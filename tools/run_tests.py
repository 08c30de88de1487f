"""The whole suite, in a few pytest processes one after the other (the README's test command).

    QT_QPA_PLATFORM=offscreen python tools/run_tests.py [--runs N] [pytest arguments]

Why not one process: after about 1300 window tests in one process, a run now and then died
of a segmentation fault inside Qt (once in pyqtgraph's GraphicsView.paintEvent, once in
QApplication.topLevelWidgets() in conftest's clean-up), never in a shorter run and never in
the program as a user runs it (one window a process).  The cause is not found (README, "Install
and run the whole test suite"); until it is, the test files are split into ``--runs``
groups in file order (default 3), each in a fresh process, so no process builds and drops
that many windows.  Every test still runs, once, in the same order; the exit status is the
worst of the runs (a run killed by a signal counts as failed and is said).

Given test paths or ``-k``/``-m`` among the arguments, it is one pytest run of what was
asked, as ``python -m pytest`` would be.
"""
from __future__ import annotations

import argparse
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"


def test_files() -> list[str]:
    return sorted(str(p.relative_to(ROOT)) for p in TESTS.glob("test_*.py"))


def groups(files: list[str], runs: int) -> list[list[str]]:
    """``files`` in order, cut into ``runs`` groups of nearly equal size (none empty)."""
    runs = max(1, min(runs, len(files)))
    size, extra = divmod(len(files), runs)
    out, at = [], 0
    for i in range(runs):
        n = size + (1 if i < extra else 0)
        out.append(files[at:at + n])
        at += n
    return out


def selects_its_own(args: list[str]) -> bool:
    """True when the arguments already say which tests to run."""
    return any(a in ("-k", "-m") or a.startswith(("-k", "-m")) and len(a) > 2
               or not a.startswith("-") and (ROOT / a.split("::")[0]).exists()
               for a in args)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=3,
                        help="pytest processes the test files are split into (default 3)")
    ours, pytest_args = parser.parse_known_args(argv)
    if ours.runs < 1:
        parser.error("--runs must be at least 1")
    base = [sys.executable, "-m", "pytest"]
    if selects_its_own(pytest_args):
        return subprocess.call(base + pytest_args, cwd=ROOT)
    worst, said = 0, []
    start = time.monotonic()
    parts = groups(test_files(), ours.runs)
    for i, files in enumerate(parts, 1):
        print(f"== run {i}/{len(parts)}: {files[0]} .. {files[-1]} ({len(files)} files)",
              flush=True)
        code = subprocess.call(base + pytest_args + files, cwd=ROOT)
        if code < 0 or code >= 128:  # killed by a signal (a crash): the run's tests after it
            said.append(f"run {i} was killed (exit {code}): its tests after the crash did "
                        "not run")
            code = 1
        elif code == 5:  # pytest: no tests collected (a group of skipped-only files is fine)
            code = 0
        worst = max(worst, code)
        if code and any(a in ("-x", "--exitfirst") for a in pytest_args):
            break  # -x: the first failure ends it all, as in one run
    print(f"== {len(parts)} runs in {time.monotonic() - start:.0f} s: exit {worst}", flush=True)
    for line in said:
        print("== " + line, flush=True)
    return worst


if __name__ == "__main__":
    sys.exit(main())
