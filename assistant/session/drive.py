"""The drive command model, free of Qt: which axes a chassis model can use, the user's speed
limits that clamp every input, the velocity the operator is asking for, the keys that make it,
and — for an Ackermann chassis — what its firmware will do with the request.

The drive panel is a view of one ``DriveModel``; the link streams whatever velocity the model
settles on.  Every value handed out is a frozen dataclass, so a view can keep one and compare.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from ..chassis_models import CHASSIS_MODELS, model_from_url
from ..sim.kinematics import (GEOMETRIES, STEER_LIMIT_RAD, VELOCITY_LIMIT, Geometry,
                              ackermann_yaw_rate, steering_angle)

DEFAULT_CHASSIS = "diff"
DEFAULT_MAX_LINEAR = 0.3  # m/s: a walking pace on a bench, enough to see every wheel turn
DEFAULT_MAX_ANGULAR = 1.0  # rad/s
# A limit of zero would make every slider dead and every key silent without saying why.
MIN_LIMIT = 0.01


def _clamp(value: float, limit: float, name: str) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} is not a finite number")
    return max(-limit, min(limit, value))


@dataclass(frozen=True)
class Velocity:
    """A velocity request in the robot frame: vx forward and vy left in m/s, vz yaw rate in
    rad/s (+ = counter-clockwise seen from above, the firmware's and ROS's convention)."""

    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0

    @property
    def is_zero(self) -> bool:
        return self.vx == 0.0 and self.vy == 0.0 and self.vz == 0.0


STOPPED = Velocity()


@dataclass(frozen=True)
class DriveLimits:
    """The operator's own maximums, at most the firmware's clamp of 3.5 m/s and 3.5 rad/s."""

    linear: float = DEFAULT_MAX_LINEAR  # m/s, for vx and vy
    angular: float = DEFAULT_MAX_ANGULAR  # rad/s, for vz

    def __post_init__(self) -> None:
        for name, v in (("linear", self.linear), ("angular", self.angular)):
            if not (math.isfinite(v) and MIN_LIMIT <= v <= VELOCITY_LIMIT):
                raise ValueError(f"the {name} limit must lie in {MIN_LIMIT}..{VELOCITY_LIMIT}, "
                                 f"got {v!r}")

    @classmethod
    def within_firmware(cls, linear: float, angular: float) -> "DriveLimits":
        """Limits from whatever was typed or stored, pulled into the range the firmware takes."""
        def fit(v: float, default: float) -> float:
            v = float(v)
            return default if not math.isfinite(v) else max(MIN_LIMIT, min(VELOCITY_LIMIT, v))
        return cls(fit(linear, DEFAULT_MAX_LINEAR), fit(angular, DEFAULT_MAX_ANGULAR))


class DriveKey(Enum):
    """What a drive key means, whichever physical key the view maps to it."""

    FORWARD = "forward"
    BACK = "back"
    TURN_LEFT = "turn_left"  # +vz, counter-clockwise
    TURN_RIGHT = "turn_right"
    STRAFE_LEFT = "strafe_left"  # +vy, mecanum and omni only
    STRAFE_RIGHT = "strafe_right"


class AckermannWarning(Enum):
    # The requested yaw rate needs a wheel angle beyond the steering limit: the firmware
    # clamps the angle, so the car turns wider and slower than asked.
    STEERING_CLAMPED = "steering_clamped"
    # vx = 0 with vz != 0: there is no turning circle, the wheels stay straight, nothing moves.
    PURE_ROTATION = "pure_rotation"


@dataclass(frozen=True)
class AckermannPreview:
    """What an Ackermann firmware makes of a request: R = vx/vz, angle = atan(L/R), clamped
    at the steering limit.  Angles in rad and radii in m are signed: + = towards the left."""

    requested_angle: float  # atan(L/R) before the clamp (0 when there is no turning circle)
    steering_angle: float  # the front-wheel angle the firmware sets
    requested_radius: float | None  # vx/vz; None when driving straight or not moving
    turning_radius: float | None  # the radius the clamped angle gives; None when straight
    yaw_rate: float  # rad/s the car will actually turn at
    limit: float  # the steering limit, rad
    warnings: tuple[AckermannWarning, ...] = ()

    @property
    def clamped(self) -> bool:
        return AckermannWarning.STEERING_CLAMPED in self.warnings

    @property
    def pure_rotation(self) -> bool:
        return AckermannWarning.PURE_ROTATION in self.warnings


# X11 key auto-repeat arrives as KeyRelease+KeyPress pairs, and Qt flags them as repeats only
# most of the time.  A release takes effect this long after it arrives, unless a press of the
# same key comes first: a held key is one command until its real release, and zero follows
# that release within RELEASE_DEBOUNCE_S plus one pass of the link's loop (well under 60 ms).
RELEASE_DEBOUNCE_S = 0.035


class HeldKeys:
    """The drive keys a person holds, with releases deferred by ``debounce_s`` (see above).

    Times are whatever clock the caller reads (seconds); nothing here reads one, so a test
    drives it with a virtual clock.  A key whose release is pending still counts as held.
    """

    def __init__(self, debounce_s: float = RELEASE_DEBOUNCE_S) -> None:
        self.debounce_s = debounce_s
        self._held: set[DriveKey] = set()
        self._releasing: dict[DriveKey, float] = {}  # key -> when its release takes effect

    @property
    def held(self) -> frozenset[DriveKey]:
        return frozenset(self._held)

    def __bool__(self) -> bool:
        return bool(self._held)

    def __contains__(self, key: DriveKey) -> bool:
        return key in self._held

    def press(self, key: DriveKey) -> bool:
        """A press; True when the set of held keys changed (not for a repeat's press)."""
        self._releasing.pop(key, None)
        if key in self._held:
            return False
        self._held.add(key)
        return True

    def release(self, key: DriveKey, now: float) -> None:
        """A release arrived at ``now``: it takes effect at ``now + debounce_s``."""
        if key in self._held:
            self._releasing[key] = now + self.debounce_s

    def next_due(self) -> float | None:
        """When the next pending release takes effect, or None."""
        return min(self._releasing.values(), default=None)

    def settle(self, now: float) -> bool:
        """Let the releases due by ``now`` take effect; True when a key was let go."""
        due = [k for k, t in self._releasing.items() if t <= now]
        for key in due:
            del self._releasing[key]
            self._held.discard(key)
        return bool(due)

    def clear(self) -> None:
        self._held.clear()
        self._releasing.clear()


def ackermann_preview(geometry: Geometry, vx: float, vz: float) -> AckermannPreview:
    """The steering the firmware will compute for a (vx, vz) request on this geometry."""
    L = geometry.axle_spacing
    angle = steering_angle(geometry, vx, vz)  # the firmware's clamped angle
    if vx == 0.0 or vz == 0.0:
        warnings = (AckermannWarning.PURE_ROTATION,) if vx == 0.0 and vz != 0.0 else ()
        return AckermannPreview(0.0, 0.0, None, None, 0.0, STEER_LIMIT_RAD, warnings)
    requested = math.atan(L * vz / vx)
    warnings = (AckermannWarning.STEERING_CLAMPED,) if abs(requested) > STEER_LIMIT_RAD else ()
    return AckermannPreview(
        requested_angle=requested,
        steering_angle=angle,
        requested_radius=vx / vz,
        turning_radius=L / math.tan(angle),
        yaw_rate=ackermann_yaw_rate(geometry, vx, angle),
        limit=STEER_LIMIT_RAD,
        warnings=warnings)


class DriveModel:
    """The operator's velocity request for one chassis model, always within the limits.

    Mutable on purpose (it is the state a panel edits); everything it returns is frozen.
    Changing the chassis or the limits re-clamps the current request, so a request can never
    be left beyond what the operator now allows.
    """

    def __init__(self, chassis: str = DEFAULT_CHASSIS, limits: DriveLimits | None = None) -> None:
        self._chassis = self._known(chassis)
        self._limits = limits or DriveLimits()
        self._velocity = STOPPED

    @staticmethod
    def _known(chassis: str) -> str:
        if chassis not in CHASSIS_MODELS:
            raise ValueError(f"unknown chassis model {chassis!r}; one of {', '.join(CHASSIS_MODELS)}")
        return chassis

    # -- what the chassis can do -------------------------------------------------------------

    @property
    def chassis(self) -> str:
        return self._chassis

    @property
    def geometry(self) -> Geometry:
        return GEOMETRIES[self._chassis]

    @property
    def lateral(self) -> bool:
        """True when vy is a live axis (mecanum and omni); elsewhere it is forced to zero."""
        return self.geometry.holonomic

    @property
    def ackermann(self) -> bool:
        """True when vz is a yaw-rate request the firmware turns into a steering angle."""
        return self._chassis == "akm"

    def set_chassis(self, chassis: str) -> Velocity:
        self._chassis = self._known(chassis)
        return self.request(self._velocity.vx, self._velocity.vy, self._velocity.vz)

    # -- limits ------------------------------------------------------------------------------

    @property
    def limits(self) -> DriveLimits:
        return self._limits

    def set_limits(self, linear: float, angular: float) -> Velocity:
        self._limits = DriveLimits.within_firmware(linear, angular)
        return self.request(self._velocity.vx, self._velocity.vy, self._velocity.vz)

    # -- the request -------------------------------------------------------------------------

    @property
    def velocity(self) -> Velocity:
        return self._velocity

    def clamp(self, vx: float = 0.0, vy: float = 0.0, vz: float = 0.0) -> Velocity:
        """The velocity this chassis and these limits allow for a request (without keeping it)."""
        lin, ang = self._limits.linear, self._limits.angular
        return Velocity(_clamp(vx, lin, "vx"),
                        _clamp(vy, lin, "vy") if self.lateral else 0.0,
                        _clamp(vz, ang, "vz"))

    def request(self, vx: float = 0.0, vy: float = 0.0, vz: float = 0.0) -> Velocity:
        """Ask for a velocity; the clamped one is kept and returned."""
        self._velocity = self.clamp(vx, vy, vz)
        return self._velocity

    def stop(self) -> Velocity:
        self._velocity = STOPPED
        return STOPPED

    def key_velocity(self, held: frozenset[DriveKey] | set[DriveKey],
                     fraction: float = 1.0) -> Velocity:
        """The velocity a set of held keys asks for: each axis at ``fraction`` of its limit,
        opposite keys cancelling, so W+A drives forward while turning left."""
        if not (math.isfinite(fraction) and 0.0 < fraction <= 1.0):
            raise ValueError(f"the key speed fraction must lie in (0, 1], got {fraction!r}")

        def axis(plus: DriveKey, minus: DriveKey) -> int:
            return (plus in held) - (minus in held)

        lin, ang = self._limits.linear * fraction, self._limits.angular * fraction
        return self.clamp(axis(DriveKey.FORWARD, DriveKey.BACK) * lin,
                          axis(DriveKey.STRAFE_LEFT, DriveKey.STRAFE_RIGHT) * lin,
                          axis(DriveKey.TURN_LEFT, DriveKey.TURN_RIGHT) * ang)

    def preview(self) -> AckermannPreview | None:
        """What the firmware will do with the current request; None unless Ackermann."""
        if not self.ackermann:
            return None
        return ackermann_preview(self.geometry, self._velocity.vx, self._velocity.vz)


__all__ = ["AckermannPreview", "AckermannWarning", "CHASSIS_MODELS", "DEFAULT_CHASSIS",
           "DEFAULT_MAX_ANGULAR", "DEFAULT_MAX_LINEAR", "DriveKey", "DriveLimits", "DriveModel",
           "HeldKeys", "MIN_LIMIT", "RELEASE_DEBOUNCE_S", "STOPPED", "Velocity", "ackermann_preview"]


# -- the model the port says, and what the chassis shows ------------------------------------------

def model_from_header(header: dict) -> str | None:
    """The chassis model a capture's header names: its ``model`` ("sim mec" for a simulated
    chassis, "mec" where the window recorded its drive panel's), else the one its port's URL
    names; None when neither does (a replay then leaves the person's pick)."""
    model = header.get("model")
    if isinstance(model, str):
        name = model.strip().lower()
        name = name[4:].strip() if name.startswith("sim ") else name
        if name in CHASSIS_MODELS:
            return name
    port = header.get("port")
    return model_from_url(port) if isinstance(port, str) else None


class Mismatch(Enum):
    SIDEWAYS = "sideways"  # vy on a model that has no Y
    SPINS = "spins"  # a turn on the spot on an Ackermann chassis


class ModelCheck:
    """Whether what the chassis reports fits the selected model, from the status frames as
    they come (the readout's values): sideways speed on a model without Y, or a turn on the
    spot on an Ackermann chassis.  One frame proves nothing (noise, a push by hand); this many
    in a row do."""

    FRAMES = 5
    SIDEWAYS_M_S = 0.03
    SPIN_RAD_S = 0.1
    STILL_M_S = 0.01

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self._seen: Mismatch | None = None
        self._count = 0
        self.mismatch: Mismatch | None = None

    def update(self, model: str, vx: float, vy: float, vz: float) -> Mismatch | None:
        """One new status frame's velocities; the mismatch shown (None: none)."""
        now: Mismatch | None = None
        if model in ("diff", "akm", "4wd") and abs(vy) > self.SIDEWAYS_M_S:
            now = Mismatch.SIDEWAYS
        elif model == "akm" and abs(vx) < self.STILL_M_S and abs(vz) > self.SPIN_RAD_S:
            now = Mismatch.SPINS
        if now is None:
            self._seen, self._count = None, 0
            self.mismatch = None
        elif now is self._seen:
            self._count += 1
            if self._count >= self.FRAMES:
                self.mismatch = now
        else:
            self._seen, self._count = now, 1
        return self.mismatch
