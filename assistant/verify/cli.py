"""``wheeltec-assistant verify PORT --setup bench|stand|floor``: the post-flash checks from the
command line, with the report in JSON, HTML and JUnit XML.

Exit status (``assistant.exit_status``): 0 every check passed (warnings allowed), 1 a check
failed, 2 bad input (an output path that cannot be written is said before the port is
opened), 3 the port could not be opened or went away, 4 a report or the capture could not be
written to the end, 130 after Ctrl-C.  A run cut short is "incomplete", never a pass.  Zero is
sent on every way out.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import threading
import time
from typing import TextIO

from ..chassis_models import model_from_url
from ..exit_status import (BAD_INPUT, CHECK_FAILED, INTERRUPTED, OUTPUT_FAILED, PORT,
                           SIGNALLED, open_failed)
from ..pathcheck import per_port
from ..protocol.fields import Text
from ..threads import Workers
from .outputs import check_outputs

PROG = "wheeltec-assistant"
EXIT_FAILED, EXIT_USAGE, EXIT_PORT, EXIT_INTERRUPTED = CHECK_FAILED, BAD_INPUT, PORT, INTERRUPTED
OPEN_WAIT_S = 15.0
MAX_COMMAND_RATE_HZ = 200.0
PROMPTS = {
    "stand": Text("stand: are the wheels off the ground (the chassis on a stand)? It will drive "
                  "each axis at 0.1 m/s / 0.5 rad/s. [y/N] ",
                  "stand：车轮是否已架空（底盘放在支架上）？将以 0.1 m/s / 0.5 rad/s 逐轴驱动。[y/N] "),
    "floor": Text("floor: is the chassis on the floor with about 1 m clear all around? It will "
                  "drive each axis at 0.1 m/s / 0.5 rad/s. [y/N] ",
                  "floor：底盘是否在地面上且四周约 1 m 无障碍？将以 0.1 m/s / 0.5 rad/s 逐轴驱动。[y/N] "),
}
VERDICT_WORDS = {"en": {"pass": "pass", "warn": "warn", "fail": "FAIL", "n/a": "n/a", "info": "info"},
                 "zh": {"pass": "通过", "warn": "警告", "fail": "不通过", "n/a": "不适用", "info": "信息"}}


class VerifyUsageError(ValueError):
    """Bad input: one line, exit status 2 (the main command line prints it)."""


def add_parser(subparsers, parser_class=None) -> argparse.ArgumentParser:
    from .runner import MODELS
    p = subparsers.add_parser(
        "verify", help="check a chassis after flashing and write a report",
        description="Run the post-flash checks that apply to the setup (bench: no motion; "
                    "stand: wheels off the ground, step responses per axis; floor: on the "
                    "ground, gyro against the reported yaw) and print one line per check, then "
                    "the verdict.  Motion needs --yes or a confirmation at the prompt.  Exit "
                    "status 0 all pass (warnings allowed), 1 a check failed, 2 bad input, 3 the "
                    "port could not be opened or went away (the run is incomplete), 4 a report "
                    "could not be written.  Zero is sent on every way out.")
    p.add_argument("ports", metavar="PORT", nargs="+",
                   help="a device path, COM port or URL (sim://diff); several ports are "
                        "verified at once, each on its own (one report per port: the --json, "
                        "--html, --junit and --capture files get the port's name before their "
                        "suffix), then a summary; the exit status is the worst of them")
    p.add_argument("--setup", choices=("bench", "stand", "floor"), required=True,
                   help="bench: no motion; stand: wheels off the ground; floor: room to move")
    p.add_argument("--model", choices=MODELS,
                   help="the car model (its axes); default: a sim:// URL's model, else "
                        "unknown (vx and vz only)")
    p.add_argument("--firmware", metavar="FILE", help="the flashed file: its name and SHA-256 "
                                                      "go into the report")
    p.add_argument("--operator", metavar="NAME", default="", help="who ran the check")
    p.add_argument("--notes", metavar="TEXT", default="", help="free text for the report")
    p.add_argument("--json", metavar="F", help="write the JSON report (the source of truth)")
    p.add_argument("--html", metavar="F", help="write the report as one self-contained HTML file")
    p.add_argument("--junit", metavar="F", help="write JUnit XML (n/a checks are <skipped>)")
    p.add_argument("--capture", metavar="F", help="write the raw capture of the run (.wtcap)")
    p.add_argument("--yes", action="store_true",
                   help="motion is safe (wheels off the ground / floor clear): do not ask")
    p.add_argument("--boot", action="store_true",
                   help="I am switching it on now: watch the boot gate and the self-test")
    p.add_argument("--baud", type=int, default=115200, help="baud rate (default 115200)")
    from ..link.held_lines import add_reset_options
    add_reset_options(p)
    p.add_argument("--lang", choices=("en", "zh"), default="en",
                   help="language of the check lines and the HTML report (default en)")
    p.set_defaults(run=cmd_verify)
    return p


def _firmware(path: str | None) -> dict | None:
    if path is None:
        return None
    if not path or not os.path.isfile(path):
        raise VerifyUsageError(f"--firmware {path!r} is not a file")
    digest = hashlib.sha256()
    size = 0
    try:
        with open(path, "rb") as f:
            while chunk := f.read(1 << 20):
                digest.update(chunk)
                size += len(chunk)
    except OSError as e:
        raise VerifyUsageError(f"--firmware {path}: {e.strerror}") from None
    return {"name": os.path.basename(path), "sha256": digest.hexdigest(), "bytes": size}


def _model_and_scale(args: argparse.Namespace) -> tuple[str, str, float]:
    """(model, where it came from, the chassis's clock scale)."""
    scale = 1.0
    url_model = model_from_url(args.port)
    if args.port.lower().startswith("sim://"):
        from ..sim.url import parse_sim_url
        scale = parse_sim_url(args.port).timescale  # a SimUrlError is a ValueError: exit 2
    if args.model:
        return args.model, "--model", scale
    if url_model:
        return url_model, "url", scale
    return "unknown", "unknown", scale


class _Progress:
    """Check lines on stdout, waits as a bar on stderr (a terminal) or one line (otherwise)."""

    def __init__(self, out: TextIO, lang: str, tag: str = "") -> None:
        self.out, self.lang = out, lang
        self.tag = f"{tag}: " if tag else ""
        self.tty = sys.stderr.isatty() and not tag  # several runs: no bar for each
        self._bar_open = False

    def __call__(self, event) -> None:
        from .runner import CheckDone, Waiting
        if isinstance(event, Waiting):
            self._wait(event)
        elif isinstance(event, CheckDone):
            self._clear()
            r = event.result
            value = "–" if r.value is None else (f"{r.value:g} {r.unit}".strip()
                                                 if isinstance(r.value, (int, float)) else str(r.value))
            word = VERDICT_WORDS[self.lang][r.verdict]
            again = " (over the whole run)" if event.revised else ""
            self.out.write(f"{word:>5}  {r.id:<19} {value:<14} {r.why.get(self.lang)}{again}\n")
            self.out.flush()

    def _wait(self, event) -> None:
        what = event.what.get(self.lang)
        if not self.tty:
            if event.done_s == 0 and not event.finished:
                print(f"{PROG}: {self.tag}{what} (up to {event.total_s:.0f} s)", file=sys.stderr)
            return
        if event.finished:
            self._clear()
            return
        width = 24
        filled = int(width * min(1.0, event.done_s / event.total_s)) if event.total_s else width
        sys.stderr.write(f"\r  [{'#' * filled}{'.' * (width - filled)}] {what} "
                         f"{event.done_s:4.1f}/{event.total_s:.0f} s\033[K")
        sys.stderr.flush()
        self._bar_open = True

    def _clear(self) -> None:
        if self._bar_open:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()
            self._bar_open = False


class _Operator:
    """The prompts of the optional checks, on the terminal."""

    def __init__(self, lang: str) -> None:
        self.lang = lang

    def confirm(self, text: Text) -> bool:
        return _ask(text.get(self.lang) + " [y/N] ").strip().lower() in ("y", "yes", "是")

    def ask_number(self, text: Text) -> float | None:
        answer = _ask(text.get(self.lang) + " ").strip()
        try:
            return float(answer) if answer else None
        except ValueError:
            return None


def _ask(prompt: str) -> str:
    sys.stderr.write(prompt)
    sys.stderr.flush()
    line = sys.stdin.readline()
    return line if line else ""


def cmd_verify(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    ports = list(getattr(args, "ports", None) or [args.port])
    if len(ports) > 1:
        return _verify_ports(args, ports, out, stdin)
    args.port = ports[0]
    return _verify_one(args, out, stdin)


# The exit status of several runs: the worst of theirs, in this order (the README's table):
# a signal, Ctrl-C, a port that failed, a report not written, a check that failed.
def _severity(code: int) -> int:
    if code > SIGNALLED and code != EXIT_INTERRUPTED:
        return 7
    return {0: 0, EXIT_FAILED: 1, EXIT_USAGE: 2, OUTPUT_FAILED: 3, EXIT_PORT: 4,
            EXIT_INTERRUPTED: 6}.get(code, 5)


def _per_port(path: str | None, name: str) -> str | None:
    """``report.json`` -> ``report.NAME.json``: each port's own file."""
    return None if path is None else per_port(path, name)


def _verify_ports(args: argparse.Namespace, ports: list[str], out: TextIO,
                  stdin: TextIO) -> int:
    """``verify PORT PORT ...``: each port verified in its own thread, with its own link,
    evidence and runner (nothing is shared but the motion confirmation, asked once); each
    port's check lines are printed together when its run ends, then one summary line per
    port.  Ctrl-C ends every run (zero sent on each)."""
    import copy
    import io
    from ..capture.format import stream_names
    from ..link import install_exit_guards
    from ..messages import Both
    names = stream_names(ports)
    runs = []
    for port, name in zip(ports, names):
        one = copy.copy(args)
        one.port = port
        for key in ("json", "html", "junit", "capture"):
            setattr(one, key, _per_port(getattr(args, key), name))
        runs.append(one)
    # every report path is checked before any port is opened
    check_outputs([(f"--{key} ({one.port})", getattr(one, key)) for one in runs
                   for key in ("json", "html", "junit", "capture")],
                  inputs=(("--firmware", args.firmware),))
    if args.setup in ("stand", "floor") and not args.yes:
        confirmed = _asked_to_move(args, _is_terminal(stdin))
        for one in runs:  # decided once for every port: each run does not ask again
            one.confirmed_by = confirmed
    install_exit_guards()
    cancel = threading.Event()
    runners: list = []
    codes: list[int | None] = [None] * len(runs)
    texts = [io.StringIO() for _ in runs]
    lock = threading.Lock()

    def verify(i: int) -> None:
        try:
            codes[i] = _verify_one(runs[i], texts[i], None, cancel=cancel, on_runner=runners.append,
                                   tag=names[i])
        except ValueError as e:  # a VerifyUsageError, a sim:// URL's: bad input, one line
            print(f"{PROG}: error: {runs[i].port}: {e}", file=sys.stderr)
            codes[i] = EXIT_USAGE
        with lock:  # the port's report as one block, as soon as it is done
            out.write(f"== {runs[i].port} ==\n{texts[i].getvalue()}")
            out.flush()

    workers = Workers()
    for i, p in enumerate(ports):
        workers.add(verify, i, name=f"verify {p}")
    try:
        workers.start_and_wait()  # short waits: Ctrl-C is taken in this thread
    except KeyboardInterrupt:
        cancel.set()
        for runner in list(runners):
            runner.interrupted = True
            runner.abort(Both("interrupted (Ctrl-C)", "被中断（Ctrl-C）"))
        workers.wait(30.0)
    done = [EXIT_INTERRUPTED if c is None else c for c in codes]
    for one, text, code in zip(runs, texts, done):
        last = text.getvalue().rstrip("\n").rsplit("\n", 1)[-1]
        verdict = last.split(":", 1)[0] if last.split(":", 1)[0] in VERDICT_HEADS.values() \
            else "NO REPORT"
        out.write(f"{one.port}: {verdict} (exit status {code})\n")
    worst = max(done, key=_severity)
    out.write(f"{len(ports)} ports: {sum(c == 0 for c in done)} passed; exit status {worst}, "
              f"the worst of them\n")
    out.flush()
    return worst


def _is_terminal(stdin: TextIO | None) -> bool:
    return stdin is not None and hasattr(stdin, "isatty") and stdin.isatty()


def _asked_to_move(args: argparse.Namespace, interactive: bool) -> str:
    """Whether the person at the terminal lets a stand or floor run move the wheels: "prompt"
    when they said yes, "" (the motion checks are n/a, and that is said) otherwise or when
    there is no terminal to ask."""
    if not interactive:
        print(f"{PROG}: no --yes and no terminal to ask: motion checks are n/a", file=sys.stderr)
        return ""
    answer = _ask(PROMPTS[args.setup].get(args.lang)).strip().lower()
    if answer in ("y", "yes", "是"):
        return "prompt"
    print(f"{PROG}: not confirmed: motion checks are n/a", file=sys.stderr)
    return ""


def _verify_one(args: argparse.Namespace, out: TextIO, stdin: TextIO | None, *,
                cancel: threading.Event | None = None, on_runner=None, tag: str = "") -> int:
    """One port's run.  ``cancel``/``on_runner``/``tag``: a run beside others (its thread
    not the main one): Ctrl-C reaches it through ``cancel`` and the runner ``on_runner`` got;
    its waits are said on stderr with ``tag``, never as a bar."""
    from .. import __version__
    from ..capture.cli import finish_recording, start_recording
    from ..link import LineSettings, Link, LinkListener, LinkState, install_exit_guards
    from .evidence import Evidence
    from .report import build_report, port_and_line, run_remarks, to_html, to_junit
    from .runner import Plan, Runner, port_lost

    firmware = _firmware(args.firmware)
    # Before the port is opened: a report that cannot be written is said now, not after a run.
    check_outputs((("--json", args.json), ("--html", args.html), ("--junit", args.junit),
                   ("--capture", args.capture)), inputs=(("--firmware", args.firmware),))
    model, model_source, scale = _model_and_scale(args)
    try:
        settings = LineSettings(args.port, baud=args.baud,
                                open_without_reset=args.open_without_reset)
    except ValueError as e:
        raise VerifyUsageError(str(e)) from None
    remarks = run_remarks(model, scale, args.setup, args.lang, front="command line")

    interactive = _is_terminal(stdin)
    confirmed_by = ""
    if args.setup in ("stand", "floor"):
        if getattr(args, "confirmed_by", None) is not None:  # several ports: asked once
            confirmed_by = args.confirmed_by
        elif args.yes:
            confirmed_by = "--yes"
        else:
            confirmed_by = _asked_to_move(args, interactive)
    plan = Plan(args.setup, model, motion=bool(confirmed_by), boot=args.boot)

    install_exit_guards()
    from ..link.safety import on_suspension, signal_name
    evidence = Evidence(scale)
    runner_box: list = [None]
    suspended: list[int] = []

    def suspend(signum: int) -> None:
        # Ctrl-Z: a check cannot be timed across a stop of unknown length; the run ends (the
        # link is held at zero already).
        suspended.append(signum)
        if runner_box[0] is not None:
            runner_box[0].abort(f"suspended ({signal_name(signum)})")

    forget_suspension = on_suspension(before=suspend)
    lost = threading.Event()
    opened = threading.Event()
    statuses: list = []

    class Listener(LinkListener):
        def on_status(self, status) -> None:
            statuses.append(status)
            if status.state == LinkState.OPEN:
                opened.set()
            elif status.state == LinkState.LOST or (status.state == LinkState.CLOSED
                                                    and opened.is_set() and not closing.is_set()):
                lost.set()
                if runner_box[0] is not None:
                    runner_box[0].abort(port_lost(status.reason))
            elif status.state == LinkState.CLOSED and status.failure:
                opened.set()  # wakes the wait below: it failed

        def on_traffic(self, item) -> None:
            evidence.add(item)

        def on_notice(self, text: str) -> None:
            print(f"{PROG}: {text}", file=sys.stderr)

    closing = threading.Event()
    link = Link(settings, Listener(), reconnect=False,
                command_rate=min(MAX_COMMAND_RATE_HZ, 20.0 * scale))
    link.set_poll_interval(0.002)  # frames timed to a few ms: the rise times are 50-300 ms
    try:
        recorder = start_recording(args.capture, link)
    except ValueError as e:
        raise VerifyUsageError(str(e)) from None
    thread = threading.Thread(target=link.run, name="verify link", daemon=True)
    started, t0 = time.time(), time.monotonic()
    runner = None
    interrupted = False
    try:
        thread.start()
        opened.wait(OPEN_WAIT_S)
        status = link.status
        if status.state != LinkState.OPEN:
            reason = status.reason or "it did not open"
            print(f"{PROG}: error: cannot open {args.port}: {reason}", file=sys.stderr)
            return open_failed(status.failure)
        print(f"{PROG}: verifying {args.port} ({args.setup}, model {model}"
              f"{'' if model_source != 'unknown' else ': unknown'})", file=sys.stderr)
        if args.boot:
            print(f"{PROG}: switch the chassis on now", file=sys.stderr)
        runner = Runner(link, evidence, plan, on_event=_Progress(out, args.lang, tag),
                        operator=_Operator(args.lang) if interactive else None)
        runner_box[0] = runner
        if on_runner is not None:
            on_runner(runner)
        if cancel is not None and cancel.is_set():
            from ..messages import Both
            runner.interrupted = True
            runner.abort(Both("interrupted (Ctrl-C)", "被中断（Ctrl-C）"))
        if lost.is_set():
            runner.abort("the port went away")
        if suspended:
            runner.abort(f"suspended ({signal_name(suspended[0])})")
        try:
            results = runner.run()
        except KeyboardInterrupt:  # a second Ctrl-C while the results were judged
            interrupted = True
            raise
        interrupted = runner.interrupted
    finally:
        forget_suspension()
        closing.set()
        if runner is None or interrupted:
            link.stop_motion(resend=True)
        link.close()  # its way out sends zero once more
        thread.join(5.0)
        record_failed = finish_recording(recorder)  # said when it happened
    duration = time.monotonic() - t0
    port, line = port_and_line(args.port, (statuses[-1].device if statuses else "") or args.port,
                               settings, link.identity)
    report = build_report(
        runner.checks, results, runner.measured, plan, port=port, line=line,
        model_source=model_source, firmware=firmware, operator=args.operator, notes=args.notes,
        remarks=remarks, motion_confirmed_by=confirmed_by, started=started, duration_s=duration,
        tool_version=__version__, capture=args.capture, aborted=runner.abort_reason if runner.aborted else "",
        time_scale=scale)
    written = [_write(args.json, json.dumps(report, ensure_ascii=False, indent=1) + "\n"),
               _write(args.html, to_html(report, args.lang)), _write(args.junit, to_junit(report))]
    verdict = report["verdict"]
    s = report["summary"]
    out.write(f"{VERDICT_HEADS[verdict]}: {s['pass']} pass, {s['warn']} warn, {s['fail']} fail, "
              f"{s['n/a']} n/a, {s['info']} info in {duration:.1f} s"
              + (f"; the run did not finish: {report['aborted']}" if report["aborted"] else "")
              + "\n")
    out.flush()
    # One status, the first that applies (the README's table, in this order).
    if suspended:
        print(f"{PROG}: {signal_name(suspended[0])}: the run was ended when it was suspended; "
              f"zero was sent before it stopped", file=sys.stderr)
        return SIGNALLED + suspended[0]
    if interrupted:
        print(f"{PROG}: interrupted; zero was sent", file=sys.stderr)
        return EXIT_INTERRUPTED
    if lost.is_set() or runner.lost:
        print(f"{PROG}: error: the port went away during the run; zero was sent to it while it "
              f"was there", file=sys.stderr)
        return EXIT_PORT
    if record_failed or not all(written):
        return OUTPUT_FAILED
    if verdict == "incomplete":  # every other way a command-line run is cut short is the link's
        return EXIT_PORT
    return EXIT_FAILED if verdict == "fail" else 0


VERDICT_HEADS = {"pass": "PASS", "fail": "FAIL", "incomplete": "INCOMPLETE"}


def _write(path: str | None, text: str) -> bool:
    """Write a report; False (said on stderr) when the disk failed it part-way, the path
    having been checked before the run."""
    if path is None:
        return True
    try:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
    except OSError as e:
        print(f"{PROG}: error: cannot write {path}: {e.strerror or e}", file=sys.stderr)
        return False
    return True
