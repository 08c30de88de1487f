"""Exit guards: however the program ends — normal exit, Ctrl-C, SIGTERM, the terminal closed
(SIGHUP), SIGQUIT, Windows closing the console or ending the session, an unhandled exception in
any thread — every open link sends zero velocity first.  Most WHEELTEC firmware keeps executing
the last command for ever, so this is the last line of defence.

Every termination takes one path: the links are closed at once (each loop's way out sends the
zero), then the program exits with 128 + the signal's number.
"""
from __future__ import annotations

import atexit
import signal
import socket
import sys
import threading
import time
from typing import Callable

from ..exit_status import SIGNALLED
from .core import live_links, stop_all_links

_installed = False
STOP_WAIT_S = 1.5  # how long a termination waits for the links to stop before the program goes on
# The signals that mean "end now": the terminal that started us went away (SIGHUP), Ctrl-\
# (SIGQUIT), Ctrl-Break on Windows (SIGBREAK), a service manager or kill (SIGTERM).  Windows
# has only SIGTERM and SIGBREAK of them.
TERMINATION_SIGNALS: tuple[int, ...] = tuple(
    getattr(signal, name) for name in ("SIGTERM", "SIGHUP", "SIGQUIT", "SIGBREAK")
    if hasattr(signal, name))
# Windows console events (wincon.h).  Ctrl-Break also arrives as SIGBREAK; close, log-off and
# shut-down arrive only here.  A process that loads user32 (the window) is not sent log-off
# and shut-down: Qt's commitDataRequest brings those (app.py).
CTRL_BREAK_EVENT, CTRL_CLOSE_EVENT, CTRL_LOGOFF_EVENT, CTRL_SHUTDOWN_EVENT = 1, 2, 5, 6
CONSOLE_EVENTS = (CTRL_BREAK_EVENT, CTRL_CLOSE_EVENT, CTRL_LOGOFF_EVENT, CTRL_SHUTDOWN_EVENT)

_terminating: int | None = None  # the signal being handled; a second one changes nothing
_wakeup: socket.socket | None = None  # where the interpreter writes each signal's number (kept open)
_console_handler = None  # the ctypes callback, kept referenced while Windows may call it


class Terminated(SystemExit):
    """A termination signal, raised in the thread that runs a link's loop (the main thread of
    ``send`` and ``monitor``): the loop's way out sends zero at once, and the command can catch
    it to report before the program exits with ``128 + signum``."""

    def __init__(self, signum: int) -> None:
        super().__init__(SIGNALLED + signum)
        self.signum = signum


def raise_if_terminated() -> None:
    """For a command whose loop ran in the main thread: a signal that came while the loop was
    already on its way out did not interrupt it (that could have cut its zero short); it is
    raised here, once the loop has returned."""
    if _terminating is not None:
        raise Terminated(_terminating)


def signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def _stop_everything_moving() -> None:
    for link in live_links():
        try:
            link.stop_motion()
        except Exception:  # a guard must never raise from inside another failure
            pass


def _close_links_elsewhere(timeout: float = STOP_WAIT_S, thread: int | None = None) -> None:
    """Close every link whose loop does not run in ``thread`` (default: the main thread) and
    wait up to ``timeout`` for their zeros.  Never call this from a signal handler: it takes
    Events' locks, which the interrupted code may hold (commit 17b213b)."""
    if thread is None:
        thread = threading.main_thread().ident
    links = [link for link in live_links() if link.loop_thread != thread]
    for link in links:
        try:
            link.close()  # lock-free for the command lock: the way out sends the zero
        except Exception:
            pass
    end = time.monotonic() + timeout
    for link in links:
        while link.running and time.monotonic() < end:
            time.sleep(0.002)


def _watch_signals(sock: socket.socket) -> None:
    """A thread: the interpreter writes each signal's number to ``sock`` from its C handler,
    whatever the main thread is doing (Qt's event loop, a long paint, holding a lock).  The
    links on other threads are closed from here at once; the main thread's Python handler,
    whenever it gets to run, does the exit."""
    while True:
        try:
            data = sock.recv(64)
        except OSError:
            return
        if not data:
            return
        if any(b in TERMINATION_SIGNALS for b in data):
            try:
                _close_links_elsewhere()
            except Exception:
                pass


def _start_signal_watcher() -> None:
    """Main thread only (set_wakeup_fd).  Leaves a wakeup fd someone else set alone."""
    global _wakeup
    try:
        reader, writer = socket.socketpair()
        writer.setblocking(False)
        previous = signal.set_wakeup_fd(writer.fileno(), warn_on_full_buffer=False)
    except (OSError, ValueError, AttributeError):
        return
    if previous != -1:
        signal.set_wakeup_fd(previous)
        reader.close()
        writer.close()
        return
    _wakeup = writer
    threading.Thread(target=_watch_signals, args=(reader,), name="exit guard signals",
                     daemon=True).start()


def _on_console_event(event: int) -> bool:
    """Windows calls this in a thread of its own.  Close, log-off and shut-down: the links are
    closed from here (not the main thread, so no lock of its can be in the way), the main
    thread is sent the SIGTERM path, and Windows is held off until the zeros are out (it ends
    the process when this returns).  Ctrl-Break: the same, then passed on, so that it arrives
    as SIGBREAK too."""
    if event not in CONSOLE_EVENTS:
        return False
    try:
        import _thread
        if event != CTRL_BREAK_EVENT:
            # First: a loop in the main thread that the close below wakes then meets the
            # signal's handler while it still serves, and unwinds with its zero.
            _thread.interrupt_main(signal.SIGTERM)
        _close_links_elsewhere(thread=threading.get_ident())  # every link; waits for the zeros
    except Exception:  # an exception here would only be printed by ctypes, and lose the rest
        pass
    return event != CTRL_BREAK_EVENT


def _install_console_handler() -> None:
    global _console_handler
    if sys.platform != "win32":
        return
    import ctypes
    from ctypes import wintypes
    handler_type = ctypes.WINFUNCTYPE(wintypes.BOOL, wintypes.DWORD)
    _console_handler = handler_type(_on_console_event)
    ctypes.windll.kernel32.SetConsoleCtrlHandler(_console_handler, True)


def install_exit_guards(on_terminate: Callable[[int], None] | None = None) -> None:
    """Install once per process.  ``on_terminate(signum)`` replaces the default reaction to a
    termination signal (raising ``Terminated``, a SystemExit, in the main thread), e.g. to quit
    a Qt event loop; either way the links have been told to stop and close first."""
    global _installed
    if _installed:
        return
    _installed = True
    atexit.register(stop_all_links)

    previous_hook = sys.excepthook

    def excepthook(kind, value, tb):
        # An unhandled exception in the window does not end a Qt program: stop the robot and
        # let the user decide; a command line program ends and its link closes with zero.
        _stop_everything_moving()
        previous_hook(kind, value, tb)

    sys.excepthook = excepthook

    previous_thread_hook = threading.excepthook

    def thread_excepthook(args):
        _stop_everything_moving()
        previous_thread_hook(args)

    threading.excepthook = thread_excepthook

    try:
        _install_console_handler()
    except Exception:  # no console, or no kernel32: the signals below still hold
        pass

    if threading.current_thread() is not threading.main_thread():
        return

    def on_termination(signum, frame):
        # The handler runs in the main thread between two bytecodes, possibly inside a lock
        # that stopping a link takes (its command lock, an Event's): taken here, that hung the
        # program with the robot still driving (17b213b).  So nothing here takes a lock.
        global _terminating
        if _terminating is not None:
            return  # on the way out already: a second signal must not cut the zero short
        _terminating = signum
        here = threading.get_ident()
        mine = [link for link in live_links() if link.loop_thread == here]
        if mine:
            # The loop runs in this thread (send, monitor).  Any other link is the watcher's
            # and then the atexit guard's: starting a thread here takes threading's own lock.
            if all(link.serving for link in mine):
                raise Terminated(signum)  # unwinding the loop sends its zero now
            return  # its way out, zero included, is under way: the command asks afterwards
        # The window: its links run on their own threads (the watcher has closed them already
        # when it could run); a helper closes them and this waits for their zeros.
        helper = threading.Thread(target=_close_links_elsewhere, name="exit guard", daemon=True)
        helper.start()
        helper.join(STOP_WAIT_S)
        if on_terminate is not None:
            on_terminate(signum)
        else:
            raise Terminated(signum)

    installed = False
    for signum in TERMINATION_SIGNALS:
        # An ignored signal stays ignored: ``nohup`` asked for the drive to outlive the terminal.
        if signal.getsignal(signum) == signal.SIG_IGN:
            continue
        signal.signal(signum, on_termination)
        installed = True
    if installed:
        _start_signal_watcher()
