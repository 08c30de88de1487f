"""When to offer the baud finder: a port that keeps giving bytes but not one valid frame for a
few seconds is most likely at the wrong baud rate.  Fed the link's counters on the window's
status tick; Qt-free, so the rule is tested without a window."""
from __future__ import annotations

OFFER_AFTER_S = 3.0  # of bytes with no valid frame
MIN_BYTES = 48  # two uplink frames' worth: a few bytes of noise at plug-in are no sign


class GarbleWatch:
    """``observe`` is True once per stretch of garble: when the open port has brought at
    least MIN_BYTES, and no valid frame, for OFFER_AFTER_S since its first byte.  A valid
    frame, a closed port or a new stretch of counters starts the watch again."""

    def __init__(self) -> None:
        self._frames: int | None = None
        self._bytes = 0
        self._first_byte_t: float | None = None
        self._offered = False

    def observe(self, now: float, bytes_in: int, frames: int, live: bool) -> bool:
        if not live or frames != self._frames or bytes_in < self._bytes:
            # a frame came, the port closed, or the counters started again (a new link)
            self._frames, self._bytes = frames, bytes_in
            self._first_byte_t, self._offered = None, False
            return False
        if bytes_in > self._bytes and self._first_byte_t is None:
            self._first_byte_t = now
        if self._offered or self._first_byte_t is None:
            return False
        if bytes_in - self._bytes >= MIN_BYTES and now - self._first_byte_t >= OFFER_AFTER_S:
            self._offered = True
            return True
        return False
