"""The plots: velocities (measured, and the commanded ones dashed), accelerations, angular rates
and battery voltage, stacked on one time axis, drawn from a ``Telemetry`` at 20 Hz (the pace
the window takes data at while they are shown), on the window's display clock.

Channels, labels and units come from the UPLINK field table; colours from the palette, so a
colour means the same here as in the hex pane.  The x axis is seconds before the newest sample
(0 at the right edge): the view range stays fixed while data rolls through it, so pyqtgraph
clips and downsamples each curve once per redraw instead of twice.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape

import numpy as np
import pyqtgraph as pg
from pyqtgraph.exporters import ImageExporter
from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (QComboBox, QFileDialog, QHBoxLayout, QLabel, QMenu,
                               QToolButton, QVBoxLayout, QWidget)

from ..protocol.fields import UPLINK, Field
from ..session.telemetry import COMMAND_CHANNELS, Telemetry
from . import palette
from .boundary import qt_override
from .graphics import GraphicsLayoutWidget
from .display_clock import DisplayClock
from .retranslating import Retranslating

# 20 Hz: smooth to the eye, never per frame, and the pace the window takes data at while the
# plots are shown (30 Hz woke the window a third more for no new data)
REFRESH_MS = 50
REDRAW_PIXELS = 2  # ...but only once the newest data has moved the curves this far
WINDOWS_S: tuple[float, ...] = (10.0, 60.0, 600.0)
DEFAULT_WINDOW_S = 60.0
# The plots, top to bottom: one per field group of the status frame.
PLOT_GROUPS: tuple[str, ...] = ("velocity", "accel", "gyro", "battery")
# X, Y and Z of one sensor in three hues that cannot be mistaken for each other, the same in
# every plot — red, green, blue as RViz and most robotics tools draw the axes (three shades
# of one colour were indistinguishable where accel Z crosses X and Y).  Solid pens: dashes
# over thousands of points are slow to stroke.
_AXIS_HUE = {"x": "#d62728", "y": "#2ca02c", "z": "#1f63c6"}
# accel Z keeps gravity (about +9.8 m/s² at rest): on the axis of accel X and Y it would flatten
# them to a line at 0, so it gets its own axis on the right.
_OWN_AXIS = frozenset({"az"})
# The least y span a plot shows, so the noise of a robot at rest does not fill it.
_MIN_SPAN = {"velocity": 0.2, "accel": 1.0, "gyro": 0.2, "battery": 0.5}
_SAMPLES_PER_PIXEL = 1.0
_HEADER_PX = 18
_AXIS_PX = 62
# A cursor shows no value for a channel whose nearest sample is farther away than this many
# samples' spacing (a break, or the edge of the data).
_CURSOR_REACH_SAMPLES = 3.0


@dataclass(frozen=True)
class Channel:
    """One curve: the field it draws and whether it is the commanded value."""

    field: Field
    commanded: bool = False

    @property
    def key(self) -> str:
        return f"command.{self.field.name}" if self.commanded else self.field.name


def _pen_color(f: Field) -> QColor:
    if f.group in ("velocity", "accel", "gyro") and f.name[-1] in _AXIS_HUE:
        return QColor(_AXIS_HUE[f.name[-1]])
    return palette.field_color(f)


def _format(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{value:.3f}"


class PlotsPanel(Retranslating, QWidget):
    """Four stacked plots with a window selector, pause, a cursor read-out and PNG export.

    ``groups`` picks which plots it holds (default all four, always top to bottom).
    Signals: ``paused_changed(bool)``.  Attributes worth knowing: ``plots`` (group name ->
    pyqtgraph PlotItem), ``curves`` (channel key -> PlotDataItem; measured curves are keyed by
    field name, commanded ones ``command.vx`` ...), ``channels`` (group -> Channel tuple),
    ``side_views`` (accel Z's own right-hand view), ``cursor_lines``, ``window_s``, ``paused``,
    ``redraws`` (how many redraws happened: tests and the bench count them), ``timer`` (its
    turns on the display clock: start, stop, isActive).
    """

    paused_changed = Signal(bool)

    def __init__(self, telemetry: Telemetry | None = None, parent: QWidget | None = None,
                 lang: str = "en", groups: Sequence[str] = PLOT_GROUPS,
                 clock: DisplayClock | None = None) -> None:
        """``clock``: the window's display clock (a panel of its own has one of its own)."""
        super().__init__(parent)
        unknown = set(groups) - set(PLOT_GROUPS)
        if unknown or not groups:
            raise ValueError(f"plot groups are {', '.join(PLOT_GROUPS)}; got {list(groups)}")
        self.groups = tuple(g for g in PLOT_GROUPS if g in groups)  # always top to bottom
        self.lang = lang
        self.telemetry: Telemetry | None = None
        self.window_s = DEFAULT_WINDOW_S
        self.paused = False
        self.redraws = 0
        self._drawn: tuple | None = None  # what the curves show: (version, window, now)
        self._paused_now: float | None = None
        self._cursor_x: float | None = None
        self._data: dict[str, tuple[np.ndarray, np.ndarray]] = {}

        self.window_combo = QComboBox(objectName="plot_window")
        self.pause_button = QToolButton(checkable=True, objectName="plot_pause")
        self.export_button = QToolButton(objectName="plot_export",
                                         popupMode=QToolButton.ToolButtonPopupMode.InstantPopup)
        self.export_menu = QMenu(self)
        self.export_button.setMenu(self.export_menu)
        self.cursor_label = QLabel(objectName="plot_cursor_time")
        self.cursor_label.setTextFormat(Qt.TextFormat.PlainText)
        bar = QHBoxLayout()
        bar.setContentsMargins(4, 2, 4, 2)
        self.window_label = QLabel()
        for w in (self.window_label, self.window_combo, self.pause_button, self.export_button):
            bar.addWidget(w)
        bar.addStretch(1)
        bar.addWidget(self.cursor_label)

        self.graphics = GraphicsLayoutWidget()
        self.graphics.setBackground("w")
        self.graphics.ci.setSpacing(0)
        self.plots: dict[str, pg.PlotItem] = {}
        self.side_views: dict[str, pg.ViewBox] = {}  # field name -> its own y axis' view
        self.cursor_lines: dict[str, pg.InfiniteLine] = {}
        self.channels: dict[str, tuple[Channel, ...]] = {}
        self.curves: dict[str, pg.PlotDataItem] = {}
        self._build_plots()

        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(0)
        layout.addLayout(bar)
        layout.addWidget(self.graphics, 1)

        clock = clock if clock is not None else DisplayClock(self)
        self.timer = clock.add("plots", self.refresh, REFRESH_MS / 1000)
        self.window_combo.currentIndexChanged.connect(
            lambda i: self.set_window(self.window_combo.itemData(i)))
        self.pause_button.toggled.connect(self.set_paused)
        self.graphics.scene().sigMouseMoved.connect(self.on_mouse_moved)
        self.retranslate()
        self.set_language(lang)
        self._apply_x_range()
        if telemetry is not None:
            self.set_telemetry(telemetry)

    # -- building --------------------------------------------------------------------------

    def _build_plots(self) -> None:
        by_group: dict[str, list[Field]] = {g: [] for g in self.groups}
        for f in UPLINK.value_fields:
            if f.group in by_group:
                by_group[f.group].append(f)
        first: pg.PlotItem | None = None
        for row, group in enumerate(self.groups):
            # no context menus: they are never shown, and building four was a fifth of the
            # panel's first build (the first look at the tab must not stall the window)
            plot = self.graphics.addPlot(row=row, col=0, enableMenu=False)
            plot.setClipToView(True)
            plot.setDownsampling(auto=True, mode="peak")
            plot.showGrid(x=True, y=True, alpha=0.25)
            plot.setMenuEnabled(False)
            plot.hideButtons()
            plot.getAxis("left").setWidth(_AXIS_PX)
            plot.getAxis("left").enableAutoSIPrefix(False)  # the unit is in the label
            plot.getAxis("bottom").enableAutoSIPrefix(False)
            # Every plot has a right axis of the same width (empty but for accel Z's), so
            # the linked time axes line up.
            plot.showAxis("right")
            plot.getAxis("right").setWidth(_AXIS_PX)
            plot.getAxis("right").setStyle(showValues=False)
            plot.vb.setLimits(minYRange=_MIN_SPAN[group])
            if row < len(self.groups) - 1:
                plot.getAxis("bottom").setStyle(showValues=False)
            if first is None:
                first = plot
            else:
                plot.setXLink(first)
            # The y range is set by _fit_y from the arrays each redraw already holds: pyqtgraph's
            # auto-range asks every curve for its bounds on every redraw, and resets the axis
            # ticks whenever the range moves by a hair.
            plot.enableAutoRange(axis="y", enable=False)
            # The header row above each plot is its legend and, with the cursor, its read-out:
            # a legend inside the view would cover the newest data.
            plot.setTitle("")
            plot.titleLabel.opts["justify"] = "left"
            plot.titleLabel.setMaximumHeight(_HEADER_PX)
            plot.layout.setRowFixedHeight(0, _HEADER_PX)
            line = pg.InfiniteLine(angle=90, movable=False,
                                   pen=pg.mkPen(palette.TIME, width=1))
            line.setVisible(False)
            plot.addItem(line, ignoreBounds=True)
            channels = [Channel(f) for f in by_group[group]]
            if group == "velocity":
                channels += [Channel(f, commanded=True) for f in by_group[group]
                             if f.name in COMMAND_CHANNELS]
            for ch in channels:
                color = _pen_color(ch.field)
                if ch.commanded:
                    pen = pg.mkPen(color, width=1.5, style=Qt.PenStyle.DashLine)
                else:
                    pen = pg.mkPen(color, width=1)
                curve = pg.PlotDataItem(pen=pen, antialias=False, connect="finite")
                curve.setClipToView(True)
                curve.setDownsampling(auto=True, method="peak")
                # Peak mode keeps each group's min and max: one group per pixel column
                # already draws the exact envelope; pyqtgraph's default of 5 strokes ten
                # points per pixel for nothing.  (No setter exists for this option.)
                curve.opts["autoDownsampleFactor"] = _SAMPLES_PER_PIXEL
                if ch.field.name in _OWN_AXIS:
                    self._own_axis_view(plot, ch.field).addItem(curve)
                else:
                    plot.addItem(curve)
                self.curves[ch.key] = curve
            self.plots[group] = plot
            self.cursor_lines[group] = line
            self.channels[group] = tuple(channels)

    def _own_axis_view(self, plot: pg.PlotItem, f: Field) -> pg.ViewBox:
        """A second view over the plot sharing its x axis, with its y axis on the right."""
        view = pg.ViewBox(enableMenu=False)
        plot.scene().addItem(view)
        axis = plot.getAxis("right")
        axis.setStyle(showValues=True)
        axis.enableAutoSIPrefix(False)
        axis.linkToView(view)
        axis.setGrid(False)
        view.setXLink(plot.vb)
        view.enableAutoRange(axis="y", enable=False)
        view.setLimits(minYRange=_MIN_SPAN[f.group])

        def follow() -> None:
            view.setGeometry(plot.vb.sceneBoundingRect())

        plot.vb.sigResized.connect(follow)
        follow()
        self.side_views[f.name] = view
        return view

    # -- text ------------------------------------------------------------------------------

    def group_title(self, group: str) -> str:
        return {"velocity": self.tr("Velocity"), "accel": self.tr("Acceleration"),
                "gyro": self.tr("Angular rate"), "battery": self.tr("Battery")}[group]

    def channel_label(self, ch: Channel) -> str:
        label = ch.field.label.get(self.lang)
        return self.tr("%1 (command)").replace("%1", label) if ch.commanded else label

    def retranslate(self) -> None:
        """Every UI string (not the field labels: those follow ``set_language``)."""
        self.window_label.setText(self.tr("Window:"))
        current = self.window_s
        self.window_combo.blockSignals(True)
        self.window_combo.clear()
        for seconds in WINDOWS_S:
            text = (self.tr("%1 min").replace("%1", f"{seconds / 60:g}") if seconds >= 60 * 2
                    else self.tr("%1 s").replace("%1", f"{seconds:g}"))
            self.window_combo.addItem(text, seconds)
        self.window_combo.setCurrentIndex(max(0, self.window_combo.findData(current)))
        self.window_combo.blockSignals(False)
        self.pause_button.setText(self.tr("Resume") if self.paused else self.tr("Pause"))
        self.pause_button.setToolTip(self.tr("Freeze the plots; data is still recorded"))
        self.export_button.setText(self.tr("Export PNG"))
        self.export_menu.clear()
        for group in self.groups:
            action = self.export_menu.addAction(self.group_title(group) + "…")
            action.triggered.connect(lambda _=False, g=group: self._export_dialog(g))
        self._label_plots()

    def set_language(self, lang: str) -> None:
        """Axis titles, legends and read-outs name the fields in this language."""
        self.lang = lang
        self._label_plots()

    def _label_plots(self) -> None:
        for group, plot in self.plots.items():
            left = [ch.field for ch in self.channels[group] if ch.field.name not in _OWN_AXIS]
            units = ", ".join(dict.fromkeys(f.unit for f in left))
            plot.setLabel("left", f"{self.group_title(group)} ({units})")
            for f in [ch.field for ch in self.channels[group] if ch.field.name in _OWN_AXIS]:
                # the right axis in its trace's colour: which curve it scales is seen at once
                color = _pen_color(f).name()
                plot.setLabel("right", f"{f.label.get(self.lang)} ({f.unit})", color=color)
                axis = plot.getAxis("right")
                axis.setPen(pg.mkPen(color))
                axis.setTextPen(pg.mkPen(color))
            self._set_header(group, None)
        self.plots[self.groups[-1]].setLabel("bottom", self.tr("Time (s before the newest sample)"))
        if self._cursor_x is not None:
            self.show_cursor(self._cursor_x)

    def _set_header(self, group: str, x: float | None) -> str:
        """The plot's header: each channel in its colour, with its value at ``x`` when the
        cursor is on; a commanded value follows its measured one, after a dashed mark.
        Returns the same as plain text."""
        html, text = [], []
        commanded = {ch.field.name: ch for ch in self.channels[group] if ch.commanded}
        for ch in self.channels[group]:
            if ch.commanded or not self.curves[ch.key].isVisible():
                continue
            entry = ch.field.label.get(self.lang)
            if ch.field.name in _OWN_AXIS and x is None:
                entry += " " + self.tr("(right axis)")
            plain = entry
            if x is not None:
                entry += f" {_format(self.value_at(ch.key, x))} {ch.field.unit}"
                plain = entry
                cmd = commanded.get(ch.field.name)
                if cmd is not None and self.curves[cmd.key].isVisible():
                    value = _format(self.value_at(cmd.key, x))
                    entry += f" (╌ {value})"
                    plain += f" ({self.channel_label(cmd)} {value} {cmd.field.unit})"
            color = _pen_color(ch.field).name()
            html.append(f'<span style="color:{color}">── {escape(entry)}</span>')
            text.append(plain)
        if commanded and x is None:
            word = escape(self.tr("command"))  # outside the f-string, where lupdate sees it
            html.append(f'<span style="color:{palette.TIME}">╌╌ {word}</span>')
        self.plots[group].setTitle("&nbsp;&nbsp;&nbsp;".join(html), size="8pt")
        self.plots[group].layout.setRowFixedHeight(0, _HEADER_PX)
        return "  ".join(text)

    # -- controls --------------------------------------------------------------------------

    def set_telemetry(self, telemetry: Telemetry | None) -> None:
        self.telemetry = telemetry
        self._drawn = None
        self._paused_now = None if telemetry is None else telemetry.end

    def set_window(self, seconds: float) -> None:
        """Show the last ``seconds`` (one of WINDOWS_S in the selector; any span works)."""
        self.window_s = float(seconds)
        index = self.window_combo.findData(self.window_s)
        if index >= 0 and index != self.window_combo.currentIndex():
            self.window_combo.blockSignals(True)
            self.window_combo.setCurrentIndex(index)
            self.window_combo.blockSignals(False)
        self._apply_x_range()
        self.refresh()

    def set_paused(self, paused: bool) -> None:
        """Paused, the plots keep what they show (they can be zoomed and exported) while the
        telemetry goes on recording; resuming jumps to the newest data."""
        paused = bool(paused)
        if paused == self.paused:
            return
        self.paused = paused
        self._paused_now = self._drawn[2] if (paused and self._drawn) else None
        if self.pause_button.isChecked() != paused:
            self.pause_button.setChecked(paused)
        self.pause_button.setText(self.tr("Resume") if paused else self.tr("Pause"))
        if not paused:
            self._apply_x_range()
            self.refresh()
        self.paused_changed.emit(paused)

    def _apply_x_range(self) -> None:
        self.plots[self.groups[0]].setXRange(-self.window_s, 0, padding=0)

    # -- drawing ---------------------------------------------------------------------------

    @qt_override()
    def showEvent(self, event) -> None:
        super().showEvent(event)
        self.timer.start()
        self.refresh()

    @qt_override()
    def hideEvent(self, event) -> None:
        self.timer.stop()
        super().hideEvent(event)

    def refresh(self, force: bool = False) -> bool:
        """Redraw if the panel is visible and not paused and the telemetry changed (or the
        window did) by at least a pixel's worth of time (``force``: by anything); True when
        it redrew.  The tick calls it; so may anyone."""
        tel = self.telemetry
        if tel is None or not self.isVisible():
            return False
        if self.paused:
            if self._drawn is None or self._drawn[1] == self.window_s or self._paused_now is None:
                return False  # frozen; only a new window span re-reads up to the pause time
            now = self._paused_now
        else:
            now = tel.end
        key = (tel.version, self.window_s, now)
        if key == self._drawn:
            return False
        # New data moves the curves by (new time span / window) of the plot's width: wait
        # until that is REDRAW_PIXELS, or the eye sees nothing new for the CPU spent.  The 10 s
        # window redraws at the full ~30 Hz, the 60 s one at ~7 Hz, the 10 min one every
        # second or so.
        if (not force and self._drawn is not None and self._drawn[1] == self.window_s
                and not self.paused
                and now - self._drawn[2] < REDRAW_PIXELS * self._seconds_per_pixel()):
            return False
        self._draw(tel, now)
        self._drawn = key
        self.redraws += 1
        return True

    def _seconds_per_pixel(self) -> float:
        first = next(iter(self.plots.values()), None)
        width = first.getViewBox().width() if first is not None else 0
        return self.window_s / width if width > 1 else 0.0

    def _draw(self, tel: Telemetry, now: float) -> None:
        measured = [ch.field.name for chs in self.channels.values() for ch in chs
                    if not ch.commanded]
        commanded = [ch.field.name for chs in self.channels.values() for ch in chs
                     if ch.commanded]
        if math.isnan(now):
            empty = np.empty(0)
            for key, curve in self.curves.items():
                curve.setData(empty, empty)
                self._data[key] = (empty, empty)
            return
        series = tel.series(self.window_s, now, measured)
        x = series.t - now  # one x array, shared by every measured curve
        for name in measured:
            y = series.values[name]
            self.curves[name].setData(x, y)
            self._data[name] = (x, y)
        if commanded:
            cx, cy = tel.command_steps(self.window_s, now, commanded)
            cx = cx - now
            for name, y in cy.items():
                key = Channel(UPLINK.field(name), commanded=True).key
                self.curves[key].setData(cx, y)
                self._data[key] = (cx, y)
        self._fit_y()
        if self._cursor_x is not None:
            self.show_cursor(self._cursor_x)

    def _fit_y(self) -> None:
        """Each plot's y range: the data's, with a margin, changed only when the data leaves
        it or fills less than half of it (so the axis does not twitch with every sample)."""
        spans: dict[object, list[float]] = {}
        for group, channels in self.channels.items():
            for ch in channels:
                view = self.side_views.get(ch.field.name, self.plots[group].vb)
                y = self._data.get(ch.key, (None, np.empty(0)))[1]
                if y.size == 0 or not np.isfinite(y).any():
                    continue
                lo, hi = float(np.nanmin(y)), float(np.nanmax(y))
                span = spans.setdefault(view, [lo, hi, _MIN_SPAN[group]])
                span[0], span[1] = min(span[0], lo), max(span[1], hi)
        for view, (lo, hi, min_span) in spans.items():
            mid, half = (lo + hi) / 2, max(hi - lo, min_span) / 2
            lo, hi = mid - half, mid + half
            (cur_lo, cur_hi) = view.viewRange()[1]
            inside = cur_lo <= lo and hi <= cur_hi
            if inside and (hi - lo) > 0.5 * (cur_hi - cur_lo):
                continue
            margin = 0.08 * (hi - lo)
            view.setYRange(lo - margin, hi + margin, padding=0)

    # -- cursor ----------------------------------------------------------------------------

    def on_mouse_moved(self, scene_pos: QPointF) -> None:
        """The mouse moved over the plots (scene coordinates): the cursor follows it."""
        for plot in self.plots.values():
            if plot.vb.sceneBoundingRect().contains(scene_pos):
                self.show_cursor(plot.vb.mapSceneToView(scene_pos).x())
                return
        self.hide_cursor()

    def value_at(self, key: str, x: float) -> float:
        """The value a curve shows at ``x`` (seconds before the newest sample): the nearest
        sample, or the command in force; NaN where the curve shows nothing."""
        xs, ys = self._data.get(key, (np.empty(0), np.empty(0)))
        if xs.size == 0:
            return math.nan
        if key.startswith("command."):
            i = int(np.searchsorted(xs, x, side="right")) - 1
            return float(ys[i]) if 0 <= i and x <= xs[-1] else math.nan
        i = int(np.searchsorted(xs, x))
        candidates = [j for j in (i - 1, i) if 0 <= j < xs.size]
        j = min(candidates, key=lambda k: abs(xs[k] - x))
        spacing = (xs[-1] - xs[0]) / max(1, xs.size - 1)
        if abs(xs[j] - x) > max(spacing * _CURSOR_REACH_SAMPLES, 1e-3):
            return math.nan
        return float(ys[j])

    def show_cursor(self, x: float) -> str:
        """Put the cursor at ``x`` and show every visible channel's value there in the plot
        headers; returns the read-out as text, one plot a line."""
        self._cursor_x = x
        self.cursor_label.setText(self.tr("cursor: %1 s").replace("%1", f"{x:.3f}"))
        lines = []
        for group in self.plots:
            self.cursor_lines[group].setPos(x)
            self.cursor_lines[group].setVisible(True)
            lines.append(self._set_header(group, x))
        return "\n".join(lines)

    def readout_text(self) -> str:
        """The read-outs as plain text (empty while the cursor is hidden)."""
        return self.show_cursor(self._cursor_x) if self._cursor_x is not None else ""

    def hide_cursor(self) -> None:
        self._cursor_x = None
        self.cursor_label.setText("")
        for group in self.plots:
            self.cursor_lines[group].setVisible(False)
            self._set_header(group, None)

    @qt_override()
    def leaveEvent(self, event) -> None:
        self.hide_cursor()
        super().leaveEvent(event)

    # -- export ----------------------------------------------------------------------------

    def export_png(self, plot_name: str, path: str, width: int | None = None) -> None:
        """Write one plot (a name from ``groups``) as it is shown now to a PNG file."""
        plot = self.plots[plot_name]
        exporter = ImageExporter(plot)
        if width is not None:
            exporter.parameters()["width"] = int(width)
        exporter.export(path)

    def _export_dialog(self, group: str) -> None:
        path, _ = QFileDialog.getSaveFileName(
            self, self.tr("Export plot as PNG"), f"{group}.png", self.tr("PNG images (*.png)"))
        if path:
            if not path.lower().endswith(".png"):
                path += ".png"
            self.export_png(group, path)
