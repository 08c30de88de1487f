"""The entry script of the PyInstaller build: the same ``main`` as the ``wheeltec-assistant``
command, so no sub-command opens the window and ``wheeltec-assistant.exe udev-rule`` still
works from a console build."""
import sys

from assistant.cli import main

if __name__ == "__main__":
    if sys.stdout is None or sys.stderr is None:
        # A windowed build has no console: a sub-command's output and errors go to the log
        # file instead of failing on a None stream (the window sets the same log up anyway).
        from assistant.logfile import setup_logging
        try:
            setup_logging()
        except OSError:
            pass
    sys.exit(main())
