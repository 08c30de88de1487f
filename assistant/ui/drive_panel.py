"""The drive panel: sliders, spin boxes and keys that drive the chassis through the link, the
exact frame on the wire, the Ackermann steering preview, and every way a person stops a robot.

The panel is a view of a Qt-free ``DriveModel`` (``session/drive.py``); the link streams what
the model settles on, as ``DriveStream`` (``session/drive_stream.py``) decides: the panel lays
out the widgets and forwards what the person does, the stream keeps the rules of what goes on
the wire and when.  It runs in the GUI thread only.  Safety rules it keeps:

* Nothing moves unless the panel is **Armed**, and it can only be armed while the port is open.
  Arming gates the sliders and spin boxes as well as the keys: one switch says "this panel may
  move the robot".
* **Hold to drive** (on by default, not remembered): a slider drives only while its handle is
  held and the spin boxes are read-only; drive keys always drive only while held.  Off, the
  sliders and spin boxes latch (the link keeps re-sending the command at its stream rate).
* Zero is sent on: key or slider release (hold mode), Stop, Space or Esc anywhere in the
  window, disarm, the window closing or the panel being hidden, the port closing or being lost,
  and focus loss.  Focus loss zeroes everything in hold mode; in latch mode it zeroes only a
  key-driven command (the key releases will never arrive), and a latched slider keeps going —
  that is what latching is for.
* Stop (the button, Space, Esc) also **disarms**, so a stray key after an emergency stop cannot
  start the robot again; arming again is one click.  It always puts a zero frame on the wire,
  even when the panel was not driving (the hex box may have sent a velocity the firmware latched).
* Stop ends **everything** that goes out, whichever pane sends it (the send pane's repeat, a
  file, a paced entry): the panes share one ``Outgoing`` (``session/outgoing.py``), which keeps
  those rules, and the panel's state line says what really goes out.
* A drive key is held until its **real** release: X11 auto-repeat sends release+press pairs
  that Qt does not always flag, so a release waits ``RELEASE_DEBOUNCE_S`` for a press of the
  same key before it counts (``HeldKeys`` in ``session/drive.py``).
"""
from __future__ import annotations

import time

import math
from typing import Callable

from PySide6.QtCore import QEvent, QObject, QSettings, QSignalBlocker, Qt, QTimer, Signal, Slot
from PySide6.QtGui import QColor, QFontDatabase, QKeyEvent, QKeySequence, QPalette, QShortcut
from PySide6.QtWidgets import (QAbstractSpinBox, QApplication, QCheckBox, QComboBox,
                               QDoubleSpinBox, QGraphicsOpacityEffect, QGridLayout, QHBoxLayout,
                               QLabel, QLineEdit, QPlainTextEdit, QPushButton, QSizePolicy,
                               QSlider, QSpinBox, QTextEdit, QVBoxLayout, QWidget)

from ..link.core import DEFAULT_COMMAND_RATE_HZ, LinkState, LinkStatus
from ..protocol.compose import describe_command
from ..protocol.hextext import format_hex
from ..session.drive import (CHASSIS_MODELS, DEFAULT_CHASSIS, DEFAULT_MAX_ANGULAR,
                             DEFAULT_MAX_LINEAR, MIN_LIMIT, AckermannPreview, DriveKey,
                             DriveLimits, Mismatch, Velocity)
from ..session.drive_stream import DriveStream
from ..session.outgoing import Activity, Outgoing, Source, StopCause
from ..sim.kinematics import VELOCITY_LIMIT
from .link_worker import LinkController
from .translation import system_language
from .boundary import qt_override
from .fold import FoldingGroupBox
from .palette import BAD
from .retranslating import Retranslating

SETTINGS_GROUP = "drivePanel"
MODEL_KEY = "model"  # one of CHASSIS_MODELS
MAX_LINEAR_KEY = "maxLinear"  # m/s
MAX_ANGULAR_KEY = "maxAngular"  # rad/s
KEY_SPEED_KEY = "keySpeedPercent"  # 10..100: a held key drives at this share of the limit
DEFAULT_KEY_SPEED = 100
COMMAND_RATE_KEY = "commandRateHz"  # the link's command stream rate
PREAMBLE_KEY = "preamble"  # nine zero bytes before every command frame
MIN_COMMAND_RATE, MAX_COMMAND_RATE = 1, 100  # Hz
# The Ackermann preview's room, in lines, kept whether or not it says anything: a warning
# appearing must not move the STOP button (nor anything else) under the person's pointer.
ACKERMANN_LINES = 5
STATE_LINES = 3  # the state line's room: two senders at once, wrapped in a narrow dock

# Sliders are integers: thousandths, i.e. mm/s and mrad/s, the wire's own resolution.
_SCALE = 1000
_WARN = "#b35900"
UNARMED_OPACITY = 0.35  # of a slider that does not drive
_SHOWN_BYTES = 11  # of a payload another pane repeats: a whole command frame

_DRIVE_KEYS: dict[int, DriveKey] = {
    Qt.Key.Key_W: DriveKey.FORWARD, Qt.Key.Key_S: DriveKey.BACK,
    Qt.Key.Key_A: DriveKey.TURN_LEFT, Qt.Key.Key_D: DriveKey.TURN_RIGHT,
    Qt.Key.Key_Q: DriveKey.STRAFE_LEFT, Qt.Key.Key_E: DriveKey.STRAFE_RIGHT,
}
_STOP_KEYS = (Qt.Key.Key_Space, Qt.Key.Key_Escape)
_TEXT_INPUTS = (QLineEdit, QAbstractSpinBox, QTextEdit, QPlainTextEdit)
_KEY_EVENTS = (QEvent.Type.KeyPress, QEvent.Type.KeyRelease, QEvent.Type.ShortcutOverride)
_FILTERED = frozenset(_KEY_EVENTS + (QEvent.Type.WindowDeactivate, QEvent.Type.Close,
                                     QEvent.Type.ApplicationStateChange))


def _is_text_input(obj: QObject) -> bool:
    """A widget a person types into: keys it needs must reach it (a space in the hex box)."""
    return isinstance(obj, _TEXT_INPUTS) and not obj.isReadOnly()


class _Axis:
    """One velocity axis: its slider and spin box, kept showing the same value."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.label = QLabel()
        self.slider = QSlider(Qt.Orientation.Horizontal, objectName=f"drive{name}Slider")
        self.slider.setTickPosition(QSlider.TickPosition.TicksBelow)
        # A focused slider would take arrow keys and Page Up/Down as drive commands.
        self.slider.setFocusPolicy(Qt.FocusPolicy.NoFocus)
        self.spin = QDoubleSpinBox(objectName=f"drive{name}Spin")
        self.spin.setDecimals(3)
        self.spin.setSingleStep(0.05)
        # A typed "0.25" must not send 0, 0.2 and 0.25 on the way: only Enter or leaving it.
        self.spin.setKeyboardTracking(False)
        self.spin.setMinimumWidth(92)
        # Fusion draws a disabled slider's handle as a live one: unarmed, the whole row is
        # faded so that it reads as "this does nothing now" from across the bench.
        self._fade = QGraphicsOpacityEffect(self.slider, opacity=UNARMED_OPACITY)
        self.slider.setGraphicsEffect(self._fade)

    def set_live(self, live: bool) -> None:
        """Live: the slider and box drive.  Not: the row is disabled and looks it."""
        self.slider.setEnabled(live)
        self.spin.setEnabled(live)
        self.label.setEnabled(live)
        self._fade.setEnabled(not live)

    def set_limit(self, limit: float) -> None:
        with QSignalBlocker(self.slider), QSignalBlocker(self.spin):
            top = round(limit * _SCALE)
            self.slider.setRange(-top, top)
            self.slider.setTickInterval(max(1, top // 2))
            self.slider.setPageStep(max(1, top // 10))
            self.spin.setRange(-limit, limit)

    def show(self, value: float) -> None:
        with QSignalBlocker(self.slider), QSignalBlocker(self.spin):
            self.slider.setValue(round(value * _SCALE))
            self.spin.setValue(value)


class DrivePanel(Retranslating, QWidget):
    """Drive the chassis by sliders, spin boxes and keys (see the module's safety rules).

    Signals: ``command_changed(Velocity)`` whenever the requested velocity changes (after
    clamping), ``armed_changed(bool)``.  Slots the window calls: ``set_flag_stop(value)`` from
    the telemetry, ``port_opened()`` (also called by the panel itself on every OPEN status),
    ``stop()``.
    """

    command_changed = Signal(object)
    armed_changed = Signal(bool)

    def __init__(self, controller: LinkController, settings: QSettings | None = None,
                 parent: QWidget | None = None, *, outgoing: Outgoing | None = None,
                 drive: DriveStream | None = None, clock=time.monotonic) -> None:
        super().__init__(parent)
        self.controller = controller
        self._settings = settings if settings is not None else QSettings()
        chassis, limits, key_speed = self._load_settings()
        # What goes on the wire and when (the panel forwards the person's intents to it): the
        # connection's (ui/connection.py), or one of its own on ``controller``.
        if drive is None:
            drive = DriveStream(controller, outgoing if outgoing is not None else Outgoing())
        self.drive = drive
        # Shared with the send pane in the window: what goes out, and what Stop ends.
        self.outgoing = drive.outgoing
        self.model = drive.model
        self.model.set_chassis(chassis)
        self.model.set_limits(limits.linear, limits.angular)
        self._clock = clock
        self._lang = system_language()  # of the decoded values; the window sets it
        self._release_timer = QTimer(self, singleShot=True)
        self._release_timer.setTimerType(Qt.TimerType.PreciseTimer)
        self._release_timer.timeout.connect(self._settle_releases)
        self._flag_stop: int | None = None
        self._hint_shown = 0.0
        self._flag_was_set = False
        self._user_chassis: str | None = None  # the person's own pick while a port names one
        self._mismatch: tuple[Mismatch, float] | None = None
        self._filtering = False
        self._locked = False  # a guided check drives: see set_locked
        self._shortcuts: list[QShortcut] = []
        # A window of several ports sets this: STOP, Space and Esc stop every port (it calls
        # each panel's stop_everything), and the window owns the Space and Esc shortcuts.
        self.stop_hook: Callable[[StopCause], None] | None = None
        self._build(key_speed)
        self._apply_stream_options()
        self.retranslate()
        self.outgoing.subscribe(self._on_outgoing)
        self.drive.subscribe(self._on_sent)
        controller.status_changed.connect(self._on_link_status)
        self._on_link_status(controller.status)
        self._refresh()

    # -- building ---------------------------------------------------------------------------

    def _build(self, key_speed: int) -> None:
        fixed = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        window_text = self.palette().color(QPalette.ColorRole.WindowText)
        window = self.palette().color(QPalette.ColorRole.Window)
        self._muted = QColor((window_text.red() + window.red()) // 2,
                             (window_text.green() + window.green()) // 2,
                             (window_text.blue() + window.blue()) // 2).name()

        self.model_combo = QComboBox(objectName="modelCombo")
        for chassis in CHASSIS_MODELS:
            self.model_combo.addItem(chassis, chassis)
        self.model_combo.setCurrentIndex(CHASSIS_MODELS.index(self.model.chassis))
        self.model_label = QLabel()

        self.arm_check = QCheckBox(objectName="armCheck")
        # Armed must be seen from across the bench.
        self.arm_check.setStyleSheet(
            f"QCheckBox#armCheck:checked {{ color: {BAD}; font-weight: bold; }}")
        self.hold_check = QCheckBox(objectName="holdCheck")
        self.hold_check.setChecked(True)  # not remembered: every session starts in hold mode

        self.axes = {name: _Axis(name) for name in ("X", "Y", "Z")}
        grid = QGridLayout()
        grid.setHorizontalSpacing(6)
        for row, axis in enumerate(self.axes.values()):
            grid.addWidget(axis.label, row, 0)
            grid.addWidget(axis.slider, row, 1)
            grid.addWidget(axis.spin, row, 2)
        grid.setColumnStretch(1, 1)
        self.axes_box = FoldingGroupBox()
        self.axes_box.setObjectName("velocityBox")
        self.axes_box.body.setLayout(grid)

        self.max_linear = QDoubleSpinBox(objectName="maxLinear")
        self.max_angular = QDoubleSpinBox(objectName="maxAngular")
        for spin, value in ((self.max_linear, self.model.limits.linear),
                            (self.max_angular, self.model.limits.angular)):
            spin.setDecimals(2)
            spin.setRange(MIN_LIMIT, VELOCITY_LIMIT)
            spin.setSingleStep(0.05)
            spin.setKeyboardTracking(False)
            spin.setValue(value)
        self.key_speed = QSpinBox(objectName="keySpeed")
        self.key_speed.setRange(10, 100)
        self.key_speed.setSingleStep(10)
        self.key_speed.setValue(key_speed)
        # One to a row: the dock stays narrow enough for a 1280-px screen beside the panes.
        limits = QGridLayout()
        self._limit_labels = [QLabel(), QLabel(), QLabel()]
        limits.addWidget(self._limit_labels[0], 0, 0)
        limits.addWidget(self.max_linear, 0, 1)
        limits.addWidget(self._limit_labels[1], 1, 0)
        limits.addWidget(self.max_angular, 1, 1)
        limits.addWidget(self._limit_labels[2], 2, 0)
        limits.addWidget(self.key_speed, 2, 1)
        rate, preamble = self._load_stream_options()
        self.command_rate = QSpinBox(objectName="commandRate")
        self.command_rate.setRange(MIN_COMMAND_RATE, MAX_COMMAND_RATE)
        self.command_rate.setKeyboardTracking(False)
        self.command_rate.setValue(rate)
        self.preamble_check = QCheckBox(objectName="preambleCheck")
        self.preamble_check.setChecked(preamble)
        self._limit_labels.append(QLabel())
        limits.addWidget(self._limit_labels[3], 3, 0)
        limits.addWidget(self.command_rate, 3, 1)
        limits.addWidget(self.preamble_check, 4, 0, 1, 3)
        limits.setColumnStretch(2, 1)
        self.limits_box = FoldingGroupBox()
        self.limits_box.setObjectName("limitsBox")
        self.limits_box.body.setLayout(limits)

        self.ackermann_label = QLabel(objectName="ackermannLabel")
        self.ackermann_label.setWordWrap(True)
        self.ackermann_label.setTextFormat(Qt.TextFormat.RichText)
        self.ackermann_label.setAlignment(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
        # Of one height whatever it says (see ACKERMANN_LINES).
        self.ackermann_label.setFixedHeight(
            self.ackermann_label.fontMetrics().lineSpacing() * ACKERMANN_LINES + 4)
        self.keys_label = QLabel(objectName="keysLabel")
        self.keys_label.setWordWrap(True)
        self.keys_label.setStyleSheet(f"color: {self._muted};")

        self.stop_button = QPushButton(objectName="stopButton")
        self.stop_button.setMinimumHeight(52)
        self.stop_button.setSizePolicy(QSizePolicy.Policy.Expanding, QSizePolicy.Policy.Fixed)
        self.stop_button.setAutoDefault(False)
        self.stop_button.setFocusPolicy(Qt.FocusPolicy.NoFocus)  # Space is ours, not a click
        self.stop_button.setStyleSheet(
            f"QPushButton#stopButton {{ background: {BAD}; color: white; font-size: 18px;"
            " font-weight: bold; border: 1px solid #8e1b1b; border-radius: 5px; }"
            " QPushButton#stopButton:pressed { background: #8e1b1b; }")

        self.frame_label = QLabel(objectName="frameLabel")
        self.frame_label.setFont(fixed)
        self.frame_label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.frame_state = QLabel(objectName="frameState")
        # What goes out can be long ("sending 7B … every 100 ms from the send pane"): it wraps
        # in a room of its own and never widens the dock, so nothing jumps when it changes.
        self.frame_state.setWordWrap(True)
        self.frame_state.setSizePolicy(QSizePolicy.Policy.Ignored, QSizePolicy.Policy.Fixed)
        self.frame_state.setAlignment(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
        self.frame_state.setFixedHeight(
            self.frame_state.fontMetrics().lineSpacing() * STATE_LINES + 2)
        self.hint_label = QLabel(objectName="hintLabel")
        self.hint_label.setWordWrap(True)
        self.hint_label.setTextFormat(Qt.TextFormat.RichText)

        top = QHBoxLayout()
        top.addWidget(self.model_label)
        top.addWidget(self.model_combo, 1)
        toggles = QHBoxLayout()
        toggles.addWidget(self.arm_check)
        toggles.addWidget(self.hold_check)
        toggles.addStretch(1)
        # STOP and what goes out, first and of one height whatever is said: the window keeps
        # them above the dock's scrolling part, in the same place whatever the rest shows.
        self.stop_area = QWidget(self, objectName="stopArea")
        stop_column = QVBoxLayout(self.stop_area)
        stop_column.setContentsMargins(0, 0, 0, 0)
        stop_column.setSpacing(2)
        stop_column.addWidget(self.stop_button)
        stop_column.addWidget(self.frame_label)
        stop_column.addWidget(self.frame_state)
        self.stop_area.setFixedHeight(stop_column.sizeHint().height())
        outer = QVBoxLayout(self)
        outer.setContentsMargins(6, 6, 6, 6)
        outer.setSpacing(6)
        outer.addWidget(self.stop_area)
        outer.addLayout(top)
        outer.addLayout(toggles)
        outer.addWidget(self.keys_label)
        outer.addWidget(self.axes_box)
        outer.addWidget(self.limits_box)
        outer.addWidget(self.ackermann_label)
        outer.addWidget(self.hint_label)
        outer.addStretch(1)

        for axis in self.axes.values():
            axis.set_limit(self._axis_limit(axis.name))
            axis.slider.valueChanged.connect(lambda value, a=axis: self._on_slider(a, value))
            axis.slider.sliderReleased.connect(lambda a=axis: self._on_slider_released(a))
            axis.spin.valueChanged.connect(lambda value, a=axis: self._on_spin(a, value))
        self.model_combo.currentIndexChanged.connect(self._on_model_picked)
        self.arm_check.toggled.connect(self._on_arm_toggled)
        self.hold_check.toggled.connect(self._on_hold_toggled)
        self.max_linear.valueChanged.connect(self._on_limits_changed)
        self.max_angular.valueChanged.connect(self._on_limits_changed)
        self.key_speed.valueChanged.connect(self._on_key_speed_changed)
        self.command_rate.valueChanged.connect(self._on_stream_options_changed)
        self.preamble_check.toggled.connect(self._on_stream_options_changed)
        self.stop_button.clicked.connect(self.stop)

    def retranslate(self) -> None:
        """Every text again, in the current language (values and states are kept)."""
        names = {"diff": self.tr("Differential (diff)"), "akm": self.tr("Ackermann (akm)"),
                 "mec": self.tr("Mecanum (mec)"), "omni": self.tr("Omni, 3 wheels (omni)"),
                 "4wd": self.tr("Four-wheel drive (4wd)")}
        for i in range(self.model_combo.count()):
            self.model_combo.setItemText(i, names[self.model_combo.itemData(i)])
        self.model_label.setText(self.tr("Chassis:"))
        self.model_combo.setToolTip(self.tr(
            "The car model the firmware was built for: it decides which axes move the robot"))
        self.arm_check.setText(self.tr("Armed"))
        self.arm_check.setToolTip(self.tr(
            "Nothing on this panel moves the robot until it is armed (only while a port is "
            "open).\nKeys while armed: W/S forward/back, A/D turn left/right, Q/E strafe "
            "(mecanum, omni).\nSpace or Esc stops and disarms."))
        self.hold_check.setText(self.tr("Hold to drive"))
        self.hold_check.setToolTip(self.tr(
            "On: the robot moves only while a slider or a key is held, and stops when it is "
            "released or the window loses focus.\nOff: the sliders and boxes keep their value "
            "and the command is re-sent until you stop it."))
        self.axes_box.setTitle(self.tr("Velocity"))
        self.axes["X"].label.setText(self.tr("X forward (m/s)"))
        self.axes["Y"].label.setText(self.tr("Y left (m/s)"))
        self.axes["Z"].label.setText(self.tr("Z turn left (rad/s)"))
        self.axes["Y"].label.setToolTip(self.tr("Sideways speed: only mecanum and omni chassis"))
        self.axes["Z"].label.setToolTip(self.tr(
            "Yaw rate, + = counter-clockwise seen from above. On an Ackermann chassis the "
            "firmware turns it into a steering angle."))
        self.limits_box.setTitle(self.tr("Limits"))
        for label, text in zip(self._limit_labels, (self.tr("Max speed:"),
                                                    self.tr("Max turn:"),
                                                    self.tr("Keys drive at:"),
                                                    self.tr("Commands at:"))):
            label.setText(text)
        self.command_rate.setSuffix(self.tr(" Hz"))
        self.command_rate.setToolTip(self.tr(
            "How often the link re-sends the drive command while it is not zero (the "
            "command line's send --rate). Most firmware has no watchdog; 20 Hz is the "
            "vendor's ROS driver's pace."))
        self.preamble_check.setText(self.tr("9 zero bytes before each frame"))
        self.preamble_check.setToolTip(self.tr(
            "Sends nine 00 bytes before every drive and stop frame (send --preamble): a "
            "chassis that began listening mid-frame can lock onto a 7B inside a frame and "
            "stay out of step; nine bytes that are not 7B always put it back in step."))
        self.max_linear.setSuffix(self.tr(" m/s"))
        self.max_angular.setSuffix(self.tr(" rad/s"))
        self.key_speed.setSuffix(self.tr(" %"))
        self.key_speed.setToolTip(self.tr("A held key drives at this share of the limits"))
        self.keys_label.setText(self.tr(
            "Keys while armed: W/S forward/back, A/D turn left/right, Q/E strafe "
            "(mecanum, omni). Space or Esc: stop."))
        self.max_linear.setToolTip(self.tr(
            "Clamps X and Y from every input; the firmware itself clamps at 3.5 m/s"))
        self.max_angular.setToolTip(self.tr(
            "Clamps Z from every input; the firmware itself clamps at 3.5 rad/s"))
        self.stop_button.setText(self.tr("STOP  (Space / Esc)"))
        self.stop_button.setToolTip(self.tr(
            "Send zero now and disarm. Space and Esc do the same anywhere in the window."))
        self._refresh()
        if hasattr(self, "hint_label"):
            self._show_hint()

    # -- settings ---------------------------------------------------------------------------

    def _key(self, name: str) -> str:
        return f"{SETTINGS_GROUP}/{name}"

    def _load_settings(self) -> tuple[str, DriveLimits, int]:
        s = self._settings
        chassis = str(s.value(self._key(MODEL_KEY), DEFAULT_CHASSIS))
        if chassis not in CHASSIS_MODELS:
            chassis = DEFAULT_CHASSIS

        def number(name: str, default: float) -> float:
            try:
                value = float(s.value(self._key(name), default))
            except (TypeError, ValueError):
                return default
            return value if math.isfinite(value) else default

        limits = DriveLimits.within_firmware(number(MAX_LINEAR_KEY, DEFAULT_MAX_LINEAR),
                                             number(MAX_ANGULAR_KEY, DEFAULT_MAX_ANGULAR))
        key_speed = int(max(10, min(100, number(KEY_SPEED_KEY, DEFAULT_KEY_SPEED))))
        return chassis, limits, key_speed

    def _load_stream_options(self) -> tuple[int, bool]:
        s = self._settings
        try:
            rate = float(s.value(self._key(COMMAND_RATE_KEY), DEFAULT_COMMAND_RATE_HZ))
        except (TypeError, ValueError):
            rate = DEFAULT_COMMAND_RATE_HZ
        if not math.isfinite(rate):
            rate = DEFAULT_COMMAND_RATE_HZ
        rate = int(max(MIN_COMMAND_RATE, min(MAX_COMMAND_RATE, round(rate))))
        preamble = str(s.value(self._key(PREAMBLE_KEY), "false")).lower() in ("true", "1")
        return rate, preamble

    def _apply_stream_options(self) -> None:
        self.controller.set_stream_options(float(self.command_rate.value()),
                                           self.preamble_check.isChecked())
        self.drive.rate_hz = float(self.command_rate.value())

    def _on_stream_options_changed(self) -> None:
        self._settings.setValue(self._key(COMMAND_RATE_KEY), self.command_rate.value())
        self._settings.setValue(self._key(PREAMBLE_KEY), self.preamble_check.isChecked())
        self._apply_stream_options()
        self.drive.show_activity()
        self._refresh()

    def _save_settings(self) -> None:
        s = self._settings
        s.setValue(self._key(MODEL_KEY), self.model.chassis)
        s.setValue(self._key(MAX_LINEAR_KEY), self.model.limits.linear)
        s.setValue(self._key(MAX_ANGULAR_KEY), self.model.limits.angular)
        s.setValue(self._key(KEY_SPEED_KEY), self.key_speed.value())

    # -- the public face --------------------------------------------------------------------

    @property
    def armed(self) -> bool:
        return self.arm_check.isChecked()

    @property
    def hold_to_drive(self) -> bool:
        return self.hold_check.isChecked()

    @property
    def velocity(self) -> Velocity:
        return self.model.velocity

    @property
    def held_keys(self) -> frozenset[DriveKey]:
        """The drive keys held now (one whose release is still being debounced included)."""
        return self.drive.held.held

    @property
    def releasing(self) -> bool:
        """A key release is waiting out the auto-repeat debounce."""
        return self.drive.next_release() is not None

    @property
    def _link_open(self) -> bool:
        return self.drive.link_open

    def set_armed(self, armed: bool) -> None:
        """Arm (only while the port is open) or disarm (which sends zero)."""
        self.arm_check.setChecked(armed and self._link_open)

    def set_language(self, lang: str) -> None:
        """'en' or 'zh': the language of decoded values (the field table's)."""
        self._lang = lang
        self._refresh()

    @Slot()
    def stop(self) -> None:
        """Stop now: every pane's repeat and stream ends, zero goes on the wire even when the
        panel was not driving, and the panel disarms (on every port of the window: see
        ``stop_hook``)."""
        self._stop_all(StopCause.STOP)

    def _stop_all(self, cause: StopCause) -> None:
        (self.stop_hook or self.stop_everything)(cause)

    def stop_everything(self, cause: StopCause) -> None:
        """End what every pane sends (see ``Outgoing.stop``), then zero the panel's command;
        zero is put on the wire when the cause calls for it."""
        self.drive.stop(cause)  # (zero last: after every other sender has ended)
        self.arm_check.setChecked(False)

    def set_locked(self, locked: bool) -> None:
        """A guided check drives the chassis (ui/verify_dialog.py): the panel disarms and
        cannot be armed until it ends, so its stream never fights the check's.  STOP, Space
        and Esc stay live: they end the check (it registers with Outgoing) and send zero."""
        self._locked = locked
        if locked:
            self.arm_check.setChecked(False)
        self._update_enabled()

    def set_port_model(self, model: str | None) -> None:
        """The model the open port names (a ``sim://`` URL) is taken; a port that names none
        gives the person's own pick back."""
        current = self.model.chassis
        if model is not None:
            if self._user_chassis is None:
                self._user_chassis = current
            target = model
        else:
            target = self._user_chassis if self._user_chassis is not None else current
            self._user_chassis = None
        self._mismatch = None
        if target != current:
            self.model_combo.blockSignals(True)  # not the person's pick: not saved as one
            self.model_combo.setCurrentIndex(CHASSIS_MODELS.index(target))
            self.model_combo.blockSignals(False)
            self.model.set_chassis(target)
            self.drive.send()
            self._update_enabled()
            self._refresh()
        self._show_hint()

    def show_model_mismatch(self, mismatch: Mismatch | None, value: float = 0.0) -> None:
        """What the chassis reports does not fit the selected model (see ModelCheck)."""
        shown = None if mismatch is None else (mismatch, round(value, 2))
        if shown == self._mismatch:
            return
        self._mismatch = shown
        self._show_hint()

    @Slot()
    def port_opened(self) -> None:
        """The port has just opened (or come back): remind the person of the boot gate."""
        self._flag_stop = None
        self._flag_was_set = False
        self.drive.link_up()
        self._show_hint()
        self._update_enabled()
        self._refresh()

    @Slot(object)
    def set_flag_stop(self, value: int | None) -> None:
        """flag_stop from the latest uplink frame (None: no telemetry).  Cheap when unchanged,
        so the window may call it for every frame."""
        if value == self._flag_stop:
            return
        now = time.monotonic()
        if value and self._flag_stop and now - self._hint_shown < 1.0:
            # Still set, another code: a stream of garbage must not re-lay the panel out for
            # every frame; the text catches up within a second.
            self._flag_stop = value
            return
        if self._flag_stop:
            self._flag_was_set = True
        self._flag_stop = value
        self._hint_shown = now
        self._show_hint()

    # -- what the person does ---------------------------------------------------------------

    def _axis_limit(self, name: str) -> float:
        limits = self.model.limits
        return limits.angular if name == "Z" else limits.linear

    def _on_slider(self, axis: _Axis, value: int) -> None:
        if not self.drive.axis(axis.name, value / _SCALE, armed=self.armed,
                               hold=self.hold_to_drive, handle_held=axis.slider.isSliderDown()):
            self._show_velocity()  # it did not drive: the slider shows what does

    def _on_slider_released(self, axis: _Axis) -> None:
        self.drive.axis_released(axis.name, armed=self.armed, hold=self.hold_to_drive)

    def _on_spin(self, axis: _Axis, value: float) -> None:
        if not self.drive.typed(axis.name, value, armed=self.armed, hold=self.hold_to_drive):
            self._show_velocity()

    def _on_model_picked(self) -> None:
        self._user_chassis = None  # picked by the person: theirs, whatever the port says
        if self._mismatch is not None:
            self._mismatch = None
            self._show_hint()
        self.model.set_chassis(self.model_combo.currentData())
        self._save_settings()
        self.drive.send()
        self._update_enabled()
        self._refresh()

    def _on_limits_changed(self) -> None:
        self.model.set_limits(self.max_linear.value(), self.max_angular.value())
        for axis in self.axes.values():
            axis.set_limit(self._axis_limit(axis.name))
        self._save_settings()
        # held keys drive at the new limit; else the clamped request goes out
        if not self.drive.keys_again(self._key_fraction(), armed=self.armed):
            self.drive.send()

    def _on_key_speed_changed(self) -> None:
        self._save_settings()
        self.drive.keys_again(self._key_fraction(), armed=self.armed)

    def _on_arm_toggled(self, armed: bool) -> None:
        if not armed:
            self._zero()
        elif not self._link_open:
            with QSignalBlocker(self.arm_check):
                self.arm_check.setChecked(False)
            return
        self._filter_events(armed and self.isVisible())
        self._update_enabled()
        self.armed_changed.emit(armed)

    def _on_hold_toggled(self, hold: bool) -> None:
        # Nothing is being held while the box is clicked: a latched command stops here.
        self.drive.hold_changed(hold)
        self._update_enabled()

    def _key_fraction(self) -> float:
        return self.key_speed.value() / 100.0

    # -- keys and window events, for the whole window ---------------------------------------

    def _filter_events(self, on: bool) -> None:
        """The application-wide event filter, only while armed: it sees every event of the
        program (thousands a second while the plots redraw), and costs a Python call each.
        Disarmed, the window's Space and Esc shortcuts are all the panel needs."""
        on = on or (self.outgoing.busy and self.isVisible())  # a space typed still stops it
        if on and not self._filtering:
            QApplication.instance().installEventFilter(self)
        elif not on and self._filtering:
            QApplication.instance().removeEventFilter(self)
        self._filtering = on

    @qt_override()
    def showEvent(self, event) -> None:
        if not self._shortcuts and self.window() is not self and self.stop_hook is None:
            for key in (Qt.Key.Key_Space, Qt.Key.Key_Escape):
                shortcut = QShortcut(QKeySequence(key), self.window())
                shortcut.setContext(Qt.ShortcutContext.WindowShortcut)
                shortcut.activated.connect(self.stop)
                self._shortcuts.append(shortcut)
        self._filter_events(self.armed)
        super().showEvent(event)

    @qt_override(degrade=lambda self, event: self._zero())
    def hideEvent(self, event) -> None:
        # Hidden (another tab, the window minimised or closing): nobody can see what is sent.
        self._zero()
        self.arm_check.setChecked(False)
        self._filter_events(False)
        super().hideEvent(event)

    # A key the panel failed to handle may have been a release: driving stops, the event
    # goes on to its widget.
    @qt_override(False, degrade=lambda self, obj, event: self._zero())
    def eventFilter(self, obj: QObject, event: QEvent) -> bool:
        kind = event.type()
        if kind not in _FILTERED:
            return False
        if kind == QEvent.Type.ApplicationStateChange:
            if QApplication.applicationState() != Qt.ApplicationState.ApplicationActive:
                self.focus_lost()
            return False
        if not isinstance(obj, QWidget) or obj.window() is not self.window():
            return False
        if kind == QEvent.Type.WindowDeactivate:
            if obj is self.window():
                self.focus_lost()
            return False
        if kind == QEvent.Type.Close:
            if obj is self.window():
                self._zero()
                self.arm_check.setChecked(False)
            return False
        return self._key_event(obj, event)

    def _key_event(self, obj: QWidget, event: QKeyEvent) -> bool:
        """True when the key was the panel's and must not reach the widget."""
        key, kind = event.key(), event.type()
        typing = _is_text_input(obj)
        if key in _STOP_KEYS:
            if kind == QEvent.Type.ShortcutOverride:
                if typing:
                    return False
                event.accept()  # Space and Esc are ours: no shortcut may take them
                return True
            if kind == QEvent.Type.KeyPress and not event.isAutoRepeat():
                if typing and key == Qt.Key.Key_Space:
                    # Stop everything and disarm, but a space typed in the hex box must not
                    # put a raw zero frame on the wire each time (see zero_needed).
                    self._stop_all(StopCause.TYPED_SPACE)
                else:
                    self.stop()  # Esc types nothing: in a text box too it is STOP
            return not typing  # in a text box the space is typed too
        drive_key = _DRIVE_KEYS.get(key)
        if drive_key is None:
            return False
        if kind == QEvent.Type.KeyRelease:
            # Releases count wherever they land and armed or not: a key pressed over the
            # panel and let go in a text box must still stop the robot.
            if drive_key not in self.drive.held:
                return False
            if not event.isAutoRepeat():
                # It counts once no press of the same key follows it (an unflagged repeat).
                self.drive.release(drive_key, self._clock())
                self._schedule_release()
            return not typing
        if not self.armed or typing:
            return False  # unarmed, or typing: the letter is the widget's
        if kind == QEvent.Type.ShortcutOverride:
            event.accept()
            return True
        if not event.isAutoRepeat():
            self.drive.press(drive_key, self._key_fraction(), armed=self.armed)
        return True

    def _schedule_release(self) -> None:
        due = self.drive.next_release()
        if due is None:
            self._release_timer.stop()
            return
        self._release_timer.start(max(0, math.ceil((due - self._clock()) * 1000)))

    @Slot()
    def _settle_releases(self) -> None:
        self.drive.settle(self._clock(), self._key_fraction(), armed=self.armed)
        self._schedule_release()  # one not yet due (the timer may round down)

    @Slot()
    def focus_lost(self) -> None:
        """The window lost focus: key releases will not arrive.  Hold mode stops; latch mode
        stops only a key-driven command (see the module's notes)."""
        self.drive.focus_lost(hold=self.hold_to_drive)

    # -- the link ---------------------------------------------------------------------------

    @Slot(object)
    def _on_link_status(self, status: LinkStatus | None) -> None:
        is_open = status is not None and status.state == LinkState.OPEN
        if is_open:
            if not self._link_open:
                self.port_opened()
            return
        # Lost, closed, reconnecting: the link has dropped its command; so does the panel,
        # and it disarms so that nothing resumes by itself when the port comes back.
        self.drive.link_down()
        self.arm_check.setChecked(False)
        self._flag_stop = None
        self._update_enabled()
        self._show_velocity()
        self._show_hint()
        self._refresh()

    def _drive(self, velocity: Velocity) -> None:
        self.drive.request(velocity, armed=self.armed)

    def _zero(self, force_wire: bool = False) -> None:
        self.drive.zero(force_wire=force_wire)

    def _on_sent(self, changed: bool) -> None:
        """The stream handed the link its command (or found it unchanged): show it."""
        if changed:
            self.command_changed.emit(self.model.velocity)
        self._show_velocity()
        self._refresh()

    def _on_outgoing(self, activities) -> None:
        # A pane began or stopped sending: a space typed in a text box must stop it too.
        self._filter_events(self.armed and self.isVisible())
        if hasattr(self, "frame_state"):
            self._refresh()

    # -- what the panel shows ---------------------------------------------------------------

    def _update_enabled(self) -> None:
        armed, hold = self.armed, self.hold_to_drive
        self.arm_check.setEnabled(self._link_open and not self._locked)
        for axis in self.axes.values():
            axis.set_live(armed and (axis.name != "Y" or self.model.lateral))
            axis.spin.setReadOnly(hold)
            axis.spin.setButtonSymbols(QAbstractSpinBox.ButtonSymbols.NoButtons if hold
                                       else QAbstractSpinBox.ButtonSymbols.UpDownArrows)
        self._show_velocity()

    def _show_velocity(self) -> None:
        v = self.model.velocity
        for axis, value in zip(self.axes.values(), (v.vx, v.vy, v.vz)):
            axis.show(value)

    def _refresh(self) -> None:
        self.frame_label.setText(format_hex(self.drive.frame))
        if not self._link_open:
            state, colour = self.tr("no port open: nothing is sent"), self._muted
        else:
            parts = [self._activity_text(a) for a in self.outgoing.activities()]
            latched = self.outgoing.latched()
            if not parts and latched is not None:
                parts.append(self.tr(
                    "the chassis keeps the last frame the send pane sent: {values}. "
                    "STOP sends zero").format(values=describe_command(latched[1], self._lang)))
            state = "; ".join(parts) if parts else self.tr("stopped")
            colour = BAD if parts else self._muted
        self.frame_state.setText(state)
        self.frame_state.setToolTip(state)
        self.frame_state.setStyleSheet(f"color: {colour};")
        self.frame_label.setToolTip(self.tr(
            "The exact 11-byte command frame (BCC and tail included) the link is sending"))
        self._show_ackermann(self.model.preview())

    def _activity_text(self, a: Activity) -> str:
        """What one pane puts on the wire, for the state line."""
        if a.source is Source.VERIFY:
            return self.tr("verifying: {what}").format(what=a.name)
        if a.source is Source.DRIVE:
            link = self.controller.link
            rate = link.command_rate if link is not None else self.command_rate.value()
            return self.tr("streaming at {rate:g} Hz").format(rate=rate)
        shown = format_hex(a.data[:_SHOWN_BYTES]) + (" …" if len(a.data) > _SHOWN_BYTES else "")
        if a.source is Source.REPEAT:
            return self.tr("sending {bytes} every {ms:g} ms from the send pane").format(
                bytes=shown, ms=round(a.period_s * 1000, 1))
        if a.source is Source.FILE:
            return self.tr("sending the file {name} from the send pane: {percent:.0f} %").format(
                name=a.name, percent=100 * a.fraction)
        return self.tr("sending {bytes} from the send pane, byte by byte").format(bytes=shown)

    def _show_ackermann(self, p: AckermannPreview | None) -> None:
        self.ackermann_label.setVisible(p is not None)
        if p is None:
            return
        lines = []
        if p.turning_radius is None:
            lines.append(self.tr("Front wheels straight"))
        else:
            side = self.tr("left") if p.steering_angle > 0 else self.tr("right")
            lines.append(self.tr("Steering {angle:.1f}° {side}, turning radius {radius:.2f} m")
                         .format(angle=abs(math.degrees(p.steering_angle)), side=side,
                                 radius=abs(p.turning_radius)))
        if p.clamped:
            lines.append(f"<span style='color:{_WARN}'>" + self.tr(
                "Beyond the {limit:.0f}° steering limit: the firmware clamps the wheels to "
                "{limit:.0f}°, a {radius:.2f} m radius, turning at {actual:.2f} rad/s instead of "
                "{asked:.2f}.").format(limit=math.degrees(p.limit), radius=abs(p.turning_radius),
                                        actual=abs(p.yaw_rate), asked=abs(self.model.velocity.vz))
                         + "</span>")
        if p.pure_rotation:
            lines.append(f"<span style='color:{_WARN}'>" + self.tr(
                "A turn without forward speed does nothing on an Ackermann chassis: it has no "
                "turning circle. Add some X.") + "</span>")
        self.ackermann_label.setText("<br>".join(lines))

    def _show_hint(self) -> None:
        if not self._link_open:
            text = self.tr("Open a port to drive.")
        elif self._flag_stop:
            text = f"<span style='color:{BAD}'>" + self.tr(
                "The chassis reports flag_stop = {value}: its firmware holds the motors and it "
                "will not move whatever is sent. On C50X boards: the battery is below 20 V, the "
                "enable (e-stop) switch is off, or the power-on self-check failed; S-series "
                "boards also stop on a drive fault.").format(value=self._flag_stop) + "</span>"
        elif self._mismatch is not None:
            kind, value = self._mismatch
            name = self.model_combo.currentText()
            if kind is Mismatch.SIDEWAYS:
                text = self.tr(
                    "The chassis reports a sideways speed (vy = {value:.2f} m/s), which a {model} "
                    "chassis cannot have: it is probably a mecanum or omni chassis. Pick its "
                    "model above.").format(value=value, model=name)
            else:
                text = self.tr(
                    "The chassis turns on the spot (vz = {value:.2f} rad/s with no forward "
                    "speed), which an Ackermann chassis cannot: pick its model above."
                ).format(value=value)
            text = f"<span style='color:{_WARN}'>" + text + "</span>"
        else:
            text = self.tr(
                "After power-on the chassis ignores commands for about 12 s and then drives "
                "itself forward briefly as a self-test. If it was just switched on, wait.")
            if self._flag_was_set and self._flag_stop == 0:
                text = self.tr("flag_stop is 0 again: the motors are enabled.") + " " + text
        self.hint_label.setText(text)


__all__ = ["DrivePanel", "KEY_SPEED_KEY", "MAX_ANGULAR_KEY", "MAX_LINEAR_KEY", "MODEL_KEY",
           "SETTINGS_GROUP"]
