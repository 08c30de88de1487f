"""A chassis on a pty that speaks at one baud rate, as a UART would.

A pty has no baud rate of its own, so before each write this chassis reads the speed the
reader set on the slave (``tcgetattr`` on the master shows the slave's settings) and, unless
the two match, turns its bytes into what a UART at the reader's rate would make of them (the
line's bits resampled at the other rate, framing errors as NUL).  Whatever the reader writes
arrives at the master and is kept in ``received``.  POSIX only."""
from __future__ import annotations

import errno
import os
import select
import termios
import threading
import tty

from wire import uplink

STANDARD_BAUDS = (115200, 9600, 19200, 38400, 57600, 230400, 460800, 921600)

SPEEDS = {getattr(termios, f"B{b}"): b for b in (*STANDARD_BAUDS, 1200, 4800, 250000)
          if hasattr(termios, f"B{b}")}


def uart_bits(data: bytes) -> list[int]:
    """The line level, one entry per bit time of the sender: idle, then per byte a start bit,
    8 data bits LSB first and a stop bit; then idle again."""
    bits = [1, 1]
    for byte in data:
        bits += [0] + [(byte >> i) & 1 for i in range(8)] + [1]
    return bits + [1, 1]


def as_received(data: bytes, sent_at: int, read_at: int) -> bytes:
    """What a UART reading at ``read_at`` baud makes of ``data`` sent at ``sent_at``."""
    if sent_at == read_at:
        return data
    bits = uart_bits(data)
    tx, rx = 1.0 / sent_at, 1.0 / read_at

    def level(t: float) -> int:
        i = int(t / tx)
        return bits[i] if i < len(bits) else 1

    out, t = bytearray(), 0.0
    while True:
        # the next falling edge at or after t (edges fall on the sender's bit boundaries)
        i = max(1, int(t / tx + 0.999999))
        while i < len(bits) and not (bits[i] == 0 and bits[i - 1] == 1):
            i += 1
        if i >= len(bits):
            return bytes(out)
        start = i * tx
        value = sum(level(start + (k + 1.5) * rx) << k for k in range(8))
        framing_error = level(start + 9.5 * rx) == 0
        out.append(0 if framing_error else value)
        t = start + 9.5 * rx


class UartChassis(threading.Thread):
    """Sends uplink frames at ``baud`` into the pty's master, garbled for any other rate the
    reader set; keeps whatever the reader wrote."""

    def __init__(self, baud: int | None) -> None:
        super().__init__(daemon=True, name=f"uart chassis {baud}")
        self.baud = baud  # None: silent
        self.master, slave = os.openpty()
        self.path = os.ttyname(slave)
        tty.setraw(slave)  # no echo of what the chassis sends back into its own ears
        os.close(slave)  # the finder opens the slave by its name, as a port
        os.set_blocking(self.master, False)
        self.frames = uplink(vx=120, vz=-300) + uplink(battery_mv=23800)
        self.received = bytearray()
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.wait(0.01):
            try:
                readable, _, _ = select.select([self.master], [], [], 0)
                if readable:
                    self.received += os.read(self.master, 4096)
            except OSError as e:
                if e.errno != errno.EIO:  # EIO: no one has the slave open right now
                    raise
            if self.baud is None:
                continue
            reader = SPEEDS.get(termios.tcgetattr(self.master)[5], 0)
            try:
                os.write(self.master, as_received(self.frames, self.baud, reader))
            except OSError as e:
                if e.errno not in (errno.EAGAIN, errno.EIO):
                    raise

    def __enter__(self) -> "UartChassis":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.join()
        try:
            self.received += os.read(self.master, 4096)
        except OSError:
            pass
        os.close(self.master)
