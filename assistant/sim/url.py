"""The ``sim://MODEL?rate=20&...`` URL: parsed into a SimConfig, or refused with a clear reason."""
from __future__ import annotations

import math
import urllib.parse
from dataclasses import fields

import serial

from .config import BOOL_SETTINGS, MODELS, STR_SETTINGS, SimConfig, SimConfigError

SCHEME = "sim"
PARAMETERS: tuple[str, ...] = tuple(f.name for f in fields(SimConfig) if f.name != "model")
_TRUE, _FALSE = ("1", "true", "yes", "on"), ("0", "false", "no", "off")


class SimUrlError(SimConfigError, serial.SerialException):
    """A ``sim://`` URL the simulator cannot honour.  It is a ``serial.SerialException`` (what
    ``serial_for_url`` callers catch) and a ``ValueError`` (what command lines catch)."""

    url_problem = True  # the link says this message as it is (link/urls.py)


def parse_sim_url(url: str) -> SimConfig:
    """``sim://MODEL?rate=HZ&battery=V&boot=S&watchdog=S&bad_bcc=P&noise=P&seed=N&recharge=0|1``,
    the firmware and the motors (``firmware=c50x|c50c&motor=firmware|ideal&motor_speed=M``),
    the faults (``reversed=left|right&reverse_wheel_encoder=A|B|C|D&reverse_z=1&
    model_scale=K&imu_axes=yxz&gyro_bias=R&selftest_failed=1&stand=1&timescale=K``), the
    charger and the dock (``recharge=1&dock=M&charger_quiet=S``) and ``s_series=1``,
    SimConfig says what each does; every part optional, the model defaults to ``diff``."""
    try:
        parts = urllib.parse.urlsplit(url)
    except ValueError as e:  # "Invalid IPv6 URL": a '[' in the model's place
        raise SimUrlError("url", f"sim:// takes a model name, got {url!r} ({e})") from None
    if parts.scheme.lower() != SCHEME:
        raise SimUrlError("url", f"expected a sim:// URL, got {url!r}")
    model = (parts.netloc or parts.path.strip("/")).lower() or "diff"
    if parts.netloc and parts.path.strip("/"):
        raise SimUrlError("model", f"sim:// takes one model name, got {parts.netloc + parts.path!r}; "
                                   f"models: {', '.join(MODELS)}")
    if model not in MODELS:
        raise SimUrlError("model", f"sim:// has no model {model!r}; models: {', '.join(MODELS)}")
    values: dict[str, object] = {"model": model}
    try:
        pairs = urllib.parse.parse_qsl(parts.query, keep_blank_values=True, strict_parsing=True)
    except ValueError:
        raise SimUrlError("url", f"sim:// parameters must be name=value pairs joined by '&', "
                                   f"got {parts.query!r}") from None
    for name, text in pairs:
        key = name.lower()
        if key not in PARAMETERS:
            raise SimUrlError(key, f"sim:// has no parameter {name!r}; parameters: "
                                   f"{', '.join(PARAMETERS)}")
        if key in values:
            raise SimUrlError(key, f"sim:// parameter {key} is given twice")
        values[key] = _parse_value(key, text)
    try:
        return SimConfig(**values)  # type: ignore[arg-type]
    except SimConfigError as e:
        raise SimUrlError(e.setting, f"sim:// parameter {e}") from None


def _parse_value(key: str, text: str) -> object:
    if key in BOOL_SETTINGS:
        if text.lower() in _TRUE:
            return True
        if text.lower() in _FALSE:
            return False
        raise SimUrlError(key, f"sim:// parameter {key} must be 0 or 1, got {text!r}")
    if key in STR_SETTINGS:
        return text.lower()
    if key == "seed":
        try:
            return int(text)
        except ValueError:
            raise SimUrlError(key, f"sim:// parameter seed must be a whole number, "
                                   f"got {text!r}") from None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise SimUrlError(key, f"sim:// parameter {key} must be a finite number, got {text!r}")
    return value


def format_sim_url(config: SimConfig) -> str:
    """The URL that ``parse_sim_url`` turns back into ``config`` (only non-default values)."""
    default = SimConfig()
    query = []
    for key in PARAMETERS:
        value = getattr(config, key)
        if value != getattr(default, key):
            text = (str(int(value)) if isinstance(value, bool) else value
                    if isinstance(value, str) else f"{value!r}")
            query.append(f"{key}={text}")
    return f"{SCHEME}://{config.model}" + (f"?{'&'.join(query)}" if query else "")
