"""The plots panel: what the curves hold, the controls, the cursor read-out and PNG export."""
from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QPointF
from PySide6.QtGui import QImage
from wire import command, uplink

from assistant.traffic import Received, Sent
from assistant.protocol import UPLINK, StreamParser
from assistant.session.telemetry import Telemetry
from assistant.ui.plots import PLOT_GROUPS, PlotsPanel

BYTE_S = 10 / 115200


class Feed:
    """Uplink frames at 20 Hz, one read each, through the real parser."""

    def __init__(self, tel: Telemetry) -> None:
        self.tel = tel
        self.parser = StreamParser()
        self.mono = 100.0

    def frames(self, n: int, **fields) -> None:
        items = []
        for i in range(n):
            self.mono += 0.05
            vx = fields.get("vx", i)
            data = uplink(vx=vx, vz=fields.get("vz", -i), battery_mv=fields.get("mv", 24000))
            items.append(Received(0, self.mono, self.parser.offset, data, self.parser.feed(data)))
        self.tel.ingest(items)


@pytest.fixture
def panel(qtbot):
    tel = Telemetry()
    w = PlotsPanel(tel)
    qtbot.addWidget(w)
    w.resize(900, 600)
    w.show()
    w.timer.stop()  # the tests call refresh() themselves
    return w


def test_every_plotted_channel_is_a_status_field_of_its_plot_group(panel):
    for group in PLOT_GROUPS:
        names = [ch.field.name for ch in panel.channels[group] if not ch.commanded]
        assert names == [f.name for f in UPLINK.value_fields if f.group == group]
    assert [ch.key for ch in panel.channels["velocity"] if ch.commanded] == \
        ["command.vx", "command.vy", "command.vz"]


def test_after_a_refresh_the_curves_hold_the_decoded_values(panel):
    feed = Feed(panel.telemetry)
    feed.frames(40, mv=23431)
    assert panel.refresh()
    x, y = panel.curves["vx"].getData()
    assert y.tolist() == [i / 1000 for i in range(40)]
    np.testing.assert_allclose(x, -np.arange(39, -1, -1) * 0.05, atol=1e-9)  # s before newest
    assert panel.curves["vz"].getData()[1].tolist() == [-i / 1000 for i in range(40)]
    assert set(panel.curves["battery"].getData()[1].tolist()) == {23.431}
    assert panel.curves["az"].getData()[1][0] == 16384 / 1672
    assert not panel.refresh()  # nothing new: no redraw


def test_the_commanded_curve_is_the_step_line_of_the_commands_sent(panel):
    feed = Feed(panel.telemetry)
    feed.frames(10)
    panel.telemetry.ingest([Sent(0, 100.1, command(vx=100), "command"),
                            Sent(0, 100.3, command(vx=-200, vz=300), "command")])
    feed.frames(4)  # newest frame at 100.7
    panel.refresh()
    x, y = panel.curves["command.vx"].getData()
    np.testing.assert_allclose(x, [-0.6, -0.4, -0.4, 0.0], atol=1e-9)
    assert y.tolist() == [0.1, 0.1, -0.2, -0.2]
    assert panel.curves["command.vz"].getData()[1].tolist() == [0.0, 0.0, 0.3, 0.3]


def test_the_window_selector_changes_the_visible_span(panel):
    Feed(panel.telemetry).frames(1200)  # 60 s
    panel.refresh()
    assert panel.curves["vx"].getData()[0].min() == pytest.approx(-59.95)
    panel.window_combo.setCurrentIndex(panel.window_combo.findData(10.0))
    assert panel.window_s == 10.0
    assert panel.plots["battery"].vb.viewRange()[0] == pytest.approx([-10.0, 0.0])
    x, y = panel.curves["vx"].getData()
    assert x.min() >= -10.0 and y[-1] == 1.199 and x.size in (200, 201)  # float edges
    panel.set_window(600.0)
    assert panel.window_combo.currentData() == 600.0
    assert panel.plots["velocity"].vb.viewRange()[0] == pytest.approx([-600.0, 0.0])


def test_pause_freezes_the_plots_while_the_telemetry_keeps_recording(panel):
    feed = Feed(panel.telemetry)
    feed.frames(20)
    panel.refresh()
    panel.pause_button.click()
    assert panel.paused
    before = panel.curves["vx"].getData()[1].copy()
    feed.frames(20, vx=777)
    assert not panel.refresh()
    assert panel.curves["vx"].getData()[1].tolist() == before.tolist()
    assert panel.telemetry.frames == 40 and panel.telemetry.last("vx") == 0.777
    panel.pause_button.click()
    assert not panel.paused and panel.curves["vx"].getData()[1][-1] == 0.777


def test_a_hidden_panel_does_not_redraw(panel):
    feed = Feed(panel.telemetry)
    feed.frames(5)
    panel.refresh()
    panel.hide()
    redraws = panel.redraws
    feed.frames(5, vx=5)
    assert not panel.refresh() and panel.redraws == redraws
    assert not panel.timer.isActive()
    panel.show()  # showing it catches up at once
    assert panel.redraws == redraws + 1 and panel.curves["vx"].getData()[1][-1] == 0.005


def test_field_labels_follow_the_language(panel):
    Feed(panel.telemetry).frames(5)
    panel.refresh()
    assert "X velocity" in panel.plots["velocity"].titleLabel.text
    panel.set_language("zh")
    assert "X 轴速度" in panel.plots["velocity"].titleLabel.text
    assert "X 轴加速度" in panel.plots["accel"].titleLabel.text
    assert "电池电压" in panel.plots["battery"].titleLabel.text
    assert "Z 轴加速度" in panel.plots["accel"].getAxis("right").labelText
    panel.set_language("en")
    assert "X 轴速度" not in panel.plots["velocity"].titleLabel.text


def test_export_png_writes_the_chosen_plot_as_an_image(panel, tmp_path):
    Feed(panel.telemetry).frames(50)
    panel.refresh()
    path = tmp_path / "velocity.png"
    panel.export_png("velocity", str(path), width=640)
    image = QImage(str(path))
    assert not image.isNull() and image.width() == 640 and image.height() > 50
    with pytest.raises(KeyError):
        panel.export_png("temperature", str(tmp_path / "x.png"))


def test_the_cursor_reads_each_channel_at_the_mouse_position(panel):
    Feed(panel.telemetry).frames(40, mv=23431)
    panel.refresh()
    plot = panel.plots["velocity"]
    x_wanted = -0.5  # 10 frames before the newest: vx = 29 mm/s, vz = -29 mrad/s
    scene = plot.vb.mapViewToScene(QPointF(x_wanted, 0.0))
    panel.on_mouse_moved(scene)
    assert panel.cursor_lines["accel"].value() == pytest.approx(x_wanted, abs=0.01)
    assert panel.cursor_lines["accel"].isVisible()
    text = panel.readout_text()
    assert "X velocity 0.029 m/s" in text and "Z velocity -0.029 rad/s" in text
    assert "battery 23.431 V" in text and "accel Z 9.799 m/s²" in text
    assert "0.029" in plot.titleLabel.text  # the header shows it too
    panel.on_mouse_moved(QPointF(-1000, -1000))  # off the plots
    assert panel.readout_text() == "" and not panel.cursor_lines["velocity"].isVisible()


def test_the_cursor_shows_nothing_across_a_break(panel):
    feed = Feed(panel.telemetry)
    feed.frames(10)
    feed.mono += 3.0  # 3 s of silence
    feed.frames(10)
    panel.refresh()
    text = panel.show_cursor(-2.0)  # inside the silence
    assert "X velocity – m/s" in text
    x, y = panel.curves["vx"].getData()
    assert np.isnan(y).sum() == 1 and panel.curves["vx"].opts["connect"] == "finite"


def test_each_axis_of_a_sensor_is_its_own_hue_and_the_right_axis_wears_accel_zs(panel):
    def pen_of(key):
        return panel.curves[key].opts["pen"].color().name()

    for group in (("vx", "vy", "vz"), ("ax", "ay", "az"), ("gx", "gy", "gz")):
        colours = [pen_of(k) for k in group]
        assert len(set(colours)) == 3, (group, colours)  # not three shades of one: three hues
    hues = [_hue(pen_of(k)) for k in ("ax", "ay", "az")]
    assert min(abs(a - b) % 360 for a in hues for b in hues if a != b) >= 60
    plot = panel.plots["accel"]
    assert plot.getAxis("right").textPen().color().name() == pen_of("az")


def _hue(name: str) -> int:
    from PySide6.QtGui import QColor
    return QColor(name).hsvHue()
