"""The plots' and the path's pyqtgraph views paint with the garbage collector held off (see
assistant/ui/graphics.py: a collection inside the scene's paint could free a graphics item
Qt is drawing), and give it back after, even when the paint fails."""
from __future__ import annotations

import gc

import pyqtgraph as pg
import pytest

from assistant.ui.graphics import GraphicsLayoutWidget, PlotWidget


@pytest.mark.parametrize("cls, base", [(PlotWidget, pg.GraphicsView),
                                       (GraphicsLayoutWidget, pg.GraphicsView)])
def test_the_scene_paints_with_no_collection_and_the_collector_comes_back(qtbot, monkeypatch,
                                                                            cls, base):
    seen = []
    real = base.paintEvent

    def paint(self, event):
        seen.append(gc.isenabled())
        return real(self, event)

    monkeypatch.setattr(base, "paintEvent", paint)
    view = cls()
    qtbot.addWidget(view)
    view.resize(200, 150)
    view.show()
    assert gc.isenabled()
    view.grab()
    assert seen and not any(seen)
    assert gc.isenabled()

    def broken(self, event):
        raise RuntimeError("a paint that fails")

    monkeypatch.setattr(base, "paintEvent", broken)
    view.grab()  # the boundary catches it, and the collector is on again
    assert gc.isenabled()
