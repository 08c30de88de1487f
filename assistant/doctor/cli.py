"""``wheeltec-assistant doctor [PORT] [--baud] [--json] [--lang]``: the report on standard
output; exit status 0 when a chassis port (PORT) can be opened, 1 otherwise, 2 bad input."""
from __future__ import annotations

import argparse
import json
from typing import TextIO

from ..exit_status import CHECK_FAILED as EXIT_FINDINGS  # noqa: F401 (the README's one table; for callers)


def add_parser(subparsers, parser_class=None) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "doctor", help="why is there no port? check the causes and say the fix",
        description="Check every reason this machine may show no chassis port, or may not "
                    "open it, and print what was found with the one command that fixes it. "
                    "Linux: the chassis' USB chip (sysfs), its driver, brltty, the device node's "
                    "group and your groups (now and at the next login), a program holding the "
                    "port, the udev rule. Windows: the COM ports with their driver, the chip "
                    "whose driver is missing. Exit status 0 when a chassis port (PORT) can be "
                    "opened, 1 otherwise.")
    p.add_argument("port", metavar="PORT", nargs="?",
                   help="the port to check (a device path or COM port); default: every chassis "
                        "adapter")
    p.add_argument("--baud", action="store_true",
                   help="also find PORT's baud rate: listen at each standard rate (115200 first) "
                        "for valid chassis frames; nothing is sent")
    p.add_argument("--json", action="store_true", help="the report as one JSON object")
    p.add_argument("--lang", choices=("en", "zh"),
                   help="the report's language (default: the system's)")
    p.set_defaults(run=cmd_doctor)
    return p


def cmd_doctor(args: argparse.Namespace, out: TextIO, stdin: TextIO) -> int:
    from . import examine
    from .render import render_text, user_language
    if args.port is not None and "://" in args.port:
        raise ValueError(f"the doctor checks a device path or COM port, not a URL ({args.port})")
    if args.baud and not args.port:
        raise ValueError("--baud needs the PORT to listen to")
    report = examine(port=args.port)
    if args.baud:
        from .baud import not_looked_for, with_baud
        report = with_baud(report, args.port) if report.usable else not_looked_for(report,
                                                                                   args.port)
    if args.json:
        out.write(json.dumps(report.to_json(), ensure_ascii=False) + "\n")
    else:
        out.write(render_text(report, args.lang or user_language()))
    return report.exit_status
