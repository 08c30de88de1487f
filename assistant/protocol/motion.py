"""Dead reckoning from the body velocities the status frame reports: the pose they add up to,
frame by frame.  One integration for every floor that draws the path: the window's odometry
view (session/odometry.py) and the MCAP export's /wheeltec/pose and /tf
(capture/export_mcap.py), which sits below the session and so cannot ask it.  Qt-free.

REP-103: x forward, y left, +θ counter-clockwise seen from above.  Per frame, with dt the time
since the frame before: θ += vz·dt; x += (vx cosθ − vy sinθ)·dt; y += (vx sinθ + vy cosθ)·dt,
the translation taken at the heading halfway through the step (second order: a circle driven
at constant vx, vz closes instead of spiralling outwards).  The start pose is (0, 0, 0).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# A frame's velocity is integrated over at most this long: frames lost to noise or a host that
# stalled are bridged, but the last velocity is never stretched over a long silence.
MAX_DT_S = 0.2


@dataclass(frozen=True)
class Steps:
    """What a run of frames did: the pose after each (θ not wrapped, so turns can be
    counted) and each frame's own step."""

    x: np.ndarray  # m
    y: np.ndarray  # m
    theta: np.ndarray  # rad
    dx: np.ndarray
    dy: np.ndarray
    dtheta: np.ndarray


class DeadReckoning:
    """The pose of the frames integrated so far; runs in the thread that calls it."""

    def __init__(self, max_dt: float = MAX_DT_S) -> None:
        self.max_dt = max_dt
        self.reset()

    def reset(self) -> None:
        """Back to the origin, pose (0, 0, 0)."""
        self.x = self.y = self.theta = 0.0  # θ not wrapped
        self.last_t: float | None = None

    def mark_gap(self) -> None:
        """The link was lost: the next frame starts a fresh step (nothing is integrated across)."""
        self.last_t = None

    def integrate(self, t, vx, vy, vz) -> Steps:
        """Frames at times ``t`` (s, non-decreasing) reporting body velocities (m/s, rad/s).
        Each frame's velocity holds over the interval before it, capped at ``max_dt``."""
        t = np.asarray(t, dtype=np.float64)
        if t.size == 0:
            empty = np.empty(0)
            return Steps(empty, empty, empty, empty, empty, empty)
        prev = t[0] if self.last_t is None else self.last_t
        dt = np.empty_like(t)
        dt[0] = t[0] - prev
        np.subtract(t[1:], t[:-1], out=dt[1:])
        np.clip(dt, 0.0, self.max_dt, out=dt)
        self.last_t = float(t[-1])
        dtheta = np.asarray(vz, dtype=np.float64) * dt
        theta = self.theta + np.cumsum(dtheta)
        mid = theta - dtheta / 2
        c, s = np.cos(mid), np.sin(mid)
        vx = np.asarray(vx, dtype=np.float64)
        vy = np.asarray(vy, dtype=np.float64)
        dx = (vx * c - vy * s) * dt
        dy = (vx * s + vy * c) * dt
        x = self.x + np.cumsum(dx)
        y = self.y + np.cumsum(dy)
        self.x, self.y, self.theta = float(x[-1]), float(y[-1]), float(theta[-1])
        return Steps(x, y, theta, dx, dy, dtheta)


__all__ = ["MAX_DT_S", "DeadReckoning", "Steps"]
