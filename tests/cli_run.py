"""The command line run in this process, as the tests that read its output want it."""
from __future__ import annotations

import io
import sys

from assistant.cli import main


def run_cli(*argv: str) -> tuple[int, str, str]:
    """main() with ``argv``: (exit status, stdout, stderr).  An exception that escapes main()
    fails the test (it would be a traceback for the user)."""
    out, err = io.StringIO(), io.StringIO()
    old, sys.stderr = sys.stderr, err
    try:
        code = main(list(argv), out=out)
    finally:
        sys.stderr = old
    return code, out.getvalue(), err.getvalue()
