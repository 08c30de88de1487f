"""The ``wireshark-plugin`` sub-command: print the dissector, or install it where Wireshark
loads a user's Lua plugins from.

``add_parser`` is all the main command line needs; it does not import the main command line
(that would be a cycle).  A folder that cannot be written is an OutputFailed (one line).
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import TextIO

from ..exit_status import OutputFailed
from . import PLUGIN_FILE, plugin_text


def personal_plugin_dir(platform: str = sys.platform, environ=os.environ) -> str:
    """Wireshark's personal Lua plugins folder (Help > About Wireshark > Folders, "Personal
    Lua Plugins"): %APPDATA%\\Wireshark\\plugins on Windows, ~/.local/lib/wireshark/plugins
    elsewhere (Linux, macOS).  Lua plugins go in it directly, not in a version folder."""
    if platform == "win32":
        appdata = environ.get("APPDATA") or os.path.join(os.path.expanduser("~"), "AppData",
                                                          "Roaming")
        return os.path.join(appdata, "Wireshark", "plugins")
    home = environ.get("HOME") or os.path.expanduser("~")
    return os.path.join(home, ".local", "lib", "wireshark", "plugins")


def install(folder: str) -> str:
    """Write the dissector into ``folder`` (made if missing); the path written."""
    path = os.path.join(folder, PLUGIN_FILE)
    try:
        os.makedirs(folder, exist_ok=True)
        tmp = path + ".tmp"
        with open(tmp, "w", encoding="utf-8", newline="\n") as f:
            f.write(plugin_text())
        os.replace(tmp, path)  # a Wireshark starting meanwhile reads the old file or the new
    except OSError as e:
        where = e.filename or path
        raise OutputFailed(f"cannot write '{where}': {e.strerror or e}") from None
    return path


def add_parser(subparsers, parser_class: type[argparse.ArgumentParser] | None = None
               ) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "wireshark-plugin", help="print or install the Wireshark dissector for WHEELTEC frames",
        description="The Wireshark dissector (Lua) for the pcap files 'export --to pcap' writes: "
                    "every frame with its fields in SI units (filters such as wheeltec.vx, "
                    "wheeltec.battery, wheeltec.command.vx, wheeltec.bcc_ok == 0), stray bytes, "
                    "frames split across reads reassembled, and the capture's markers, gaps and "
                    "port events.  Without --install it is printed.")
    if parser_class is not None and not isinstance(p, parser_class):
        raise TypeError(f"subparsers make {type(p).__name__}, not {parser_class.__name__}")
    p.add_argument("--install", action="store_true",
                   help="write it into Wireshark's personal Lua plugins folder "
                        f"({personal_plugin_dir()}); restart Wireshark, or Analyze > Reload "
                        "Lua Plugins")
    p.add_argument("--dir", metavar="DIR",
                   help="with --install: this folder instead (e.g. the global plugins folder)")
    p.set_defaults(run=run)
    return p


def run(args: argparse.Namespace, out: TextIO, stdin=None) -> int:
    if args.dir is not None and not args.install:
        raise ValueError("--dir goes with --install")
    if not args.install:
        out.write(plugin_text())
        return 0
    if args.dir == "":
        raise ValueError("--dir needs a folder")
    path = install(args.dir if args.dir is not None else personal_plugin_dir())
    out.write(f"wrote {path}\n")
    out.write("restart Wireshark (or Analyze > Reload Lua Plugins) to load it; for one run "
              f"without installing: tshark -X lua_script:{path} -r CAPTURE.pcap\n")
    return 0
