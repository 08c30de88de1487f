import os
import sys
import threading
import time

import pytest

# The tests import their wire builders and peers as plain modules, next to them.
sys.path.insert(0, os.path.dirname(__file__))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

from assistant import url_schemes  # noqa: E402

url_schemes.register()  # sim:// and replay:// open, as after the program's entry points


@pytest.fixture
def peer():
    """The far end of a pty pair: the test plays the chassis (tests/peers.py)."""
    if os.name != "posix":
        pytest.skip("pty pairs are POSIX (the test plays the chassis on a pty master)")
    from peers import PtyPeer
    p = PtyPeer()
    yield p
    p.close()


@pytest.fixture
def peers():
    """``peers()`` makes another far end of a pty pair (several ports in one test); all are
    closed after the test."""
    if os.name != "posix":
        pytest.skip("pty pairs are POSIX (the test plays the chassis on a pty master)")
    from peers import PtyPeer
    made = []

    def make():
        made.append(PtyPeer())
        return made[-1]
    yield make
    for p in made:
        p.close()


@pytest.fixture(autouse=True)
def no_thread_left_behind(request):
    """Fail any test that leaves a QThread or a Python thread running (napari's habit): a
    leaked link thread would keep a port open and could keep a robot driving."""
    started = []
    qthread = None
    if "PySide6.QtCore" in sys.modules or request.node.get_closest_marker("qt") or \
            "qtbot" in getattr(request, "fixturenames", ()):
        from PySide6.QtCore import QThread
        qthread = QThread
        original = QThread.start

        def start(self, *args):
            started.append(self)
            return original(self, *args)

        QThread.start = start
    before = set(threading.enumerate())
    yield
    if qthread is not None:
        qthread.start = original
    # a thread told to stop may need a moment to finish (more on a loaded machine; the wait
    # ends as soon as none is left, so it costs nothing when nothing leaked)
    end = time.monotonic() + 10.0
    while time.monotonic() < end:
        left_q = [t for t in started if _running(t)]
        left_py = [t for t in threading.enumerate() if t not in before and t.is_alive()
                   and not isinstance(t, threading._DummyThread)]
        if not left_q and not left_py:
            return
        time.sleep(0.02)
    for t in left_q:  # stop them so one leak does not cascade into the next test
        t.quit()
        t.wait(2000)
    pytest.fail(f"test left threads running: QThreads {[t.objectName() for t in left_q]}, "
                f"Python threads {[t.name for t in left_py]}")


def _running(thread) -> bool:
    try:
        return thread.isRunning()
    except RuntimeError:  # the C++ object is already gone: it is not running
        return False


@pytest.fixture(autouse=True)
def no_window_left_open(request):
    """After each test (its own fixtures have closed what they made by then): every window
    still shown is closed and deleted, and what the window's gc.freeze() froze is let go.  A
    window a test left shown goes on painting, and its clock on ticking, in the tests after
    it; the window freezes the collector's objects when it builds a page (a real window is
    the only one in its process), which kept such a leftover alive, and one segfaulted a whole
    run in pyqtgraph's GraphicsView.paintEvent (its scene already gone) dozens of tests
    later."""
    yield
    widgets = sys.modules.get("PySide6.QtWidgets")
    if widgets is None or widgets.QApplication.instance() is None:
        return
    import gc

    from PySide6.QtCore import QCoreApplication, QEvent
    left = [w for w in widgets.QApplication.topLevelWidgets() if w.isVisible()]
    report = os.environ.get("WHEELTEC_LEFTOVERS")  # a file: which tests leave what shown
    if left and report:
        with open(report, "a", encoding="utf-8") as f:
            f.write(f"{request.node.nodeid}: {[type(w).__name__ for w in left]}\n")
    for w in left:
        try:
            w.close()
            w.deleteLater()
        except RuntimeError:  # already gone
            pass
    if left:
        QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)
    gc.unfreeze()


@pytest.fixture
def window(qtbot, tmp_path):
    """The main window as most window tests want it: its settings in a file of the test's own,
    a port list that stays empty (the watcher is never started), captures kept in the test's
    folder and no message boxes.  A test file that needs another window defines its own."""
    from PySide6.QtCore import QSettings

    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow
    settings = QSettings(str(tmp_path / "settings.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    qtbot.addWidget(w)
    w.capture.interactive = False  # no message boxes
    w.capture.set_folder(str(tmp_path / "captures"))
    w.show()
    yield w
    w.close()
