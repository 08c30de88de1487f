"""The files the package ships beside its code — the udev rule, the desktop entry, the icon —
and where they go on the user's machine.  Qt-free: the command line prints and installs them.

Read through ``importlib.resources`` so they are found in a wheel, an editable install and a
PyInstaller bundle alike.
"""
from __future__ import annotations

import os
import re
import shutil
import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

UDEV_RULE = "99-wheeltec.rules"
DESKTOP_FILE = "wheeltec-assistant.desktop"
ICON_NAME = "wheeltec-assistant"  # the desktop entry's Icon= and the files' stem
ICON_SIZES = (16, 32, 48, 128, 256)
COMMAND = "wheeltec-assistant"


def _file(name: str):
    return resources.files(__name__).joinpath(name)


def udev_rule(chip: tuple[int, int] | None = None) -> str:
    """The text of the udev rule that links the controller to /dev/wheeltec_controller; with
    ``chip`` (VID, PID), the rule for that chip alone (the port doctor writes the one for the
    chip it sees, so a lidar's CP2102 does not compete for the name with a CH340 chassis)."""
    text = _file(UDEV_RULE).read_text(encoding="utf-8")
    if chip is None:
        return text
    return _one_chip(text, *chip)


_RULE_IDS = re.compile(r'ATTRS\{idVendor\}=="([0-9a-fA-F]{4})", ATTRS\{idProduct\}=="([0-9a-fA-F]{4})"')


def _one_chip(text: str, vid: int, pid: int) -> str:
    """The comments of the rule file, then its line for (vid, pid); a chip the file does not
    list gets a line of the same form."""
    head, rules, said = [], [], ""
    for line in text.splitlines():
        m = _RULE_IDS.search(line)
        if m:
            rules.append((line, (int(m.group(1), 16), int(m.group(2), 16)), said))
        elif not rules:
            head.append(line)
        said = line[1:].strip() if line.startswith("#") else ""  # "# CH340" names the next
    # the file's header ends at its last blank line before the rules (what follows names a chip)
    blank = max((i for i, line in enumerate(head) if not line.strip()), default=len(head))
    comments = head[:blank]
    line, name = next(((r, n) for r, ids, n in rules if ids == (vid, pid)), (None, ""))
    if line is None:
        line = _RULE_IDS.sub(f'ATTRS{{idVendor}}=="{vid:04x}", ATTRS{{idProduct}}=="{pid:04x}"',
                             rules[0][0])
    name = f"{name} ({vid:04x}:{pid:04x})" if name else f"{vid:04x}:{pid:04x}"
    return "\n".join(comments) + f"\n\n# {name}\n{line}\n"


def desktop_entry() -> str:
    """The text of the freedesktop.org desktop entry (``Exec=wheeltec-assistant``)."""
    return _file(DESKTOP_FILE).read_text(encoding="utf-8")


def icon_png(size: int):
    """The rendered icon of one of ``ICON_SIZES`` (a Traversable; ``str()`` of it is a path
    in every install this package supports)."""
    if size not in ICON_SIZES:
        raise ValueError(f"no {size} px icon; there are {ICON_SIZES}")
    return _file(f"icons/{ICON_NAME}-{size}.png")


def icon_svg():
    return _file(f"icons/{ICON_NAME}.svg")


# -- the desktop entry on a Linux desktop -------------------------------------------------------

@dataclass(frozen=True)
class DesktopInstall:
    """What ``install-desktop`` wrote (or removed) and the command the entry starts."""
    files: tuple[Path, ...]
    exec_command: str


def data_home() -> Path:
    """$XDG_DATA_HOME, else ~/.local/share: where a user's menu entries and icons live."""
    return Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share")


def _targets(root: Path) -> list[tuple[Path, object]]:
    icons = root / "icons" / "hicolor"
    pairs = [(icons / f"{n}x{n}" / "apps" / f"{ICON_NAME}.png", icon_png(n)) for n in ICON_SIZES]
    pairs.append((icons / "scalable" / "apps" / f"{ICON_NAME}.svg", icon_svg()))
    return pairs


def launch_command() -> str:
    """The Exec= command that starts this installation.  A desktop launcher does not see an
    activated virtual environment's PATH, so the shipped entry's bare ``wheeltec-assistant``
    is replaced by the full path of this installation's script (or of the frozen .exe)."""
    if getattr(sys, "frozen", False):  # a PyInstaller build: the executable is the program
        return _quote(sys.executable)
    beside_python = Path(sys.executable).parent / COMMAND  # venv/bin, /usr/bin, /usr/local/bin
    if beside_python.exists():
        return _quote(str(beside_python))
    found = shutil.which(COMMAND)  # pip install --user puts it in ~/.local/bin
    if found:
        return _quote(str(Path(found).resolve()))
    return f"{_quote(sys.executable)} -m assistant"


def _quote(path: str) -> str:
    # Desktop Entry spec: arguments with spaces are double-quoted; " ` $ \ are escaped inside.
    if not any(c in path for c in " \t\"'`$\\"):
        return path
    return '"' + "".join("\\" + c if c in '"`$\\' else c for c in path) + '"'


def install_desktop(root: Path | None = None) -> DesktopInstall:
    """Copy the desktop entry and the icons into the user's data directory (no root needed);
    the menu of GNOME, KDE and others picks them up within seconds."""
    root = root or data_home()
    command = launch_command()
    entry = root / "applications" / DESKTOP_FILE
    written = [entry]
    entry.parent.mkdir(parents=True, exist_ok=True)
    text = desktop_entry().replace(f"Exec={COMMAND}\n", f"Exec={command}\n")
    entry.write_text(text, encoding="utf-8")
    for target, source in _targets(root):
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(source.read_bytes())
        written.append(target)
    return DesktopInstall(tuple(written), command)


def remove_desktop(root: Path | None = None) -> DesktopInstall:
    """Undo ``install_desktop``: remove the files it writes (the directories stay)."""
    root = root or data_home()
    removed = []
    for path in [root / "applications" / DESKTOP_FILE] + [t for t, _ in _targets(root)]:
        if path.exists():
            path.unlink()
            removed.append(path)
    return DesktopInstall(tuple(removed), "")
