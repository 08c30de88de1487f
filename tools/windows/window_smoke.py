"""The window, offscreen, on a simulated chassis, as check.sh runs it with the Windows Python:
it waits for FRAMES frames (or DEADLINE_S), saves a grab() of the window as a PNG and prints one
JSON line: the title, the frames, the health badges' verdicts and the seconds it took to open.

    python window_smoke.py OUT.png LANG [URL]
"""
import json
import sys
import time

T0 = time.monotonic()

from PySide6.QtCore import QTimer  # noqa: E402 (after T0: the import is part of the start)
from PySide6.QtWidgets import QApplication  # noqa: E402

FRAMES = 60  # 3 s of the simulator's 20 frames/s: enough for the badges to judge the link
DEADLINE_S = 60.0


def main() -> int:
    out_png, lang = sys.argv[1], sys.argv[2]
    url = sys.argv[3] if len(sys.argv) > 3 else "sim://diff"
    app = QApplication(sys.argv[:1])
    found = {}

    def check() -> None:
        window = next((w for w in app.topLevelWidgets() if w.objectName() == "mainWindow"), None)
        if window is not None and "opened_s" not in found and window.isVisible():
            found["opened_s"] = round(time.monotonic() - T0, 2)
        in_time = time.monotonic() - T0 < DEADLINE_S
        if window is None or (window.session.stats.frames < FRAMES and in_time):
            QTimer.singleShot(100, check)
            return
        window.health.refresh()  # the badges' verdicts as of now, not of their last 2 Hz turn
        if not window.health.results and in_time:
            # "No data" for the moment: on a loaded machine the frames reach the window in
            # bursts, and the newest can be a second old when the 60th is counted; look again
            QTimer.singleShot(100, check)
            return
        found.update(lang=lang, title=window.windowTitle(), frames=window.session.stats.frames,
                     verdicts={bid: r.verdict for bid, r in (window.health.results or {}).items()},
                     no_data=window.health.no_data,  # why there are no verdicts, if none
                     saved=window.grab().save(out_png))
        window.close()
        app.quit()

    QTimer.singleShot(100, check)
    from assistant.app import run_window
    code = run_window(url, lang)
    found["exit"] = code
    print(json.dumps(found), flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
