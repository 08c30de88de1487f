"""The receive pane: every field of the manual's frame named and coloured, bad frames marked,
stray text readable, pausing loses nothing, the scrollback is capped."""
from __future__ import annotations

import time

import pytest
from PySide6.QtCore import QPoint, QRect, Qt
from PySide6.QtGui import QColor, QImage, QPainter
from wire import MANUAL_UPLINK, STOP_COMMAND, command, uplink

from assistant.link.core import Gap, Received, Sent
from assistant.protocol import UPLINK, StreamParser
from assistant.session import Session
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
