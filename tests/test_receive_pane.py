"""The receive pane: every field of the manual's frame named and coloured, bad frames marked,
stray text readable, pausing loses nothing, the scrollback is capped."""
from __future__ import annotations

import time

import pytest
from PySide6.QtCore import QPoint, QRect, Qt
from PySide6.QtGui import QColor, QImage, QPainter
from wire import MANUAL_UPLINK, STOP_COMMAND, command, uplink

from assistant.traffic import Gap, Received, Sent
from assistant.protocol import UPLINK, StreamParser
from assistant.session import SENT, Session
from assistant.ui import palette
from assistant.ui.receive_pane import ReceivePane, row_text


class Feed:
    def __init__(self) -> None:
        self.parser = StreamParser()
        self.session = Session()

    def rx(self, data: bytes) -> None:
        offset = self.parser.offset
        self.session.ingest([Received(time.time(), time.monotonic(), offset, data,
                                      self.parser.feed(data))])

    def items(self, *items) -> None:
        self.session.ingest(items)


@pytest.fixture
def pane(qtbot):
    p = ReceivePane()
    p.resize(1100, 500)
    qtbot.addWidget(p)
    p.show()
    return p


def hover(pane: ReceivePane, row: int, byte: int) -> str:
    rect = pane.view.row_rect(row)
    x = rect.x() + pane.delegate.hex_x() + pane.delegate.cw * (3 * byte + 0.5)
    return pane.hover_text(QPoint(int(x), rect.center().y()))


def test_hovering_each_byte_of_the_manual_frame_names_its_field_and_value(pane):
    feed = Feed()
    feed.rx(MANUAL_UPLINK + MANUAL_UPLINK)
    pane.pull(feed.session)
    expect = {0: "header", 1: "flag_stop", 2: "0.155 m/s", 3: "X velocity", 6: "-0.033 rad/s",
              8: "accel X", 12: "9.8995 m/s²", 14: "-3 LSB", 18: "gyro Z", 20: "23431 mV",
              21: "23.431 V", 22: "ok", 23: "tail"}
    for byte, words in expect.items():
        assert words in hover(pane, 0, byte), (byte, hover(pane, 0, byte))
    assert "counter-clockwise" in hover(pane, 0, 7)


def _ink(image: QImage, rect: QRect) -> list[QColor]:
    """The strongly coloured pixels inside rect (glyph cores, not antialiasing)."""
    out = []
    for x in range(rect.left(), rect.right()):
        for y in range(rect.top(), rect.bottom()):
            c = image.pixelColor(x, y)
            if c.lightness() < 150:
                out.append(c)
    return out


def test_each_field_is_painted_in_its_own_colour(pane):
    feed = Feed()
    feed.rx(MANUAL_UPLINK * 2)
    pane.time_check.setChecked(False)
    pane.pull(feed.session)
    d = pane.delegate
    h = d.row_height
    image = QImage(d.row_width, h, QImage.Format.Format_RGB32)
    image.fill(QColor("white"))
    painter = QPainter(image)
    d.paint(painter, pane.view.rows[1], QRect(0, 0, image.width(), h), False,
            QColor("blue"), QColor("white"))
    painter.end()

    def colour_of(byte: int) -> QColor:
        x0 = int(d.hex_x() + d.cw * 3 * byte)
        ink = _ink(image, QRect(x0, 0, int(d.cw * 2), h))
        assert ink, f"nothing painted at byte {byte}"
        return min(ink, key=lambda c: c.lightness())

    def close(a: QColor, b: QColor) -> bool:
        return abs(a.hue() - b.hue()) < 25 or (a.saturation() < 40 and b.saturation() < 40)

    seen = {}
    for f in UPLINK.fields:
        got = colour_of(f.offset)
        assert close(got, palette.field_color(f)), (f.name, got.name(), palette.field_color(f).name())
        seen[palette.field_key(f)] = got
    # vx, vy, vz, accelerations, angular rates, battery, flag: all told apart
    keys = ["vx", "vy", "vz", "accel", "gyro", "battery", "flag"]
    hues = [seen[k].hue() for k in keys]
    assert min(abs(a - b) for i, a in enumerate(hues) for b in hues[i + 1:]) > 8


def test_selecting_a_frame_fills_the_decoded_table(pane, qtbot):
    feed = Feed()
    feed.rx(MANUAL_UPLINK * 2)
    pane.pull(feed.session)
    with qtbot.waitSignal(pane.entry_selected):
        pane.view.set_current(0)
    t = pane.table
    rows = {t.item(r, 0).text(): [t.item(r, c).text() for c in range(5)] for r in range(t.rowCount())}
    assert t.rowCount() == len(UPLINK.fields)
    assert rows["battery"][1:4] == ["20-21: 5B 87", "23431 mV", "23.431 V"]
    assert rows["gyro X"][2:4] == ["-3 LSB", "-0.0008 rad/s"]
    assert "ok" in rows["BCC"][4]
    pane.set_language("zh")
    labels = [t.item(r, 0).text() for r in range(t.rowCount())]
    assert "电池电压" in labels


def test_a_corrupted_frame_is_marked_with_both_checksums_and_counted(pane):
    feed = Feed()
    bad = uplink(vx=120, bcc_delta=5)
    feed.rx(MANUAL_UPLINK + bad + MANUAL_UPLINK)
    pane.pull(feed.session)
    lines = [row_text(r) for r in pane.view.rows]
    expected = bad[22] ^ 5
    assert len(lines) == 3
    assert f"✗ BCC 0x{bad[22]:02X}, expected 0x{expected:02X}" in lines[1]
    assert feed.session.stats.bad_checksum == 1 and feed.session.stats.frames == 2
    assert "BCC" in hover(pane, 1, 22) and "expected" in hover(pane, 1, 22)


def test_a_boot_banner_is_readable_and_apart_from_the_frames(pane):
    feed = Feed()
    feed.rx(b"WHEELTEC C50X v2.1\r\n" + MANUAL_UPLINK)
    pane.pull(feed.session)
    first = row_text(pane.view.rows[0])
    assert "|WHEELTEC C50X v2.1..|" in first and first.split()[1] == "??"
    assert "stray byte 0: 0x57 'W'" in hover(pane, 0, 0)


def test_sent_frames_and_gaps_show_in_the_log(pane):
    feed = Feed()
    feed.items(Sent(time.time(), 0.0, command(vx=100), "command"), Gap(1.0, 3.5, 0),
               Sent(time.time(), 0.0, STOP_COMMAND, "zero"))
    pane.pull(feed.session)
    lines = [row_text(r) for r in pane.view.rows]
    assert " TX 7B 00 00 00 64 00 00 00 00 1F 7D" in lines[0] and "vx 0.100 m/s" in lines[0]
    assert "link lost for 2.5 s" in lines[1]
    assert "TX 7B 00 00 00 00 00 00 00 00 7B 7D" in lines[2]


def test_pause_keeps_everything_and_resume_shows_it_in_order(pane):
    feed = Feed()
    feed.rx(uplink(vx=1))
    pane.pull(feed.session)
    pane.pause_button.click()
    assert pane.paused
    for vx in range(2, 40):
        feed.rx(uplink(vx=vx))
        pane.pull(feed.session)
    assert len(pane.view.rows) == 1
    assert "38" in pane.paused_label.text()
    assert feed.session.stats.frames == 39  # counted while paused
    pane.pause_button.click()
    pane.pull(feed.session)
    vxs = [int(r.entry.data[2] << 8 | r.entry.data[3]) for r in pane.view.rows]
    assert vxs == list(range(1, 40))


def test_the_scrollback_is_capped(pane):
    feed = Feed()
    pane.view.capacity = 100
    for _ in range(5):
        feed.rx(MANUAL_UPLINK * 70)
        pane.pull(feed.session)
    assert len(pane.view.rows) == 100
    assert pane.view.rows[-1].entry.offset == 349 * 24


def test_text_mode_decodes_utf8_and_gbk_across_reads(pane):
    feed = Feed()
    pane.mode_combo.setCurrentIndex(pane.mode_combo.findData("gbk"))
    data = "电机自检 ok\r\n".encode("gbk")
    feed.rx(data[:3])
    feed.rx(data[3:] + MANUAL_UPLINK)  # a split character, then a frame ends the stray run
    pane.pull(feed.session)
    assert "电机自检 ok\n" in pane.text_view.toPlainText()
    pane.mode_combo.setCurrentIndex(pane.mode_combo.findData("utf-8"))
    feed.rx("温度 25°C\n".encode() + MANUAL_UPLINK)
    pane.pull(feed.session)
    assert "温度 25°C\n" in pane.text_view.toPlainText()
    pane.mode_combo.setCurrentIndex(pane.mode_combo.findData("frames"))
    assert pane.stack.currentWidget() is pane.view


def test_copy_puts_the_selected_lines_on_the_clipboard(pane):
    from PySide6.QtGui import QGuiApplication
    feed = Feed()
    feed.rx(MANUAL_UPLINK + b"hi" + MANUAL_UPLINK)
    pane.pull(feed.session)
    pane.view.select_all()
    pane.copy_selection()
    text = QGuiApplication.clipboard().text()
    assert text.count("RX 7B 00 00 9B") == 2 and "|hi|" in text


def test_following_paints_only_the_new_lines(pane, qtbot):
    feed = Feed()
    feed.rx(MANUAL_UPLINK * 200)
    pane.pull(feed.session)
    qtbot.wait(50)
    painted = []
    original = pane.delegate.paint
    pane.delegate.paint = lambda painter, row, *a: (painted.append(row), original(painter, row, *a))
    feed.rx(uplink(vx=1) + uplink(vx=2))
    pane.pull(feed.session)
    qtbot.wait(50)  # the pending paint: the old lines are scrolled, not painted again
    visible = pane.view.viewport().height() // pane.delegate.row_height
    assert visible > 5
    assert {r.entry.data[3] for r in painted} <= {1, 2, 0x9B}  # the new lines, maybe one above
    assert len(painted) <= 4
    assert pane.view.rows[-1].entry.data == uplink(vx=2)


def test_clicks_and_keys_select_lines_and_selection_survives_the_cap(pane, qtbot):
    feed = Feed()
    pane.view.capacity = 50
    for vx in range(1, 41):
        feed.rx(uplink(vx=vx))
    pane.pull(feed.session)
    view = pane.view
    view.verticalScrollBar().setValue(10)
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                     pos=view.row_rect(12).center())
    assert view.current() == 12
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton,
                     Qt.KeyboardModifier.ShiftModifier, view.row_rect(14).center())
    assert [r.entry.data[3] for r in view.selected_rows()] == [13, 14, 15]
    qtbot.keyClick(view, Qt.Key.Key_Down)
    assert view.current() == 15 and len(view.selected_rows()) == 1
    assert pane.table.item(2, 3).text() == "0.016 m/s"  # the table follows the cursor
    for vx in range(41, 61):  # 10 lines fall out of the cap, the selected one stays
        feed.rx(uplink(vx=vx))
    pane.pull(feed.session)
    assert len(view.rows) == 50 and [r.entry.data[3] for r in view.selected_rows()] == [16]
    assert view.rows[view.current()].entry.data[3] == 16


def test_following_leaves_on_screen_exactly_what_a_fresh_paint_would(pane, qtbot):
    from PySide6.QtWidgets import QApplication
    h = pane.delegate.row_height
    for height in range(500, 500 + h):  # a viewport that is not a whole number of rows
        pane.resize(1100, height)
        QApplication.processEvents()
        if pane.view.viewport().height() % h >= 3:
            break
    assert pane.view.viewport().height() % h >= 3
    feed = Feed()
    feed.rx(uplink() * 100)
    pane.pull(feed.session)
    qtbot.wait(20)
    for i in range(12):  # two lines at a time, as a 20 Hz chassis read every 0.1 s gives
        feed.rx(uplink(vx=i) + uplink(vx=100 + i))
        pane.pull(feed.session)
        qtbot.wait(10)
    vp = pane.view.viewport()
    origin = vp.mapTo(pane.window(), QPoint(0, 0))
    shown = vp.screen().grabWindow(pane.window().winId(), origin.x(), origin.y(),
                                   vp.width(), vp.height()).toImage()
    fresh = vp.grab().toImage()  # painted from scratch
    assert shown.size() == fresh.size()
    wrong = [y for y in range(shown.height())
             if any(shown.pixel(x, y) != fresh.pixel(x, y) for x in range(0, shown.width(), 2))]
    assert wrong == [], f"pixel rows that scrolling left stale: {wrong[:12]}"


# -- following, fields, the decoded table, copy (issue 12, points 3, 5, 6, 7) ---------------

def _wheel(view, notches: int) -> None:
    """Turn the mouse wheel over the rows (positive: up, away from the newest line)."""
    from PySide6.QtCore import QPointF
    from PySide6.QtGui import QWheelEvent
    from PySide6.QtWidgets import QApplication
    vp = view.viewport()
    at = QPointF(vp.rect().center())
    event = QWheelEvent(at, QPointF(vp.mapToGlobal(at.toPoint())), QPoint(0, 0),
                        QPoint(0, 120 * notches), Qt.MouseButton.NoButton,
                        Qt.KeyboardModifier.NoModifier, Qt.ScrollPhase.NoScrollPhase, False)
    QApplication.sendEvent(vp, event)


def _newest_on_screen(view) -> bool:
    rect = view.row_rect(len(view.rows) - 1)
    return view.viewport().rect().contains(rect.topLeft()) and \
        rect.bottom() <= view.viewport().rect().bottom()


def test_a_fresh_pane_has_its_scroll_bar_and_end_brings_back_the_newest_line(pane, qtbot):
    view = pane.view
    assert view.verticalScrollBar().isVisible()  # before any line, not only once it overflows
    feed = Feed()
    for vx in range(300):
        feed.rx(uplink(vx=vx))
    pane.pull(feed.session)
    assert _newest_on_screen(view)
    _wheel(view, 5)
    feed.rx(uplink(vx=1000))
    pane.pull(feed.session)
    assert not _newest_on_screen(view)
    qtbot.keyClick(view, Qt.Key.Key_End)
    assert _newest_on_screen(view) and view.rows[-1].entry.data == uplink(vx=1000)
    feed.rx(uplink(vx=1001) + uplink(vx=1002))
    pane.pull(feed.session)
    assert _newest_on_screen(view) and view.rows[-1].entry.data == uplink(vx=1002)
    assert pane.follow_check.isChecked()


def test_scrolling_up_unticks_follow_and_counts_the_lines_that_came_since(pane, qtbot):
    view = pane.view
    feed = Feed()
    feed.rx(uplink() * 200)
    pane.pull(feed.session)
    assert pane.follow_check.isChecked() and not view.jump_button.isVisible()
    _wheel(view, 3)
    assert not pane.follow_check.isChecked()  # not "Follow" ticked on a view that stays put
    for i in range(7):
        feed.rx(uplink(vx=i))
        pane.pull(feed.session)
    assert view.jump_button.isVisible() and "7 new line" in view.jump_button.text()
    assert not _newest_on_screen(view)
    qtbot.mouseClick(view.jump_button, Qt.MouseButton.LeftButton)
    assert pane.follow_check.isChecked() and _newest_on_screen(view)
    assert not view.jump_button.isVisible()
    # Ticking Follow again, and Resume, bring the newest line back too.
    _wheel(view, 3)
    feed.rx(uplink(vx=50))
    pane.pull(feed.session)
    assert not _newest_on_screen(view)
    pane.follow_check.click()
    assert pane.follow_check.isChecked() and _newest_on_screen(view)
    _wheel(view, 3)
    pane.pause_button.click()
    feed.rx(uplink(vx=51))
    pane.pull(feed.session)
    pane.pause_button.click()
    pane.pull(feed.session)
    assert _newest_on_screen(view) and view.rows[-1].entry.data == uplink(vx=51)
    # Scrolling back down to the bottom follows again.
    _wheel(view, 3)
    assert not pane.follow_check.isChecked()
    _wheel(view, -10)
    assert pane.follow_check.isChecked()
    feed.rx(uplink(vx=52))
    pane.pull(feed.session)
    assert _newest_on_screen(view)


def _summary_end_x(pane, row: int) -> float:
    """Where the row's last character ends, in viewport coordinates."""
    view, d = pane.view, pane.delegate
    text = row_text(view.rows[row], d.show_time, d.summary_groups)
    return view.row_rect(row).x() + 4 + d.cw * len(text)


@pytest.mark.parametrize("imu", [False, True])
def test_scrolling_sideways_reaches_the_battery_and_the_imu(qtbot, tmp_path, imu):
    from PySide6.QtCore import QSettings
    settings = QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat)
    pane = ReceivePane(settings=settings)
    pane.resize(900, 400)
    qtbot.addWidget(pane)
    pane.show()
    assert pane.time_check.isChecked()
    if imu:
        pane.field_actions["imu"].trigger()  # the Fields menu
    feed = Feed()
    feed.rx(MANUAL_UPLINK * 3)
    pane.pull(feed.session)
    text = row_text(pane.view.rows[0], True, pane.delegate.summary_groups)
    assert text.endswith("battery 23.431 V")
    assert ("az 9.8995 m/s²" in text and "gz 0.0080 rad/s" in text) == imu
    bar = pane.view.horizontalScrollBar()
    assert _summary_end_x(pane, 0) > pane.view.viewport().width()  # it does need scrolling
    bar.setValue(bar.maximum())
    end = _summary_end_x(pane, 0)
    assert end <= pane.view.viewport().width()
    # and it is painted there: ink in the last characters ("23.431 V")
    image = pane.view.viewport().grab().toImage()
    rect = pane.view.row_rect(0)
    ink = _ink(image, QRect(int(end - 8 * pane.delegate.cw), max(0, rect.y()),
                            int(8 * pane.delegate.cw), rect.height()))
    assert len(ink) > 10
    # the choice is kept for the next start
    again = ReceivePane(settings=settings)
    qtbot.addWidget(again)
    assert again.field_actions["imu"].isChecked() == imu
    assert again.delegate.summary_groups == pane.delegate.summary_groups


def test_the_decoded_table_says_which_frame_it_shows_and_when_it_is_not_live(pane, qtbot):
    from assistant.link.core import LinkState
    t = pane.table

    def value(label: str) -> str:
        return next(t.item(r, 3).text() for r in range(t.rowCount())
                    if t.item(r, 0).text() == label)

    feed = Feed()
    pane.set_link_state(LinkState.OPEN, feed.session.log.link_seq)
    feed.rx(uplink(vx=100) + uplink(vx=200))
    pane.pull(feed.session)
    assert pane.table_caption.text() == "Newest frame, live"
    assert "RX byte 24" in pane.table_caption.toolTip()  # its time and place
    assert value("X velocity") == "0.200 m/s"  # the newest, without selecting anything
    pane.view.set_current(0)  # a selected line: its own time and offset
    assert value("X velocity") == "0.100 m/s"
    assert pane.table_caption.text().startswith("Selected line") and "RX byte 0" in \
        pane.table_caption.text()
    pane.live_button.click()
    assert value("X velocity") == "0.200 m/s" and "live" in pane.table_caption.text()

    pane.set_link_state(LinkState.CLOSED)  # the port closes: the frame is kept, and marked
    assert "port is closed" in pane.table_caption.text()
    assert "live" not in pane.table_caption.text()
    assert value("X velocity") == "0.200 m/s"
    feed.session.new_link(115200)  # another port opens: nothing of the old one passes as live
    pane.set_link_state(LinkState.OPEN, feed.session.log.link_seq)
    assert t.rowCount() == 0 and "waiting" in pane.table_caption.text()
    pane.view.set_current(0)
    assert "earlier connection" in pane.table_caption.text()
    pane.live_button.click()
    feed.rx(uplink(vx=300))
    pane.pull(feed.session)
    assert value("X velocity") == "0.300 m/s" and "live" in pane.table_caption.text()


def test_the_decoded_table_and_its_caption_follow_the_language(pane, qtbot):
    import re

    from PySide6.QtCore import QCoreApplication

    from assistant.link.core import LinkState
    from assistant.ui.translation import Translations
    translations = Translations(QCoreApplication.instance())
    feed = Feed()
    pane.set_link_state(LinkState.OPEN, feed.session.log.link_seq)
    feed.rx(MANUAL_UPLINK)
    pane.pull(feed.session)  # live: nothing selected
    try:
        translations.install("zh")
        pane.set_language("zh")
        qtbot.waitUntil(lambda: pane.table.horizontalHeaderItem(0).text() != "Field")
        assert re.search(r"[\u4e00-\u9fff]", pane.table_caption.text())
        labels = [pane.table.item(r, 0).text() for r in range(pane.table.rowCount())]
        assert "电池电压" in labels and "battery" not in labels
        assert re.search(r"[\u4e00-\u9fff]", pane.table.horizontalHeaderItem(0).text())
        pane.set_link_state(LinkState.CLOSED)
        assert re.search(r"[\u4e00-\u9fff]", pane.table_caption.text())
        assert not re.search(r"[A-Za-z]{3,}", pane.table_caption.text())
    finally:
        translations.install("en")
        pane.set_language("en")
    qtbot.waitUntil(lambda: "closed" in pane.table_caption.text())


def test_copied_lines_decode_to_the_same_frames(pane, qtbot):
    import io
    import json

    from PySide6.QtGui import QGuiApplication

    from assistant.cli import main
    feed = Feed()
    frames = [uplink(vx=v, vz=-v, battery_mv=23000 + v) for v in range(5)]
    feed.rx(frames[0] + b"boot ok\r\n" + frames[1] + uplink(vx=9, bcc_delta=1) + frames[2])
    feed.items(Sent(time.time(), 0.0, command(vx=100), "command"), Gap(1.0, 3.5, 0))
    feed.rx(frames[3] + frames[4])
    pane.field_actions["imu"].trigger()
    pane.pull(feed.session)
    pane.view.select_all()
    pane.copy_selection()
    text = QGuiApplication.clipboard().text()
    assert "TX 7B" in text and "link lost" in text and ":" in text.split()[0]

    def decode(*args, text=text):
        out = io.StringIO()
        assert main(["decode", "--json", *args], out=out, stdin=io.StringIO(text)) == 0
        return [json.loads(line) for line in out.getvalue().splitlines()]

    events = decode()
    received = b"".join(r.entry.data for r in pane.view.rows if r.entry.kind != SENT)
    assert events == decode(text=received.hex())  # every event and its offset, the summary
    got = [e for e in events if e["kind"] == "uplink"]
    assert [(e["vx"], e["vz"], e["battery"]) for e in got] == \
        [(v / 1000, -v / 1000, (23000 + v) / 1000) for v in range(5)]
    assert [e["kind"] for e in events].count("bad_checksum") == 1
    commands = [e for e in decode("--commands") if e["kind"] == "command"]
    assert [c["vx"] for c in commands] == [0.1]


class _CountingPainter(QPainter):
    """A painter that counts the texts it is asked to shape (drawText) and the glyph runs."""

    def __init__(self, device) -> None:
        super().__init__(device)
        self.texts: list[str] = []
        self.runs = 0

    def drawText(self, *args):  # noqa: N802 - Qt's name
        self.texts.append(str(args[-1]))
        return super().drawText(*args)

    def drawGlyphRun(self, *args):  # noqa: N802 - Qt's name
        self.runs += 1
        return super().drawGlyphRun(*args)


def _paint_rows(painter_of, pane, image: QImage, draw_cells=None) -> _CountingPainter:
    rows = pane.view.rows
    painter = painter_of(image)
    delegate = pane.delegate
    if draw_cells is not None:
        delegate.cells.draw = draw_cells
    try:
        for i, row in enumerate(rows):
            rect = QRect(0, i * delegate.row_height, image.width(), delegate.row_height)
            delegate.paint(painter, row, rect, False, QColor("blue"), QColor("white"))
    finally:
        painter.end()
        if draw_cells is not None:
            del delegate.cells.draw
    return painter


def test_a_frames_stamp_and_reading_are_drawn_as_glyphs_not_shaped_text(pane):
    """drawText shapes its string at every call: the stamp and the reading of every frame's
    row were most of the pane's painting.  They are glyph runs at arithmetic positions, and
    the pixels are the very ones drawText gives."""
    feed = Feed()
    feed.rx(MANUAL_UPLINK + uplink(vx=-1250, battery_mv=24500) + MANUAL_UPLINK)
    pane.pull(feed.session)
    assert len(pane.view.rows) == 3
    size = (1100, 3 * pane.delegate.row_height)
    fast, slow = (QImage(*size, QImage.Format.Format_RGB32) for _ in range(2))
    fast.fill(QColor("white"))
    slow.fill(QColor("white"))
    painter = _paint_rows(_CountingPainter, pane, fast)
    assert painter.texts == [] and painter.runs == 6  # stamp and reading, three rows
    painter = _paint_rows(_CountingPainter, pane, slow, draw_cells=lambda *a: False)
    assert len(painter.texts) == 6 and painter.runs == 0  # (the old way, to compare)
    assert fast == slow


def test_a_reading_with_a_character_the_font_lacks_is_left_to_drawtext(pane):
    """A character the pane's font has no glyph for (drawText takes it from a fallback font)
    makes the text go through drawText."""
    cells = pane.delegate.cells
    image = QImage(400, 40, QImage.Format.Format_RGB32)
    painter = QPainter(image)
    try:
        assert cells.draw(painter, 4, 20, "vx 0.155 m/s")
        lacking = next(ch for ch in ("\ue000", "\U0010fffd", "\u4e2d")
                       if 0 in cells.raw.glyphIndexesForString(ch))
        assert not cells.draw(painter, 4, 20, f"vx {lacking}")
    finally:
        painter.end()


def test_a_reading_is_drawn_up_to_the_edge_of_sight_and_no_further(pane):
    """In a window of ordinary size the pane shows a third of a frame's reading: the rest is
    not drawn (it cost as much as the row's hex), and what is in sight is the same."""
    feed = Feed()
    feed.rx(MANUAL_UPLINK + uplink(vx=-1250, battery_mv=24500))
    pane.pull(feed.session)
    delegate = pane.delegate
    summary_x = delegate.hex_x() + delegate.cw * (3 * 24 + 1)
    right = int(summary_x + 12.5 * delegate.cw)  # twelve and a half characters in sight
    size = (1100, 2 * delegate.row_height)
    whole, cut = (QImage(*size, QImage.Format.Format_RGB32) for _ in range(2))
    glyphs = {}
    for image, edge in ((whole, None), (cut, right)):
        image.fill(QColor("white"))

        class Counting(QPainter):
            def drawGlyphRun(self, pos, run, edge=edge):  # noqa: N802 - Qt's name
                glyphs.setdefault(edge, []).append(len(run.glyphIndexes()))
                return super().drawGlyphRun(pos, run)

        painter = Counting(image)
        try:
            delegate.begin(painter, edge)
            for i, row in enumerate(pane.view.rows):
                rect = QRect(0, i * delegate.row_height, size[0], delegate.row_height)
                delegate.paint(painter, row, rect, False, QColor("blue"), QColor("white"))
        finally:
            painter.end()
    assert whole.copy(0, 0, right + 1, size[1]) == cut.copy(0, 0, right + 1, size[1])
    readings = glyphs[right][1::2]  # (stamp, reading) per row
    in_sight = int((right - summary_x) / delegate.cw)  # whole characters in sight
    assert readings == [in_sight + 2] * 2  # and two more, for a glyph's overhang
    assert all(n > 40 for n in glyphs[None][1::2])
    assert cut.copy(right + 3 * int(delegate.cw), 0, 200, size[1]) != \
        whole.copy(right + 3 * int(delegate.cw), 0, 200, size[1])  # (the rest was not drawn)


def test_a_colours_hex_glyphs_are_made_all_at_once_and_as_each_alone_would_be(pane):
    """The first frame in a colour makes all 256 of its two-digit glyphs on one image (one
    painter, not one each: ~130 us a glyph in the running window, for a minute of noise),
    one colour a paint, the others' glyphs one at a time meanwhile (all eight colours of a
    frame at once made its paint a 76 ms stall); each is the very pixmap a painter of its
    own would draw."""
    from PySide6.QtCore import QPointF

    feed = Feed()
    feed.rx(MANUAL_UPLINK + uplink(vx=-1250, battery_mv=24500))
    pane.pull(feed.session)
    delegate = pane.delegate
    image = QImage(1100, 2 * delegate.row_height, QImage.Format.Format_RGB32)
    colours = set(delegate._columns(UPLINK)[1])
    assert len(colours) > 2
    _paint_rows(QPainter, pane, image)
    whole = [c for c in colours if len(delegate._glyphs[c]) == 256]
    assert len(whole) == 1  # one colour's sheet in this paint, the others' glyphs alone
    w, h = 2 * delegate.cw + 1, delegate.row_height
    for colour in sorted(colours):
        for value, made in list(delegate._glyphs[colour].items())[:3]:
            alone = QImage(int(w + 1), int(h + 1), QImage.Format.Format_ARGB32_Premultiplied)
            alone.fill(Qt.GlobalColor.transparent)
            painter = QPainter(alone)
            painter.setFont(delegate.font)
            painter.setPen(QColor(colour))
            painter.drawText(QPointF(0, delegate.metrics.ascent()), f"{value:02X}")
            painter.end()
            assert made.toImage().convertToFormat(
                QImage.Format.Format_ARGB32_Premultiplied) == alone, (colour, value)
    _paint_rows(QPainter, pane, image)  # the next paint: the next colour short of a glyph
    feed.rx(uplink(vx=-1249, battery_mv=24501))
    pane.pull(feed.session)
    image = QImage(1100, 3 * delegate.row_height, QImage.Format.Format_RGB32)
    _paint_rows(QPainter, pane, image)
    assert sum(len(delegate._glyphs[c]) == 256 for c in colours) == 2


def test_a_live_refresh_touches_only_the_cells_of_the_fields_that_changed(pane, monkeypatch):
    """Frame after frame, the decoded table formats the fields whose bytes are new and asks
    the table for the items of the cells that changed, and nothing else (asking for every
    item's text was most of a refresh's ~0.7 ms)."""
    from PySide6.QtWidgets import QTableWidget

    feed = Feed()
    feed.rx(uplink(vx=100))
    pane.pull(feed.session)
    before = pane._newest_frame
    feed.rx(uplink(vx=200))
    pane.pull(feed.session)  # (throttled: the table still shows the first frame)
    after = pane._newest_frame
    t = pane.table

    def texts() -> dict:
        return {(r, c): t.item(r, c).text() for r in range(t.rowCount()) for c in range(5)}

    pane._show_table(before)
    shown = texts()
    asked = []
    real_item = QTableWidget.item
    monkeypatch.setattr(QTableWidget, "item",
                        lambda self, r, c: (asked.append((r, c)), real_item(self, r, c))[1])
    pane._show_table(after)
    monkeypatch.setattr(QTableWidget, "item", real_item)
    now = texts()
    changed = {cell for cell in now if now[cell] != shown[cell]}
    assert "0.200 m/s" in now.values()
    assert changed and set(asked) == changed  # vx's and the checksum's changed cells only
    monkeypatch.setattr(QTableWidget, "item",
                        lambda self, r, c: (asked.append((r, c)), real_item(self, r, c))[1])
    asked.clear()
    pane._show_table(after)  # the same bytes again: nothing to do
    assert asked == []


def test_a_floods_pull_measures_one_line_of_each_kind_and_keeps_the_widest(pane, monkeypatch):
    # A flood's pull is the log's 5000 lines at once: one row each, but only one row of each
    # kind of line is measured (a frame type's full lines all paint as wide), and the widest
    # of them (a long stray run's, here) still sets how far the view scrolls sideways.
    feed = Feed()
    feed.rx(uplink() * 2000 + b"boot banner, a long one " * 4 + uplink() * 2000)
    measured = []
    real = pane.delegate.width
    monkeypatch.setattr(pane.delegate, "width", lambda row: (measured.append(row), real(row))[1])
    pane.pull(feed.session)
    assert len(pane.view.rows) > 4000
    assert len(measured) <= 4  # frames, the stray run's full rows and its last
    assert pane.delegate.row_width == max(real(r) for r in pane.view.rows)
    # a whole line is its log entry, no object made for it; a long stray run is in pieces
    entries = feed.session.log.entries_since(0)
    assert pane.view.rows[0] is entries[0] and pane.view.rows[-1] is entries[-1]
    pieces = [r for r in pane.view.rows if r.entry.kind == "stray"]
    assert len(pieces) > 1 and b"".join(r.data for r in pieces) == pieces[0].entry.data


def test_lines_said_to_have_fallen_out_while_paused_are_the_last_pauses_only(qtbot):
    pane = ReceivePane()
    qtbot.addWidget(pane)
    pane.show()
    feed = Feed()
    feed.session = Session(capacity=10)
    # not paused: 25 lines between two pulls (a flood, or the pane out of sight) outrun the
    # 10-line log; that is scrollback going by, not a pause's loss
    for vx in range(25):
        feed.rx(uplink(vx=vx))
    pane.pull(feed.session)
    pane.pause_button.click()
    for vx in range(25, 40):  # 15 lines while paused: 5 fall out of the log
        feed.rx(uplink(vx=vx))
        pane.pull(feed.session)
    pane.pause_button.click()
    pane.pull(feed.session)
    said = pane.paused_label.text()  # ("5 lines" once the English catalogue's plurals are in)
    assert said.startswith("5 line") and said.endswith("fell out of the scrollback while paused")
    # a pause in which nothing fell out says nothing
    pane.pause_button.click()
    feed.rx(uplink(vx=40))
    pane.pause_button.click()
    pane.pull(feed.session)
    assert pane.paused_label.text() == ""
