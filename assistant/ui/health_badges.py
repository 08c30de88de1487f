"""The live health badges beside the readout: the verify checks that need no motion script
(assistant.verify.live) judged on the last seconds of telemetry twice a second while
shown, each a small coloured badge — green pass, amber warn, red fail, grey not judged — with
its value, the check's explanation and why on hover, in the window's language.  A badge that
turns red says why in the status bar, once (``turned_red``)."""
from __future__ import annotations

from typing import Iterable

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import QLabel, QWidget

from ..session import Session
from .flow_layout import FlowLayout
from .fold import FoldingGroupBox
from .retranslating import Retranslating

# Twice a second, as the status bar: at 4 Hz the judging cost 0.45 % of a core at 100 frames/s
# (the window's whole budget is 4 %); a badge that tells of the last 8 s needs no more.
REFRESH_MS = 500
FIRST_MS = 300  # assistant.verify is imported this long after the first show, not at start-up
TIP_WIDTH = 420  # px: a tooltip of two sentences, not a narrow column
# (by the badge's name: a bare style would colour its tooltip too)
STYLE = "QLabel#{name} {{ border-radius: 3px; padding: 1px 5px; color: {fg}; background: {bg}; }}"
COLOURS = {"pass": ("#ffffff", "#2e7d32"), "warn": ("#1a1a1a", "#f9a825"),
           "fail": ("#ffffff", "#c62828"), "n/a": ("#404040", "#d0d0d0"),
           "info": ("#404040", "#d0d0d0")}


class HealthBadges(Retranslating, FoldingGroupBox):
    turned_red = Signal(str)  # why, in the window's language

    def __init__(self, session: Session, parent: QWidget | None = None, lang: str = "en",
                 window_s: float = 8.0) -> None:
        super().__init__(parent)
        self.setObjectName("healthBadges")
        self.session = session
        self.lang = lang
        self.window_s = window_s
        self.health = None  # assistant.verify.live.LiveHealth, made at the first refresh
        self.results: dict = {}
        self._tipped: dict = {}  # the result each badge's tooltip tells of
        self.badges: dict[str, QLabel] = {}
        # as many to a row as the dock's width holds: never wider than the widest badge
        self._flow = FlowLayout(self.body, spacing=3)
        self._flow.setContentsMargins(8, 4, 8, 4)
        self.body.shown.connect(self._on_shown)
        self.body.hidden.connect(self._timer_stop)
        self._link_seq = None
        self._timer = QTimer(self, interval=REFRESH_MS)
        self._timer.timeout.connect(self.refresh)
        self.retranslate()

    def add(self, items: Iterable) -> None:
        """The window's drain hands over what it ingested; queued only, and only while shown."""
        if self.health is not None and self._timer.isActive():
            self.health.add(items)

    def set_language(self, lang: str) -> None:
        self.lang = lang
        self.retranslate()
        self._show(self.results)

    def retranslate(self) -> None:
        self.setTitle(self.tr("Health"))
        self.setToolTip(self.tr("The verify checks that need no motion script, on the last %1 s "
                                "of telemetry; hover a badge for its value and why.")
                        .replace("%1", f"{self.window_s:g}"))

    def _on_shown(self) -> None:
        """In sight (the dock shown, the section unfolded): judge from now on; folded or
        hidden, nothing is queued or judged."""
        if self.health is None:
            QTimer.singleShot(FIRST_MS, self._start)
        else:
            self._start()

    def _timer_stop(self) -> None:
        self._timer.stop()

    def _start(self) -> None:
        if not self.body.isVisible():
            return
        if self.health is None:
            from ..verify.live import BADGES, LiveHealth
            self.health = LiveHealth(self.window_s)
            for bid in BADGES:
                label = QLabel(objectName=f"health_{bid}".replace(".", "_"),
                               alignment=Qt.AlignmentFlag.AlignCenter)
                self._flow.addWidget(label)
                self.badges[bid] = label
        else:
            self.health.reset()  # what came while hidden was not kept: start afresh
        self._timer.start()
        self.refresh()

    def refresh(self) -> None:
        if self.health is None:
            return
        seq = self.session.log.link_seq
        if seq != self._link_seq:  # a new port: forget the last one's traffic
            self._link_seq = seq
            self.health.reset()
        results = self.health.evaluate(self.session.now())
        said = []  # the badges that turned red at this refresh, in one message
        for bid, result in results.items():
            before = self.results.get(bid)
            if result.verdict == "fail" and (before is None or before.verdict != "fail"):
                title, _ = self.health.title(bid)
                said.append(self.tr("%1: %2").replace("%1", title.get(self.lang))
                            .replace("%2", result.why.get(self.lang)))
        self.results = results
        if said:
            self.turned_red.emit("  ·  ".join(said))
        self._show(results, everything=False)

    def _show(self, results: dict, everything: bool = True) -> None:
        """Colours and texts; the tooltips of the badge under the mouse and of those whose
        verdict changed (or all of them, ``everything``): building eight rich-text tooltips at
        every refresh was most of the badges' cost."""
        if self.health is None:
            return
        for bid, label in self.badges.items():
            result = results.get(bid)
            old = self._tipped.get(bid)
            if not (everything or label.underMouse() or old is None or result is None
                    or old.verdict != result.verdict):
                continue
            self._tipped[bid] = result
            title, explain = self.health.title(bid)
            verdict = result.verdict if result is not None else "n/a"
            fg, bg = COLOURS[verdict]
            text = title.get(self.lang)
            if label.text() != text:
                label.setText(text)
            style = STYLE.format(name=label.objectName().replace(".", "_"), fg=fg, bg=bg)
            if label.styleSheet() != style:
                label.setStyleSheet(style)
            label.setToolTip(self._tip(bid, result, title.get(self.lang), explain.get(self.lang)))

    def _tip(self, bid: str, result, title: str, explain: str) -> str:
        words = {"pass": self.tr("pass"), "warn": self.tr("warning"), "fail": self.tr("fail"),
                 "n/a": self.tr("not judged"), "info": self.tr("information")}
        lines = [f"<b>{_html(title)}</b>: {_html(explain)}"]
        if result is not None:
            value = "–" if result.value is None else f"{result.value:g}" if isinstance(
                result.value, float) else str(result.value)
            unit = f" {result.unit}" if result.unit and result.value is not None else ""
            lines.append(self.tr("%1 — value %2, limit %3").replace("%1", words[result.verdict])
                         .replace("%2", value + unit).replace("%3", _html(result.limit)))
            lines.append(_html(result.why.get(self.lang)))
        return f"<table width='{TIP_WIDTH}'><tr><td>{'<br>'.join(lines)}</td></tr></table>"


def _html(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
