"""pyqtgraph's views with the garbage collector held off while the scene paints.

Why: three full test runs in a row segfaulted inside pyqtgraph's GraphicsView.paintEvent
(in Qt's own QGraphicsView painting, under no Python frame of an item), each after ~1300
tests, never in a shorter run.  Python code runs inside that paint (pyqtgraph's items paint
in Python) and its allocations can start a full collection there; one that frees the last
Python reference of a graphics item still in the scene deletes the C++ item while Qt is
walking the scene's items: a use after free, as timing-dependent as what was seen.  Holding
the collector off for the paint (it runs at the next allocation after) removes that window.
The same crash in the real window would end the process with the link — so it is fixed here
for the program, not only for the tests.
"""
from __future__ import annotations

import gc

import pyqtgraph as pg

from .boundary import qt_override


def _paint_without_collecting(paint, view, event):
    enabled = gc.isenabled()
    gc.disable()
    try:
        return paint(view, event)
    finally:
        if enabled:
            gc.enable()


class PlotWidget(pg.PlotWidget):
    """pg.PlotWidget; see the module's docstring."""

    @qt_override()
    def paintEvent(self, event) -> None:  # noqa: N802 - Qt's name
        _paint_without_collecting(pg.PlotWidget.paintEvent, self, event)


class GraphicsLayoutWidget(pg.GraphicsLayoutWidget):
    """pg.GraphicsLayoutWidget; see the module's docstring."""

    @qt_override()
    def paintEvent(self, event) -> None:  # noqa: N802 - Qt's name
        _paint_without_collecting(pg.GraphicsLayoutWidget.paintEvent, self, event)
