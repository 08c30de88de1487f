"""The translations CI guards: the .ts sources are what lupdate makes of the code, every
zh_CN message is translated with its placeholders intact, the compiled catalogs are fresh,
an installed wheel loads them, and the live window speaks one language at a time."""
from __future__ import annotations

import os
import pathlib
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

import pytest
from PySide6.QtCore import QCoreApplication, QSettings

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "i18n"))
import update  # noqa: E402  (i18n/update.py: the same commands the developers run)

ZH = ROOT / "i18n" / "wheeltec_assistant_zh_CN.ts"
PLACEHOLDER = re.compile(r"\{[^{}]*\}|%n|%\d")


def messages(path: pathlib.Path):
    for context in ET.parse(path).getroot().iter("context"):
        name = context.findtext("name")
        for m in context.iter("message"):
            yield name, m


def test_lupdate_would_not_change_the_ts_files(tmp_path):
    copies = {}
    for locale, path in update.TS.items():
        copies[locale] = tmp_path / path.name
        shutil.copy(path, copies[locale])
    update.lupdate(copies)
    for locale, path in update.TS.items():
        assert copies[locale].read_text(encoding="utf-8") == path.read_text(encoding="utf-8"), \
            f"{path.name} is stale: run python i18n/update.py and translate what is new"


def test_every_chinese_message_is_finished_and_keeps_its_placeholders():
    count = 0
    for context, m in messages(ZH):
        source = m.findtext("source")
        t = m.find("translation")
        assert t.get("type") not in ("unfinished", "vanished", "obsolete"), (context, source)
        forms = [f.text or "" for f in t.findall("numerusform")] or [t.text or ""]
        for text in forms:
            assert text.strip(), (context, source)
            assert sorted(PLACEHOLDER.findall(text)) == sorted(PLACEHOLDER.findall(source)), \
                (context, source, text)
            words = [w for w in _english_words(PLACEHOLDER.sub(" ", source)) if len(w) > 2]
            assert re.search(r"[\u4e00-\u9fff]", text) or not words, \
                (context, source, text)  # translated, not copied
        count += 1
    assert count > 200


def test_the_compiled_catalogs_are_fresh(tmp_path):
    update.lrelease(out_dir=tmp_path)
    for qm in tmp_path.glob("*.qm"):
        shipped = ROOT / "assistant" / "translations" / qm.name
        assert shipped.read_bytes() == qm.read_bytes(), \
            f"{qm.name} is stale: run python i18n/update.py --release"


def test_an_installed_wheel_loads_its_translations(tmp_path):
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet",
                            "-w", str(tmp_path / "dist"), str(ROOT)],
                           capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stderr
    (wheel,) = (tmp_path / "dist").glob("*.whl")
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        assert "assistant/translations/wheeltec_assistant_zh_CN.qm" in names
        z.extractall(site)
    code = f"""
import sys
sys.path.insert(0, {str(site)!r})
import assistant
assert assistant.__file__.startswith({str(site)!r}), assistant.__file__
from PySide6.QtCore import QCoreApplication
from assistant.ui.translation import Translations
app = QCoreApplication([])
assert Translations(app).install("zh")
print(QCoreApplication.translate("MainWindow", "WHEELTEC Serial Assistant"))
"""
    # PYTHONIOENCODING: it prints Chinese, which Windows would write into the pipe in cp1252
    run = subprocess.run([sys.executable, "-s", "-c", code], capture_output=True, text=True,
                         encoding="utf-8", timeout=120, cwd=tmp_path,
                         env=dict(os.environ, PYTHONPATH="", QT_QPA_PLATFORM="offscreen",
                                  PYTHONIOENCODING="utf-8"))
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "WHEELTEC 底盘调试助手"


# -- the live window ---------------------------------------------------------------------------

# Words that stay as they are in a Chinese window: units, protocol and product names, hex,
# field names that are deliberately both (vx, flag_stop ...), and what the user typed.
ALLOWED_ASCII = re.compile(
    r"^(?:[0-9A-F]{2}(?: [0-9A-F]{2})*|[\d.,:+\-–%×/ ]+|WHEELTEC|BCC|DTR|RTS|CTS|ROS|PNG|UTF-8|"
    r"GBK|UTF|LF|CR|CRLF|USB|VID|PID|ID|IMU|REP-103|Hz|ms|min|m/s|mm/s|rad/s|mrad/s|m/s²|V|A|B|B/s|s|mm|m|mV|LSB|sim|"
    r"diff|akm|mec|omni|4wd|vx|vy|vz|ax|ay|az|gx|gy|gz|flag_stop|battery|mode|flag|x|y|z|θ|"
    r"X|Y|Z|W|S|A|D|Q|E|Esc|Enter|Ctrl|Shift|Space|N|\u2014|\u2026)$")


def _texts(window):
    from PySide6.QtWidgets import (QAbstractButton, QComboBox, QGroupBox, QLabel, QTableWidget,
                                   QTabWidget)
    for w in window.findChildren(QLabel):
        if w.isVisibleTo(window) and w.text():
            yield w, w.text()
    for w in window.findChildren(QAbstractButton):
        if w.isVisibleTo(window) and w.text():
            yield w, w.text()
    for w in window.findChildren(QGroupBox):
        yield w, w.title()
    for w in window.findChildren(QComboBox):
        if w.isVisibleTo(window) and w.objectName() not in ("portCombo", "historyCombo"):
            for i in range(w.count()):
                yield w, w.itemText(i)
    for w in window.findChildren(QTableWidget):
        for r in range(w.rowCount()):
            for c in range(w.columnCount()):
                if w.item(r, c) is not None:
                    yield w, w.item(r, c).text()
    for w in window.findChildren(QTabWidget):
        for i in range(w.count()):
            yield w, w.tabText(i)
    for plot in window.plots.plots.values():  # pyqtgraph headers: legend and read-out
        yield window.plots, plot.titleLabel.text
    for action in window.menuBar().actions():
        yield window, action.text()
    yield window, window.windowTitle()


def _english_words(text: str) -> list[str]:
    plain = re.sub(r"&[a-z]+;", " ", re.sub(r"<[^>]+>", " ", text)).replace("&", "")
    words = re.findall(r"[A-Za-z0-9][A-Za-z0-9_]*(?:[-/][A-Za-z0-9²]+)*", plain)
    return [w for w in words if re.search("[A-Za-z]{2}", w) and not ALLOWED_ASCII.match(w)]


@pytest.fixture
def window(qtbot, tmp_path):
    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.translation import Translations
    from assistant.ui.main_window import MainWindow
    translations = Translations(QCoreApplication.instance())
    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: []), translations=translations)
    qtbot.addWidget(w)
    w.show()
    yield w
    w.close()
    translations.install("en")


def test_switching_to_chinese_live_leaves_no_english_and_back(window, qtbot):
    import time

    from wire import MANUAL_UPLINK

    from assistant.traffic import Received
    from assistant.protocol import StreamParser
    p = StreamParser()
    window.session.ingest([Received(time.time(), time.monotonic(), 0, MANUAL_UPLINK * 2,
                                    p.feed(MANUAL_UPLINK * 2))])
    window.receive_pane.pull(window.session)
    window.receive_pane.view.set_current(0)  # the decoded table shows the manual's frame
    window.set_language("zh")
    qtbot.wait(10)  # LanguageChange is posted
    assert window.windowTitle() == "WHEELTEC 底盘调试助手"
    leftovers = {(type(w).__name__, w.objectName(), text) for w, text in _texts(window)
                 if _english_words(text)}
    assert not leftovers, sorted(leftovers)
    window.set_language("en")
    qtbot.wait(10)
    assert window.windowTitle() == "WHEELTEC Serial Assistant"
    chinese = {(type(w).__name__, text) for w, text in _texts(window)
               if re.search(r"[\u4e00-\u9fff]", text) and text != "中文"}
    assert not chinese, sorted(chinese)[:15]
    assert window.settings.value("ui/language") == "en"
