"""What a simulated chassis is: the model and the knobs of the ``sim://`` URL, as one value."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

MODELS: tuple[str, ...] = ("diff", "akm", "mec", "omni", "4wd")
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
        if not isinstance(self.recharge, bool):
            raise SimConfigError("recharge", f"recharge must be true or false, got {self.recharge!r}")


SETTINGS: tuple[str, ...] = tuple(f.name for f in fields(SimConfig))


def _check(name: str, value: object, lo: float, hi: float, unit: str, low_open: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SimConfigError(name, f"{name} must be a finite number, got {value!r}")
    if value > hi or value < lo or (low_open and value == lo):
        if low_open:
            span = f"above {lo:g} and at most {hi:g} {unit}"
        elif unit:
            span = f"between {lo:g} and {hi:g} {unit}"
        else:  # a probability
            span = f"a probability between {lo:g} and {hi:g}"
        raise SimConfigError(name, f"{name} must be {span}, got {value:g}")
