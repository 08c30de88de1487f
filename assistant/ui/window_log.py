"""The window's start of its log: the log file (``assistant/logfile.py``), Qt's own messages
routed into it, and one line saying which program and versions wrote it."""
from __future__ import annotations

import logging
import sys
from pathlib import Path

from ..logfile import log, setup_logging


def start_window_log() -> Path | None:
    """What the window calls first: the log file, Qt's messages into it, and one line saying
    which program and versions wrote it.  A log directory that cannot be created (a read-only
    home) must not keep the window from opening: then there is no log, and None."""
    try:
        path = setup_logging()
    except OSError as e:
        if sys.stderr is not None:
            print(f"wheeltec-assistant: no log file: {e}", file=sys.stderr)
        return None
    route_qt_messages()
    import PySide6

    from .. import __version__
    log.info("WHEELTEC Serial Assistant %s, Python %s, PySide6 %s, %s", __version__,
             sys.version.split()[0], PySide6.__version__, sys.platform)
    return path


def route_qt_messages() -> None:
    """Send Qt's own warnings (qWarning and friends, printed on the C++ side's stderr, which a
    windowed program does not have) into the log too.  Callable before the QApplication
    exists, so a platform plugin that fails to load is recorded."""
    from PySide6.QtCore import QtMsgType, qInstallMessageHandler

    qt_log = logging.getLogger("qt")
    levels = {QtMsgType.QtDebugMsg: logging.DEBUG, QtMsgType.QtInfoMsg: logging.INFO,
              QtMsgType.QtWarningMsg: logging.WARNING, QtMsgType.QtCriticalMsg: logging.ERROR,
              QtMsgType.QtFatalMsg: logging.CRITICAL}
    console = sys.__stderr__  # the real one, if this process has it

    def handler(kind, context, message):
        # Qt's own default format: "qt.qpa.plugin: Could not load the Qt platform plugin ..."
        category = getattr(context, "category", None)
        text = f"{category}: {message}" if category and category != "default" else message
        qt_log.log(levels.get(kind, logging.WARNING), text)
        if console is not None:  # keep what a terminal user sees today
            try:
                console.write(text + "\n")
                console.flush()
            except (OSError, ValueError):
                pass

    qInstallMessageHandler(handler)
