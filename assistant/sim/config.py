"""What a simulated chassis is: the model and the knobs of the ``sim://`` URL, as one value."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..chassis_models import CHASSIS_MODELS
from .kinematics import GEOMETRIES

MODELS: tuple[str, ...] = CHASSIS_MODELS
# The firmware the board runs (protocol.md, "flag_stop"): C50X (2025) reports Turn_Off() in
# byte 1; older C50C-style firmware its software Flag_Stop.
FIRMWARES: tuple[str, ...] = ("c50x", "c50c")
# What turns the wheels: the firmware's integer speed PI and a motor behind it, or wheels that
# follow their setpoint with a short lag (the simulator's first model, kept for tests).
MOTORS: tuple[str, ...] = ("firmware", "ideal")
# The wheels by the firmware's letters: A, B left and C, D right on four wheels, A left and B
# right on two, A, B, C on omni.
WHEEL_LETTERS: tuple[str, ...] = ("A", "B", "C", "D")
# The firmware's compile-time rates run from RATE_1_HZ to RATE_1000_HZ.
MAX_RATE_HZ = 1000.0


class SimConfigError(ValueError):
    """A simulator setting out of range or unknown; ``setting`` names it (a SimConfig field)."""

    def __init__(self, setting: str, message: str) -> None:
        super().__init__(message)
        self.setting = setting


@dataclass(frozen=True)
class SimConfig:
    """Everything that makes one simulated chassis differ from another.

    ``battery`` is the pack's resting voltage at power-on; ``boot`` seconds of ignored commands
    (then a 2 s self-test) with 0 = no boot gate; ``watchdog`` seconds without a valid command
    before the target is zeroed, 0 = latch for ever (what most firmware does); ``bad_bcc`` and
    ``noise`` are per-frame probabilities of a corrupted BCC and of a burst of random bytes;
    ``recharge`` adds the 8-byte auto-recharge frame after every status frame.

    The faults a bad flash or a wrong setting produce (README, "Simulated faults"), each
    tripping its own check of ``verify``: ``reversed`` = "left"/"right", that side's motors
    turn backwards (their encoders see it); ``reverse_z``, the uplink's Z velocity has the wrong
    sign; ``model_scale``, the firmware's geometry (wheel spacing, half spacings, omni radius)
    is this many times the real chassis's, as when the wrong car type is selected: command and
    feedback scale alike, only the gyro sees the body turn faster or slower; ``imu_axes``, the
    chip's remap ("xyz" = right; each reported axis names the body axis it reads, a '-'
    inverts it: "yxz" swaps X and Y, "xy-z" inverts Z); ``gyro_bias`` rad/s on gyro Z left
    after the boot calibration; ``selftest_failed``, the boot self-test disabled the motors
    while flag_stop stays 0.  ``stand``: the wheels are off the ground, so the IMU feels no
    body motion.  ``timescale``: the chassis's clock runs this many times faster than real
    time (tests; ``verify`` scales its own clock to match for a sim:// URL).
    ``reverse_wheel_encoder``: that wheel's motor and its encoder are both wired backwards (a
    mirrored harness): the speed loop closes around it, so the reported speeds are right and
    the self-test passes, but on the floor the body turns while it is told to go straight (only
    the gyro shows it; nothing on a stand).

    ``firmware`` = "c50x": flag_stop is the C50X's Turn_Off(): 0 through the boot gate, 1 for
    good after a failed self-test, 1 below 20 V except while auto-recharge is on, 1 on the
    e-stop; the charger board's 0x7C frame comes twice per status frame.  "c50c": the older
    software flag: 1 through the boot gate, below 20 V and on the e-stop, while a failed
    self-test leaves it 0 with the motors off; one 0x7C per status frame.  ``motor`` =
    "firmware": each wheel is driven by the firmware's incremental PI on integers through a
    motor with a first-order lag, so a zero command can leave a small residue until the
    parking check clears it 5 s later (motor.py); "ideal": the wheels follow their setpoint
    with a 30 ms lag.  ``motor_speed``: the wheel speed (m/s) a motor reaches at full PWM under
    motor=firmware: a weaker motor or a heavier gearbox is lower, and the loop closes slower.
    ``startup``: seconds from power-on (for ``sim://``, the open: a board its port's opening
    resets) to the first uplink frame, while the microcontroller starts; the boot gate counts
    from the end of it.  0 = frames from power-on.

    Auto-recharge (protocol.md, "The mode byte in detail"): ``recharge`` fits the charger board
    (the 0x7C frames, and the firmware keeps recharge mode on only while the board answers);
    ``dock`` puts the charging dock this many metres straight ahead of where the robot powers
    on (negative: behind it; 0 = no dock in reach), its IR seen within DOCK_IR_RANGE of it; the
    robot docks reversing (its contacts are at its back), at the docking speed; ``charger_quiet``: the
    charger board stops answering this many seconds after power-on (0 = never), and the
    firmware drops recharge mode a second later.  ``s_series``: an S-series chassis (the 0xFA
    ultrasonic frames, the RGB lights of mode 4, the buzzer of mode 0x0F, a 1 s command
    watchdog unless a frame's flag byte turns it off).
    """

    model: str = "diff"
    rate: float = 20.0
    battery: float = 24.0
    boot: float = 0.0
    watchdog: float = 0.0
    bad_bcc: float = 0.0
    noise: float = 0.0
    seed: int = 1
    recharge: bool = False
    reversed: str = ""
    reverse_z: bool = False
    model_scale: float = 1.0
    imu_axes: str = "xyz"
    gyro_bias: float = 0.0
    selftest_failed: bool = False
    stand: bool = False
    timescale: float = 1.0
    dock: float = 0.0
    charger_quiet: float = 0.0
    s_series: bool = False
    firmware: str = "c50x"
    motor: str = "firmware"
    reverse_wheel_encoder: str = ""
    motor_speed: float = 8.0
    startup: float = 0.0

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise SimConfigError("model", f"no model {self.model!r}; models: {', '.join(MODELS)}")
        _check("rate", self.rate, 0.0, MAX_RATE_HZ, "Hz", low_open=True)
        # 12 V and 24 V packs exist; the battery field carries up to 65.535 V.
        _check("battery", self.battery, 0.0, 65.0, "V")
        _check("boot", self.boot, 0.0, 3600.0, "s")
        _check("watchdog", self.watchdog, 0.0, 3600.0, "s")
        _check("bad_bcc", self.bad_bcc, 0.0, 1.0, "")
        _check("noise", self.noise, 0.0, 1.0, "")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise SimConfigError("seed", f"seed must be a whole number, got {self.seed!r}")
        for name in BOOL_SETTINGS:
            if not isinstance(getattr(self, name), bool):
                raise SimConfigError(name, f"{name} must be true or false, "
                                           f"got {getattr(self, name)!r}")
        if self.reversed not in SIDES:
            raise SimConfigError("reversed", f"reversed must be left or right, got {self.reversed!r}")
        _check("model_scale", self.model_scale, 0.5, 2.0, "")
        _check("gyro_bias", self.gyro_bias, -1.0, 1.0, "rad/s")
        _check("timescale", self.timescale, 0.1, 100.0, "")
        _check("dock", self.dock, -100.0, 100.0, "m")
        _check("charger_quiet", self.charger_quiet, 0.0, 3600.0, "s")
        imu_axis_map(self.imu_axes)  # raises for a spec that is no remap
        if self.firmware not in FIRMWARES:
            raise SimConfigError("firmware", f"firmware must be {' or '.join(FIRMWARES)}, "
                                             f"got {self.firmware!r}")
        if self.motor not in MOTORS:
            raise SimConfigError("motor", f"motor must be {' or '.join(MOTORS)}, "
                                          f"got {self.motor!r}")
        _check("motor_speed", self.motor_speed, 0.5, 20.0, "m/s")
        _check("startup", self.startup, 0.0, 60.0, "s")
        wheel = self.reverse_wheel_encoder
        if not isinstance(wheel, str):
            raise SimConfigError("reverse_wheel_encoder", f"reverse_wheel_encoder must be a "
                                                          f"wheel letter, got {wheel!r}")
        # A letter in either case; kept upper case, as the firmware names them.
        object.__setattr__(self, "reverse_wheel_encoder", wheel.upper())
        letters = WHEEL_LETTERS[:GEOMETRIES[self.model].wheels]
        if wheel and wheel.upper() not in letters:
            raise SimConfigError("reverse_wheel_encoder", f"reverse_wheel_encoder must be "
                                                          f"{', '.join(letters)} on {self.model}, "
                                                          f"got {wheel!r}")


# The settings that are true or false, and the sides a reversed wheel pair can be on.
BOOL_SETTINGS: tuple[str, ...] = ("recharge", "reverse_z", "selftest_failed", "stand",
                                   "s_series")
STR_SETTINGS: tuple[str, ...] = ("reversed", "imu_axes", "firmware", "motor",
                                  "reverse_wheel_encoder")
SIDES: tuple[str, ...] = ("", "left", "right")


def imu_axis_map(spec: str) -> tuple[tuple[int, float], ...]:
    """``imu_axes`` as (body axis index, sign) for each reported axis X, Y, Z; SimConfigError
    for anything but the three letters x, y, z once each, each optionally after a '-'."""
    out: list[tuple[int, float]] = []
    sign = 1.0
    for c in spec.lower() if isinstance(spec, str) else "?":
        if c == "-" and sign > 0:
            sign = -1.0
        elif c in "xyz":
            out.append(("xyz".index(c), sign))
            sign = 1.0
        else:
            out = []
            break
    if len(out) != 3 or sign < 0 or len({axis for axis, _ in out}) != 3:
        raise SimConfigError("imu_axes", f"imu_axes must name x, y and z once each, a '-' "
                                         f"before an inverted one (e.g. yxz, xy-z), got {spec!r}")
    return tuple(out)


SETTINGS: tuple[str, ...] = tuple(f.name for f in fields(SimConfig))


def _check(name: str, value: object, lo: float, hi: float, unit: str, low_open: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SimConfigError(name, f"{name} must be a finite number, got {value!r}")
    if value > hi or value < lo or (low_open and value == lo):
        if low_open:
            span = f"above {lo:g} and at most {hi:g} {unit}"
        elif unit:
            span = f"between {lo:g} and {hi:g} {unit}"
        elif not (lo == 0.0 and hi == 1.0):
            span = f"between {lo:g} and {hi:g}"
        else:  # a probability
            span = f"a probability between {lo:g} and {hi:g}"
        raise SimConfigError(name, f"{name} must be {span}, got {value:g}")
