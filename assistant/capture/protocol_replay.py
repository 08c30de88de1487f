"""pyserial's handler for ``replay://PATH?speed=1.0&loop=0&start=SECONDS``: a capture played
back as a serial port (``serial.protocol_handler_packages`` finds it once ``assistant.capture``
is imported).  Reads give the recorded RX bytes at their pace; writes are refused with
ReplayWriteRefused; the end of the capture is ReplayEnded (unless the player holds there)."""
from __future__ import annotations

import numbers

from serial import PortNotOpenError, SerialBase, SerialException

from .replay import Player, ReplayWriteRefused, open_player


class Serial(SerialBase):
    """A ``replay://`` port.  ``player`` is the Player (transport controls); the link asks
    ``recorded_traffic(data)`` for the recorded reads and times behind what it read, and what
    was recorded between them."""

    def __init__(self, *args, **kwargs) -> None:
        self.player: Player | None = None
        self._owns_player = False
        self._cancel = False
        super().__init__(*args, **kwargs)

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        self.player = open_player(self.port)
        self._owns_player = "player=" not in self.port
        self._reconfigure_port()
        self._cancel = False
        self.is_open = True

    def close(self) -> None:
        was_open, self.is_open = self.is_open, False
        player = self.player
        if was_open and player is not None:
            if self._owns_player:
                player.close()
            else:
                player.wake()

    def notices(self) -> list[str]:
        """What the link says once the port is open: the damage its capture's reading found
        (one line), when this port opened the player (the window says its own's itself)."""
        player = self.player
        if player is None or not self._owns_player or not player.damage:
            return []
        return [player.damage]

    def _reconfigure_port(self) -> None:
        # A recording has no line to set; only nonsense is refused, as a port would.
        if not isinstance(self._baudrate, numbers.Integral) or not 0 < self._baudrate < 2 ** 32:
            raise ValueError(f"invalid baudrate: {self._baudrate!r}")

    def _update_dtr_state(self) -> None:
        """A recording has no modem lines to drive; the change is accepted and does nothing."""

    def _update_rts_state(self) -> None:
        """As DTR."""

    def _update_break_state(self) -> None:
        """As DTR."""

    # -- reading and writing -------------------------------------------------------------------

    def _player(self) -> Player:
        if not self.is_open or self.player is None:
            raise PortNotOpenError()
        return self.player

    @property
    def in_waiting(self) -> int:
        return self._player().due()

    def read(self, size: int = 1) -> bytes:
        player = self._player()
        try:
            return player.read(size, self._timeout, cancelled=self._cancelled)
        finally:
            self._cancel = False

    def _cancelled(self) -> bool:
        return self._cancel or not self.is_open

    def recorded_reads(self, data: bytes) -> list[tuple[bytes, float, float]]:
        """``data`` (the last read) as the recorded reads it came from, each with its recorded
        wall-clock and monotonic time (the link stamps them so)."""
        return self._player().stamps(data)

    def recorded_traffic(self, data: bytes) -> list:
        """The same, with the writes and the port's losses and returns recorded between those
        reads in their places (``Replayed``): the link reports them as it did live."""
        return self._player().recorded(data)

    @property
    def recorded_waiting(self) -> bool:
        """The last read returned no byte but took writes or events (``recorded_traffic(b"")``)."""
        return self._player().recorded_waiting

    def write(self, data: bytes) -> int:
        self._player()
        raise ReplayWriteRefused(
            f"not sent: this port is a replayed capture ({self.player.path}); it takes no "
            f"commands ({len(bytes(data))} bytes refused)")

    def cancel_read(self) -> None:
        self._cancel = True
        if self.player is not None:
            self.player.wake()

    def cancel_write(self) -> None:
        """Writes are refused at once; nothing to cancel."""

    def reset_input_buffer(self) -> None:
        self._player()

    def reset_output_buffer(self) -> None:
        self._player()

    @property
    def out_waiting(self) -> int:
        self._player()
        return 0

    def flush(self) -> None:
        self._player()

    @property
    def cts(self) -> bool:
        self._player()
        return True

    @property
    def dsr(self) -> bool:
        self._player()
        return True

    @property
    def ri(self) -> bool:
        self._player()
        return False

    @property
    def cd(self) -> bool:
        self._player()
        return True
