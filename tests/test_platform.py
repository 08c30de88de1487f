"""What the assistant ships for Ubuntu and Windows desktops: the udev rule, the desktop entry
and icons, the log file of a window without a console, and the PyInstaller spec."""
from __future__ import annotations

import ast
import configparser
import fnmatch
import io
import os
import pathlib
import re
import shutil
import struct
import subprocess
import sys
import textwrap
from importlib import resources as importlib_resources

import pytest

from assistant import resources
from assistant.cli import main

ROOT = pathlib.Path(__file__).resolve().parent.parent
PACKAGE_RESOURCES = ROOT / "assistant" / "resources"
SPEC = ROOT / "packaging" / "wheeltec-assistant.spec"
ICO = ROOT / "packaging" / "wheeltec-assistant.ico"

# protocol.md, "Link": the bridges WHEELTEC boards carry (written out here, not imported).
ADAPTERS = {"CH9102": ("1a86", "55d4"), "CH343": ("1a86", "55d3"), "CH340": ("1a86", "7523"),
            "CP2102": ("10c4", "ea60")}


def _entry_point() -> list[str]:
    exe = shutil.which("wheeltec-assistant", path=os.path.dirname(sys.executable))
    return [exe] if exe else [sys.executable, "-m", "assistant"]


def _rule_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]


# -- the udev rule --------------------------------------------------------------------------------

def test_udev_rule_gives_each_of_the_four_adapters_the_controller_link():
    out = io.StringIO()
    assert main(["udev-rule"], out=out) == 0
    lines = _rule_lines(out.getvalue())
    assert len(lines) == len(ADAPTERS)
    for chip, (vid, pid) in ADAPTERS.items():
        line = next((x for x in lines if f'ATTRS{{idVendor}}=="{vid}"' in x
                     and f'ATTRS{{idProduct}}=="{pid}"' in x), None)
        assert line is not None, f"no rule for the {chip} ({vid}:{pid})"
        assert 'SUBSYSTEM=="tty"' in line and 'SYMLINK+="wheeltec_controller"' in line
        assert 'GROUP="dialout"' in line and 'MODE="0660"' in line
    text = out.getvalue()
    assert "sudo udevadm control --reload-rules && sudo udevadm trigger" in text
    assert "/etc/udev/rules.d/" in text


def test_the_rule_covers_exactly_the_adapters_the_port_list_marks():
    from assistant.link.ports import CHASSIS_ADAPTERS, CONTROLLER_LINK
    pairs = set(re.findall(r'idVendor}=="([0-9a-f]{4})", ATTRS{idProduct}=="([0-9a-f]{4})"',
                           resources.udev_rule()))
    assert pairs == {(f"{v:04x}", f"{p:04x}") for v, p in CHASSIS_ADAPTERS}
    assert CONTROLLER_LINK == "/dev/" + re.search(r'SYMLINK\+="([^"]+)"', resources.udev_rule())[1]


def test_the_installed_command_prints_the_rule_for_tee():
    result = subprocess.run(_entry_point() + ["udev-rule"], capture_output=True, timeout=60)
    assert result.returncode == 0 and result.stderr == b""
    # (text output on Windows ends its lines with CRLF; the rule is for Linux anyway)
    assert result.stdout.decode("utf-8").replace(os.linesep, "\n") == (
        PACKAGE_RESOURCES / resources.UDEV_RULE).read_text(encoding="utf-8")


def test_the_rule_is_package_data_and_the_only_copy():
    shipped = importlib_resources.files("assistant.resources").joinpath("99-wheeltec.rules")
    assert shipped.is_file()
    assert "wheeltec_controller" in shipped.read_text(encoding="utf-8")
    skip = {".git", ".venv", ".ci-venv", "build", "dist", "node_modules"}
    copies = [p for p in ROOT.rglob("*.rules") if not skip & set(p.relative_to(ROOT).parts)]
    for copy in copies:  # a second copy anywhere must be the same text
        assert copy.read_bytes() == shipped.read_bytes(), f"{copy} differs from the package's rule"


def test_every_shipped_resource_is_declared_as_package_data():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"]["package-data"]["assistant.resources"]
    files = [p.relative_to(PACKAGE_RESOURCES).as_posix() for p in PACKAGE_RESOURCES.rglob("*")
             if p.is_file() and p.suffix not in (".py", ".pyc")]
    assert len(files) >= 8
    for name in files:
        assert any(fnmatch.fnmatch(name, pat) for pat in patterns), f"{name} would not be in a wheel"


# -- the desktop entry and the icon ---------------------------------------------------------------

def _desktop(text: str) -> configparser.SectionProxy:
    parser = configparser.ConfigParser(interpolation=None, strict=True)
    parser.optionxform = str  # keys are case-sensitive in a desktop entry
    parser.read_string(text)
    return parser["Desktop Entry"]


def test_the_desktop_entry_parses_with_the_keys_a_menu_needs():
    entry = _desktop(resources.desktop_entry())
    assert entry["Type"] == "Application"
    assert entry["Name"] == "WHEELTEC Serial Assistant"
    assert entry["Name[zh_CN]"] == "WHEELTEC 底盘调试助手"
    assert entry["Comment"] and entry["Comment[zh_CN]"] and entry["Comment"] != entry["Comment[zh_CN]"]
    assert entry["Exec"] == "wheeltec-assistant"
    assert entry["Icon"] == resources.ICON_NAME == "wheeltec-assistant"
    assert entry["Terminal"] == "false"
    assert entry["Categories"].endswith(";")
    assert {"Development", "Electronics"} <= set(entry["Categories"].split(";"))
    assert "serial" in entry["Keywords"].split(";") and "串口" in entry["Keywords[zh_CN]"].split(";")


@pytest.mark.parametrize("size", [16, 32, 48, 128, 256])
def test_each_icon_png_loads_at_its_size_with_the_drawing_in_it(qapp, size):
    from PySide6.QtGui import QImage
    path = PACKAGE_RESOURCES / "icons" / f"wheeltec-assistant-{size}.png"
    image = QImage(str(resources.icon_png(size)))
    assert str(resources.icon_png(size)) == str(path)
    assert not image.isNull() and (image.width(), image.height()) == (size, size)
    assert image.hasAlphaChannel()
    assert image.pixelColor(0, 0).alpha() == 0  # a transparent corner: not a square tile
    assert image.pixelColor(size // 2, size // 8).alpha() == 255  # the body


def test_the_window_icon_offers_every_size(qapp):
    from assistant.app import window_icon
    sizes = sorted(s.width() for s in window_icon().availableSizes())
    assert sizes == list(resources.ICON_SIZES)


def test_the_windows_ico_holds_the_packaged_pngs():
    data = ICO.read_bytes()
    reserved, kind, count = struct.unpack_from("<HHH", data)
    assert (reserved, kind, count) == (0, 1, len(resources.ICON_SIZES))
    for i in range(count):
        w, h, _, _, planes, bits, length, offset = struct.unpack_from("<BBBBHHII", data, 6 + 16 * i)
        size = w or 256
        assert (w, h, planes, bits) == (size % 256, size % 256, 1, 32)
        png = (PACKAGE_RESOURCES / "icons" / f"wheeltec-assistant-{size}.png").read_bytes()
        assert data[offset:offset + length] == png, f"the {size} px entry is stale: render again"


@pytest.mark.skipif(sys.platform in ("win32", "darwin"),
                    reason="desktop entries are the Linux desktops' (XDG); elsewhere the command "
                           "refuses (test_install_desktop_is_refused_off_linux)")
def test_install_desktop_writes_the_entry_for_this_installation_and_remove_undoes_it(
        tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    out = io.StringIO()
    assert main(["install-desktop"], out=out) == 0
    entry = _desktop((tmp_path / "applications" / "wheeltec-assistant.desktop").read_text("utf-8"))
    command = entry["Exec"]
    assert command == resources.launch_command()
    assert pathlib.Path(command.split(" -m ")[0].strip('"')).is_file()  # a launcher has no venv PATH
    for size in resources.ICON_SIZES:
        icon = tmp_path / f"icons/hicolor/{size}x{size}/apps/wheeltec-assistant.png"
        assert icon.read_bytes() == resources.icon_png(size).read_bytes()
    assert (tmp_path / "icons/hicolor/scalable/apps/wheeltec-assistant.svg").is_file()
    assert out.getvalue().count("wrote ") == len(resources.ICON_SIZES) + 2

    assert main(["install-desktop", "--remove"], out=io.StringIO()) == 0
    assert [p for p in tmp_path.rglob("*") if p.is_file()] == []


@pytest.mark.parametrize("platform", ["win32", "darwin"])
def test_install_desktop_is_refused_off_linux(tmp_path, monkeypatch, capsys, platform):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path))
    monkeypatch.setattr(sys, "platform", platform)
    assert main(["install-desktop"], out=io.StringIO()) == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_a_path_with_spaces_is_quoted_for_exec():
    assert resources._quote("/usr/bin/wheeltec-assistant") == "/usr/bin/wheeltec-assistant"
    assert resources._quote("/home/li lei/venv/bin/x") == '"/home/li lei/venv/bin/x"'
    assert resources._quote('/a b/$x"') == '"/a b/\\$x\\""'


# -- the log file of a window without a console -------------------------------------------------

NO_CONSOLE = """
import sys
sys.stdout = sys.stderr = None   # what pythonw, a gui-script or a windowed build gives us
"""


def _run(script: str, tmp_path: pathlib.Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, WHEELTEC_ASSISTANT_LOG_DIR=str(tmp_path / "logs"),
               QT_QPA_PLATFORM="offscreen", HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path))
    return subprocess.run([sys.executable, "-c", NO_CONSOLE + textwrap.dedent(script)],
                          capture_output=True, text=True, timeout=60, env=env)


def test_without_a_console_prints_and_an_unhandled_exception_land_in_the_log(tmp_path):
    result = _run("""
        import logging, threading
        import assistant.link.safety as safety
        from assistant.logfile import setup_logging
        from assistant.link import install_exit_guards
        # Mark where the exit guards run, to see that they still run, and first.
        safety._stop_everything_moving = lambda: logging.getLogger("test").info("guards ran")
        setup_logging()
        install_exit_guards()
        print("a print with no console")
        t = threading.Thread(target=lambda: 1 / 0, name="worker")
        t.start(); t.join()
        raise RuntimeError("unhandled boom")
    """, tmp_path)
    assert result.returncode == 1
    log = (tmp_path / "logs" / "wheeltec-assistant.log").read_text(encoding="utf-8")
    assert "INFO stdout: a print with no console" in log
    assert "unhandled exception in thread worker" in log and "ZeroDivisionError" in log
    assert "RuntimeError: unhandled boom" in log
    # once each: the default hooks would write the same traceback again through stderr
    assert log.count("RuntimeError: unhandled boom") == 1 and log.count("ZeroDivisionError") == 1
    assert log.index("guards ran") < log.index("RuntimeError: unhandled boom")
    assert (tmp_path / "logs" / "faults.log").is_file()


def test_with_a_console_the_traceback_goes_to_both(tmp_path):
    env = dict(os.environ, WHEELTEC_ASSISTANT_LOG_DIR=str(tmp_path))
    code = "from assistant.logfile import setup_logging\nsetup_logging()\nraise KeyError('both')\n"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60, env=env)
    assert result.returncode == 1 and "KeyError: 'both'" in result.stderr
    assert "KeyError: 'both'" in (tmp_path / "wheeltec-assistant.log").read_text(encoding="utf-8")


def test_the_log_is_bounded(tmp_path):
    result = _run("""
        import logging
        from assistant import logfile
        logfile.MAX_BYTES = 20_000
        logfile.setup_logging()
        for i in range(3000):
            logging.getLogger("test").warning("line %d %s", i, "x" * 40)
    """, tmp_path)
    assert result.returncode == 0, result.stderr
    files = sorted((tmp_path / "logs").glob("wheeltec-assistant.log*"))
    assert len(files) == 1 + 3  # the file and three old ones, no more
    assert all(f.stat().st_size <= 20_000 for f in files)


def test_the_window_started_without_a_console_logs_a_slot_failure_and_has_its_icon(tmp_path):
    result = _run("""
        from PySide6.QtCore import QTimer
        from PySide6.QtWidgets import QApplication
        app = QApplication([])
        def fail():
            raise RuntimeError("a slot failed")
        def done():
            sizes = [s.width() for s in app.windowIcon().availableSizes()]
            import logging
            logging.getLogger("test").info("icon sizes %s", sizes)
            app.quit()
        QTimer.singleShot(300, fail)
        QTimer.singleShot(900, done)
        from assistant.app import run_window
        raise SystemExit(run_window("sim://diff"))
    """, tmp_path)
    assert result.returncode == 0, result.stderr
    log = (tmp_path / "logs" / "wheeltec-assistant.log").read_text(encoding="utf-8")
    assert "WHEELTEC Serial Assistant" in log and "(no console)" in log
    assert "RuntimeError: a slot failed" in log and "Traceback" in log
    assert "icon sizes [16, 32, 48, 128, 256]" in log


def test_the_log_directory_follows_the_platform(monkeypatch):
    from assistant import logfile
    monkeypatch.delenv(logfile.ENV_LOG_DIR, raising=False)
    monkeypatch.setattr(sys, "platform", "win32")
    monkeypatch.setenv("LOCALAPPDATA", r"C:\Users\li\AppData\Local")
    assert logfile.log_dir() == pathlib.Path(r"C:\Users\li\AppData\Local") / \
        "WHEELTEC Serial Assistant" / "logs"
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.setenv("XDG_STATE_HOME", "/home/li/.state")
    assert logfile.log_dir() == pathlib.Path("/home/li/.state/wheeltec-assistant")
    monkeypatch.delenv("XDG_STATE_HOME")
    assert logfile.log_dir() == pathlib.Path.home() / ".local/state/wheeltec-assistant"


# -- the PyInstaller spec ------------------------------------------------------------------------

def test_the_pyinstaller_spec_is_python_and_names_what_analysis_cannot_see():
    source = SPEC.read_text(encoding="utf-8")
    tree = ast.parse(source)
    compile(source, str(SPEC), "exec")
    strings = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
    hidden = next(n for n in ast.walk(tree) if isinstance(n, ast.Assign)
                  and any(getattr(t, "id", "") == "hiddenimports" for t in n.targets))
    hidden_strings = {n.value for n in ast.walk(hidden.value) if isinstance(n, ast.Constant)}
    assert "assistant.sim.protocol_sim" in hidden_strings
    assert "serial.urlhandler" in hidden_strings
    exe = next(n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "EXE")
    keywords = {k.arg: k.value for k in exe.keywords}
    assert isinstance(keywords["console"], ast.Constant) and keywords["console"].value is False
    assert "WHEELTEC Serial Assistant" in strings
    assert "translations/*.qm" in strings
    for name in ("wheeltec_assistant_main.py", "wheeltec-assistant.ico"):
        assert name in strings and (SPEC.parent / name).is_file()
    entry = (SPEC.parent / "wheeltec_assistant_main.py").read_text(encoding="utf-8")
    assert "from assistant.cli import main" in entry
    compile(entry, "wheeltec_assistant_main.py", "exec")


# -- the READMEs ---------------------------------------------------------------------------------

def _commands(path: pathlib.Path) -> list[str]:
    """The ```sh blocks, comments left out: the prose and the comments are translated, the
    commands must be the same."""
    blocks = re.findall(r"```sh\n(.*?)```", path.read_text(encoding="utf-8"), re.S)
    return ["\n".join(re.sub(r"\s+# .*$", "", line).rstrip() for line in b.splitlines())
            for b in blocks]


def test_the_chinese_readme_has_the_same_commands_and_links_back():
    en, zh = ROOT / "README.md", ROOT / "README.zh-CN.md"
    assert len(_commands(en)) >= 12
    assert _commands(zh) == _commands(en)
    assert "README.zh-CN.md" in en.read_text(encoding="utf-8")
    assert "README.md" in zh.read_text(encoding="utf-8")


# -- POSIX-only names stay where they are used ----------------------------------------------------

def test_the_link_imports_and_explains_a_held_port_without_the_posix_only_modules():
    """On Windows there is no fcntl, termios, tty, os.openpty, SIGHUP or SIGQUIT: the link, its
    port locking, its exit guards and the words for a busy port must not need them to import or
    to explain a refusal."""
    code = textwrap.dedent("""
        import errno, os, sys
        import serial  # pyserial's own POSIX back end may have them; ours must not
        for name in ("fcntl", "termios", "tty", "pty"):
            sys.modules[name] = None  # importing it now raises ImportError
        if hasattr(os, "openpty"):  # (Windows has none to remove)
            del os.openpty
        import signal
        windows = {"SIGABRT", "SIGFPE", "SIGILL", "SIGINT", "SIGSEGV", "SIGTERM"}
        for name in dir(signal):  # the exit guards' table (link/safety.py) names many more
            if name.startswith("SIG") and not name.startswith("SIG_") and name not in windows:
                delattr(signal, name)
        import assistant.link
        from assistant.link import core, exclusive, line, safety
        # (Windows' Ctrl-Break, SIGBREAK, is one of them there)
        assert safety.TERMINATION_SIGNALS == tuple(
            s for s in (signal.SIGTERM, getattr(signal, "SIGBREAK", None), signal.SIGABRT)
            if s is not None)
        assert safety.SUSPEND_SIGNALS == ()
        from assistant.link.line import describe_open_error
        os.name = "nt"
        assert exclusive.holders_of("COM3") == []
        err = describe_open_error("COM3", serial.SerialException(errno.EBUSY, "busy"))
        assert err.reason == "busy" and "COM3" in str(err), err
        print("imported without them")
    """)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "imported without them"
