"""The live health badges beside the readout: the verify checks that need no motion script
(assistant.verify.live) judged on the last seconds of telemetry about twice a second while
shown (on the window's display clock), each a small coloured badge — green pass, amber warn, red fail, grey not judged — with
its value, the check's explanation and why on hover, in the window's language.  A badge that
turns red says why in the status bar, once (``turned_red``).  With no port open, or no status
frame for a second, every badge is grey and says there is no data: what the last seconds of
a closed port said is no verdict on the chassis now.  The setup (bench, stand, floor) is the
person's, as in Tools → Verify chassis…: a floor check is not judged on a stand, where the
wheels turn and the body does not."""
from __future__ import annotations

from typing import Iterable

from PySide6.QtCore import QSettings, Qt, QTimer, Signal
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

from ..messages import in_language
from ..protocol.fields import UPLINK
from ..session import Session
from .display_clock import DisplayClock
from .flow_layout import FlowLayout
from .fold import FoldingGroupBox
from .retranslating import Retranslating

# About twice a second, as the status bar: at 4 Hz the judging cost 0.45 % of a core at 100
# frames/s (the window's whole budget is 4 %); a badge that tells of the last 8 s needs no
# more.  (600 ms: a multiple of the window's other display periods, ui/display_clock.py.)
REFRESH_MS = 600
FIRST_MS = 300  # assistant.verify is imported this long after the first show, not at start-up
TIP_WIDTH = 420  # px: a tooltip of two sentences, not a narrow column
NO_DATA_S = 1.0  # no status frame for this long: no verdict (the readout greys then too)
SETUPS = ("bench", "stand", "floor")  # as the guided check's
SETUP_KEY = "health/setup"
DEFAULT_SETUP = "stand"  # as the guided check's first choice
# (by the badge's name: a bare style would colour its tooltip too)
STYLE = "QLabel#{name} {{ border-radius: 3px; padding: 1px 5px; color: {fg}; background: {bg}; }}"
COLOURS = {"pass": ("#ffffff", "#2e7d32"), "warn": ("#1a1a1a", "#f9a825"),
           "fail": ("#ffffff", "#c62828"), "n/a": ("#404040", "#d0d0d0"),
           "info": ("#404040", "#d0d0d0")}


class HealthBadges(Retranslating, FoldingGroupBox):
    turned_red = Signal(str)  # why, in the window's language

    def __init__(self, session: Session, parent: QWidget | None = None, lang: str = "en",
                 window_s: float = 8.0, settings: QSettings | None = None,
                 clock: DisplayClock | None = None) -> None:
        """``clock``: the window's display clock (badges of their own have one of their own)."""
        super().__init__(parent)
        self.setObjectName("healthBadges")
        self.session = session
        self.lang = lang
        self.window_s = window_s
        self._settings = settings
        self.health = None  # assistant.verify.live.LiveHealth, made at the first refresh
        self.results: dict = {}
        self.no_data: str | None = None  # why every badge is grey, when it is
        self._link_open = False
        self._tipped: dict = {}  # what each badge's tooltip tells of
        self._red: list = []  # (title, why) of the badges that last turned red
        self.badges: dict[str, QLabel] = {}
        self.setup_label = QLabel()
        self.setup_combo = QComboBox(objectName="healthSetup")
        for setup in SETUPS:
            self.setup_combo.addItem("", setup)
        saved = str(settings.value(SETUP_KEY, DEFAULT_SETUP)) if settings is not None \
            else DEFAULT_SETUP
        self.setup_combo.setCurrentIndex(SETUPS.index(saved if saved in SETUPS
                                                      else DEFAULT_SETUP))
        self.setup_combo.currentIndexChanged.connect(self._on_setup)
        setup_row = QHBoxLayout()
        setup_row.addWidget(self.setup_label)
        setup_row.addWidget(self.setup_combo, 1)
        column = QVBoxLayout(self.body)
        column.setContentsMargins(8, 4, 8, 4)
        column.setSpacing(4)
        column.addLayout(setup_row)
        # as many to a row as the dock's width holds: never wider than the widest badge
        badges = QWidget(self.body)
        self._flow = FlowLayout(badges, spacing=3)
        self._flow.setContentsMargins(0, 0, 0, 0)
        column.addWidget(badges)
        self.body.shown.connect(self._on_shown)
        self.body.hidden.connect(self._turn_stop)
        self._link_seq = None
        clock = clock if clock is not None else DisplayClock(self)
        self._turn = clock.add("health badges", self.refresh, REFRESH_MS / 1000)
        self.retranslate()

    def add(self, items: Iterable) -> None:
        """The window's drain hands over what it ingested, a slice at a time, only while
        shown: taken in at once, so that a refresh only judges (a refresh that took 0.6 s of a
        flood in one go was the window's longest event)."""
        if self.health is not None and self._turn.isActive():
            self.health.take(items)

    def set_period(self, seconds: float) -> None:
        """Judge every ``seconds`` (REFRESH_MS at the least): the window slows it to how often
        the hex pane shows what is new on a stream too fast to read (the judging was the
        largest of the window's turns after the pane's at 100 frames/s)."""
        self._turn.set_period(max(seconds, REFRESH_MS / 1000))

    def set_language(self, lang: str) -> None:
        self.lang = lang
        self.retranslate()
        self._show(self.results)

    @property
    def setup(self) -> str:
        return SETUPS[max(0, self.setup_combo.currentIndex())]

    def set_setup(self, setup: str) -> None:
        self.setup_combo.setCurrentIndex(SETUPS.index(setup))

    def _on_setup(self) -> None:
        if self._settings is not None:
            self._settings.setValue(SETUP_KEY, self.setup)
        if self.health is not None:
            self.health.setup = self.setup  # judged in the new setup from the next refresh
            self.refresh()

    def set_link_open(self, is_open: bool) -> None:
        """The window's port opened, or closed, was lost or is reconnecting."""
        if is_open != self._link_open:
            self._link_open = is_open
            if self.health is not None and self._turn.isActive():
                self.refresh()

    def retranslate(self) -> None:
        self.setTitle(self.tr("Health"))
        self.setup_label.setText(self.tr("Setup:"))
        names = {"bench": self.tr("Bench: no motion"),
                 "stand": self.tr("Stand: wheels off the ground"),
                 "floor": self.tr("Floor: room to move")}
        for i, setup in enumerate(SETUPS):
            self.setup_combo.setItemText(i, names[setup])
        self.setup_combo.setToolTip(self.tr(
            "Where the chassis is: the checks that need the floor are not judged on a stand, "
            "where the wheels turn and the body does not."))
        self.setToolTip(self.tr("The verify checks that need no motion script, on the last %1 s "
                                "of telemetry; hover a badge for its value and why.")
                        .replace("%1", f"{self.window_s:g}"))
        if self.health is not None:
            self.refresh()  # the badges' words and their "no data" in the new language, now

    def _on_shown(self) -> None:
        """In sight (the dock shown, the section unfolded): judge from now on; folded or
        hidden, nothing is queued or judged."""
        if self.health is None:
            QTimer.singleShot(FIRST_MS, self._start)
        else:
            self._start()

    def _turn_stop(self) -> None:
        self._turn.stop()

    def _start(self) -> None:
        if not self.body.isVisible():
            return
        if self.health is None:
            from ..verify.live import BADGES, LiveHealth
            self.health = LiveHealth(self.window_s, setup=self.setup)
            for bid in BADGES:
                label = QLabel(objectName=f"health_{bid}".replace(".", "_"),
                               alignment=Qt.AlignmentFlag.AlignCenter)
                self._flow.addWidget(label)
                self.badges[bid] = label
        else:
            self.health.reset()  # what came while hidden was not kept: start afresh
        self._turn.start()
        self.refresh()

    def refresh(self) -> None:
        if self.health is None:
            return
        seq = self.session.log.link_seq
        if seq != self._link_seq:  # a new port: forget the last one's traffic
            self._link_seq = seq
            self.health.reset()
        now = self.session.now()
        newest = self.session.newest(UPLINK.name)
        if not self._link_open:
            no_data = self.tr("No data: the port is not open.")
        elif newest is None:
            no_data = self.tr("No data: no status frame yet.")
        elif now - newest.mono > NO_DATA_S:
            no_data = self.tr("No data: no status frame for %1 s.").replace(
                "%1", f"{now - newest.mono:.0f}")
        else:
            no_data = None
        if no_data is not None:
            self.health.evaluate(now)  # what is queued is taken in, and ages out
            self.results, self.no_data = {}, no_data
            self._show({}, everything=False)
            return
        self.no_data = None
        results = self.health.evaluate(now)
        red = []  # the badges that turned red at this refresh, in one message
        for bid, result in results.items():
            before = self.results.get(bid)
            if result.verdict == "fail" and (before is None or before.verdict != "fail"):
                red.append((self.health.title(bid)[0], result.why))
        self.results = results
        if red:
            self._red = red
            self.turned_red.emit(self._red_text(red))
        self._show(results, everything=False)

    def red_said(self):
        """What the last ``turned_red`` said, as a function that says it in the language of
        the moment it is called (the status bar says it again after a switch)."""
        red = self._red
        return lambda: self._red_text(red)

    def _red_text(self, red) -> str:
        return "  ·  ".join(self.tr("%1: %2").replace("%1", title.get(self.lang))
                            .replace("%2", why.get(self.lang)) for title, why in red)

    def _show(self, results: dict, everything: bool = True) -> None:
        """Colours and texts; the tooltips of the badge under the mouse and of those whose
        verdict changed (or all of them, ``everything``): building eight rich-text tooltips at
        every refresh was most of the badges' cost."""
        if self.health is None:
            return
        for bid, label in self.badges.items():
            result = results.get(bid)
            verdict = result.verdict if result is not None else "n/a"
            if not (everything or label.underMouse()
                    or self._tipped.get(bid) != (verdict, self.no_data)):
                continue
            self._tipped[bid] = (verdict, self.no_data)
            title, explain = self.health.title(bid)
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
        if self.no_data is not None:
            lines.append(_html(self.no_data))
        elif result is not None:
            value = "–" if result.value is None else f"{result.value:g}" if isinstance(
                result.value, float) else str(result.value)
            from ..verify.checks import unit_in  # (imported with the badges: see _start)
            unit = (f" {unit_in(result.unit, self.lang)}"
                    if result.unit and result.value is not None else "")
            lines.append(self.tr("%1 — value %2, limit %3").replace("%1", words[result.verdict])
                         .replace("%2", value + unit)
                         .replace("%3", _html(in_language(result.limit, self.lang))))
            lines.append(_html(result.why.get(self.lang)))
        return f"<table width='{TIP_WIDTH}'><tr><td>{'<br>'.join(lines)}</td></tr></table>"


def _html(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
