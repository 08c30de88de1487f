"""The live readout: the newest status frame as numbers, from the field table, in both
languages, greyed when it is old."""
from __future__ import annotations

import time

import pytest
from wire import MANUAL_UPLINK, uplink

from assistant.traffic import Received
from assistant.protocol import UPLINK, StreamParser
from assistant.session import Session
from assistant.session.readout import battery_text, readout


def feed(session: Session, data: bytes, mono: float = 10.0) -> None:
    parser = StreamParser()
    session.ingest([Received(100.0, mono, 0, data, parser.parse(data))])


def test_the_manual_frame_reads_as_protocol_md_says():
    values = readout(UPLINK, MANUAL_UPLINK)
    assert values["flag_stop"].text == "0 (motors enabled)"
    assert values["vx"].text == "0.155 m/s" and values["vz"].text == "-0.033 rad/s"
    assert [round(values[a].value, 4) for a in ("ax", "ay", "az")] == [0.0574, 0.0072, 9.8995]
    assert [round(values[g].value, 5) for g in ("gx", "gy", "gz")] == [-0.0008, 0.0016, 0.00799]
    assert values["battery"].text == "23.43 V"
    assert battery_text(values["battery"].value) == "23.43 V · 66 % (6S)"
    assert readout(UPLINK, uplink(flag_stop=1), "zh")["flag_stop"].text == "1 (停止：电机失能)"


def test_the_session_keeps_the_newest_frame_until_the_port_changes():
    session = Session()
    assert session.newest() is None
    feed(session, uplink(vx=1) + uplink(vx=2) + b"\x00\x01", mono=5.0)
    feed(session, b"noise only")
    newest = session.newest()
    assert newest.data == uplink(vx=2) and newest.mono == 5.0
    session.new_link(115200)
    assert session.newest() is None


@pytest.fixture
def panel(qtbot):
    from assistant.ui.readout import LiveReadout
    session = Session()
    widget = LiveReadout(session)
    qtbot.addWidget(widget)
    widget.show()
    return session, widget


def test_the_readout_shows_the_manual_frames_values(panel, monkeypatch):
    import assistant.ui.readout as module
    session, widget = panel
    widget.refresh()
    assert widget.values["vx"].text() == "–"
    monkeypatch.setattr(time, "monotonic", lambda: 10.2)
    feed(session, MANUAL_UPLINK, mono=10.0)
    widget.refresh()
    shown = {k: label.text() for k, label in widget.values.items()}
    assert shown["flag_stop"] == "0 (motors enabled)"
    assert (shown["vx"], shown["vy"], shown["vz"]) == ("0.155 m/s", "0.000 m/s", "-0.033 rad/s")
    assert (shown["ax"], shown["ay"], shown["az"]) == ("0.06", "0.01", "9.90")
    assert (shown["gx"], shown["gy"], shown["gz"]) == ("-0.001", "0.002", "0.008")
    assert shown["battery"] == "23.43 V · 66 % (6S)"
    assert widget.values["vx"].styleSheet() == ""
    # a second later nothing new came: the values are greyed and say how old they are
    monkeypatch.setattr(time, "monotonic", lambda: 13.5)
    widget.refresh()
    assert widget.values["vx"].styleSheet() == module.STALE
    assert "3.5" in widget._age.text()
    # and in Chinese the flag's meaning is Chinese
    widget.set_language("zh")
    assert widget.values["flag_stop"].text() == "0 (电机使能)"


def test_a_stopped_chassis_shows_flag_stop_in_red(panel, monkeypatch):
    import assistant.ui.readout as module
    session, widget = panel
    monkeypatch.setattr(time, "monotonic", lambda: 10.1)
    feed(session, uplink(flag_stop=1), mono=10.0)
    widget.refresh()
    assert widget.values["flag_stop"].text().startswith("1 (stopped")
    assert widget.values["flag_stop"].styleSheet() == module.BAD


def test_the_window_has_the_readout_beside_the_link_quality(qtbot, tmp_path):
    from PySide6.QtCore import QSettings

    from assistant.ui.hotplug import PortWatcher
    from assistant.ui.main_window import MainWindow
    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings, watcher=PortWatcher(scan=lambda: [], interval_ms=1000))
    qtbot.addWidget(w)
    w.show()
    assert w.readout.isVisible()
    feed(w.session, MANUAL_UPLINK)
    w.readout.refresh()
    assert w.readout.values["battery"].text().startswith("23.43 V")
    w.close()


def test_a_new_value_repaints_its_label_alone_not_the_group_box_behind_it(panel, qtbot):
    # Each value label paints its own background: the box's frame (a pixmap Fusion draws for
    # every dirty region) is not painted again for every new reading.
    from PySide6.QtCore import QEvent, QObject
    _session, widget = panel
    qtbot.waitExposed(widget)
    qtbot.wait(50)

    class Paints(QObject):
        count = 0

        def eventFilter(self, obj, event):  # noqa: N802
            if event.type() == QEvent.Type.Paint:
                Paints.count += 1
            return False

    counter = Paints(widget)
    widget.installEventFilter(counter)
    label = widget.values["vx"]
    for i in range(5):
        label.setText(f"{i}.000 m/s")
        qtbot.wait(20)
    assert label.text() == "4.000 m/s"
    assert Paints.count == 0
