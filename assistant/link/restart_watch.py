"""Did the chassis restart when its port opened?  Told from what it sends in the first
seconds, so that a student whose commands are ignored by a boot gate is told why.

A chassis that was already running answers an open at once: its next status frame is at
most one period away (50 ms at 20 Hz).  One that the open reset (its DTR/RTS wired to reset
and boot, ``held_lines``) first goes quiet while the microcontroller starts, then streams from
its power-on, and the C50X firmware then does what protocol.md's "Boot gate" says: it ignores
commands for the first 10 s (7.5 s on C50C), drives itself forward at 0.2 m/s (0.1 on C50C)
for ~2 s as its self-test, and takes commands from ~12.3 s.  flag_stop is no help on C50X (it
is 0 through the gate of a good chassis).  So the two signs, each said once:
  * a frame gap right after the open: no frame for many periods of the rate that follows;
  * the self-test drive: forward motion 6-16 s after the open that nobody asked for (no
    velocity command other than zero was written in the seconds before it).
Qt-free; one thread (the link's).
"""
from __future__ import annotations

import numpy as np

from ..messages import QT_TRANSLATE_NOOP, Message
from ..protocol import UPLINK

# A first frame later than this after the open is a gap whatever the rate ...
MIN_GAP_S = 0.3
# ... and later than this many periods of the rate that follows (a 1 Hz chassis is allowed
# its second), plus the longest a poll may sit on a frame that has arrived.
GAP_PERIODS = 5
POLL_SLACK_S = 0.1
RATE_FRAMES = 8  # the frames after the first that measure the rate
# The self-test drive: forward speed above this (the firmware drives 0.1 or 0.2 m/s), with
# little turning, starting this long after the open.
SELF_TEST_SPEED = 0.05
SELF_TEST_MAX_VZ = 0.3
SELF_TEST_WINDOW_S = (6.0, 16.0)
# A command other than zero written this long before the motion means the motion may be
# the command's: no self-test is claimed then.
COMMAND_QUIET_S = 2.0
WATCH_S = 20.0  # after this the watch says nothing more until the next open


def _say(template: str, **args: object) -> Message:
    return Message("link", template, **args)


class RestartWatch:
    """Fed with the open, the uplink frames (``frames``) and the writes (``sent``); each
    returns the messages to say now (at most one gap message and one self-test message per
    open).  ``holds_lines`` says whether the port was opened without a reset, for the hint;
    ``clock_scale``, chassis seconds per host second (a simulator running faster)."""

    def __init__(self, opened: float, holds_lines: bool = True, clock_scale: float = 1.0) -> None:
        self.opened = opened
        self.holds_lines = holds_lines
        self.scale = clock_scale
        self._first: float | None = None
        self._rate_times: list[float] = []
        self.gap: float | None = None  # the gap seen, once the rate says it is one
        self.self_test_at: float | None = None  # seconds after the open
        self._last_drive = -np.inf  # the last non-zero command written (monotonic)
        self.done = False

    # -- what the link feeds ---------------------------------------------------------------

    def sent(self, mono: float, moving: bool) -> None:
        """A write: ``moving`` when it may have told the chassis to move (a non-zero
        command, or raw bytes the user typed)."""
        if moving:
            self._last_drive = self.opened + (mono - self.opened) * self.scale

    def frames(self, times: np.ndarray, vx: np.ndarray, vz: np.ndarray) -> list[Message]:
        """Status frames: their arrival times (monotonic), forward speeds (m/s) and yaw
        rates (rad/s), in order."""
        if self.done or not len(times):
            return []
        said: list[Message] = []
        times = self.opened + (np.asarray(times, dtype=np.float64) - self.opened) * self.scale
        if self._first is None:
            self._first = float(times[0])
        if self.gap is None and len(self._rate_times) <= RATE_FRAMES:
            self._rate_times.extend(float(t) for t in times[:RATE_FRAMES + 1 - len(self._rate_times)])
            message = self._judge_gap()
            if message is not None:
                said.append(message)
        if self.self_test_at is None:
            message = self._look_for_self_test(times, vx, vz)
            if message is not None:
                said.append(message)
        if float(times[-1]) - self.opened > WATCH_S:
            self.done = True
        return said

    # -- the two signs ---------------------------------------------------------------------

    def _judge_gap(self) -> Message | None:
        times = self._rate_times
        if len(times) <= RATE_FRAMES:
            return None  # the rate is not known yet
        period = (times[-1] - times[0]) / (len(times) - 1)
        gap = times[0] - self.opened
        if gap <= max(MIN_GAP_S, GAP_PERIODS * period + POLL_SLACK_S * self.scale):
            self.gap = 0.0  # answered at once: running already
            return None
        self.gap = gap
        hint = "" if self.holds_lines else _say(QT_TRANSLATE_NOOP(
            "link", " To open it without a reset: --no-reset, or 'Open without a reset' in "
                    "the line settings."))
        return _say(QT_TRANSLATE_NOOP(
            "link", "The chassis sent nothing for {gap:.1f} s after the port opened, then "
                    "started afresh: it probably restarted as the port opened (or was just switched on). For about 10 s "
                    "after a start it ignores every command (its boot gate), then drives "
                    "itself forward for about 2 s (its self-test).{hint}"),
            gap=gap, hint=hint)

    def _look_for_self_test(self, times: np.ndarray, vx: np.ndarray,
                            vz: np.ndarray) -> Message | None:
        after = times - self.opened
        low, high = SELF_TEST_WINDOW_S
        moving = (vx >= SELF_TEST_SPEED) & (np.abs(vz) <= SELF_TEST_MAX_VZ) \
            & (after >= low) & (after <= high)
        if not moving.any():
            return None
        start = float(times[int(np.argmax(moving))])
        if start - self._last_drive <= COMMAND_QUIET_S:
            return None  # it may be doing what it was told
        self.self_test_at = start - self.opened
        if self.gap:
            return _say(QT_TRANSLATE_NOOP(
                "link", "The chassis drove itself forward {seconds:.0f} s after the port "
                        "opened: its self-test after a start. It did restart as the port "
                        "opened; commands take effect from now on."),
                seconds=self.self_test_at)
        return _say(QT_TRANSLATE_NOOP(
            "link", "The chassis drove itself forward {seconds:.0f} s after the port opened: "
                    "its self-test after a start, so it was switched on or restarted about "
                    "then (perhaps by the port opening). Commands take effect from now on."),
            seconds=self.self_test_at)


def frame_times(item, spec=UPLINK) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The status frames of a ``Received``: when each one's last byte arrived, its vx and
    its vz; None when it has none."""
    block = item.batch.blocks.get(spec.name)
    if block is None or not len(block):
        return None
    stamps = item.arrival_stamps()
    ends = np.array([end for end, _ in stamps], dtype=np.int64)
    monos = np.array([mono for _, mono in stamps], dtype=np.float64)
    where = np.searchsorted(ends, block.offsets + spec.length, side="left")
    times = monos[np.minimum(where, len(monos) - 1)]
    return times, block.si("vx"), block.si("vz")
