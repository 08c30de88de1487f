"""Benchmark: plot redraws at the 10 minute window.  Prints one JSON object.

    python bench/plots.py [--redraws 30]

Two telemetries are filled with 10 minutes of uplink frames through the real parser: one at
the firmware's 20 Hz, one at 480 frames/s (the 115200-baud line rate).  For each, a 1100×700
PlotsPanel (all four plots) and panels holding one plot alone are redrawn ``--redraws`` times
at the 10 minute window, with one more read of data ingested before every redraw.  A redraw
is ``refresh()`` (read the window, set the curves' data: pyqtgraph clips and downsamples
there) plus a synchronous repaint of the plots (the path building and stroking).  Figures:
median and max ms per redraw; the issue's target is one plot <= 15 ms.  Run it offscreen.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from assistant.traffic import Received, Sent  # noqa: E402
from assistant.protocol import UPLINK, StreamParser, encode_command  # noqa: E402
from assistant.session.telemetry import Telemetry  # noqa: E402
from assistant.ui.plots import PLOT_GROUPS, PlotsPanel  # noqa: E402

MINUTES = 10
READ_S = 0.1  # the window drains at about 10 Hz


def frames(t: np.ndarray) -> bytes:
    """Uplink frames at times ``t`` with moving, noisy values (so peak downsampling works
    on something like real data), built with numpy and the field table's dtype."""
    rng = np.random.default_rng(7)
    n = t.size
    raw = np.zeros(n, dtype=UPLINK.dtype)
    raw["header"], raw["tail"] = UPLINK.header, UPLINK.tail
    raw["vx"] = 400 * np.sin(t / 7) + rng.normal(0, 4, n)
    raw["vy"] = 150 * np.sin(t / 11)
    raw["vz"] = 600 * np.sin(t / 5)
    raw["ax"] = rng.normal(0, 60, n)
    raw["ay"] = rng.normal(0, 60, n)
    raw["az"] = 16384 + rng.normal(0, 60, n)
    raw["gx"] = rng.normal(0, 20, n)
    raw["gy"] = rng.normal(0, 20, n)
    raw["gz"] = 600 * np.sin(t / 5) * 3.753 + rng.normal(0, 20, n)
    raw["battery"] = 24000 - t * 0.5 + rng.normal(0, 4, n)
    rows = raw.view(np.uint8).reshape(n, UPLINK.length)
    rows[:, UPLINK.bcc_index] = np.bitwise_xor.reduce(rows[:, :UPLINK.bcc_index], axis=1)
    return rows.tobytes()


class Source:
    """A chassis streaming at ``rate`` frames/s, read every READ_S seconds."""

    def __init__(self, rate: float) -> None:
        self.rate = rate
        self.parser = StreamParser()
        self.mono = 1000.0
        self.k = 0

    def reads(self, seconds: float) -> list:
        items = []
        for _ in range(int(round(seconds / READ_S))):
            n = int(round((self.mono + READ_S - 1000.0) * self.rate)) - self.k
            t = (self.k + np.arange(n)) / self.rate
            self.k += n
            self.mono += READ_S
            data = frames(t)
            items.append(Received(0, self.mono, self.parser.offset, data, self.parser.feed(data)))
            if self.k % int(self.rate) < n:  # a new command about once a second
                vx = round(0.3 * float(np.sin(self.mono)), 3)
                items.append(Sent(0, self.mono, encode_command(vx, 0, 0.2), "command"))
        return items


def time_redraws(panel: PlotsPanel, tel: Telemetry, source: Source, redraws: int) -> dict:
    app = QApplication.instance()
    panel.set_window(600.0)
    panel.refresh(force=True)
    panel.graphics.viewport().repaint()
    ms, refresh_ms = [], []
    for _ in range(redraws):
        tel.ingest(source.reads(READ_S))
        start = time.perf_counter()
        drew = panel.refresh(force=True)
        mid = time.perf_counter()
        panel.graphics.viewport().repaint()
        end = time.perf_counter()
        assert drew
        ms.append((end - start) * 1000)
        refresh_ms.append((mid - start) * 1000)
        app.processEvents()
    return {"median_ms": round(statistics.median(ms), 2), "max_ms": round(max(ms), 2),
            "refresh_only_median_ms": round(statistics.median(refresh_ms), 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--redraws", type=int, default=30)
    args = ap.parse_args(argv)
    app = QApplication.instance() or QApplication([])
    result: dict = {"window_s": 600, "redraws": args.redraws, "size": [1100, 700]}
    for rate in (20.0, 480.0):
        tel = Telemetry()
        source = Source(rate)
        t0 = time.perf_counter()
        for _ in range(MINUTES * 6):
            tel.ingest(source.reads(10.0))
        fill_s = time.perf_counter() - t0
        series = tel.series(600.0)
        entry: dict = {"frames": tel.frames, "fill_s": round(fill_s, 2),
                       "points_per_curve": len(series), "binned": series.binned,
                       "telemetry_mib": round(tel.nbytes / 2**20, 2)}
        for name, groups in [("all_four", PLOT_GROUPS)] + [(g, (g,)) for g in PLOT_GROUPS]:
            panel = PlotsPanel(tel, groups=groups)
            panel.resize(1100, 700 if len(groups) > 1 else 250)
            panel.show()
            panel.timer.stop()
            app.processEvents()
            entry[name] = time_redraws(panel, tel, source, args.redraws)
            panel.close()
            panel.deleteLater()
            app.processEvents()
        result[f"{rate:g}_hz"] = entry
    one_plot = max(result[k][g]["median_ms"] for k in ("20_hz", "480_hz") for g in PLOT_GROUPS)
    result["worst_one_plot_median_ms"] = one_plot
    result["target_one_plot_ms"] = 15
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
