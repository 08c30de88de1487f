"""pyserial's handler for ``sim://`` URLs: a simulated chassis as a first-class serial port.

``serial.serial_for_url("sim://mec?rate=50")`` finds this module through
``serial.protocol_handler_packages`` (``assistant.sim.register()`` adds the package).  The port
is powered on when it is opened and runs on the monotonic clock: a read blocks until the next
frame is due, as on hardware, so a reader sees frames arrive at the configured rate.
"""
from __future__ import annotations

import numbers
import threading
import time

from serial import PortNotOpenError, SerialBase, SerialException

from .chassis import Chassis
from .config import SimConfig
from .url import parse_sim_url

# Like an OS receive buffer: a reader that stops reading loses the oldest bytes, and memory
# stays bounded however long it stops for.
BACKLOG_BYTES = 4096


class Serial(SerialBase):
    """A ``sim://`` port.  Thread-safe for one reading thread plus writers in other threads;
    ``cancel_read`` and ``close`` may be called from any thread and wake a blocked read.

    ``chassis`` is the simulated chassis (None while closed), ``config`` its SimConfig and
    ``overrun_bytes`` how many uplink bytes were dropped because nobody read them in time.
    """

    # A read with a timeout blocks until the next frame is due and cancel_read() ends it: the
    # link waits in it and stamps each frame when it is sent (see link.core.COALESCE_S).
    prompt_read = True

    def __init__(self, *args, **kwargs) -> None:
        self._lock = threading.Condition()
        self._backlog = bytearray()
        self._cancel_pending = False
        self._power_on = 0.0
        self._timescale = 1.0
        self.chassis: Chassis | None = None
        self.config: SimConfig | None = None
        self.overrun_bytes = 0
        super().__init__(*args, **kwargs)

    # -- opening and closing --------------------------------------------------------------------

    def open(self) -> None:
        if self.is_open:
            raise SerialException("Port is already open.")
        if self._port is None:
            raise SerialException("Port must be configured before it can be used.")
        self.from_url(self.port)
        self._reconfigure_port()
        with self._lock:
            self.chassis = Chassis(self.config)
            self._timescale = self.config.timescale  # chassis seconds per real second
            # (a start-up silence: the chassis's clock starts that much after the open)
            self._power_on = time.monotonic() + self.config.startup / self._timescale
            self._backlog.clear()
            self._cancel_pending = False
            self.overrun_bytes = 0
            self.is_open = True

    def from_url(self, url: str) -> None:
        """Apply the options of a ``sim://`` URL (raises SimUrlError, a SerialException)."""
        self.config = parse_sim_url(url)

    def close(self) -> None:
        with self._lock:
            self.is_open = False
            self._lock.notify_all()  # a blocked read returns what it has

    def _reconfigure_port(self) -> None:
        # The simulated UART takes any speed and framing; only nonsense is refused.
        if not isinstance(self._baudrate, numbers.Integral) or not 0 < self._baudrate < 2 ** 32:
            raise ValueError(f"invalid baudrate: {self._baudrate!r}")

    def _update_dtr_state(self) -> None:
        """DTR is accepted and has no effect (no reset or boot line is simulated)."""

    def _update_rts_state(self) -> None:
        """RTS is accepted and has no effect."""

    def _update_break_state(self) -> None:
        """A break is accepted and has no effect."""

    # -- the simulation clock -------------------------------------------------------------------

    @property
    def clock_scale(self) -> float:
        """Chassis seconds per real second (``timescale``): what a watch of the chassis's own
        timings (the link's restart watch) scales the host's clock by."""
        return self._timescale

    def _now(self) -> float:
        """Chassis seconds since power-on (``timescale`` of them per real second)."""
        return (time.monotonic() - self._power_on) * self._timescale

    def _catch_up(self) -> None:
        """Advance the chassis to now and buffer what it sent (call with the lock held)."""
        data = self.chassis.advance_to(max(self.chassis.time, self._now()))
        if data:
            self._backlog += data
            excess = len(self._backlog) - BACKLOG_BYTES
            if excess > 0:
                del self._backlog[:excess]
                self.overrun_bytes += excess

    # -- reading and writing --------------------------------------------------------------------

    @property
    def in_waiting(self) -> int:
        with self._lock:
            if not self.is_open:
                raise PortNotOpenError()
            self._catch_up()
            return len(self._backlog)

    def read(self, size: int = 1) -> bytes:
        """Up to ``size`` bytes; blocks until they are all there, the timeout passes (None =
        wait for ever, 0 = return what is there), ``cancel_read`` or ``close``."""
        with self._lock:
            if not self.is_open:
                raise PortNotOpenError()
            timeout = self._timeout
            deadline = None if timeout is None else self._now() + timeout * self._timescale
            out = bytearray()
            while self.is_open:
                self._catch_up()
                take = min(size - len(out), len(self._backlog))
                if take:
                    out += self._backlog[:take]
                    del self._backlog[:take]
                if len(out) >= size or timeout == 0:
                    break
                if self._cancel_pending:
                    break
                wake = self.chassis.next_frame_time
                if deadline is not None:
                    if self._now() >= deadline:
                        break
                    wake = min(wake, deadline)
                self._lock.wait(max(0.0, (wake - self._now()) / self._timescale))
            # Like pyserial's POSIX port, a cancel stays pending until a read consumes it.
            self._cancel_pending = False
            return bytes(out)

    def write(self, data: bytes) -> int:
        """Deliver bytes to the firmware receiver now; returns how many (all of them)."""
        with self._lock:
            if not self.is_open:
                raise PortNotOpenError()
            payload = bytes(memoryview(data))
            self._catch_up()
            self.chassis.receive(payload)
            return len(payload)

    def cancel_read(self) -> None:
        with self._lock:
            self._cancel_pending = True
            self._lock.notify_all()

    def cancel_write(self) -> None:
        """Writes never block here, so there is nothing to cancel."""

    def reset_input_buffer(self) -> None:
        with self._lock:
            if not self.is_open:
                raise PortNotOpenError()
            self._catch_up()
            self._backlog.clear()

    def reset_output_buffer(self) -> None:
        """Writes are delivered at once; no output is ever buffered."""
        if not self.is_open:
            raise PortNotOpenError()

    @property
    def out_waiting(self) -> int:
        if not self.is_open:
            raise PortNotOpenError()
        return 0

    # -- modem lines: the chassis has none, so they read as a plain three-wire link -------------

    @property
    def cts(self) -> bool:
        if not self.is_open:
            raise PortNotOpenError()
        return True

    @property
    def dsr(self) -> bool:
        if not self.is_open:
            raise PortNotOpenError()
        return True

    @property
    def ri(self) -> bool:
        if not self.is_open:
            raise PortNotOpenError()
        return False

    @property
    def cd(self) -> bool:
        if not self.is_open:
            raise PortNotOpenError()
        return True
