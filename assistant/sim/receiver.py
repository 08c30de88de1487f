"""The firmware's command receiver, byte for byte: a counter, no resynchronisation.

This is deliberately the naive reader of the STM32 firmware (``protocol.md``, "How the firmware
receives"), not a good parser: a 0x7B starts a window only when none is open, the window is
judged after exactly 11 bytes, and a bad window is dropped whole.  That is what makes the
mis-sync hazard real, and a simulator that parsed better would hide it from the host.
"""
from __future__ import annotations

from functools import reduce
from operator import xor

COMMAND_HEADER = 0x7B
COMMAND_TAIL = 0x7D
COMMAND_LENGTH = 11


class FirmwareReceiver:
    """Feed it what the host sent; get back the windows that passed the firmware's check.

    ``frames_accepted`` and ``frames_dropped`` count whole windows (the firmware keeps no such
    counters; they are here so that tests and the operator can see what it silently did).
    """

    def __init__(self) -> None:
        self._window = bytearray()
        self.frames_accepted = 0
        self.frames_dropped = 0
        self.bytes_ignored = 0  # bytes seen outside any window (not 0x7B)

    @property
    def in_window(self) -> bool:
        """True while a frame has started and fewer than 11 bytes of it have arrived."""
        return bool(self._window)

    @property
    def window(self) -> bytes:
        """The bytes of the open window (empty when none is open)."""
        return bytes(self._window)

    def feed(self, data: bytes) -> list[bytes]:
        """Run the firmware's per-byte receive interrupt over ``data``; the valid command
        frames it completed, in order."""
        accepted: list[bytes] = []
        window = self._window
        for byte in data:
            if not window and byte != COMMAND_HEADER:
                self.bytes_ignored += 1
                continue
            window.append(byte)
            if len(window) < COMMAND_LENGTH:
                continue
            frame = bytes(window)
            window.clear()
            if frame[10] == COMMAND_TAIL and frame[9] == reduce(xor, frame[:9], 0):
                self.frames_accepted += 1
                accepted.append(frame)
            else:
                self.frames_dropped += 1
        return accepted
