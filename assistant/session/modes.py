"""The command frame's other modes as the host sees them, free of Qt: auto-recharge asked for,
confirmed by the chassis or dropped by it (and why), the live 0x7C values, and the one-shot
frames of the docking speeds (mode 3), the S-series lights (mode 4) and buzzer (mode 0x0F).

The only confirmation a chassis gives is byte 5 of its 0x7C frame (protocol.md, "The mode byte
in detail"): a request counts as taken only once a 0x7C frame that arrived after it says so.
The firmware drops recharge by itself (no charger board, the charger quiet for over 1 s), and a
board without a charger sends no 0x7C frame at all.  Which mode the streamed frames carry is
``Outgoing.stream_mode``: ``RechargeModel`` sets it, Stop turns it back to 0.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from enum import Enum
from typing import Callable

from ..protocol.codec import bcc, decode, encode_command
from ..protocol.fields import COMMAND, RECHARGE
from .outgoing import Outgoing

RECHARGE_MODES: tuple[int, ...] = (1, 2)  # 1: drive until the IR is seen; 2: dock once seen
# 0x7C frames come after every status frame (20 Hz): a request that no 0x7C frame has confirmed
# within this long was not taken.
CONFIRM_WAIT_S = 1.5
STALE_S = 1.0  # a 0x7C frame older than this no longer says what the chassis does
# A 0x7C frame this soon after turning recharge off may have left before the chassis got the
# mode-0 frame: only later ones say the chassis is still (or again) in recharge mode.
SETTLE_S = 0.3
DOCKING_MODE, LIGHTS_MODE, BUZZER_MODE = 3, 4, 0x0F
BUZZER_TOGGLE = 0xF0  # byte 2 of a mode-0x0F frame: toggles the buzzer (a firmware debug feature)


class RechargeState(Enum):
    OFF = "off"
    REQUESTED = "requested"  # asked for; no 0x7C frame has confirmed it yet
    CONFIRMED = "confirmed"  # byte 5 of a 0x7C frame that came after the request is 1
    DROPPED = "dropped"  # the chassis did not take it, or turned it off by itself
    ENDING = "ending"  # turned off here; the chassis has not said so yet
    ON_ELSEWHERE = "on_elsewhere"  # the chassis says on, and this window did not ask


class DropReason(Enum):
    NO_CHARGER = "no_charger"  # no 0x7C frame at all: the chassis has no charger board
    NOT_TAKEN = "not_taken"  # 0x7C frames come, byte 5 stayed 0
    TURNED_OFF = "turned_off"  # confirmed, then byte 5 went to 0 without a mode-0 frame from here
    FRAMES_STOPPED = "frames_stopped"  # confirmed, then the 0x7C frames stopped coming


@dataclass(frozen=True)
class ChargerReading:
    """The newest 0x7C frame's values."""

    current: float  # A into the battery
    ir_receivers: int  # how many IR receivers see the dock (0-4)
    charging: bool
    recharge_on: bool  # byte 5
    age_s: float


@dataclass(frozen=True)
class RechargeView:
    state: RechargeState
    mode: int  # the mode asked for (1, 2), or the one that was dropped; 0 otherwise
    reason: DropReason | None = None
    reading: ChargerReading | None = None  # None: no fresh 0x7C frame


class RechargeModel:
    """Auto-recharge as this window asks for it and the chassis confirms it.

    GUI thread; ``clock`` is the monotonic clock the session's NewestFrame.mono is read on (a
    test passes its own).  ``update`` is called on the view's tick with the newest 0x7C frame.
    """

    def __init__(self, outgoing: Outgoing, clock: Callable[[], float] = time.monotonic) -> None:
        self.outgoing = outgoing
        self._clock = clock
        self._mode = 0  # asked for
        self._since = -float("inf")  # when the asked-for mode last changed
        self._confirmed = False
        self._dropped: tuple[int, DropReason] | None = None
        self._setting = False
        outgoing.subscribe_mode(self._on_stream_mode)

    @property
    def requested_mode(self) -> int:
        return self._mode

    def request(self, mode: int) -> None:
        """Ask for recharge mode 1 or 2, or 0 to turn it off.  The streamed frames carry it
        from now on (the drive panel sends a zero in it at once when nothing drives)."""
        if mode not in (0, *RECHARGE_MODES):
            raise ValueError(f"auto-recharge is mode 0, 1 or 2, got {mode!r}")
        self._dropped = None
        self._start(mode)
        self._set_stream(mode)

    def set_flag(self, flag: int) -> None:
        """The flag byte of every streamed frame (S-series: non-zero turns its watchdog off)."""
        self.outgoing.set_stream_mode(self.outgoing.stream_mode[0], flag)

    def reset(self) -> None:
        """A new port: nothing asked, nothing known."""
        self._dropped = None
        self._start(0)

    def update(self, newest) -> RechargeView:
        """The state now, from the session's newest 0x7C frame (a NewestFrame, or None)."""
        now = self._clock()
        reading = None
        fresh = False  # a frame that came after the last change of the asked-for mode
        settled = False  # and long enough after it to have seen that change
        if newest is not None and now - newest.mono <= STALE_S:
            values = decode(RECHARGE, newest.data)
            reading = ChargerReading(float(values["charge_current"]), int(values["ir_receivers"]),
                                     bool(values["charging"]), bool(values["recharge_mode"]),
                                     max(0.0, now - newest.mono))
            fresh = newest.mono >= self._since
            settled = newest.mono >= self._since + SETTLE_S
        mode = self._mode
        if mode in RECHARGE_MODES:
            if fresh and reading.recharge_on:
                self._confirmed = True
                return RechargeView(RechargeState.CONFIRMED, mode, None, reading)
            if self._confirmed:
                if reading is None:
                    return self._drop(DropReason.FRAMES_STOPPED, reading)
                if fresh:  # byte 5 went to 0: the chassis turned it off
                    return self._drop(DropReason.TURNED_OFF, reading)
                return RechargeView(RechargeState.CONFIRMED, mode, None, reading)
            if now - self._since >= CONFIRM_WAIT_S:
                return self._drop(DropReason.NOT_TAKEN if fresh else DropReason.NO_CHARGER,
                                  reading)
            return RechargeView(RechargeState.REQUESTED, mode, None, reading)
        if self._dropped is not None:
            return RechargeView(RechargeState.DROPPED, self._dropped[0], self._dropped[1], reading)
        if reading is not None and reading.recharge_on:
            return RechargeView(RechargeState.ON_ELSEWHERE if settled else RechargeState.ENDING,
                                0, None, reading)
        return RechargeView(RechargeState.OFF, 0, None, reading)

    # -- inside ------------------------------------------------------------------------------

    def _start(self, mode: int) -> None:
        self._mode = mode
        self._since = self._clock()
        self._confirmed = False

    def _drop(self, reason: DropReason, reading: ChargerReading | None) -> RechargeView:
        """The chassis said no: stop asking (a mode-1 frame would turn it on again for a
        moment), and say why until the person asks again."""
        self._dropped = (self._mode, reason)
        self._start(0)
        self._set_stream(0)
        return RechargeView(RechargeState.DROPPED, self._dropped[0], reason, reading)

    def _set_stream(self, mode: int) -> None:
        self._setting = True
        try:
            self.outgoing.set_stream_mode(mode)
        finally:
            self._setting = False

    def _on_stream_mode(self, mode: int, flag: int) -> None:
        # A Stop (or a plain frame from the hex box) turned the stream back to mode 0.
        if not self._setting and mode != self._mode:
            self._dropped = None
            self._start(mode if mode in RECHARGE_MODES else 0)


def s_series_shown(user_says: bool, newest_ultrasonic) -> bool:
    """The S-series controls show when the person says the chassis is one, or its 0xFA
    ultrasonic frames show it is."""
    return bool(user_says) or newest_ultrasonic is not None


def docking_frame(vx: float, vy: float, vz: float) -> bytes:
    """Mode 3: the speeds the recharge logic docks at (bytes 3-8 as X/Y/Z); nothing moves."""
    return encode_command(vx, vy, vz, DOCKING_MODE, 0)


def _frame(mode: int, flag: int, payload: bytes = b"") -> bytes:
    body = bytes([COMMAND.header, mode, flag]) + payload.ljust(6, b"\0")
    return body + bytes([bcc(body), COMMAND.tail])


def lights_frame(rgb: tuple[int, int, int] | None) -> bytes:
    """Mode 4 (S-series): byte 2 = 1 and R, G, B in bytes 3-5; None: byte 2 = 0, back to the
    firmware's own lighting."""
    if rgb is None:
        return _frame(LIGHTS_MODE, 0)
    if len(rgb) != 3 or not all(isinstance(c, int) and 0 <= c <= 255 for c in rgb):
        raise ValueError(f"a colour is three bytes R, G, B, got {rgb!r}")
    return _frame(LIGHTS_MODE, 1, bytes(rgb))


def buzzer_frame() -> bytes:
    """Mode 0x0F with byte 2 = 0xF0 (S-series): toggles the buzzer; the source marks it a debug
    feature."""
    return _frame(BUZZER_MODE, BUZZER_TOGGLE)


__all__ = ["BUZZER_MODE", "CONFIRM_WAIT_S", "ChargerReading", "DOCKING_MODE", "DropReason",
           "LIGHTS_MODE", "RECHARGE_MODES", "RechargeModel", "RechargeState", "RechargeView",
           "STALE_S", "buzzer_frame", "docking_frame", "lights_frame", "s_series_shown"]
