"""The Modes tab: auto-recharge as the chassis confirms it (0x7C byte 5), the live charger
values, the docking speeds (mode 3), and on the S-series the lights (mode 4), the buzzer
(mode 0x0F) and the watchdog flag (byte 2).  Layout and wiring only: the rules are
``session.modes`` and ``session.outgoing``."""
from __future__ import annotations

from PySide6.QtCore import QSettings, Signal, Slot
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (QButtonGroup, QCheckBox, QColorDialog, QDoubleSpinBox,
                               QFormLayout, QGridLayout, QGroupBox, QLabel,
                               QPushButton, QRadioButton, QScrollArea, QVBoxLayout, QWidget)

from ..link import LinkState, LinkStatus
from ..protocol.fields import RECHARGE
from ..protocol.hextext import format_hex
from ..session.modes import (DropReason, RechargeModel, RechargeState, RechargeView,
                             buzzer_frame, docking_frame, lights_frame, s_series_shown)
from ..session.outgoing import Outgoing
from .boundary import qt_override
from .display_clock import DisplayClock
from .retranslating import Retranslating

# 0x7C frames come at 20 Hz; three or four looks a second are plenty to read (300 ms: a
# multiple of the window's other display periods, ui/display_clock.py)
TICK_MS = 300
OK = "color: #2e7d32; font-weight: bold;"
WARN = "color: #b35900; font-weight: bold;"
BAD = "color: #c62828; font-weight: bold;"
MUTED = "color: #5f6368;"  # readable grey: palette(mid) was too faint to read under Fusion
S_SERIES_KEY = "modes/sSeries"


class ModesPanel(Retranslating, QScrollArea):
    """``session`` gives the newest 0x7C and 0xFA frames; frames go out through
    ``controller``; ``outgoing`` is the window's (Stop turns the stream's mode back to 0)."""

    frame_sent = Signal(bytes)

    def __init__(self, session, controller, outgoing: Outgoing,
                 settings: QSettings | None = None, parent: QWidget | None = None, *,
                 lang: str = "en", clock: DisplayClock | None = None) -> None:
        """``clock``: the window's display clock (a panel of its own has one of its own)."""
        super().__init__(parent)
        self.setObjectName("modesPanel")
        self.setWidgetResizable(True)
        self.session, self.controller, self.outgoing = session, controller, outgoing
        self._settings = settings if settings is not None else QSettings()
        self._lang = lang
        self.model = RechargeModel(outgoing)
        self.view: RechargeView | None = None
        self._colour: tuple[int, int, int] = (255, 255, 255)
        self._sent_port: str | None = None  # the port the "Sent:" line's frame went to
        self._build()
        clock = clock if clock is not None else DisplayClock(self)
        self._timer = clock.add("modes", self.refresh, TICK_MS / 1000)
        self._timer.start()
        outgoing.subscribe_mode(self._on_stream_mode)
        controller.status_changed.connect(self._on_link_status)
        self.retranslate()
        self._on_link_status(controller.status)

    # -- building ---------------------------------------------------------------------------

    def _build(self) -> None:
        page = QWidget(objectName="modesPage")
        layout = QVBoxLayout(page)

        self.recharge_box = QGroupBox(objectName="rechargeBox")
        grid = QGridLayout(self.recharge_box)
        self.recharge_group = QButtonGroup(self)
        self.recharge_buttons: dict[int, QRadioButton] = {}
        self.recharge_explain: dict[int, QLabel] = {}
        for row, mode in enumerate((0, 1, 2)):
            button = QRadioButton(objectName=f"recharge{mode}")
            explain = QLabel(objectName=f"rechargeExplain{mode}", wordWrap=True)
            explain.setStyleSheet(MUTED)
            self.recharge_group.addButton(button, mode)
            self.recharge_buttons[mode], self.recharge_explain[mode] = button, explain
            grid.addWidget(button, row, 0)
            grid.addWidget(explain, row, 1)
        self.recharge_buttons[0].setChecked(True)
        self.recharge_group.idClicked.connect(self._on_recharge_clicked)
        self.stop_note = QLabel(objectName="stopNote", wordWrap=True)
        grid.addWidget(self.stop_note, 3, 0, 1, 2)
        self.state_label = QLabel(objectName="rechargeState", wordWrap=True)
        grid.addWidget(self.state_label, 4, 0, 1, 2)
        grid.setColumnStretch(1, 1)
        layout.addWidget(self.recharge_box)

        self.charger_box = QGroupBox(objectName="chargerBox")
        form = QFormLayout(self.charger_box)
        self.charger_names: dict[str, QLabel] = {}
        self.charger_values: dict[str, QLabel] = {}
        for name in ("charge_current", "ir_receivers", "charging", "recharge_mode"):
            self.charger_names[name] = QLabel()
            self.charger_values[name] = QLabel("–", objectName=f"charger_{name}")
            form.addRow(self.charger_names[name], self.charger_values[name])
        layout.addWidget(self.charger_box)

        self.docking_box = QGroupBox(objectName="dockingBox")
        dock = QGridLayout(self.docking_box)
        self.docking_explain = QLabel(wordWrap=True)
        self.docking_explain.setStyleSheet(MUTED)
        dock.addWidget(self.docking_explain, 0, 0, 1, 6)
        self.docking_spins: dict[str, QDoubleSpinBox] = {}
        for col, (axis, unit) in enumerate((("vx", "m/s"), ("vy", "m/s"), ("vz", "rad/s"))):
            spin = QDoubleSpinBox(objectName=f"docking_{axis}", decimals=3, singleStep=0.01,
                                  minimum=-3.5, maximum=3.5, suffix=f" {unit}")
            # the C50X firmware's own docking speeds: backwards onto the dock, turning 0.2
            spin.setValue({"vx": -0.1, "vz": 0.2}.get(axis, 0.0))
            spin.valueChanged.connect(self._show_docking_frame)
            label = QLabel(axis[1].upper())
            dock.addWidget(label, 1, 2 * col)
            dock.addWidget(spin, 1, 2 * col + 1)
            self.docking_spins[axis] = spin
        self.docking_frame_label = QLabel(objectName="dockingFrame")
        self.docking_frame_label.setStyleSheet("font-family: monospace;")
        self.docking_send = QPushButton(objectName="dockingSend")
        self.docking_send.clicked.connect(self.send_docking_speeds)
        dock.addWidget(self.docking_frame_label, 2, 0, 1, 5)
        dock.addWidget(self.docking_send, 2, 5)
        layout.addWidget(self.docking_box)

        self.s_series_check = QCheckBox(objectName="sSeriesCheck")
        self.s_series_check.setChecked(self._settings.value(S_SERIES_KEY, False, bool))
        self.s_series_check.toggled.connect(self._on_s_series_toggled)
        layout.addWidget(self.s_series_check)
        self.s_series_box = QGroupBox(objectName="sSeriesBox")
        s = QGridLayout(self.s_series_box)
        self.colour_button = QPushButton(objectName="colourButton")
        self.colour_button.clicked.connect(self._pick_colour)
        self.colour_swatch = QLabel(objectName="colourSwatch", minimumWidth=40)
        self.lights_default = QPushButton(objectName="lightsDefault")
        self.lights_default.clicked.connect(lambda: self.send_lights(None))
        self.lights_frame_label = QLabel(objectName="lightsFrame")
        self.lights_frame_label.setStyleSheet("font-family: monospace;")
        s.addWidget(self.colour_button, 0, 0)
        s.addWidget(self.colour_swatch, 0, 1)
        s.addWidget(self.lights_default, 0, 2)
        s.addWidget(self.lights_frame_label, 1, 0, 1, 3)
        self.buzzer_button = QPushButton(objectName="buzzerButton")
        self.buzzer_button.clicked.connect(self.toggle_buzzer)
        self.buzzer_note = QLabel(wordWrap=True)
        self.buzzer_note.setStyleSheet(MUTED)
        s.addWidget(self.buzzer_button, 2, 0)
        s.addWidget(self.buzzer_note, 2, 1, 1, 2)
        self.watchdog_check = QCheckBox(objectName="watchdogCheck")
        self.watchdog_check.toggled.connect(self._on_watchdog_toggled)
        self.watchdog_note = QLabel(wordWrap=True)
        self.watchdog_note.setStyleSheet(MUTED)
        s.addWidget(self.watchdog_check, 3, 0, 1, 3)
        s.addWidget(self.watchdog_note, 4, 0, 1, 3)
        s.setColumnStretch(2, 1)
        layout.addWidget(self.s_series_box)
        self.s_series_box.setVisible(False)

        self.last_sent = QLabel(objectName="modesLastSent", wordWrap=True)
        self.last_sent.setStyleSheet(MUTED)
        layout.addWidget(self.last_sent)
        layout.addStretch(1)
        self.setWidget(page)
        self._show_colour()
        self._show_docking_frame()

    def retranslate(self) -> None:
        self.recharge_box.setTitle(self.tr("Auto-recharge"))
        self.recharge_buttons[0].setText(self.tr("Off (mode 0)"))
        self.recharge_buttons[1].setText(self.tr("Mode 1"))
        self.recharge_buttons[2].setText(self.tr("Mode 2"))
        self.recharge_explain[0].setText(self.tr(
            "Plain velocity frames: the chassis drives what it is sent, and leaves recharge "
            "mode."))
        self.recharge_explain[1].setText(self.tr(
            "The drive panel's speeds still drive until the dock's infrared is seen; then the "
            "chassis docks by itself."))
        self.recharge_explain[2].setText(self.tr(
            "The speeds sent are ignored: the chassis waits, and docks once it sees the dock's "
            "infrared."))
        self.stop_note.setText(self.tr(
            "While it is on, every frame the window streams keeps the mode, zeros included. "
            "Stop also cancels docking: STOP, Space, Esc, closing the port or the window send a "
            "plain mode-0 zero, which stops motion and ends recharge."))
        self.charger_box.setTitle(self.tr("Charger (the newest 0x7C frame)"))
        for name, label in self.charger_names.items():
            label.setText(RECHARGE.field(name).label.get(self._lang))
            label.setToolTip(RECHARGE.field(name).explain.get(self._lang))
        self.docking_box.setTitle(self.tr("Docking speeds (mode 3)"))
        self.docking_explain.setText(self.tr(
            "The speeds the chassis docks at once it sees the dock. Setting them moves nothing "
            "and leaves recharge as it is."))
        self.docking_send.setText(self.tr("Send"))
        self.s_series_check.setText(self.tr("This chassis is an S-series (lights, buzzer, "
                                            "watchdog); shown by itself when 0xFA frames come"))
        self.s_series_box.setTitle(self.tr("S-series"))
        self.colour_button.setText(self.tr("Lights colour..."))
        self.lights_default.setText(self.tr("Back to default"))
        self.buzzer_button.setText(self.tr("Toggle buzzer"))
        self.buzzer_note.setText(self.tr(
            "Mode 0x0F, byte 2 = 0xF0: a debug feature of the firmware. Each press toggles it."))
        self.watchdog_check.setText(self.tr("Watchdog off (flag byte 2 = 1 in every frame)"))
        self.watchdog_note.setText(self.tr(
            "The S-series stops by itself when no command came for 1 s. A non-zero flag byte "
            "turns that watchdog off: the robot then keeps the last command for ever, and only "
            "the window's own zeros stop it."))
        self._show_view(self.view)

    def set_language(self, lang: str) -> None:
        """'en' or 'zh': the field tables' labels."""
        self._lang = lang
        self.retranslate()

    # -- what the person does ---------------------------------------------------------------

    @Slot(int)
    def _on_recharge_clicked(self, mode: int) -> None:
        self.request_recharge(mode)

    def request_recharge(self, mode: int) -> None:
        """Ask for auto-recharge mode 1 or 2, or turn it off (0)."""
        self.model.request(mode)
        self._check_button(mode)
        self.refresh()

    def send_docking_speeds(self) -> bytes:
        frame = self.docking_frame()
        self._send(frame)
        return frame

    def docking_frame(self) -> bytes:
        s = self.docking_spins
        return docking_frame(s["vx"].value(), s["vy"].value(), s["vz"].value())

    def send_lights(self, rgb: tuple[int, int, int] | None) -> bytes:
        """The colour (R, G, B), or None for the firmware's own lighting."""
        if rgb is not None:
            self._colour = tuple(rgb)  # type: ignore[assignment]
            self._show_colour()
        frame = lights_frame(rgb)
        self.lights_frame_label.setText(format_hex(frame))
        self._send(frame)
        return frame

    def toggle_buzzer(self) -> bytes:
        frame = buzzer_frame()
        self._send(frame)
        return frame

    def _pick_colour(self) -> None:
        colour = QColorDialog.getColor(QColor(*self._colour), self, self.tr("Lights colour"))
        if colour.isValid():
            self.send_lights((colour.red(), colour.green(), colour.blue()))

    def _on_watchdog_toggled(self, off: bool) -> None:
        self.model.set_flag(1 if off else 0)

    def _on_s_series_toggled(self, on: bool) -> None:
        self._settings.setValue(S_SERIES_KEY, bool(on))
        self.refresh()

    def _send(self, frame: bytes) -> None:
        self.controller.send(frame)
        self.last_sent.setText(self.tr("Sent: %1").replace("%1", format_hex(frame)))
        status = self.controller.status  # the port it went to (see _on_link_status)
        self._sent_port = status.url if status is not None else None
        self.frame_sent.emit(frame)

    # -- what the panel shows ---------------------------------------------------------------

    @Slot()
    def refresh(self) -> None:
        self.view = self.model.update(self.session.newest(RECHARGE.name))
        self._show_view(self.view)
        shown = s_series_shown(self.s_series_check.isChecked(),
                               self.session.newest("ultrasonic"))
        if self.s_series_box.isHidden() == shown:
            self.s_series_box.setVisible(shown)

    @property
    def s_series_visible(self) -> bool:
        """Whether the S-series controls are shown (when the tab is)."""
        return not self.s_series_box.isHidden()

    def _show_view(self, view: RechargeView | None) -> None:
        if view is None:
            return
        texts = {
            RechargeState.OFF: (self.tr("Off"), MUTED),
            RechargeState.REQUESTED: (self.tr("Mode %1 requested, not confirmed yet (waiting "
                                              "for byte 5 of a 0x7C frame)"), WARN),
            RechargeState.CONFIRMED: (self.tr("On, mode %1: confirmed by the chassis (0x7C "
                                              "byte 5 = 1)"), OK),
            RechargeState.DROPPED: (self.tr("Mode %1 dropped by the chassis: %2"), BAD),
            RechargeState.ENDING: (self.tr("Turned off; the chassis has not confirmed it yet"),
                                   WARN),
            RechargeState.ON_ELSEWHERE: (self.tr("On: the chassis says so (0x7C byte 5 = 1), "
                                                 "though this window did not ask"), WARN),
        }
        reasons = {
            DropReason.NO_CHARGER: self.tr("no 0x7C frames: no charger board"),
            DropReason.NOT_TAKEN: self.tr("0x7C byte 5 stayed 0, the chassis did not take it"),
            DropReason.TURNED_OFF: self.tr("it turned recharge off by itself (the charger "
                                           "quiet for over 1 s?)"),
            DropReason.FRAMES_STOPPED: self.tr("its 0x7C frames stopped coming"),
        }
        text, style = texts[view.state]
        text = text.replace("%1", str(view.mode))
        if view.reason is not None:
            text = text.replace("%2", reasons[view.reason])
        self._put(self.state_label, self.tr("State: %1").replace("%1", text), style)
        r = view.reading
        values = self.charger_values
        if r is None:
            for label in values.values():
                self._put(label, "–")
            return
        yes, no = self.tr("yes"), self.tr("no")
        self._put(values["charge_current"], f"{r.current:.3f} A")
        self._put(values["ir_receivers"], f"{r.ir_receivers} / 4")
        self._put(values["charging"], yes if r.charging else no, OK if r.charging else "")
        self._put(values["recharge_mode"], self.tr("on") if r.recharge_on else self.tr("off"))

    def _show_docking_frame(self) -> None:
        try:
            text = format_hex(self.docking_frame())
        except ValueError as e:  # noqa: PERF203 - a value no frame can carry
            text = str(e)
        self.docking_frame_label.setText(text)

    def _show_colour(self) -> None:
        r, g, b = self._colour
        self.colour_swatch.setStyleSheet(f"background: rgb({r}, {g}, {b}); "
                                         "border: 1px solid palette(mid);")
        self.lights_frame_label.setText(format_hex(lights_frame(self._colour)))

    def _check_button(self, mode: int) -> None:
        button = self.recharge_buttons.get(mode)
        if button is not None and not button.isChecked():
            button.setChecked(True)

    def _put(self, label: QLabel, text: str, style: str = "") -> None:
        if label.text() != text:
            label.setText(text)
        if label.styleSheet() != style:
            label.setStyleSheet(style)

    def _on_stream_mode(self, mode: int, flag: int) -> None:
        # A Stop, a drop or the hex box changed the mode the stream carries.
        self._check_button(mode if mode in (1, 2) else 0)
        if self.watchdog_check.isChecked() != bool(flag):
            blocked = self.watchdog_check.blockSignals(True)
            self.watchdog_check.setChecked(bool(flag))
            self.watchdog_check.blockSignals(blocked)

    @Slot(object)
    def _on_link_status(self, status: LinkStatus | None) -> None:
        is_open = status is not None and status.state == LinkState.OPEN
        if not is_open:
            self.model.reset()
            self._check_button(0)
        if is_open and self._sent_port not in (None, status.url):
            # what went to the port before is not what this one was sent
            self.last_sent.setText("")
            self._sent_port = None
        # Nothing can be asked of a chassis that is not there (nor confirmed by it).
        for widget in (*self.recharge_buttons.values(), self.docking_send, self.colour_button,
                       self.lights_default, self.buzzer_button):
            widget.setEnabled(is_open)
        self.refresh()

    @qt_override()
    def showEvent(self, event) -> None:
        super().showEvent(event)
        self.refresh()


__all__ = ["ModesPanel", "S_SERIES_KEY"]
