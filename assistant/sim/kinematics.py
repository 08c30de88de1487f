"""Wheel kinematics of the five C50X car models: body velocity to wheel speeds and back.

The forward direction is the table in ``protocol.md`` (what the firmware reports); the inverse
is its exact inverse, which is what the firmware's motion controller drives.  A, B are the left
wheels and C, D the right ones; the two-wheel models use A = left, B = right; omni uses three.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

# The firmware clamps every commanded |v| to this (m/s, or rad/s for the yaw rate).
VELOCITY_LIMIT = 3.5
# Ackermann front-wheel steering limit (25 degrees on some variants).
STEER_LIMIT_RAD = math.radians(30.0)

_SQRT3_2 = math.sqrt(3.0) / 2.0


@dataclass(frozen=True)
class Geometry:
    """The dimensions (m) the firmware's kinematics use for one car model."""

    model: str
    wheels: int
    wheel_spacing: float = 0.0  # W, diff and Ackermann: left to right wheel
    axle_spacing: float = 0.0  # L, Ackermann: front to rear axle
    half_spacings: float = 0.0  # a + b, mecanum and 4WD
    omni_radius: float = 0.0  # R, omni: centre to wheel

    @property
    def holonomic(self) -> bool:
        """True when the car can move sideways (its Vy is not always zero)."""
        return self.model in ("mec", "omni")


# Mid-range values of the C50X car types (protocol.md gives the ranges).
GEOMETRIES: dict[str, Geometry] = {
    "diff": Geometry("diff", 2, wheel_spacing=0.406),
    "akm": Geometry("akm", 2, wheel_spacing=0.438, axle_spacing=0.322),
    "mec": Geometry("mec", 4, half_spacings=0.165 + 0.155),
    "omni": Geometry("omni", 3, omni_radius=0.187),
    "4wd": Geometry("4wd", 4, half_spacings=0.225 + 0.205),
}


@dataclass(frozen=True)
class BodyVelocity:
    """A velocity in the robot frame: vx forward and vy left in m/s, vz yaw rate in rad/s
    (+ = counter-clockwise seen from above)."""

    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0


def steering_angle(geometry: Geometry, vx: float, vz: float) -> float:
    """The Ackermann front-wheel angle (rad) for a yaw-rate command: R = vx/vz, angle =
    atan(L/R), clamped.  With vx = 0 there is no turning circle: the wheels stay straight."""
    if vx == 0.0 or vz == 0.0:
        return 0.0
    angle = math.atan(geometry.axle_spacing * vz / vx)  # atan(L / R), the sign follows R
    return max(-STEER_LIMIT_RAD, min(STEER_LIMIT_RAD, angle))


def ackermann_yaw_rate(geometry: Geometry, vx: float, angle: float) -> float:
    """The yaw rate a car moving at vx with its front wheels at ``angle`` actually turns at."""
    return vx * math.tan(angle) / geometry.axle_spacing


def inverse(geometry: Geometry, v: BodyVelocity) -> tuple[float, ...]:
    """Wheel ground speeds (m/s) for a body velocity.  Non-holonomic models ignore vy; for
    Ackermann ``v.vz`` must already be the yaw rate its steering allows."""
    m = geometry.model
    if m in ("diff", "akm"):
        half = v.vz * geometry.wheel_spacing / 2.0
        return (v.vx - half, v.vx + half)
    if m in ("mec", "4wd"):
        turn = v.vz * geometry.half_spacings
        vy = v.vy if m == "mec" else 0.0
        return (v.vx + vy - turn, v.vx - vy - turn, v.vx + vy + turn, v.vx - vy + turn)
    if m == "omni":
        spin = v.vz * geometry.omni_radius
        return (v.vy + spin,
                -v.vy / 2.0 - _SQRT3_2 * v.vx + spin,
                -v.vy / 2.0 + _SQRT3_2 * v.vx + spin)
    raise ValueError(f"no kinematics for model {m!r}")


def forward(geometry: Geometry, wheels: tuple[float, ...]) -> BodyVelocity:
    """The body velocity the firmware reports for wheel speeds (protocol.md's table)."""
    m = geometry.model
    if m in ("diff", "akm"):
        a, b = wheels
        return BodyVelocity((a + b) / 2.0, 0.0, (b - a) / geometry.wheel_spacing)
    if m in ("mec", "4wd"):
        a, b, c, d = wheels
        vy = (a - b + c - d) / 4.0 if m == "mec" else 0.0
        return BodyVelocity((a + b + c + d) / 4.0, vy,
                            (-a - b + c + d) / 4.0 / geometry.half_spacings)
    if m == "omni":
        a, b, c = wheels
        return BodyVelocity((c - b) / 2.0 / _SQRT3_2, (2.0 * a - b - c) / 3.0,
                            (a + b + c) / 3.0 / geometry.omni_radius)
    raise ValueError(f"no kinematics for model {m!r}")
