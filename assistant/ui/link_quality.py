"""Link quality at a glance: the rate the chassis keeps, how evenly frames arrive, bad
checksums, stray bytes, gaps and the age of the last frame — sampled from the session's
statistics on the window's status tick."""
from __future__ import annotations

from PySide6.QtWidgets import QFormLayout, QLabel, QWidget

from ..session import StatsSnapshot
from .fold import FoldingGroupBox
from .retranslating import Retranslating
from .steady import make_steady, set_steady_text

WARN = "color: #b35900;"
BAD = "color: #c62828;"


class LinkQuality(Retranslating, FoldingGroupBox):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("linkQuality")
        self._form = QFormLayout(self.body)
        self._form.setContentsMargins(8, 4, 8, 4)
        self.values = {k: QLabel(objectName=f"quality_{k}") for k in
                       ("rate", "jitter", "bad", "stray", "gaps", "age")}
        self._names = {k: QLabel() for k in self.values}
        for k, label in self.values.items():
            # A fixed width: a text that changes four times a second must not make the whole
            # dock (drive panel included) lay itself out and repaint each time.
            make_steady(label, "0" * 24)
            self._form.addRow(self._names[k], label)
        self.retranslate()
        self.show_stats(None)

    def retranslate(self) -> None:
        self.setTitle(self.tr("Link quality"))
        words = {"rate": self.tr("Frames/s"), "jitter": self.tr("Arrival jitter"),
                 "bad": self.tr("Bad checksums"), "stray": self.tr("Stray bytes"),
                 "gaps": self.tr("Gaps"), "age": self.tr("Last frame")}
        for k, w in words.items():
            self._names[k].setText(w)
        self.values["rate"].setToolTip(self.tr(
            "Frames counted over the last second. The clock is the pace the chassis keeps: a "
            "straight line fitted to the arrival times of the recent frames, so a late or early "
            "read does not move it (20.00 Hz is the firmware's 50 ms timer)."))
        self.values["jitter"].setToolTip(self.tr(
            "How far frame arrivals stray from a steady clock fitted to them, measured on this "
            "computer: a frame waits in the serial buffer until it is read, so the read "
            "interval limits the resolution."))

    def _put(self, key: str, text: str, style: str = "") -> None:
        label = self.values[key]
        set_steady_text(label, text)
        if label.styleSheet() != style:
            label.setStyleSheet(style)

    def show_stats(self, s: StatsSnapshot | None, live: bool = True) -> None:
        """``live``: the port is open.  A closed or lost port has no rate, and the age of
        its last frame is no warning."""
        if s is None:
            for k in self.values:
                self._put(k, "–")
            return
        rate = f"{s.frames_per_s:.0f}"
        if s.fitted_rate_hz is not None:
            rate += self.tr(" (clock %1 Hz)").replace("%1", f"{s.fitted_rate_hz:.2f}")
        self._put("rate", rate if live else "–")
        self._put("jitter", "–" if s.jitter_ms is None or not live else f"{s.jitter_ms:.1f} ms")
        self._put("bad", str(s.bad_checksum), BAD if s.bad_checksum else "")
        self._put("stray", self.tr("%1 B").replace("%1", str(s.stray_bytes)),
                  WARN if s.stray_bytes else "")
        self._put("gaps", str(s.gaps), WARN if s.gaps else "")
        if s.last_frame_age_s is None:
            self._put("age", self.tr("none yet"))
        else:
            self._put("age", self.tr("%1 s ago").replace("%1", f"{s.last_frame_age_s:.1f}"),
                      WARN if live and s.last_frame_age_s > 1.0 else "")
