"""Shims for the gaps of Wine 8 that the Windows CPython meets: installed by check.sh into the
Wine prefix's site-packages only, never part of the program.  Each one names the gap; on a
real Windows machine none of them is needed (and this file is not there)."""
import os
import sys

# The embeddable CPython starts isolated (as -I) because of the python312._pth that check.sh
# gives it (the only way it has to put site-packages on its path): PYTHON* variables are
# ignored.  A Windows Python from python.org honours them, and the suite's child processes
# rely on two: PYTHONPATH (a copy of the package to import instead, tests/test_new_frame_type)
# and PYTHONIOENCODING (UTF-8 into a pipe).  Both are put back here, as Python itself reads
# them.  (check.sh passes neither in from Linux: a Windows program sets them for its child.)
if sys.flags.ignore_environment:
    _paths = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    sys.path[0:0] = [p for p in _paths if p not in sys.path]
    _encoding, _, _errors = os.environ.get("PYTHONIOENCODING", "").partition(":")
    if _encoding or _errors:
        for _stream in (sys.stdin, sys.stdout, sys.stderr):
            if hasattr(_stream, "reconfigure"):
                # stderr keeps its own errors handler (backslashreplace), as in Python's startup
                _stream.reconfigure(encoding=_encoding or None,
                                    errors=(_errors or None) if _stream is not sys.stderr else None)

# Wine drops every variable named QT_* on its way from Linux into a Windows program, so
# check.sh passes them as WINEQT_* (WINEQT_QPA_PLATFORM=offscreen) and they are put back here.
# A Windows child started by a Windows program keeps its QT_* (that is Windows to Windows).
for _name, _value in list(os.environ.items()):
    if _name.upper().startswith("WINEQT_"):
        os.environ.setdefault(_name[len("WINE"):], _value)

# Wine has no CopyFile2 (kernel32): shutil.copy2 (and so pip install of a source tree) fails
# with "not implemented" unless Python falls back to its own copy, which it does without it.
try:
    import _winapi
    if hasattr(_winapi, "CopyFile2"):
        del _winapi.CopyFile2
except ImportError:
    pass


def _cfgmgr32_shim() -> None:
    """Wine's cfgmgr32.dll has no CM_MapCrToWin32Err, which pyserial's port listing binds at
    import (serial.tools.list_ports_windows): without a stand-in, importing it fails with an
    AttributeError.  The stand-in returns the caller's default error, as Windows does for a
    code it has no mapping for."""
    import ctypes

    def cm_map_cr_to_win32_err(code, default):
        return getattr(default, "value", default)

    loader = getattr(ctypes, "windll", None)
    if loader is None:
        return
    load = loader.LoadLibrary

    def load_library(name, *args, **kwargs):
        library = load(name, *args, **kwargs)
        if os.path.basename(str(name)).lower().startswith("cfgmgr32"):
            try:
                library.CM_MapCrToWin32Err
            except AttributeError:
                library.CM_MapCrToWin32Err = cm_map_cr_to_win32_err
        return library

    loader.LoadLibrary = load_library


_cfgmgr32_shim()
