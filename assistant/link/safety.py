"""Exit guards: however the program ends — normal exit, Ctrl-C, SIGTERM, the terminal closed
(SIGHUP), SIGQUIT, any other signal whose default action ends the process, Windows closing the
console or ending the session, an unhandled exception in any thread — every open link sends
zero velocity first.  Most WHEELTEC firmware keeps executing the last command for ever, so this
is the last line of defence.  And however it is suspended (Ctrl-Z: SIGTSTP; SIGTTIN, SIGTTOU)
the zero is on the wire before it stops, and nothing drives when it is continued.

Every termination takes one path: the links are closed at once (each loop's way out sends the
zero), then the program exits with 128 + the signal's number.  Every suspension takes another:
each link is held at zero (``Link.hold``), the commands' hooks run (``on_suspension``), the
process stops with the signal's own default action, and once continued the links are
released (at zero) and the hooks' ``after`` run.
"""
from __future__ import annotations

import atexit
import os
import select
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
SUSPEND_WAIT_S = 1.5  # how long a suspension waits for the zeros (and the window) before it stops


def _signals(*names: str) -> tuple[int, ...]:
    """The ones of ``names`` this platform has (Windows has few), each number once (SIGIO and
    SIGPOLL are one signal on Linux)."""
    return tuple(dict.fromkeys(getattr(signal, n) for n in names if hasattr(signal, n)))


def _realtime_signals() -> tuple[int, ...]:
    """SIGRTMIN..SIGRTMAX (Linux): their default action ends the process too."""
    low, high = getattr(signal, "SIGRTMIN", None), getattr(signal, "SIGRTMAX", None)
    return tuple(range(low, high + 1)) if low is not None and high is not None else ()


# Every signal, in one table, by what it does to a program that may be driving (signal(7)).
#
# TERMINATION_SIGNALS: the default action ends the process, so each takes the zero path and the
# program exits with 128 + its number.  The terminal that started us went away (SIGHUP), Ctrl-\
# (SIGQUIT), Ctrl-Break on Windows (SIGBREAK), a service manager or kill (SIGTERM); and every
# other one a person, a script or a limit can send: kill -USR1/-USR2, timers and profilers
# nobody here set (SIGALRM, SIGVTALRM, SIGPROF), ``ulimit -t`` (SIGXCPU), kill -ABRT, a UPS
# daemon (SIGPWR), SIGIO/SIGPOLL, SIGSTKFLT, SIGSYS, SIGTRAP, SIGEMT, SIGLOST and the real-time
# signals.  Windows has only SIGTERM, SIGBREAK and SIGABRT of them.
TERMINATION_SIGNALS: tuple[int, ...] = _signals(
    "SIGTERM", "SIGHUP", "SIGQUIT", "SIGBREAK", "SIGUSR1", "SIGUSR2", "SIGALRM", "SIGVTALRM",
    "SIGPROF", "SIGXCPU", "SIGABRT", "SIGPWR", "SIGIO", "SIGPOLL", "SIGSTKFLT", "SIGSYS",
    "SIGTRAP", "SIGEMT", "SIGLOST") + _realtime_signals()
# SUSPEND_SIGNALS: the default action stops the process (Ctrl-Z; a background job reading or
# writing its terminal): zero on the wire first, then the stop the shell expects.
SUSPEND_SIGNALS: tuple[int, ...] = _signals("SIGTSTP", "SIGTTIN", "SIGTTOU")
# Left as they are, on purpose:
#   SIGINT                  Ctrl-C: KeyboardInterrupt in a command (its loop's way out sends the
#                           zero), the window's own quit (app.py).
#   SIGKILL, SIGSTOP        cannot be caught: the README's safety section says what then.
#   SIGSEGV, SIGBUS,        a real fault: a handler that returns runs the faulting instruction
#   SIGILL, SIGFPE          again, for ever; faulthandler reports them (the window's log).
#   SIGPIPE, SIGXFSZ        ignored by Python from the start: a closed pipe is an EPIPE write
#                           error (``monitor | head`` ends quietly, zero sent), a file past
#                           ``ulimit -f`` an EFBIG one (the recording fails and says so).
#   SIGCHLD, SIGURG, SIGWINCH, SIGCONT   their default action ends nothing.
# Windows console events (wincon.h).  Ctrl-Break also arrives as SIGBREAK; close, log-off and
# shut-down arrive only here.  A process that loads user32 (the window) is not sent log-off
# and shut-down: Qt's commitDataRequest brings those (app.py).
CTRL_BREAK_EVENT, CTRL_CLOSE_EVENT, CTRL_LOGOFF_EVENT, CTRL_SHUTDOWN_EVENT = 1, 2, 5, 6
CONSOLE_EVENTS = (CTRL_BREAK_EVENT, CTRL_CLOSE_EVENT, CTRL_LOGOFF_EVENT, CTRL_SHUTDOWN_EVENT)

_terminating: int | None = None  # the signal being handled; a second one changes nothing
_wakeup: socket.socket | None = None  # where the interpreter writes each signal's number (kept open)
_console_handler = None  # the ctypes callback, kept referenced while Windows may call it
_watching = False  # the signal watcher thread runs (else a suspension starts a helper)
_handled: dict[int, str] = {}  # the signals the guards took over: "terminate" or "suspend"
# A suspension in progress: the signal the main thread is to stop with now that the zeros are
# out (set by the thread doing the suspension), and whether it has stopped and been continued
# (set by the main thread's handler).  Plain values: the handler takes no lock.
_suspending = False
_stop_with: int | None = None
_continued = False
_suspension_hooks: list[tuple[Callable[[int], None] | None, Callable[[int], None] | None]] = []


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


def on_suspension(before: Callable[[int], None] | None = None,
                  after: Callable[[int], None] | None = None) -> Callable[[], None]:
    """Hooks of a suspension (SIGTSTP, SIGTTIN, SIGTTOU), called with the signal's number in
    a thread that is not the main thread: ``before`` once every link is held at zero and before
    the process stops (end what would drive again: a check, the window's panes; it may wait, up
    to SUSPEND_WAIT_S), ``after`` once it has been continued and the links released.  Returns
    the function that removes them."""
    entry = (before, after)
    _suspension_hooks.append(entry)

    def remove() -> None:
        if entry in _suspension_hooks:
            _suspension_hooks.remove(entry)

    return remove


def _run_hooks(which: int, signum: int) -> None:
    for hooks in list(_suspension_hooks):
        hook = hooks[which]
        if hook is not None:
            try:
                hook(signum)
            except Exception:  # a hook must not keep the zero off the wire or the stop away
                pass


def _suspend(signum: int, sock: socket.socket | None = None) -> None:
    """Not the main thread (the watcher, or a helper): hold every link at zero and wait for the
    zeros, run the hooks, have the main thread stop the process, and once it is continued,
    release the links.  Termination signals that come meanwhile still close the links."""
    global _suspending, _stop_with, _continued
    held = []
    try:
        for link in live_links():
            try:
                held.append((link, link.hold()))
            except Exception:
                pass
        _run_hooks(0, signum)
        end = time.monotonic() + SUSPEND_WAIT_S
        while time.monotonic() < end and not all(link.held(t) for link, t in held):
            time.sleep(0.002)
        _continued = False
        _stop_with = signum
        import _thread
        _thread.interrupt_main(signum)  # its handler stops the process (signal.signal: main only)
        main = threading.main_thread().ident
        while not _continued and _terminating is None:
            for link in live_links():
                if link.loop_thread == main:
                    link.retry_now()  # a loop waiting in select() lets the handler run
            _wait_on(sock, 0.01)
    finally:
        _stop_with = None
        for link, _ in held:  # whatever happened: a link must not stay mute for good
            try:
                link.release()
            except Exception:
                pass
        _suspending = False
    _run_hooks(1, signum)


def _wait_on(sock: socket.socket | None, seconds: float) -> None:
    """Sleep, or read the signals that come meanwhile: a termination closes the links still."""
    if sock is None:
        time.sleep(seconds)
        return
    try:
        if select.select([sock], [], [], seconds)[0] and _is_termination(sock.recv(64)):
            _close_links_elsewhere()
    except (OSError, ValueError):
        time.sleep(seconds)


def _is_termination(data: bytes) -> bool:
    return any(_handled.get(b) == "terminate" for b in data)


def _stop_process(signum: int) -> None:
    """Main thread, in the signal's handler: stop as the signal's default action does (the
    shell sees SIGTSTP, SIGTTIN or SIGTTOU, as it expects), and carry on when continued.  An
    orphaned process group is not stopped by the kernel (nobody could continue it): then this
    returns at once."""
    previous = signal.signal(signum, signal.SIG_DFL)
    try:
        os.kill(os.getpid(), signum)  # returns once the process is continued (SIGCONT)
    finally:
        signal.signal(signum, previous)


def _watch_signals(sock: socket.socket) -> None:
    """A thread: the interpreter writes each signal's number to ``sock`` from its C handler,
    whatever the main thread is doing (Qt's event loop, a long paint, holding a lock).  The
    links on other threads are closed from here at once; the main thread's Python handler,
    whenever it gets to run, does the exit.  A suspension is run from here."""
    global _suspending
    while True:
        try:
            data = sock.recv(64)
        except OSError:
            return
        if not data:
            return
        if _is_termination(data):
            try:
                _close_links_elsewhere()
            except Exception:
                pass
            continue  # on the way out: a suspension now would only delay the exit
        suspend = next((b for b in data if _handled.get(b) == "suspend"), None)
        if suspend is not None and _terminating is None and not _suspending:
            _suspending = True
            try:
                _suspend(suspend, sock)
            except Exception:
                pass


def _start_signal_watcher() -> None:
    """Main thread only (set_wakeup_fd).  Leaves a wakeup fd someone else set alone."""
    global _wakeup, _watching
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
    _watching = True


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

    def on_suspension_signal(signum, frame):
        # Ctrl-Z.  Lock-free like the handler above: the watcher thread holds the links at zero
        # and then has this run again (interrupt_main) to stop the process, in the main thread,
        # as signal.signal requires.
        global _suspending, _stop_with, _continued
        if _terminating is not None:
            _continued = True  # on the way out: no stop; whoever suspends gives up waiting
            return
        stop_with = _stop_with
        if stop_with is not None:
            _stop_with = None
            try:
                _stop_process(stop_with)
            finally:
                _continued = True
            return
        if not _watching and not _suspending:
            # No watcher thread (another wakeup fd was set): a helper does its part.
            _suspending = True
            threading.Thread(target=_suspend, args=(signum,), name="exit guard suspend",
                             daemon=True).start()

    table = [(s, "terminate", on_termination) for s in TERMINATION_SIGNALS]
    table += [(s, "suspend", on_suspension_signal) for s in SUSPEND_SIGNALS]
    for signum, kind, handler in table:
        if _take_over(signum):
            signal.signal(signum, handler)
            _handled[signum] = kind
    _keep_faulthandler_first()
    if _handled:
        _start_signal_watcher()


def _take_over(signum: int) -> bool:
    """Whether the guards handle ``signum``: not when it is ignored (``nohup`` asked for the
    drive to outlive the terminal), nor when someone installed a Python handler of their own
    (pytest-timeout's SIGALRM, a profiler's SIGPROF): that handler decides.  Nor SIGABRT while
    faulthandler has it and is not the window's log's (_keep_faulthandler_first)."""
    try:
        current = signal.getsignal(signum)
    except (OSError, ValueError):
        return False
    if current == signal.SIG_IGN or callable(current):
        return False
    if signum == getattr(signal, "SIGABRT", None):
        import faulthandler
        return not faulthandler.is_enabled() or _log_fault_file() is not None
    return True


def _log_fault_file():
    """The crash file faulthandler writes to in a window with no console (logfile.py), if any."""
    logfile = sys.modules.get(__package__.rpartition(".")[0] + ".logfile")
    return getattr(logfile, "_fault_file", None)


def _keep_faulthandler_first() -> None:
    """The window's crash file keeps SIGABRT (a qFatal's abort()): faulthandler is enabled
    again after our handler, so that it writes its report first and then passes the signal on
    to ours (it re-raises it with the handler it found), which puts zero on the wire."""
    import faulthandler
    abort = getattr(signal, "SIGABRT", None)
    fault_file = _log_fault_file()
    if abort is None or fault_file is None or not faulthandler.is_enabled():
        return
    if _handled.get(abort) != "terminate":
        return
    handler = signal.getsignal(abort)
    faulthandler.disable()  # puts back the handlers it found (the default ones)
    signal.signal(abort, handler)
    faulthandler.enable(fault_file)
