"""What the drive panel puts on the wire and when, free of Qt: the velocity a person asks for
by slider, box or key becomes a command the link streams, and every way of letting go or
stopping becomes a zero.

The panel lays out the widgets and forwards intents (an axis moved with its handle held or
not, a box edited, a key pressed or released, focus lost, arm, hold, stop); this keeps the
rules (see ui/drive_panel.py's module notes for the safety rules as a person meets them):

* Nothing drives unarmed: a request while not armed is a zero.
* **Hold to drive**: a slider drives only while its handle is held, and its release is a
  zero on that axis; boxes drive only in latch mode.  Focus lost zeroes everything in hold
  mode, and in latch mode only a key-driven command (the key releases will never arrive).
* **Change detection**: the link is given a command only when its frame changes (the link
  re-sends it at its command rate); a zero it already holds is not given again, except by a
  Stop, which always puts zeros on the wire (the firmware keeps a velocity the hex box sent).
* **Stop**: everything that goes out ends first (``Outgoing.stop``), then the zero: zero is
  last on the wire.
* The frame is encoded once per change, in the stream's mode (while auto-recharge is on its
  zeros keep the mode too), and that one frame is what the panel shows and what the state
  line reports.
Which thread: the one that owns the panel (the GUI thread).
"""
from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from ..protocol.codec import encode_command
from .drive import DriveKey, DriveModel, HeldKeys, Velocity
from .outgoing import Activity, Outgoing, Source, StopCause, StopOutcome

DEFAULT_RATE_HZ = 20.0


class CommandLink(Protocol):
    """Where the commands go (link/worker.py's LinkController).  ``link``: the open link or
    None; its ``command`` is what it streams now."""

    link: object | None

    def set_command(self, vx: float = 0.0, vy: float = 0.0, vz: float = 0.0,
                    mode: int = 0, flag: int = 0) -> bytes | None: ...

    def stop_motion(self, resend: bool = False, mode: int | None = None,
                    flag: int | None = None) -> None: ...


class DriveStream:
    """The drive panel's command stream on one link (see the module's docstring).

    ``subscribe(listener)``: ``listener(changed)`` after every hand-over to the link is
    decided (``changed``: the command frame changed), so a view shows the new state.
    """

    def __init__(self, link: CommandLink, outgoing: Outgoing, model: DriveModel | None = None,
                 *, rate_hz: float = DEFAULT_RATE_HZ) -> None:
        self.link = link
        self.outgoing = outgoing
        self.model = model if model is not None else DriveModel()
        self.held = HeldKeys()
        self.rate_hz = float(rate_hz)  # the link's command rate: how often DRIVE repeats
        self.link_open = False
        self._last_frame: bytes | None = None  # the frame the link was last given
        self._frame_key: tuple | None = None
        self._frame = b""
        self._stopping = False
        self._listeners: list[Callable[[bool], object]] = []
        outgoing.subscribe_mode(self._on_stream_mode)

    def subscribe(self, listener: Callable[[bool], object]) -> None:
        self._listeners.append(listener)

    @property
    def velocity(self) -> Velocity:
        return self.model.velocity

    @property
    def frame(self) -> bytes:
        """The command frame of the velocity asked for, in the stream's mode: encoded once
        for each velocity and mode."""
        v = self.model.velocity
        key = (v, self.outgoing.stream_mode)
        if key != self._frame_key:
            self._frame_key, self._frame = key, encode_command(v.vx, v.vy, v.vz, *key[1])
        return self._frame

    # -- intents -----------------------------------------------------------------------------

    def request(self, velocity: Velocity, *, armed: bool) -> None:
        """Drive at ``velocity`` (clamped by the model); unarmed, that is a zero."""
        if not armed:
            velocity = Velocity()
        self.model.request(velocity.vx, velocity.vy, velocity.vz)
        self.send()

    def axis(self, name: str, value: float, *, armed: bool, hold: bool, handle_held: bool) -> bool:
        """A slider of axis ``name`` ("X", "Y", "Z") moved to ``value``.  It drives only armed,
        and in hold mode only while its handle is held (a click on the groove moves the value
        without a handle to release, which would latch).  True when it drove."""
        if not armed or (hold and not handle_held):
            return False
        self.request(self._with_axis(name, value), armed=armed)
        return True

    def axis_released(self, name: str, *, armed: bool, hold: bool) -> None:
        """The slider's handle was let go: in hold mode that axis is zero again."""
        if hold:
            self.request(self._with_axis(name, 0.0), armed=armed)

    def typed(self, name: str, value: float, *, armed: bool, hold: bool) -> bool:
        """A value entered in axis ``name``'s box: it drives only armed, in latch mode."""
        if not armed or hold:
            return False
        self.request(self._with_axis(name, value), armed=armed)
        return True

    def press(self, key: DriveKey, fraction: float, *, armed: bool) -> None:
        """A drive key's press (not an auto-repeat's): held keys drive at ``fraction``."""
        if self.held.press(key):
            self._drive_keys(fraction, armed)

    def release(self, key: DriveKey, now: float) -> None:
        """A drive key's release arrived at ``now``: it counts once no press of the same key
        follows within the debounce (see ``settle`` and ``next_release``)."""
        self.held.release(key, now)

    def next_release(self) -> float | None:
        """When the next pending release takes effect (the caller's clock), or None."""
        return self.held.next_due()

    def settle(self, now: float, fraction: float, *, armed: bool) -> None:
        """The releases due by ``now`` take effect: the keys still held drive (none: zero)."""
        if self.held.settle(now):
            self._drive_keys(fraction, armed)

    def keys_again(self, fraction: float, *, armed: bool) -> bool:
        """Keys held drive again at their new speed or the new limits; True if any is held."""
        if not self.held:
            return False
        self._drive_keys(fraction, armed)
        return True

    def _drive_keys(self, fraction: float, armed: bool) -> None:
        self.request(self.model.key_velocity(self.held.held, fraction), armed=armed)

    def focus_lost(self, *, hold: bool) -> None:
        """The window lost focus: key releases will not arrive.  Hold mode stops; latch mode
        stops only a key-driven command."""
        keys_were_driving = bool(self.held)
        self.held.clear()
        if hold or keys_were_driving:
            self.zero()

    def hold_changed(self, hold: bool) -> None:
        """Hold to drive turned on while nothing is held: a latched command stops here."""
        if hold and not self.held:
            self.zero()

    def zero(self, force_wire: bool = False) -> None:
        """Zero velocity; ``force_wire``: zeros go out even when the link holds zero already."""
        self.held.clear()
        self.model.stop()
        self.send(force_wire=force_wire)

    def stop(self, cause: StopCause) -> StopOutcome:
        """End what every pane sends (``Outgoing.stop``), then zero this stream; zero goes on
        the wire when the cause calls for it, after everything else has ended."""
        self._stopping = True  # the stop turns the stream's mode to 0; its zero follows
        try:
            outcome = self.outgoing.stop(cause)
        finally:
            self._stopping = False
        self.zero(force_wire=outcome.send_zero)
        return outcome

    # -- the link --------------------------------------------------------------------------

    def link_up(self) -> None:
        self.link_open = True

    def link_down(self) -> None:
        """Lost, closed, reconnecting: the link has dropped its command; so does the stream,
        so nothing resumes by itself when the port comes back."""
        self.link_open = False
        self.held.clear()
        self.model.stop()
        self.outgoing.end(Source.DRIVE)
        self._last_frame = None

    def set_rate(self, rate_hz: float) -> None:
        """The link's command rate changed: the DRIVE activity says the new period."""
        self.rate_hz = float(rate_hz)
        self.show_activity()

    def send(self, force_wire: bool = False) -> bool:
        """Hand the velocity to the link if its frame changed (the link re-sends it), in the
        stream's mode.  True when the frame changed."""
        v = self.model.velocity
        frame = self.frame
        mode, flag = self.outgoing.stream_mode
        changed = frame != self._last_frame
        if changed:
            if v.is_zero:
                # The link would send nothing for a zero it already holds, yet the firmware
                # may be latched on a frame the hex box sent: a Stop resends the zeros.
                self.link.stop_motion(resend=force_wire and self._link_holds_zero(),
                                      mode=mode, flag=flag)
            else:
                self.link.set_command(v.vx, v.vy, v.vz, mode, flag)
            self._last_frame = frame if self.link_open else None
        elif force_wire:
            self.link.stop_motion(resend=True, mode=mode, flag=flag)
        if v.is_zero and (changed or force_wire) and self.link_open:
            self.outgoing.note_zero()
        self.show_activity()
        for listener in list(self._listeners):
            listener(changed)
        return changed

    def show_activity(self) -> None:
        """What the stream puts on the wire, for every pane's state line."""
        if self.model.velocity.is_zero or not self.link_open:
            self.outgoing.end(Source.DRIVE)
        else:
            self.outgoing.show(Activity(Source.DRIVE, self.frame, 1.0 / self.rate_hz))

    def _link_holds_zero(self) -> bool:
        link = self.link.link
        return link is None or link.command.is_zero

    def _with_axis(self, name: str, value: float) -> Velocity:
        v = self.model.velocity
        return Velocity(value if name == "X" else v.vx, value if name == "Y" else v.vy,
                        value if name == "Z" else v.vz)

    def _on_stream_mode(self, mode: int, flag: int) -> None:
        """Auto-recharge was turned on or off (or the flag byte changed): the stream goes on
        in the new mode at once, a zero in it when nothing drives.  A stop sends its own zero."""
        if not self._stopping:
            self.send()


__all__ = ["CommandLink", "DEFAULT_RATE_HZ", "DriveStream"]
