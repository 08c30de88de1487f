"""The window against a hostile line, and the boundary that keeps an exception inside a Qt
override from killing it: PySide6 dies with SIGSEGV when one escapes ``paintEvent``, with no
zero frame sent."""
from __future__ import annotations

import importlib
import inspect
import json
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest
from PySide6.QtCore import QAbstractItemModel, QObject
from wire import MANUAL_UPLINK

import assistant.ui
from assistant.traffic import Received
from assistant.protocol import StreamParser
from assistant.session import BAD
from assistant.ui import boundary
from assistant.ui.hex_log import RowPainter

HERE = Path(__file__).resolve().parent
CHILD = HERE / "hostile_window.py"
SOAK_S = float(os.environ.get("HOSTILE_SECONDS", "60"))
PORTS_CHILD = HERE / "hostile_ports.py"
PORTS_SOAK_S = float(os.environ.get("HOSTILE_PORTS_SECONDS", "20"))

# What Qt calls from C++ on a QObject subclass: an exception escaping one of these is fatal.
VIRTUAL = re.compile(r"^(\w+Event|event|eventFilter|sizeHint|minimumSizeHint|scrollContentsBy|"
                     r"viewportEvent|paint)$")
MODEL_VIRTUAL = {"data", "rowCount", "columnCount", "headerData", "flags", "index", "parent",
                 "setData", "roleNames"}


def test_every_qt_override_in_the_window_is_guarded():
    unguarded = []
    checked = 0
    for info in pkgutil.iter_modules(assistant.ui.__path__):
        module = importlib.import_module(f"assistant.ui.{info.name}")
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if cls.__module__ != module.__name__:
                continue
            is_qt = issubclass(cls, QObject)
            is_model = issubclass(cls, QAbstractItemModel)
            mixin = cls.__name__ == "Retranslating"  # mixed into Qt classes
            if not (is_qt or mixin):
                continue
            for name, func in vars(cls).items():
                if not callable(func) or not (VIRTUAL.match(name) or
                                              (is_model and name in MODEL_VIRTUAL)):
                    continue
                checked += 1
                if not hasattr(func, "__wrapped__"):
                    unguarded.append(f"{cls.__qualname__}.{name}")
    assert checked >= 15
    assert unguarded == [], "decorate these with ui.boundary.qt_override: " + ", ".join(unguarded)


def test_a_line_that_fails_to_paint_is_shown_unreadable_and_the_window_goes_on(
        qtbot, window, monkeypatch, caplog):
    bad = MANUAL_UPLINK[:22] + bytes([MANUAL_UPLINK[22] ^ 1]) + MANUAL_UPLINK[23:]
    data = MANUAL_UPLINK + bad + MANUAL_UPLINK
    parser = StreamParser()
    window.session.ingest([Received(100.0, 10.0, 0, data, parser.parse(data))])
    view = window.receive_pane.view
    window.drain()
    qtbot.waitUntil(lambda: any(r.entry.kind == BAD for r in view.rows), timeout=3000)

    real = RowPainter.paint

    def paint(self, painter, row, *args):
        if row.entry.kind == BAD:
            raise IndexError("a line this painter cannot draw")
        return real(self, painter, row, *args)

    unreadable = []
    monkeypatch.setattr(RowPainter, "paint", paint)
    real_unreadable = type(view)._paint_unreadable
    monkeypatch.setattr(type(view), "_paint_unreadable",
                        lambda self, p, rect: (unreadable.append(rect), real_unreadable(self, p, rect)))
    before = sum(boundary.failures.values())
    view.viewport().repaint()
    image = view.viewport().grab()
    assert not image.isNull()
    assert unreadable, "the failing line was not drawn as unreadable"
    assert sum(boundary.failures.values()) > before
    assert "IndexError: a line this painter cannot draw" in caplog.text  # the traceback
    # and the view goes on painting what comes next
    monkeypatch.setattr(RowPainter, "paint", real)
    view.viewport().repaint()


def test_an_exception_in_the_drive_panels_key_filter_stops_driving(qtbot, window, monkeypatch):
    panel = window.drive_panel
    zeroed = []
    monkeypatch.setattr(type(panel), "_zero", lambda self, force_wire=False: zeroed.append(1))

    def broken(self, obj, event):
        raise RuntimeError("a key handler bug")

    monkeypatch.setattr(type(panel), "_key_event", broken)
    from PySide6.QtCore import QEvent, Qt
    from PySide6.QtGui import QKeyEvent
    event = QKeyEvent(QEvent.Type.KeyRelease, Qt.Key.Key_W, Qt.KeyboardModifier.NoModifier)
    assert panel.eventFilter(window, event) is False  # the event goes on its way
    assert zeroed


def run_children(*argvs: list[str], seconds: float, child: Path = CHILD) -> list[dict]:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", PYTHONPATH=str(HERE.parent))
    procs = [subprocess.Popen([sys.executable, str(child), *argv[:1], str(seconds), *argv[1:]],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                              text=True) for argv in argvs]
    out = []
    for proc in procs:
        stdout, stderr = proc.communicate(timeout=seconds + 60)
        assert proc.returncode == 0, f"the window died (exit {proc.returncode}):\n{stderr[-3000:]}"
        out.append(json.loads(stdout.strip().splitlines()[-1]))
    return out


@pytest.mark.skipif(os.name != "posix", reason="the random line is fed through a pty")
def test_the_window_stays_up_on_a_wrong_baud_rate_and_a_noisy_chassis_every_byte_counted():
    random_line, noisy = run_children(
        ["random"], ["sim", "sim://diff?noise=0.3&bad_bcc=0.05&rate=200"], seconds=SOAK_S)
    # random bytes (what a wrong baud rate looks like): every byte fed was read and counted
    assert random_line["fed"] > 0.8 * 11520 * SOAK_S
    # Exactly: the feeder starts only once the port is open (opening flushes the tty's
    # input), and the window closes the port only once it has read all that was fed.
    assert random_line["bytes_in"] == random_line["fed"], random_line
    assert random_line["accounted"] == random_line["bytes_in"], random_line
    assert random_line["caught"] == 0  # nothing even had to be caught
    # the noisy simulator: frames, bad BCCs and stray bytes, each byte counted once
    assert noisy["frames"] > 100 * SOAK_S and noisy["bad"] > 0 and noisy["stray"] > 0
    assert noisy["bytes_in"] == noisy["accounted"]
    assert noisy["caught"] == 0


@pytest.mark.skipif(os.name != "posix", reason="the hostile lines are pty pairs (POSIX)")
def test_four_ports_three_of_them_hostile_and_one_pulled_again_and_again():
    """tests/hostile_ports.py: random bytes, damaged frames on a cable pulled every 3 s, a good
    chassis and a noisy simulator, each on its own page, while the tabs and views flip."""
    (run,) = run_children([], seconds=PORTS_SOAK_S, child=PORTS_CHILD)
    noise, damaged, good, sim = run["pages"]
    assert run["caught"] == 0  # nothing even had to be caught
    # the good chassis beside them: every frame counted, once, and nothing else
    assert good["frames"] == run["good_sent"] > 50 * PORTS_SOAK_S and good["bad"] == 0
    assert good["bytes_in"] == good["fed"] and good["gaps"] == 0
    # random bytes: all read, none taken for a frame's worth of anything but stray bytes
    assert noise["bytes_in"] == noise["fed"] > 0 and noise["frames"] == 0
    # the pulled cable: each pull a gap, each time taken back (the bytes in the pty's buffer
    # when it was pulled are gone with it), and open at the end
    assert run["pulls"] >= 2 and damaged["gaps"] == run["pulls"] and damaged["state"] == "OPEN"
    assert damaged["frames"] > 0 and damaged["bad"] > 0 and 0 < damaged["bytes_in"] <= damaged["fed"]
    assert sim["frames"] > 0 and sim["bad"] > 0 and sim["stray"] > 0
    assert all(p["state"] == "OPEN" for p in run["pages"])
