"""The exit statuses of every command, in one place (the README's "Exit statuses" table says
the same): a script or a production line reads the number, so each one means one thing in
every command.  Imports nothing, so any layer may use it.
"""
from __future__ import annotations

OK = 0
# verify: a check failed (the chassis is not good).  Python itself also exits 1 after an
# unhandled exception, with a traceback: that is a bug to report, never a verdict.
CHECK_FAILED = 1  # also doctor's: no chassis port is usable yet (its findings say why)
# Bad input: an argument, a file or a path the command cannot use, said before anything is
# sent or written (a report or recording path that cannot be written is refused before the
# first motion); a capture that is damaged or ends inside a record (decode, export, replay://).
BAD_INPUT = 2
PORT = 3  # the port could not be opened, or went away while the command needed it
# Writing failed part-way: standard output, a --record capture or a --log text log, a report,
# an export (a full disk, an I/O error); what could be written before is kept.
OUTPUT_FAILED = 4
INTERRUPTED = 130  # Ctrl-C cut the work short (send, verify); zero was sent
SIGNALLED = 128  # + N: ended by signal N (SIGTERM 143, SIGHUP 129, SIGQUIT 131); zero was sent


class OutputFailed(Exception):
    """Writing failed part-way: the command line prints ``str()`` as one line and exits with
    OUTPUT_FAILED.  Not an OSError on purpose (a link takes an OSError for a lost port)."""


def open_failed(failure: str) -> int:
    """The status for a port that could not be opened (``LinkStatus.failure``): a URL that is
    wrong in itself (``sim://nope``, ``replay://`` of a missing file) is bad input; a device
    that is missing, busy or refused is the port's."""
    return BAD_INPUT if failure == "url" else PORT
