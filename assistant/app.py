"""Start the window: the Qt application, its settings store, the exit guards, and the port to
open on start.  ``wheeltec-assistant`` with no sub-command lands here."""
from __future__ import annotations

import signal
import sys

ORGANIZATION = "WHEELTEC"
APPLICATION = "WHEELTEC Serial Assistant"


def window_icon():
    """The application icon, every rendered size (Qt picks the one that fits the title bar,
    the task bar or Alt-Tab)."""
    from PySide6.QtGui import QIcon

    from .resources import ICON_SIZES, icon_png

    icon = QIcon()
    for size in ICON_SIZES:
        icon.addFile(str(icon_png(size)))
    return icon


def settle_memory(collect: bool = True) -> None:
    """Once the window is built: what exists now (Qt wrappers, modules, field tables) is
    moved out of the garbage collector's sight, so a full collection — triggered by the log's
    churn during a flood — scans only newer objects and does not stall the window; the
    collector is on from here.  ``collect``: free what is garbage already first.  run_window
    builds the window with the collector off and does not: what that leaves unreachable is
    next to nothing (42 objects, 17 kB), and finding it was a full scan of the ~70,000
    objects just made (~30-40 ms), while the freeze alone moves a list."""
    import gc
    if collect:
        gc.collect()
    gc.freeze()
    gc.enable()


def end_with_the_session(app, window) -> None:
    """The desktop session is ending (log-out, shut-down; on Windows the WM_QUERYENDSESSION that
    a process with a window gets instead of the console's events): the path SIGTERM takes.  The
    zero is on the wire and the port closed before the session manager hears back; the window
    quits just after (Qt asks that a program not exit inside commitDataRequest itself)."""
    from PySide6.QtCore import QTimer
    window.save_settings()
    window.shutdown()
    QTimer.singleShot(0, app.quit)


def stop_everything_when_suspended(window):
    """Ctrl-Z in the terminal that started the window (SIGTSTP, SIGTTIN, SIGTTOU): the exit
    guards have held the link at zero; here every pane's repeat and stream ends and the drive
    panel disarms, in the GUI thread and before the process stops, so that once continued (fg)
    nothing drives until the person arms the panel again.  The guards wait for it at most
    SUSPEND_WAIT_S: a GUI thread busy for longer stops with the link held at zero, and does
    this first thing when continued.  Returns the function that undoes it."""
    import threading

    from PySide6.QtCore import QObject, Signal, Slot

    from .link.safety import SUSPEND_WAIT_S, on_suspension
    from .session.outgoing import StopCause

    class Bridge(QObject):
        """Lives in the GUI thread; ``asked`` is emitted from the guards' thread (queued)."""
        asked = Signal()

        def __init__(self) -> None:
            super().__init__(window)
            self.done = threading.Event()
            self.asked.connect(self.stop)

        @Slot()
        def stop(self) -> None:
            try:
                window.stop_all(StopCause.SUSPENDED)  # every port's senders end
            finally:
                self.done.set()

    bridge = Bridge()

    def before(signum: int) -> None:
        bridge.done.clear()
        bridge.asked.emit()
        bridge.done.wait(SUSPEND_WAIT_S)

    return on_suspension(before=before)


PREWARM_MS = 1500


def prewarm_plots() -> None:
    """Import pyqtgraph once the window is up (see run_window), so the first look at the
    Plots or Path tab does not wait for it; a failure here is only a slower first Plots tab,
    and the import is tried again, with its error, when the tab is built.

    On the GUI thread, never on a helper: importing it creates shiboken types (pyqtgraph
    copies every QtGui/QtCore name, subclasses Qt classes), and shiboken keeps its per-type
    data in one unlocked map (PepType_SOTP, PySide 6.12, abi3 wheels) that the GUI thread
    reads without the GIL whenever Qt asks a Python-made object for its metaObject().  Done
    on a helper, it segfaulted the window about 1 run in 20: in a timer event
    (MetaObjectBuilder::update) while the helper was in PepType_SOTP, or at exit while the
    interpreter finalized around it.  The import is one stall of the GUI thread (~0.15 s on
    a quiet machine), 1.5 s after the window shows, instead of one at the first Plots tab."""
    try:
        import pyqtgraph  # noqa: F401
    except Exception:  # noqa: BLE001 - shown when the tab imports it for real
        pass


def close_down(app, window, timers, on_commit) -> None:
    """After the event loop has ended and the window has shut down (zero on the wire, link
    and watcher threads joined): take the rest apart in order, while Qt and the interpreter
    are both whole, rather than whenever the collector and PySide's exit hook get to it."""
    from PySide6.QtCore import QCoreApplication, QEvent

    for timer in timers:  # nothing new starts (the prewarm's import, a tick of the idle timer)
        timer.stop()
    # A Ctrl-C from now on ends the interpreter as usual, not through a finished window.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    for sig, slot in ((app.aboutToQuit, window.shutdown), (app.commitDataRequest, on_commit)):
        try:
            sig.disconnect(slot)
        except (RuntimeError, TypeError):  # never connected (a window that failed to start)
            pass
    window.hide()
    window.deleteLater()
    # Deferred deletes run outside an event loop only when asked for by name.
    QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)


def saved_session(name: str):
    """The session (session/profiles.Profile) the window saved as ``name``, read from its
    settings for the command line's ``--session``; ProfileError when there is none, and
    ImportError without PySide6 (QSettings is where the window keeps them)."""
    from PySide6.QtCore import QSettings

    from .session.profiles import ProfileBook
    return ProfileBook(QSettings(ORGANIZATION, APPLICATION)).get(name)


def run_window(port: str | None = None, lang: str | None = None,
               argv: list[str] | None = None, session: str | None = None,
               open_without_reset: bool | None = None) -> int:
    import gc

    # No collection while the window is built: everything made until it shows lives as long
    # as the window, and each automatic collection scanned it again (~0.1 s of the start, to
    # free almost nothing).  settle_memory freezes it and turns the collector back on before
    # the window shows; the finally below, if the window never got that far.
    gc.disable()
    try:
        return _run_window(port, lang, argv, session, open_without_reset)
    finally:
        gc.enable()


def _run_window(port: str | None, lang: str | None, argv: list[str] | None,
                session: str | None, open_without_reset: bool | None) -> int:
    from .ui.window_log import start_window_log

    # First, before Qt loads its platform plugin and before the exit guards chain onto the
    # exception hooks: without a console (pythonw, a desktop launcher, a windowed build) the
    # log file is the only place a failure can be read.
    start_window_log()

    from PySide6.QtCore import QSettings, QTimer
    from PySide6.QtWidgets import QApplication

    from . import url_schemes
    from .link import install_exit_guards
    from .ui.translation import LANGUAGES, Translations, system_language
    from .ui import startup_probe
    from .ui.main_window import MainWindow

    url_schemes.register()  # the port bar offers sim:// and opens replay://
    app = QApplication.instance() or QApplication(argv if argv is not None else sys.argv[:1])
    app.setOrganizationName(ORGANIZATION)
    app.setApplicationName(APPLICATION)
    app.setWindowIcon(window_icon())
    app.setDesktopFileName("wheeltec-assistant")  # Wayland docks match the window to its entry
    settings = QSettings()
    if session is not None:  # --session NAME: a name that is not saved is said before any window
        from .exit_status import BAD_INPUT
        from .session.profiles import ProfileBook
        book = ProfileBook(settings)
        if session not in book:
            print(f"wheeltec-assistant: error: {book.unknown(session)}", file=sys.stderr)
            return BAD_INPUT
    lang = lang or settings.value("ui/language") or system_language()
    # SIGTERM, SIGHUP (the terminal that started us closed), SIGQUIT, every other signal that
    # would end the process (link/safety.py), Windows' console events: the guards have closed
    # the link (zero on the wire); the window then quits, 128 + signum.
    from .exit_status import SIGNALLED
    install_exit_guards(on_terminate=lambda signum: app.exit(SIGNALLED + signum))
    # Ctrl-C in the terminal: quit through the window's close path (zero on the wire).  The
    # idle timer lets the interpreter run its signal handlers while Qt's loop is waiting.
    signal.signal(signal.SIGINT, lambda *_: app.quit())
    idle = QTimer(interval=200)
    idle.timeout.connect(lambda: None)
    idle.start()

    translations = Translations(app)
    lang = str(lang) if str(lang) in LANGUAGES else "en"
    translations.install(lang)
    window = MainWindow(settings, lang=lang, translations=translations)
    app.aboutToQuit.connect(window.shutdown)

    def on_commit(manager) -> None:
        end_with_the_session(app, window)

    app.commitDataRequest.connect(on_commit)
    forget_suspension = stop_everything_when_suspended(window)
    settle_memory(collect=False)
    startup_probe.install(window)  # bench/startup.py's, only when asked for
    if session is not None:
        window.sessions.load(session)
    window.show()
    if open_without_reset is not None:  # --no-reset / --reset-on-open
        window.port_bar.set_open_without_reset(open_without_reset)
    if port:
        window.port_bar.select_url(port)
        try:
            window.open_port(window.port_bar.line_settings(), window.port_bar.reconnect_enabled())
        except ValueError as e:
            window.statusBar().showMessage(str(e), 10000)
    # pyqtgraph is left out of the start and imported once the window is up (prewarm_plots).
    prewarm = QTimer(singleShot=True, interval=PREWARM_MS)
    prewarm.timeout.connect(prewarm_plots)
    prewarm.start()
    code = app.exec()
    forget_suspension()
    try:
        window.save_settings()
    finally:
        window.shutdown()
        close_down(app, window, (idle, prewarm), on_commit)
    return code
