"""The window's log file: where warnings, Qt's messages and the traceback of an unhandled
exception go, so that a window started without a console (a desktop launcher, ``pythonw``, a
gui-script, a PyInstaller ``--windowed`` build — where ``sys.stdout`` and ``sys.stderr`` are
None) still leaves a trace a user can attach to a bug report.

Qt-free (Qt's own messages are routed here by ``ui/window_log.py``).  The directory is, in
this order: the environment variable ``WHEELTEC_ASSISTANT_LOG_DIR``;
``%LOCALAPPDATA%\\WHEELTEC Serial Assistant\\logs`` on Windows;
``~/Library/Logs/WHEELTEC Serial Assistant`` on macOS; otherwise
``$XDG_STATE_HOME/wheeltec-assistant`` (``~/.local/state/wheeltec-assistant``), the XDG place
for logs.
"""
from __future__ import annotations

import faulthandler
import io
import logging
import logging.handlers
import os
import sys
import threading
from pathlib import Path

APP_DIR_NAME = "WHEELTEC Serial Assistant"
ENV_LOG_DIR = "WHEELTEC_ASSISTANT_LOG_DIR"
LOG_NAME = "wheeltec-assistant.log"
FAULT_NAME = "faults.log"
MAX_BYTES = 1 << 20  # per file; with BACKUPS old files that is at most 4 MiB on disk
BACKUPS = 3
FORMAT = "%(asctime)s %(levelname)s %(name)s: %(message)s"

log = logging.getLogger("wheeltec")

_handler: logging.Handler | None = None
_fault_file = None


def log_dir() -> Path:
    """Where the log files go on this platform (not created here)."""
    override = os.environ.get(ENV_LOG_DIR)
    if override:
        return Path(override)
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local"
        return Path(base) / APP_DIR_NAME / "logs"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Logs" / APP_DIR_NAME
    state = os.environ.get("XDG_STATE_HOME") or Path.home() / ".local" / "state"
    return Path(state) / "wheeltec-assistant"


class _LogStream(io.TextIOBase):
    """Stands in for a missing sys.stdout/sys.stderr: complete lines become log records, so
    stray prints and the default hooks' output land in the one bounded, rotating file."""

    def __init__(self, logger: logging.Logger, level: int) -> None:
        super().__init__()
        self._logger, self._level = logger, level
        self._pending = ""
        self._lock = threading.Lock()
        self._inside = threading.local()

    @property
    def encoding(self) -> str:  # code that checks the stream's encoding before printing
        return "utf-8"

    def writable(self) -> bool:
        return True

    def isatty(self) -> bool:
        return False

    def write(self, text: str) -> int:
        # A handler that fails (disk full; Windows refusing to rotate a file another copy of
        # the program holds) reports on sys.stderr, which is this stream: drop that report
        # instead of recursing.
        if getattr(self._inside, "active", False):
            return len(text)
        with self._lock:
            lines = (self._pending + text).split("\n")
            self._pending = lines.pop()
        self._inside.active = True
        try:
            for line in lines:
                if line.strip():
                    self._logger.log(self._level, line.rstrip())
        finally:
            self._inside.active = False
        return len(text)

    def flush(self) -> None:
        with self._lock:
            pending, self._pending = self._pending, ""
        if pending.strip():
            self._logger.log(self._level, pending.rstrip())


def setup_logging(directory: Path | None = None) -> Path:
    """Log to a rotating file in ``directory`` (default ``log_dir()``) and return its path.

    Where stdout or stderr is None it is replaced by a stream into the log.  Unhandled
    exceptions, in the main thread and in others, are written to the log whatever the
    console; install this before ``install_exit_guards`` so that the guards' hooks (stop the
    robot first) run before these ones.  Safe to call more than once: later calls only return
    the path.
    """
    global _handler, _fault_file
    directory = Path(directory) if directory is not None else log_dir()
    path = directory / LOG_NAME
    if _handler is not None:
        return path
    directory.mkdir(parents=True, exist_ok=True)
    handler = logging.handlers.RotatingFileHandler(path, maxBytes=MAX_BYTES, backupCount=BACKUPS,
                                                   encoding="utf-8", delay=False)
    handler.setFormatter(logging.Formatter(FORMAT))
    root = logging.getLogger()
    root.addHandler(handler)
    if root.level == logging.NOTSET or root.level > logging.INFO:
        root.setLevel(logging.INFO)
    _handler = handler

    no_console = sys.stdout is None or sys.stderr is None
    if sys.stdout is None:
        sys.stdout = _LogStream(logging.getLogger("stdout"), logging.INFO)
    if sys.stderr is None:
        sys.stderr = _LogStream(logging.getLogger("stderr"), logging.WARNING)
    if no_console:
        # A crash inside Qt's C++ code never reaches Python's hooks; faulthandler needs a real
        # file descriptor, so it gets a file of its own (overwritten each start, so it holds
        # the last crash only).
        _fault_file = open(directory / FAULT_NAME, "w", encoding="utf-8")
        faulthandler.enable(_fault_file)
    _chain_exception_hooks(no_console)
    log.info("log started (%s console)", "no" if no_console else "with a")
    return path


def _chain_exception_hooks(no_console: bool) -> None:
    previous = sys.excepthook

    def excepthook(kind, value, tb):
        log.critical("unhandled exception", exc_info=(kind, value, tb))
        # Without a console the default hook would only write the same traceback into the log
        # a second time (stderr is the log now); any other hook in the chain still runs.
        if not (no_console and previous is sys.__excepthook__):
            previous(kind, value, tb)

    sys.excepthook = excepthook

    previous_thread = threading.excepthook

    def thread_excepthook(args):
        if args.exc_type is not SystemExit:
            log.critical("unhandled exception in thread %s",
                         args.thread.name if args.thread else "?",
                         exc_info=(args.exc_type, args.exc_value, args.exc_traceback))
        if not (no_console and previous_thread is threading.__excepthook__):
            previous_thread(args)

    threading.excepthook = thread_excepthook
