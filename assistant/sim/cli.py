"""The ``sim`` sub-command: serve a simulated chassis on a pty or a TCP port.

``add_parser`` is all the main command line needs; it does not import the main command line
(that would be a cycle).  Bad values are reported through argparse, or as ``ValueError`` from
``run_sim``, each with a one-line message.
"""
from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import threading
from contextlib import contextmanager
from typing import Callable, Iterator, TextIO

from .config import FIRMWARES, MODELS, MOTORS, SimConfig, SimConfigError
from .serve import serve_pty, serve_tcp
from .url import format_sim_url


def add_parser(subparsers: argparse._SubParsersAction,
               parser_class: type[argparse.ArgumentParser] | None = None
               ) -> argparse.ArgumentParser:
    """Add ``sim`` to ``subparsers``; its ``run`` default is ``run_sim``.

    argparse makes every sub-command with the class ``subparsers`` was created with; when
    ``parser_class`` is given it is checked to be that class, so that errors go through the
    caller's ``error()``.
    """
    p = subparsers.add_parser(
        "sim", help="serve a simulated chassis on a pty or a TCP port",
        description="Run a simulated WHEELTEC chassis that behaves like the firmware (its "
                    "receiver, ramp, clamp, integer speed loop, boot gate and self-test, IMU, "
                    "battery, flag_stop and auto-recharge) and serve it "
                    "on a pseudo-terminal (POSIX) or a TCP port.  The first line printed is the "
                    "device path or socket:// URL to open; Ctrl+C stops.  Inside the assistant "
                    "the same chassis is the URL sim://MODEL?rate=...")
    if parser_class is not None and not isinstance(p, parser_class):
        raise TypeError(f"subparsers make {type(p).__name__}, not {parser_class.__name__}")
    default = SimConfig()
    p.add_argument("--model", choices=MODELS, default=default.model,
                   help=f"car model (default {default.model})")
    p.add_argument("--rate", type=_setting("rate", float), default=default.rate, metavar="HZ",
                   help=f"uplink frames per second (default {default.rate:g})")
    p.add_argument("--battery", type=_setting("battery", float), default=default.battery,
                   metavar="V", help=f"battery voltage at power-on (default {default.battery:g})")
    p.add_argument("--boot", type=_setting("boot", float), default=default.boot, metavar="S",
                   help="ignore commands for S seconds after power-on, then self-test for 2 s "
                        "(the firmware: 10; default 0 = off)")
    p.add_argument("--watchdog", type=_setting("watchdog", float), default=default.watchdog,
                   metavar="S", help="stop when no command came for S seconds "
                                     "(default 0 = keep the last command for ever, as most "
                                     "firmware does)")
    p.add_argument("--bad-bcc", type=_setting("bad_bcc", float), default=default.bad_bcc,
                   metavar="P", help="probability of a frame with a corrupted BCC (default 0)")
    p.add_argument("--noise", type=_setting("noise", float), default=default.noise, metavar="P",
                   help="probability of a burst of random bytes before a frame (default 0)")
    p.add_argument("--seed", type=_setting("seed", int), default=default.seed, metavar="N",
                   help=f"random seed for sensor noise and faults (default {default.seed})")
    p.add_argument("--recharge", action="store_true",
                   help="fit the charger board: its 8-byte auto-recharge frames join the status "
                        "frames (two per status frame on C50X, one on C50C)")
    p.add_argument("--firmware", choices=FIRMWARES, default=default.firmware,
                   help="c50x: flag_stop is Turn_Off() (0 through the boot gate, 1 after a "
                        "failed self-test); c50c: the older software flag (1 through the boot "
                        "gate; a failed self-test leaves it 0 with the motors off) "
                        f"(default {default.firmware})")
    p.add_argument("--motor", choices=MOTORS, default=default.motor,
                   help="firmware: the firmware's integer speed PI drives each motor (a small "
                        "residue after a zero command until its parking check clears it); "
                        f"ideal: the wheels follow their setpoint (default {default.motor})")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--pty", action="store_true",
                       help="serve on a new pseudo-terminal (Linux, macOS)")
    where.add_argument("--tcp", type=_port, metavar="PORT",
                       help="serve on a TCP port (0 = any free port); open it as "
                            "socket://127.0.0.1:PORT")
    p.add_argument("--count", type=_count, default=1, metavar="N",
                   help=f"serve N chassis at once (1 to {MAX_COUNT}), one per line printed: N "
                        "ptys, or N TCP ports (from PORT on, or N free ones for 0); each its "
                        "own chassis, seeds SEED, SEED+1, ...; --link PATH makes PATH1, PATH2, ...")
    p.add_argument("--link", metavar="PATH",
                   help="with --pty: also make PATH a symlink to the pty (removed on exit)")
    p.add_argument("--host", default="127.0.0.1",
                   help="with --tcp: the address to listen on (default 127.0.0.1)")
    p.add_argument("--record", metavar="FILE",
                   help="record the traffic to FILE (a .wtcap capture, as the host sees it: "
                        "what the chassis sent is RX, what it was sent is TX; on a pty only "
                        "while a client holds it open, where the system can tell: Linux)")
    p.set_defaults(run=run_sim)
    return p


def _setting(name: str, kind: type) -> Callable[[str], object]:
    """An argparse type that parses one SimConfig setting and checks it by SimConfig's rules.
    argparse puts "argument --OPTION:" before the message, so the message does not name it."""

    def parse(text: str) -> object:
        try:
            value = kind(text)
        except ValueError:
            what = "a whole number" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        if kind is float and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        try:
            SimConfig(**{name: value})
        except SimConfigError as e:
            raise argparse.ArgumentTypeError(str(e).removeprefix(f"{name} ")) from None
        return value

    parse.__name__ = name  # argparse names the type in its messages
    return parse


def _option_message(e: SimConfigError) -> str:
    """SimConfig's message with the setting's name spelled as its command-line option."""
    return str(e).replace(e.setting, "--" + e.setting.replace("_", "-"), 1)


MAX_COUNT = 32


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"takes a whole number, got {text!r}") from None
    if not 1 <= n <= MAX_COUNT:
        raise argparse.ArgumentTypeError(f"serves 1 to {MAX_COUNT} chassis, got {n}")
    return n


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"takes a port number, got {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"a port is 0..65535, got {port}")
    return port


def config_from_args(args: argparse.Namespace) -> SimConfig:
    """The SimConfig that the parsed ``sim`` options describe (ValueError if impossible)."""
    try:
        return SimConfig(model=args.model, rate=args.rate, battery=args.battery, boot=args.boot,
                         watchdog=args.watchdog, bad_bcc=args.bad_bcc, noise=args.noise,
                         seed=args.seed, recharge=bool(args.recharge),
                         firmware=args.firmware, motor=args.motor)
    except SimConfigError as e:
        raise ValueError(_option_message(e)) from None


def run_sim(args: argparse.Namespace, out: TextIO, stdin: TextIO | None = None, *,
            stop: threading.Event | None = None) -> int:
    """Serve until Ctrl+C, SIGTERM or ``stop``; the first line on ``out`` is where to connect.
    Returns 0 after cleaning up (the --link symlink is removed), OUTPUT_FAILED when the
    --record capture could not be written to the end."""
    config = config_from_args(args)
    if args.link and not args.pty:
        raise ValueError("--link goes with --pty (a TCP server has no device path)")
    if args.pty and os.name != "posix":
        raise ValueError("--pty needs a POSIX system (Linux, macOS); on Windows use --tcp PORT "
                         "and open socket://127.0.0.1:PORT")
    stop = stop if stop is not None else threading.Event()
    count = getattr(args, "count", 1) or 1
    if count > 1:
        return _run_several(args, config, count, out, stop)
    recording = _SimRecording(getattr(args, "record", None), config)

    def announce(where: str) -> None:
        recording.opened(where)
        print(where, file=out, flush=True)
        print(f"simulated chassis {format_sim_url(config)} on {where}; Ctrl+C stops",
              file=sys.stderr, flush=True)

    try:
        with _stop_on_termination(stop):
            if args.pty:
                serve_pty(config, link=args.link, on_ready=announce, stop=stop,
                          tap=recording.tap, on_clients=recording.clients)
            else:
                serve_tcp(config, args.tcp, host=args.host, on_ready=announce, stop=stop,
                          tap=recording.tap)
    finally:
        recording.close()
    from ..exit_status import OUTPUT_FAILED
    return 0 if recording.error is None else OUTPUT_FAILED  # a full disk, said when it happened


def _run_several(args: argparse.Namespace, config: SimConfig, count: int, out: TextIO,
                 stop: threading.Event) -> int:
    """``sim --count N``: N chassis, each served in its own thread as ``sim`` serves one;
    the N places to connect are printed one per line, in order, once all of them are ready.
    A server that cannot start stops the others and is said in one line (ValueError)."""
    if getattr(args, "record", None) is not None:
        raise ValueError("--record records one chassis; with --count, record on the host side "
                         "(monitor PORT PORT ... --record FILE holds every port)")
    import dataclasses
    configs = [dataclasses.replace(config, seed=config.seed + i) for i in range(count)]
    ready: list[str | None] = [None] * count
    failed: list[BaseException] = []
    changed = threading.Condition()

    def serve(i: int) -> None:
        def on_ready(where: str) -> None:
            with changed:
                ready[i] = where
                changed.notify_all()
        try:
            if args.pty:
                serve_pty(configs[i], link=f"{args.link}{i + 1}" if args.link else None,
                          on_ready=on_ready, stop=stop)
            else:
                serve_tcp(configs[i], args.tcp + i if args.tcp else 0, host=args.host,
                          on_ready=on_ready, stop=stop)
        except Exception as e:  # noqa: BLE001 - said by the main thread, in one line
            with changed:
                failed.append(e)
                changed.notify_all()

    threads = [threading.Thread(target=serve, args=(i,), name=f"sim {i + 1}", daemon=True)
               for i in range(count)]
    try:
        with _stop_on_termination(stop):
            for t in threads:
                t.start()
            with changed:
                while not failed and not all(ready) and not stop.is_set():
                    changed.wait(0.2)
            if failed:
                stop.set()
                raise ValueError(str(failed[0]))
            if not stop.is_set():
                for where in ready:
                    print(where, file=out, flush=True)
                for i, where in enumerate(ready):
                    print(f"simulated chassis {i + 1} {format_sim_url(configs[i])} on {where}"
                          + ("; Ctrl+C stops them all" if i == count - 1 else ""),
                          file=sys.stderr, flush=True)
            while not stop.is_set() and all(t.is_alive() for t in threads):
                stop.wait(0.2)
            if failed:
                raise ValueError(str(failed[0]))
    except KeyboardInterrupt:
        pass
    finally:
        stop.set()
        for t in threads:
            t.join(5.0)
    return 0


class _SimRecording:
    """``sim --record FILE``: the served traffic in a capture, RX being what the chassis sent
    (what a host reads) and TX what it received.  A write that fails is said once on stderr;
    the chassis keeps serving."""

    def __init__(self, path: str | None, config: SimConfig) -> None:
        self.writer = None
        self.error: str | None = None
        self.tap = None
        self._config = config
        self._where = ""
        if path is None:
            return
        from ..capture import CaptureError, CaptureWriter  # only when recording
        try:
            self.writer = CaptureWriter(path, on_error=self._failed)
        except CaptureError as e:
            raise ValueError(str(e)) from None
        self.tap = self._tap

    def _failed(self, text: str) -> None:
        self.error = text
        print(f"wheeltec-assistant: error: {text}", file=sys.stderr, flush=True)

    def opened(self, where: str) -> None:
        if self.writer is None:
            return
        import time
        from ..capture import make_header
        self.writer.start(make_header(port=where, model=f"sim {self._config.model}",
                                      source="sim", notes=f"served by {format_sim_url(self._config)}"))
        self._where = where
        self.writer.event(time.monotonic_ns(), "open", url=where)

    def clients(self, present: bool) -> None:
        """A pty's first client came, or its last went: while none holds it, the server
        sends nothing, so nothing is recorded; the capture says where (an "open" and a
        "close", which readers flush their parser at, as at a port's)."""
        if self.writer is None:
            return
        import time
        if present:
            self.writer.event(time.monotonic_ns(), "open", url=self._where,
                              reason="a client opened the pty")
        else:
            self.writer.event(time.monotonic_ns(), "close",
                              reason="no client holds the pty: what the chassis sends is not "
                                     "recorded until one opens it")

    def _tap(self, direction: str, data: bytes) -> None:
        import time
        from ..capture import RX, TX
        self.writer.write(RX if direction == "rx" else TX, time.monotonic_ns(), data)

    def close(self) -> None:
        if self.writer is not None:
            import time
            self.writer.event(time.monotonic_ns(), "close", reason="the simulator stopped")
            self.writer.close()


@contextmanager
def _stop_on_termination(stop: threading.Event) -> Iterator[None]:
    """SIGTERM (and SIGHUP: the terminal went away) end the server as Ctrl+C does, so the
    symlink is removed.  Signal handlers can only be set from the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    names = [n for n in ("SIGTERM", "SIGHUP") if hasattr(signal, n)]
    previous = {}
    for name in names:
        sig = getattr(signal, name)
        previous[sig] = signal.signal(sig, lambda signum, frame: stop.set())
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
