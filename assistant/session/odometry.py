"""Dead reckoning from the velocities the chassis reports: the x–y path it drove, its pose and
the distance, for the top-down odometry view.  Qt-free.

The integration is protocol/motion.py's (REP-103, a step per frame at the heading halfway
through it), the one the MCAP export's path uses too; here the path is kept as a bounded ring
of points and the distance travelled is counted.
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..protocol.motion import MAX_DT_S, DeadReckoning
from ..traffic import Gap, Traffic
from .telemetry import DEFAULT_BAUD, FrameClock, uplink_runs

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
        self._motion = DeadReckoning(max_dt)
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
        self._motion.reset()
        self.distance = 0.0  # metres travelled along the path (turning on the spot adds none)
        self._turned = 0.0  # |θ| accumulated, for the path's turn step
        self._head = 0
        self._size = 0
        self._step_k = 0  # index of the distance step / turn step of the last path point
        self._turn_k = 0
        self.clock.reset()
        self._append_path(np.zeros(1), np.zeros(1))
        self.version += 1

    @property
    def max_dt(self) -> float:
        return self._motion.max_dt

    @property
    def pose(self) -> Pose:
        m = self._motion
        theta = math.remainder(m.theta, math.tau)
        return Pose(m.x, m.y, math.pi if theta == -math.pi else theta)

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
        self._motion.mark_gap()

    def integrate(self, t: np.ndarray, vx: np.ndarray, vy: np.ndarray, vz: np.ndarray) -> None:
        """Frames at times ``t`` (s, non-decreasing) reporting body velocities (m/s, rad/s).
        Each frame's velocity holds over the interval before it, capped at ``max_dt``."""
        before = (self._motion.x, self._motion.y, self._motion.theta)
        steps = self._motion.integrate(t, vx, vy, vz)
        if steps.x.size == 0:
            return
        x, y, dx, dy, dtheta = steps.x, steps.y, steps.dx, steps.dy, steps.dtheta
        travelled = self.distance + np.cumsum(np.hypot(dx, dy))
        turned = self._turned + np.cumsum(np.abs(dtheta))
        # A path point wherever another distance or turn step has been completed.
        step_k = np.floor(travelled / self.path_step).astype(np.int64)
        turn_k = np.floor(turned / self.path_turn).astype(np.int64)
        keep = np.empty(x.size, dtype=bool)
        keep[0] = step_k[0] != self._step_k or turn_k[0] != self._turn_k
        keep[1:] = (step_k[1:] != step_k[:-1]) | (turn_k[1:] != turn_k[:-1])
        if keep.any():
            self._append_path(x[keep], y[keep])
            self._step_k, self._turn_k = int(step_k[-1]), int(turn_k[-1])
        moved = before != (self._motion.x, self._motion.y, self._motion.theta)
        self.distance = float(travelled[-1])
        self._turned = float(turned[-1])
        if moved:
            self.version += 1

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
        px, py = self._motion.x, self._motion.y
        if x.size == 0 or x[-1] != px or y[-1] != py:
            return np.append(x, px), np.append(y, py)
        return x.copy(), y.copy()
