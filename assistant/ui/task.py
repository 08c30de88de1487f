"""One way to run work off the GUI thread — an export, a black box saved, a verify run — and
hear of it in the GUI thread: ``Task(work)``, ``start()``, then ``progress(event)`` for each
thing the work reports on its way and ``done(result, error)`` once, when it has ended.
(Picard's ``util/thread.py`` is the shape: the thread rules are kept in one place.)

Which thread: ``work`` runs in a Python thread of its own and never touches a widget; a Task
is a GUI-thread object, and everything it emits is emitted in the GUI thread.  The work's
words reach it through private signals connected *queued* to the Task's own slots, which
emit the public ones: whoever listens, however connected (a lambda, a direct connection),
hears in the GUI thread, and ``done`` comes after every ``progress``.  The link's own loop is
not a task: it lives as long as a port is open and has its inbox (``link_worker.py``).
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, Qt, Signal, Slot

Report = Callable[[Any], None]


class Task(QObject):
    """``work(report)`` in a thread of its own; ``report(event)`` may be called from the work
    any number of times.  Signals (GUI thread): ``progress(event)``, then ``done(result,
    error)`` — error is the exception the work raised (result None), else None."""

    progress = Signal(object)
    done = Signal(object, object)
    _reported = Signal(object)  # from the work's thread
    _ended = Signal(object, object)  # from the work's thread, its last word

    def __init__(self, work: Callable[[Report], Any], name: str,
                 parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.setObjectName(name)
        self.name = name
        self._work = work
        self._thread: threading.Thread | None = None
        self._ended_flag = False
        self._reported.connect(self._on_reported, Qt.ConnectionType.QueuedConnection)
        self._ended.connect(self._on_ended, Qt.ConnectionType.QueuedConnection)

    @property
    def running(self) -> bool:
        """Started and ``done`` not yet emitted (GUI thread)."""
        return self._thread is not None and not self._ended_flag

    def start(self) -> None:
        if self._thread is not None:
            raise RuntimeError(f"task {self.name!r} was started already")
        self._thread = threading.Thread(target=self._run, name=self.name, daemon=True)
        self._thread.start()

    def wait(self, timeout_s: float | None = None) -> bool:
        """Join the work's thread (closing the window: no thread is left behind); True when it
        has ended.  ``done`` still arrives through the event loop, if there is one."""
        if self._thread is None:
            return True
        self._thread.join(timeout_s)
        return not self._thread.is_alive()

    def _run(self) -> None:  # the work's thread
        try:
            result, error = self._work(self.report), None
        except Exception as e:  # noqa: BLE001 - said in the window, never lost in a thread
            result, error = None, e
        try:
            self._ended.emit(result, error)
        except RuntimeError:  # the Task was deleted meanwhile (the window closed)
            pass

    def report(self, event: Any) -> None:
        """Hand ``event`` to ``progress`` in the GUI thread; any thread may call it (the work
        is given it as its argument, and whatever the work drives may be given it too)."""
        try:
            self._reported.emit(event)
        except RuntimeError:  # deleted meanwhile: nobody is listening any more
            pass

    @Slot(object)
    def _on_reported(self, event: Any) -> None:
        if not self._ended_flag:
            self.progress.emit(event)

    @Slot(object, object)
    def _on_ended(self, result: Any, error: Any) -> None:
        if self._thread is not None:
            self._thread.join()  # its last word was this: it ends at once
        self._ended_flag = True
        self.done.emit(result, error)
