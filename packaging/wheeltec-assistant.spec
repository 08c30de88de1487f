# PyInstaller spec: a windowed build of the WHEELTEC Serial Assistant (no console window; the
# log goes to %LOCALAPPDATA%\WHEELTEC Serial Assistant\logs).  Build from the repository root:
#
#     pip install pyinstaller && pyinstaller packaging/wheeltec-assistant.spec
#
# The result is dist/WHEELTEC Serial Assistant/ (one folder: starts faster than --onefile,
# which unpacks ~100 MB of Qt to a temporary directory on every start).  See packaging/README.md.
import glob
import os

from PyInstaller.utils.hooks import collect_submodules

ROOT = os.path.dirname(SPECPATH)  # noqa: F821 (SPECPATH is defined by PyInstaller)
PACKAGE = os.path.join(ROOT, "assistant")
NAME = "WHEELTEC Serial Assistant"


def files(pattern, dest):
    """(source, destination folder) pairs for the bundle; the destination mirrors the
    package so that importlib.resources finds the files as it does in an installed wheel."""
    return [(path, dest) for path in sorted(glob.glob(os.path.join(PACKAGE, pattern)))]


resources = (files("resources/*.rules", "assistant/resources")
             + files("resources/*.desktop", "assistant/resources")
             + files("resources/icons/*", "assistant/resources/icons")
             + files("wireshark/*.lua", "assistant/wireshark"))  # wireshark-plugin prints it
translations = files("translations/*.qm", "assistant/translations")
if not translations:
    print(f"WARNING: no assistant/translations/*.qm: '{NAME}' will only speak English "
          "(build the translations first)")

hiddenimports = (
    # pyserial imports a URL scheme's handler by name only when such a URL is opened
    # (serial.serial_for_url -> importlib.import_module("<package>.protocol_<scheme>")), so
    # the analysis cannot see them: sim:// and replay:// are ours (assistant/url_schemes.py),
    # socket://, loop://, rfc2217:// pyserial's.
    ["assistant.sim.protocol_sim", "assistant.capture.protocol_replay"]
    + collect_submodules("serial.urlhandler")
    # pyqtgraph picks its Qt binding at run time and keeps colour maps as data files; the hook
    # in pyinstaller-hooks-contrib (installed with PyInstaller) collects those and the
    # multiprocess bootstrap.  Our own modules import pyqtgraph statically.
)

a = Analysis(  # noqa: F821
    [os.path.join(SPECPATH, "wheeltec_assistant_main.py")],  # noqa: F821
    pathex=[ROOT],
    datas=resources + translations,
    hiddenimports=hiddenimports,
    # One Qt binding only: PyInstaller refuses to bundle two, and pyqtgraph would find any
    # other one installed on the build machine.
    excludes=["PyQt5", "PyQt6", "PySide2", "tkinter", "matplotlib", "IPython"],
    noarchive=False,
)
pyz = PYZ(a.pure)  # noqa: F821
exe = EXE(  # noqa: F821
    pyz,
    a.scripts,
    [],
    exclude_binaries=True,
    name=NAME,
    console=False,  # windowed: pythonw-like, sys.stdout/sys.stderr are None (see assistant/logfile.py)
    icon=os.path.join(SPECPATH, "wheeltec-assistant.ico"),  # noqa: F821
    upx=False,  # UPX-packed Qt DLLs trip antivirus scanners and save little
)
coll = COLLECT(exe, a.binaries, a.datas, name=NAME, upx=False)  # noqa: F821
