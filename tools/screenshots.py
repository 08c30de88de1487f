"""The README's screenshots: the window on the simulated chassis, each tab and the Verify
dialog, and the window with a second simulated chassis in a connection tab of its own, at
1280×720 and 1366×768, in English and Chinese, into resources/screenshots/.

    python tools/screenshots.py [--out resources/screenshots] [--sizes 1280x720,1366x768]

Run it under a real X server (Xvfb with a window manager, as the README's window checks do:
``Xvfb :37 -screen 0 1366x768x24 & openbox & DISPLAY=:37 python tools/screenshots.py``) or
offscreen (``QT_QPA_PLATFORM=offscreen``; a CJK font must be installed for the Chinese
images, e.g. Debian's fonts-wqy-microhei).  Each image is the window's own grab(), so a window
manager's frame is not in it.  The settings are a temporary file: the user's are untouched.
Prints one line per image saved.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

# (tab index, file name part); the Verify dialog is shot after the tabs
TABS = ((0, "traffic"), (1, "plots"), (2, "path"), (3, "modes"))
URL = "sim://diff?rate=20"
SECOND_URL = "sim://mec?rate=20"  # the second port (File → Open another port…)


def wait(app, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        app.processEvents()
        time.sleep(0.01)


def shoot(app, lang: str, size: tuple[int, int], out: Path) -> list[Path]:
    from PySide6.QtCore import QSettings

    from assistant.link import LineSettings
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.translation import Translations
    from assistant.ui.main_window import MainWindow

    tmp = tempfile.mkdtemp(prefix="wheeltec-shots-")
    settings = QSettings(os.path.join(tmp, "settings.ini"), QSettings.Format.IniFormat)
    translations = Translations(app)
    translations.install(lang)
    window = MainWindow(settings, lang=lang, translations=translations,
                        watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    saved = []
    try:
        window.resize(*size)
        window.show()
        window.open_port(LineSettings(URL), False)
        wait(app, 3.0)  # frames in the pane, the badges judged, the readout live
        name = f"{size[0]}x{size[1]}-{lang}"
        for index, part in TABS:
            window.tabs.setCurrentIndex(index)
            wait(app, 1.5)
            path = out / f"{name}-{part}.png"
            if not window.grab().save(str(path)):
                raise OSError(f"could not write {path}")
            saved.append(path)
        window.tabs.setCurrentIndex(0)
        window.open_verify()
        wait(app, 1.0)
        dialog = window._verify_dialog
        path = out / f"{name}-verify.png"
        if not dialog.grab().save(str(path)):
            raise OSError(f"could not write {path}")
        saved.append(path)
        dialog.close()
        # two chassis: the second port opened beside the first, shown and driven
        second = window.add_port(SECOND_URL)  # the port picker names it, as a person would
        second.open_port(LineSettings(SECOND_URL), False)
        wait(app, 2.5)
        path = out / f"{name}-two-ports.png"
        if not window.grab().save(str(path)):
            raise OSError(f"could not write {path}")
        saved.append(path)
    finally:
        window.close_port()
        window.close()
        window.shutdown()
        translations.install("en")
    return saved


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "resources" / "screenshots"))
    ap.add_argument("--sizes", default="1280x720,1366x768")
    ap.add_argument("--langs", default="en,zh")
    args = ap.parse_args()
    try:
        sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    except ValueError:
        print(f"screenshots: --sizes wants WxH,WxH (got {args.sizes!r})", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    from PySide6.QtWidgets import QApplication
    app = QApplication.instance() or QApplication(sys.argv[:1])
    for lang in args.langs.split(","):
        for size in sizes:
            for path in shoot(app, lang, size, out):
                print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
