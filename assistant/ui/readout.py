"""The live readout beside the link quality: the newest uplink frame as numbers — flag_stop,
vx/vy/vz, the IMU's three axes, the battery in volts and percent — refreshed about three
times a second while shown, on the window's display clock.  Labels and explanations come from the field table, in the window's
language; values older than a second are greyed and say how old they are."""
from __future__ import annotations


from PySide6.QtCore import Qt
from PySide6.QtWidgets import QGridLayout, QLabel, QWidget

from ..protocol.fields import UPLINK
from ..session import NewestFrame, Session
from ..session.readout import battery_text, readout
from .display_clock import DisplayClock
from .fold import FoldingGroupBox
from .retranslating import Retranslating

REFRESH_MS = 300  # (a multiple of the window's other display periods: ui/display_clock.py)
STALE_S = 1.0
STALE = "color: #8a8a8a;"
BAD = "color: #c62828;"

# (row key, fields shown in its X / Y / Z columns, or one field across them)
ROWS = (
    ("flag", ("flag_stop",)),
    ("velocity", ("vx", "vy", "vz")),
    ("accel", ("ax", "ay", "az")),
    ("gyro", ("gx", "gy", "gz")),
    ("battery", ("battery",)),
)


class LiveReadout(Retranslating, FoldingGroupBox):
    def __init__(self, session: Session, parent: QWidget | None = None, lang: str = "en",
                 clock: DisplayClock | None = None) -> None:
        """``clock``: the window's display clock (a readout of its own has one of its own)."""
        super().__init__(parent)
        self.setObjectName("liveReadout")
        self.session = session
        self.lang = lang
        grid = QGridLayout(self.body)
        grid.setContentsMargins(8, 4, 8, 4)
        grid.setHorizontalSpacing(10)
        grid.setVerticalSpacing(2)
        self._axis_heads = [QLabel(axis, alignment=Qt.AlignmentFlag.AlignRight)
                            for axis in ("X", "Y", "Z")]
        for col, head in enumerate(self._axis_heads, start=1):
            grid.addWidget(head, 0, col)
        self._names: dict[str, QLabel] = {}
        self.values: dict[str, QLabel] = {}
        digits = self.fontMetrics().horizontalAdvance("-0.000 rad/s")
        for row, (key, names) in enumerate(ROWS, start=1):
            self._names[key] = QLabel()
            grid.addWidget(self._names[key], row, 0)
            if len(names) == 1:
                label = _fixed(QLabel(objectName=f"readout_{names[0]}"), digits * 3)
                grid.addWidget(label, row, 1, 1, 3)
                self.values[names[0]] = label
            else:
                for col, name in enumerate(names, start=1):
                    label = _fixed(QLabel(objectName=f"readout_{name}",
                                          alignment=Qt.AlignmentFlag.AlignRight), digits)
                    grid.addWidget(label, row, col)
                    self.values[name] = label
        self._age = _fixed(QLabel(objectName="readout_age"), digits * 4)
        grid.addWidget(self._age, len(ROWS) + 1, 0, 1, 4)
        self._shown: NewestFrame | None = None
        clock = clock if clock is not None else DisplayClock(self)
        self._turn = clock.add("readout", self.refresh, REFRESH_MS / 1000)
        # refreshed while in sight only (the dock shown and the section unfolded)
        self.body.shown.connect(self._on_shown)
        self.body.hidden.connect(self._turn.stop)
        self.retranslate()
        self.refresh()

    def set_language(self, lang: str) -> None:
        self.lang = lang
        self._shown = None  # flag meanings are words: show them again in the new language
        self.retranslate()
        self.refresh()

    def retranslate(self) -> None:
        self.setTitle(self.tr("Live values"))
        fields = {f.name: f for f in UPLINK.fields}
        words = {"flag": fields["flag_stop"].label.get(self.lang),
                 "velocity": self.tr("Velocity"), "accel": self.tr("Accel (m/s²)"),
                 "gyro": self.tr("Gyro (rad/s)"), "battery": self.tr("Battery")}
        for key, label in self._names.items():
            label.setText(words[key])
        for name, label in self.values.items():
            f = fields[name]
            label.setToolTip(f"{f.label.get(self.lang)}: {f.explain.get(self.lang)}")
        self._names["velocity"].setToolTip(self.tr("vx and vy in m/s, vz (yaw rate) in rad/s"))

    def _on_shown(self) -> None:
        self._turn.start()
        self.refresh()

    def set_period(self, seconds: float) -> None:
        """Refresh every ``seconds`` (REFRESH_MS at the least): the window slows it to the
        hex pane's pace on a stream too fast to read, so the two repaint in one paint (a
        readout repainting on its own cost the window ~3 ms a paint at 100 frames/s)."""
        self._turn.set_period(max(seconds, REFRESH_MS / 1000))

    def refresh(self) -> None:
        newest = self.session.newest(UPLINK.name)
        if newest is None:
            for label in self.values.values():
                _put(label, "–", "")
            _put(self._age, self.tr("no status frame yet"), STALE)
            self._shown = None
            return
        if newest is not self._shown:
            self._shown = newest
            values = readout(UPLINK, newest.data, self.lang)
            for name, label in self.values.items():
                if name == "battery":
                    text = battery_text(values[name].value)
                elif name in ("ax", "ay", "az", "gx", "gy", "gz"):
                    f = values[name].field
                    text = f"{values[name].value:.{3 if f.group == 'gyro' else 2}f}"
                else:
                    text = values[name].text
                label.setText(_no_negative_zero(text))
        age = self.session.now() - newest.mono  # a replay's clock while replaying
        stale = age > STALE_S
        for name, label in self.values.items():
            style = STALE if stale else ""
            if name == "flag_stop" and not stale and self._shown is not None:
                style = BAD if self._shown.data[1] else ""
            _put(label, label.text(), style)
        if stale:
            _put(self._age, self.tr("stale: the newest status frame is %1 s old")
                 .replace("%1", f"{age:.1f}"), STALE)
        else:
            _put(self._age, self.tr("live: the newest status frame is %1 s old")
                 .replace("%1", f"{age:.1f}"), "")


def _fixed(label: QLabel, width: int) -> QLabel:
    """A label of fixed size: a new text then repaints it alone.  A label that may change
    size makes every setText lay the whole dock out again (~0.3 % of a core at 4 Hz here)."""
    label.setFixedSize(width, label.sizeHint().height())
    # Opaque (its own background): a new text then repaints the label alone, not the group
    # box's frame behind it too (Fusion draws the frame's pixmap for every dirty label).
    label.setAutoFillBackground(True)
    return label


def _put(label: QLabel, text: str, style: str) -> None:
    if label.text() != text:
        label.setText(text)
    if label.styleSheet() != style:
        label.setStyleSheet(style)


def _no_negative_zero(text: str) -> str:
    """"-0.00" reads as a reading below zero: a value that rounds to zero shows as zero."""
    if text.startswith("-") and not any(c in "123456789" for c in text.split(" ")[0]):
        return text[1:]
    return text
