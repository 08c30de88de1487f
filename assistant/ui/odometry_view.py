"""The top-down odometry view: the x–y path dead-reckoned from the reported velocities, the
robot's pose as a triangle, and a read-out of x, y, θ and the distance, with a Reset button.
It samples an ``Odometry`` on the window's display clock, only while shown and only when the
pose moved."""
from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, Qt
from PySide6.QtGui import QPolygonF
from PySide6.QtWidgets import (QGraphicsPolygonItem, QHBoxLayout, QLabel, QPushButton,
                               QVBoxLayout, QWidget)

from ..session.odometry import Odometry, Pose
from . import palette
from .boundary import qt_override
from .graphics import PlotWidget
from .display_clock import DisplayClock
from .retranslating import Retranslating

REFRESH_MS = 100  # a path grows slowly: 10 Hz looks smooth
PATH_COLOR = "#1f5fbf"
ROBOT_COLOR = "#c62828"
# The robot marker's length as a share of the visible span, within these bounds (m): big
# enough to see the heading on a 20 m drive, not bigger than a chassis on a 1 m one.
MARKER_SHARE = 0.08
MARKER_MIN_M, MARKER_MAX_M = 0.05, 1.0
MIN_VIEW_M = 1.0  # the view never zooms closer than this span, so a parked robot is framed


def triangle(pose: Pose, length: float) -> tuple[np.ndarray, np.ndarray]:
    """A closed isosceles triangle at the pose, its apex pointing along θ (x forward)."""
    local = np.array([[length * 0.6, 0.0], [-length * 0.4, length * 0.25],
                      [-length * 0.4, -length * 0.25], [length * 0.6, 0.0]])
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    x = pose.x + local[:, 0] * c - local[:, 1] * s
    y = pose.y + local[:, 0] * s + local[:, 1] * c
    return x, y


class OdometryView(Retranslating, QWidget):
    """Attributes: ``plot`` (the pyqtgraph PlotItem), ``path_curve``, ``robot``, ``readout``
    (QLabel), ``reset_button``, ``redraws``."""

    def __init__(self, odometry: Odometry | None = None, parent: QWidget | None = None,
                 clock: DisplayClock | None = None) -> None:
        """``clock``: the window's display clock (a view of its own has one of its own)."""
        super().__init__(parent)
        self.odometry: Odometry | None = None
        self.redraws = 0
        self._drawn: int | None = None

        self.graphics = PlotWidget(background="w", enableMenu=False)  # no menu: see plots
        self.plot = self.graphics.getPlotItem()
        self.plot.setAspectLocked(True, ratio=1.0)
        self.plot.showGrid(x=True, y=True, alpha=0.3)
        self.plot.setMenuEnabled(False)
        for name in ("left", "bottom"):
            self.plot.getAxis(name).enableAutoSIPrefix(False)
        self.path_curve = pg.PlotDataItem(pen=pg.mkPen(PATH_COLOR, width=1.5), antialias=False)
        self.start_marker = pg.ScatterPlotItem([0.0], [0.0], size=7, symbol="o",
                                               brush=pg.mkBrush(palette.TIME), pen=None)
        self.robot = QGraphicsPolygonItem()
        pen = pg.mkPen(ROBOT_COLOR, width=1.5)
        pen.setCosmetic(True)  # a pixel wide whatever the zoom
        self.robot.setPen(pen)
        self.robot.setBrush(pg.mkBrush(ROBOT_COLOR + "60"))
        for item in (self.path_curve, self.start_marker, self.robot):
            self.plot.addItem(item)

        self.readout = QLabel(objectName="odometry_readout")
        self.readout.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.reset_button = QPushButton(objectName="odometry_reset")
        self.reset_button.clicked.connect(self.reset)
        bar = QHBoxLayout()
        bar.setContentsMargins(4, 2, 4, 2)
        bar.addWidget(self.readout, 1)
        bar.addWidget(self.reset_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addLayout(bar)
        layout.addWidget(self.graphics, 1)

        clock = clock if clock is not None else DisplayClock(self)
        self.timer = clock.add("path", self.refresh, REFRESH_MS / 1000)
        self.retranslate()
        if odometry is not None:
            self.set_odometry(odometry)

    def retranslate(self) -> None:
        self.reset_button.setText(self.tr("Reset"))
        self.reset_button.setToolTip(self.tr("Put the robot back at the origin and clear the path"))
        self.plot.setLabel("left", self.tr("y (m, left)"))
        self.plot.setLabel("bottom", self.tr("x (m, forward at the start)"))
        self._show_readout()

    def set_odometry(self, odometry: Odometry | None) -> None:
        self.odometry = odometry
        self._drawn = None
        self.refresh()

    def reset(self) -> None:
        if self.odometry is not None:
            self.odometry.reset()
            self.refresh()

    @qt_override()
    def showEvent(self, event) -> None:
        super().showEvent(event)
        self.timer.start()
        self.refresh()

    @qt_override()
    def hideEvent(self, event) -> None:
        self.timer.stop()
        super().hideEvent(event)

    def refresh(self) -> bool:
        """Redraw if shown and the odometry changed; True when it redrew."""
        odo = self.odometry
        if odo is None or not self.isVisible() or odo.version == self._drawn:
            return False
        x, y = odo.path()
        self.path_curve.setData(x, y)
        pose = odo.pose
        lo_x, hi_x = min(x.min(), pose.x), max(x.max(), pose.x)
        lo_y, hi_y = min(y.min(), pose.y), max(y.max(), pose.y)
        span = max(hi_x - lo_x, hi_y - lo_y, MIN_VIEW_M)
        length = min(MARKER_MAX_M, max(MARKER_MIN_M, span * MARKER_SHARE))
        rx, ry = triangle(pose, length)
        self.robot.setPolygon(QPolygonF([QPointF(a, b) for a, b in zip(rx.tolist(), ry.tolist())]))
        pad = span * 0.08 + length
        cx, cy = (lo_x + hi_x) / 2, (lo_y + hi_y) / 2
        half = span / 2 + pad
        self.plot.setRange(xRange=(cx - half, cx + half), yRange=(cy - half, cy + half),
                           padding=0)
        self._drawn = odo.version
        self.redraws += 1
        self._show_readout()
        return True

    def _show_readout(self) -> None:
        if self.odometry is None:
            self.readout.setText("")
            return
        p = self.odometry.pose
        self.readout.setText(
            self.tr("x %1 m   y %2 m   θ %3°   distance %4 m")
            .replace("%1", f"{p.x:+.3f}").replace("%2", f"{p.y:+.3f}")
            .replace("%3", f"{p.heading_deg:+.1f}").replace("%4", f"{self.odometry.distance:.3f}"))
