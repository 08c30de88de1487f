"""The protocol core and the command line work where Qt cannot even be imported."""
from __future__ import annotations

import ast
import pathlib
import subprocess
import sys

import assistant

BLOCKER = """
import sys
class Blocked:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in ('PySide6', 'shiboken6', 'PyQt5', 'PyQt6', 'pyqtgraph'):
            raise ImportError('blocked by the test: ' + name)
sys.meta_path.insert(0, Blocked())
"""


def run_with_qt_blocked(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter where importing Qt or pyqtgraph fails."""
    return subprocess.run([sys.executable, "-c", BLOCKER + code], capture_output=True,
                          text=True, timeout=60)


def test_protocol_and_cli_import_and_run_with_pyside6_unimportable():
    result = run_with_qt_blocked("""
import assistant.protocol, assistant.sim, assistant.cli, assistant.capture
import assistant.capture.export, assistant.capture.cli, assistant.capture.protocol_replay
import assistant.verify, assistant.verify.cli
import assistant.doctor, assistant.doctor.cli, assistant.doctor.render
import assistant.tee, assistant.tee.cli
import assistant.link, assistant.link.core, assistant.link.line, assistant.link.ports
import assistant.link.safety, assistant.link.exclusive, assistant.link.lockfile
import assistant.session, assistant.session.drive, assistant.session.outgoing, assistant.session.modes
import assistant.traffic, assistant.chassis_models, assistant.url_schemes, assistant.logfile
import assistant.sim.serve, assistant.sim.cli, assistant.sim.pty_clients
import assistant.wireshark, assistant.wireshark.cli, assistant.wireshark.generate
from assistant.cli import main
assert main(['decode', '--json', '7B0000000064000000001F7D', '--commands']) == 0
assert not any(m.split('.')[0] in ('PySide6', 'shiboken6') for m in sys.modules)
print('qt-free')
""")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().endswith("qt-free")


def test_no_module_of_the_protocol_package_names_qt():
    root = pathlib.Path(assistant.__file__).parent
    files = sorted((root / "protocol").glob("*.py")) + sorted((root / "capture").glob("*.py")) \
        + sorted((root / "verify").glob("*.py")) + sorted((root / "doctor").glob("*.py")) \
        + sorted((root / "tee").glob("*.py")) + sorted((root / "wireshark").glob("*.py")) \
        + [root / "cli.py"]
    assert len(files) > 3
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                assert not name.startswith(("PySide", "PyQt", "shiboken", "pyqtgraph")), \
                    f"{path.name} imports {name}"
