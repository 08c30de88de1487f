"""Dead reckoning from the velocities the chassis reports: the x–y path it drove, its pose and
the distance, for the top-down odometry view.  Qt-free.

REP-103: x forward, y left, +θ counter-clockwise seen from above.  Per frame, with dt the time
since the frame before: θ += vz·dt; x += (vx cosθ − vy sinθ)·dt; y += (vx sinθ + vy cosθ)·dt,
the translation taken at the heading halfway through the step (second order: a circle driven
at constant vx, vz closes instead of spiralling outwards).  The start pose is (0, 0, 0).
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..traffic import Gap, Traffic
from .telemetry import DEFAULT_BAUD, FrameClock, uplink_runs

# A frame's velocity is integrated over at most this long: frames lost to noise or a host that
# stalled are bridged, but the last velocity is never stretched over a long silence.
MAX_DT_S = 0.2
# The path keeps a point each time the robot has travelled this far or turned this much: a
# parked robot adds nothing, a long drive stays bounded.
PATH_STEP_M = 0.005
PATH_TURN_RAD = math.radians(1.0)
PATH_CAPACITY = 32768


@dataclass(frozen=True)
class Pose:
    x: float  # m
    y: float  # m
    theta: float  # rad, wrapped to (-π, π]

    @property
    def heading_deg(self) -> float:
        return math.degrees(self.theta)


class Odometry:
    """Integrates uplink vx, vy, vz into a pose and a bounded path (a ring of points).

    Runs in the thread that calls it.  ``version`` changes whenever the pose moves or the path
    is reset, so a view redraws only when something changed."""

    def __init__(self, baud: int = DEFAULT_BAUD, *, max_dt: float = MAX_DT_S,
                 path_capacity: int = PATH_CAPACITY, path_step: float = PATH_STEP_M,
                 path_turn: float = PATH_TURN_RAD) -> None:
        self.max_dt = max_dt
        self.path_step = path_step
        self.path_turn = path_turn
        self.clock = FrameClock(baud)
        # np.full writes every page now (np.zeros' pages become resident only as the path
        # reaches them, ~19 minutes of driving at 480 frames/s): the size is reached at once.
        self._px = np.full(path_capacity, 0.0)
        self._py = np.full(path_capacity, 0.0)
        self.version = 0
        self.reset()

    def set_baud(self, baud: int) -> None:
        self.clock.set_baud(baud)

    def reset(self) -> None:
        """Back to the origin: pose (0, 0, 0), distance 0, an empty path."""
        self._x = self._y = self._theta = 0.0  # θ unwrapped, so turns can be counted
        self.distance = 0.0  # metres travelled along the path (turning on the spot adds none)
        self._turned = 0.0  # |θ| accumulated, for the path's turn step
        self._last_t: float | None = None
        self._head = 0
        self._size = 0
        self._step_k = 0  # index of the distance step / turn step of the last path point
        self._turn_k = 0
        self.clock.reset()
        self._append_path(np.zeros(1), np.zeros(1))
        self.version += 1

    @property
    def pose(self) -> Pose:
        theta = math.remainder(self._theta, math.tau)
        return Pose(self._x, self._y, math.pi if theta == -math.pi else theta)

    @property
    def capacity(self) -> int:
        return self._px.size

    # -- feeding ---------------------------------------------------------------------------

    def ingest(self, items: Iterable[Traffic]) -> int:
        """Traffic drained from the link; the number of uplink frames integrated."""
        n = 0
        for run in uplink_runs(items, self.clock):
            if isinstance(run, Gap):
                self.mark_gap()
            else:
                t, block = run
                self.integrate(t, *block.si_rows(("vx", "vy", "vz")))
                n += len(block)
        return n

    def mark_gap(self) -> None:
        """The link was lost: the next frame starts a fresh step (nothing is integrated across)."""
        self._last_t = None

    def integrate(self, t: np.ndarray, vx: np.ndarray, vy: np.ndarray, vz: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Frames at times ``t`` (s, non-decreasing) reporting body velocities (m/s, rad/s).
        Each frame's velocity holds over the interval before it, capped at ``max_dt``.
        Returns the pose after each frame, x and y (m) and θ (rad, not wrapped): the whole
        path, for a caller that keeps it frame by frame (the MCAP export's /wheeltec/pose)."""
        t = np.asarray(t, dtype=np.float64)
        if t.size == 0:
            return np.empty(0), np.empty(0), np.empty(0)
        prev = t[0] if self._last_t is None else self._last_t
        dt = np.empty_like(t)
        dt[0] = t[0] - prev
        np.subtract(t[1:], t[:-1], out=dt[1:])
        np.clip(dt, 0.0, self.max_dt, out=dt)
        self._last_t = float(t[-1])
        dtheta = np.asarray(vz, dtype=np.float64) * dt
        theta = self._theta + np.cumsum(dtheta)
        mid = theta - dtheta / 2
        c, s = np.cos(mid), np.sin(mid)
        vx = np.asarray(vx, dtype=np.float64)
        vy = np.asarray(vy, dtype=np.float64)
        dx = (vx * c - vy * s) * dt
        dy = (vx * s + vy * c) * dt
        x = self._x + np.cumsum(dx)
        y = self._y + np.cumsum(dy)
        travelled = self.distance + np.cumsum(np.hypot(dx, dy))
        turned = self._turned + np.cumsum(np.abs(dtheta))
        # A path point wherever another distance or turn step has been completed.
        step_k = np.floor(travelled / self.path_step).astype(np.int64)
        turn_k = np.floor(turned / self.path_turn).astype(np.int64)
        keep = np.empty(t.size, dtype=bool)
        keep[0] = step_k[0] != self._step_k or turn_k[0] != self._turn_k
        keep[1:] = (step_k[1:] != step_k[:-1]) | (turn_k[1:] != turn_k[:-1])
        if keep.any():
            self._append_path(x[keep], y[keep])
            self._step_k, self._turn_k = int(step_k[-1]), int(turn_k[-1])
        moved = self._x != x[-1] or self._y != y[-1] or self._theta != theta[-1]
        self._x, self._y, self._theta = float(x[-1]), float(y[-1]), float(theta[-1])
        self.distance = float(travelled[-1])
        self._turned = float(turned[-1])
        if moved:
            self.version += 1
        return x, y, theta

    def _append_path(self, x: np.ndarray, y: np.ndarray) -> None:
        cap = self.capacity
        if x.size > cap:
            x, y = x[-cap:], y[-cap:]
        idx = (self._head + np.arange(x.size)) % cap
        self._px[idx] = x
        self._py[idx] = y
        self._head = (self._head + x.size) % cap
        self._size = min(cap, self._size + x.size)

    # -- reading ---------------------------------------------------------------------------

    def path(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the kept path points, oldest first, ending at the current pose."""
        if self._size < self.capacity:
            x, y = self._px[:self._size], self._py[:self._size]
        else:
            order = np.r_[self._head:self.capacity, 0:self._head]
            x, y = self._px[order], self._py[order]
        if x.size == 0 or x[-1] != self._x or y[-1] != self._y:
            return np.append(x, self._x), np.append(y, self._y)
        return x.copy(), y.copy()
