"""A prompt start: the first screen (the traffic tab) is built and shown without pyqtgraph,
which the Plots and Path tabs import when they are first shown; and the window reports its
first frame on screen to bench/startup.py when asked to."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from PySide6.QtCore import QSettings

from assistant.ui.hotplug import PortWatcher
from assistant.session.pacing import LIVE_TICK_S, TICK_S
from assistant.ui.main_window import PATH_TAB, PLOTS_TAB, MainWindow

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_python(code: str, tmp_path, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)], cwd=ROOT, capture_output=True,
        text=True, encoding="utf-8", timeout=60,  # the child writes UTF-8 (PYTHONIOENCODING)
        env={**os.environ, "QT_QPA_PLATFORM": "offscreen", "PYTHONIOENCODING": "utf-8",
             "WHEELTEC_ASSISTANT_LOG_DIR": str(tmp_path / "logs"), **env})


def test_the_window_is_shown_without_pyqtgraph_and_its_tabs_import_it_when_shown(tmp_path):
    result = run_python(f"""
        import sys
        from PySide6.QtCore import QSettings
        from PySide6.QtWidgets import QApplication
        app = QApplication([])
        from assistant.ui.main_window import MainWindow
        window = MainWindow(QSettings({str(tmp_path / "s.ini")!r}, QSettings.Format.IniFormat))
        window.show()
        app.processEvents()
        print("shown", window.isVisible(), "pyqtgraph" in sys.modules)
        window.tabs.setCurrentIndex(1)
        app.processEvents()
        print("plots", window.plots.isVisible(), "pyqtgraph" in sys.modules)
        window.shutdown()
    """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert "shown True False" in result.stdout
    assert "plots True True" in result.stdout


def test_the_plots_and_the_path_are_built_when_their_tab_is_first_shown(window):
    assert window._plots is None and window._odometry_view is None
    texts = [window.tabs.tabText(i) for i in range(window.tabs.count())]
    window.tabs.setCurrentIndex(PLOTS_TAB)
    assert window.tabs.currentWidget() is window.plots and window.plots.isVisible()
    assert window.connection.core.pacing.tick_s == LIVE_TICK_S  # fed fresh while shown, as before
    window.tabs.setCurrentIndex(PATH_TAB)
    assert window.tabs.currentWidget() is window.odometry_view
    assert window.odometry_view.isVisible()
    assert [window.tabs.tabText(i) for i in range(window.tabs.count())] == texts
    plots = window.plots
    window.tabs.setCurrentIndex(0)
    assert window.connection.core.pacing.tick_s == TICK_S
    window.tabs.setCurrentWidget(window.plots)  # built once: the same panel comes back
    assert window.plots is plots and window.tabs.currentIndex() == PLOTS_TAB


def test_asking_for_the_plots_builds_them_in_their_tab_without_switching_to_it(window):
    plots = window.plots
    assert window.tabs.currentIndex() == 0 and window.tabs.widget(PLOTS_TAB) is plots
    assert not plots.isVisible()


def test_a_window_closed_on_the_plots_tab_opens_on_it_again(qtbot, tmp_path):
    path = str(tmp_path / "settings.ini")
    first = MainWindow(QSettings(path, QSettings.Format.IniFormat),
                       watcher=PortWatcher(scan=lambda: [], interval_ms=50))
    qtbot.addWidget(first)
    first.tabs.setCurrentIndex(PLOTS_TAB)
    first.close()
    again = MainWindow(QSettings(path, QSettings.Format.IniFormat),
                       watcher=PortWatcher(scan=lambda: [], interval_ms=50))
    qtbot.addWidget(again)
    assert again.tabs.currentIndex() == PLOTS_TAB
    assert again.tabs.currentWidget() is again.plots
    again.close()


def test_the_window_reports_its_first_frame_on_screen_when_asked(tmp_path):
    probe = tmp_path / "probe.txt"
    result = run_python(f"""
        import os, time
        from PySide6.QtCore import QTimer
        from PySide6.QtWidgets import QApplication
        app = QApplication([])
        start = time.monotonic()
        def look():
            if os.path.exists({str(probe)!r}) or time.monotonic() - start > 20:
                app.quit()
        timer = QTimer(interval=50)
        timer.timeout.connect(look)
        timer.start()
        from assistant.app import run_window
        raise SystemExit(run_window("sim://diff"))
    """, tmp_path, WHEELTEC_STARTUP_PROBE=str(probe),
        XDG_CONFIG_HOME=str(tmp_path / "config"))
    assert result.returncode == 0, result.stderr
    name, t = probe.read_text().split()
    assert name == "first_frame" and float(t) > 0


def test_a_tab_built_later_is_put_out_of_the_collectors_sight_like_the_rest(window):
    import gc
    before = gc.get_freeze_count()
    window.tabs.setCurrentIndex(PLOTS_TAB)
    # the panel and what pyqtgraph made for it are frozen, as settle_memory froze the window
    assert gc.get_freeze_count() > before
    gc.unfreeze()  # the rest of the test session collects as before


def test_pyqtgraph_is_imported_once_the_window_is_up_and_only_on_the_gui_thread(tmp_path):
    # run_window imports it PREWARM_MS after the window shows, so the first look at the Plots
    # tab builds the panel without waiting for the import; on the GUI thread, since making
    # shiboken types on another thread while the GUI thread runs crashed the window (app.py)
    result = run_python("""
        import sys, threading
        from PySide6.QtCore import QTimer
        from PySide6.QtWidgets import QApplication
        off_gui = set()

        def audit(event, args):
            if event == "import" and args[0].startswith("pyqtgraph") \\
                    and threading.current_thread() is not threading.main_thread():
                off_gui.add(threading.current_thread().name)

        sys.addaudithook(audit)
        app = QApplication([])
        shown = {}

        def look():
            shown.setdefault("without", "pyqtgraph" not in sys.modules)
            if "pyqtgraph" in sys.modules:
                app.quit()

        timer = QTimer(interval=20)
        timer.timeout.connect(look)
        timer.start()
        QTimer.singleShot(30000, app.quit)
        from assistant.app import run_window
        code = run_window("sim://diff")
        print("shown without it", shown["without"], "imported", "pyqtgraph" in sys.modules,
              "off the GUI thread", sorted(off_gui), "exit", code)
    """, tmp_path, HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path / "config"))
    assert result.returncode == 0, result.stderr
    assert "shown without it True imported True off the GUI thread [] exit 0" in result.stdout, \
        result.stdout
    assert "pyqtgraph" not in result.stderr  # no warning from the import


# The modules of the commands, which the window's command line does not need: building every
# command's parser imported them all before the window (a tenth of a second of its start).
COMMAND_MODULES = ("assistant.verify", "assistant.doctor", "assistant.tee",
                   "assistant.wireshark", "assistant.sim.cli", "assistant.capture.cli")


def test_the_windows_command_line_builds_no_commands_parser(tmp_path):
    result = run_python(f"""
        import sys
        import assistant.app
        assistant.app.run_window = lambda *args, **more: print("window", args, more) or 0
        from assistant.cli import main
        code = main(["--port", "sim://mec", "--lang", "zh", "--no-reset"])
        print("loaded", sorted(m for m in sys.modules if m.startswith({COMMAND_MODULES!r})))
        raise SystemExit(code)
    """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert "window ('sim://mec', 'zh') {'open_without_reset': True}" in result.stdout
    assert "loaded []" in result.stdout, result.stdout


@pytest.mark.parametrize("argv", [
    [], ["--port", "sim://diff"], ["--port=COM7", "--lang", "zh"], ["--po", "sim://mec"],
    ["--session", "bench", "--reset-on-open"], ["--no-reset"], ["--port", "decode"]])
def test_the_windows_arguments_read_as_the_full_command_line_reads_them(argv):
    from assistant.cli import _window_args, build_parser
    assert vars(_window_args(argv)) == {k: v for k, v in vars(build_parser().parse_args(argv))
                                        .items() if k != "command"}


@pytest.mark.parametrize("argv", [
    ["decode", "7B"], ["-h"], ["--help"], ["--version"], ["--lang", "fr"], ["--port"],
    ["--no-reset", "--reset-on-open"], ["--bogus"], ["sim://diff"], ["--port", "x", "ports"]])
def test_anything_but_the_windows_arguments_goes_to_the_full_command_line(argv):
    from assistant.cli import _window_args
    assert _window_args(argv) is None


def test_the_window_is_built_without_the_collector_and_frozen_before_it_shows(tmp_path):
    # No collection at all while the window is built (each automatic one scanned everything
    # made so far again, to free almost nothing); what was made is frozen, the collector on,
    # before the window shows.
    result = run_python("""
        import gc
        from PySide6.QtCore import QTimer
        from PySide6.QtWidgets import QApplication
        from assistant.ui.main_window import MainWindow
        from assistant.app import run_window
        app = QApplication([])
        # counted from run_window on: compiling a module on import (no bytecode cache) can
        # start an automatic collection of its own before it
        collections = []
        gc.callbacks.append(lambda phase, info: phase == "stop" and collections.append(1))
        seen = {}
        show = MainWindow.show

        def shown(window):
            seen["at show"] = (gc.isenabled(), len(collections), gc.get_freeze_count() > 10000)
            show(window)
            QTimer.singleShot(0, app.quit)

        MainWindow.show = shown
        code = run_window()
        print("at show", seen["at show"], "after", gc.isenabled())
        raise SystemExit(code)
    """, tmp_path, HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path / "config"))
    assert result.returncode == 0, result.stderr
    assert "at show (True, 0, True) after True" in result.stdout, result.stdout


def test_a_window_started_in_chinese_sets_its_texts_once_and_in_chinese(tmp_path):
    # The language is installed before the window is built; the window installing it again
    # sent every widget a LanguageChange, and the whole window set its texts a second time in
    # the first turn of the event loop.  Its texts come from its own construction now, in
    # Chinese, the link quality's counters included.
    result = run_python(f"""
        import sys
        sys.path.insert(0, {os.path.join(ROOT, "tests")!r})
        from PySide6.QtCore import QEvent, QObject, QSettings
        from PySide6.QtWidgets import QApplication
        from untranslated import leftovers, widget_texts
        from assistant.ui.hotplug import PortWatcher
        from assistant.ui.main_window import MainWindow
        from assistant.ui.translation import Translations
        app = QApplication([])
        translations = Translations(app)
        translations.install("zh")

        class Count(QObject):
            changes = 0

            def eventFilter(self, watched, event):
                if event.type() == QEvent.Type.LanguageChange and watched.isWidgetType():
                    Count.changes += 1
                return False

        count = Count()
        settings = QSettings({str(tmp_path / "s.ini")!r}, QSettings.Format.IniFormat)
        settings.setValue("capture/folder", {str(tmp_path / "captures")!r})  # no English in it
        window = MainWindow(settings, lang="zh", translations=translations,
                            watcher=PortWatcher(scan=lambda: []))
        app.installEventFilter(count)
        window.show()
        for _ in range(5):
            app.processEvents()
        print("changes", Count.changes, "title", window.windowTitle())
        print("age", window.link_quality.values["age"].text())
        print("english", leftovers(widget_texts(window)))
        window.shutdown()
    """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert "changes 0 title WHEELTEC 底盘调试助手" in result.stdout, result.stdout
    assert "age 尚无" in result.stdout and "english []" in result.stdout, result.stdout


def test_the_window_starts_on_the_simulator_without_the_port_doctor_or_hashlib(tmp_path):
    # The baud finder's offer needs the doctor's garble watch only at a device port; the
    # package imports every check it has (~20-40 ms of the start).  hashlib (OpenSSL, through
    # secrets) only names a temporary file when one is written; html (and its entities) only
    # marks up what is typed in the send pane.
    result = run_python("""
        import sys
        from PySide6.QtCore import QTimer
        from PySide6.QtWidgets import QApplication
        from assistant.ui.main_window import MainWindow
        app = QApplication([])

        def look():
            w = next((w for w in QApplication.topLevelWidgets() if isinstance(w, MainWindow)),
                     None)
            if w is not None and w.session.stats.frames >= 3:
                print("frames doctor", "assistant.doctor" in sys.modules,
                      "hashlib", "hashlib" in sys.modules, "html", "html" in sys.modules)
                app.quit()

        timer = QTimer(interval=20)
        timer.timeout.connect(look)
        timer.start()
        QTimer.singleShot(20000, app.quit)
        from assistant.app import run_window
        raise SystemExit(run_window("sim://diff"))
    """, tmp_path, HOME=str(tmp_path), XDG_CONFIG_HOME=str(tmp_path / "config"))
    assert result.returncode == 0, result.stderr
    assert "frames doctor False hashlib False html False" in result.stdout, result.stdout


def test_the_health_badges_import_the_checks_without_the_report_and_the_runner(tmp_path):
    # verify.live is imported a moment after the window shows, often before the first frame;
    # the guided check's runner and report come with the dialog, and by name as before.
    result = run_python("""
        import sys
        import assistant.verify.live
        print("with the badges", sorted(m for m in sys.modules
                                        if m in ("assistant.verify.report", "assistant.verify.runner")))
        import assistant.verify as verify
        from assistant.verify import Runner, build_report
        from assistant.verify.runner import Runner as runner_class
        print("by name", Runner is runner_class and build_report is verify.build_report,
              set(verify.__all__) <= set(dir(verify)))
    """, tmp_path)
    assert result.returncode == 0, result.stderr
    assert "with the badges []" in result.stdout and "by name True True" in result.stdout, \
        result.stdout
