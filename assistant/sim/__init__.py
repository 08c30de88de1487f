"""A simulated WHEELTEC chassis, free of Qt: the firmware's behaviour, a ``sim://`` serial URL
and pty/TCP servers that put it where any serial program can open it.

Importing the package registers the ``sim://`` scheme with pyserial.
"""
from __future__ import annotations

import serial

from .chassis import Chassis
from .config import MODELS, SimConfig, SimConfigError
from .kinematics import GEOMETRIES, BodyVelocity, Geometry
from .receiver import FirmwareReceiver
from .url import SimUrlError, format_sim_url, parse_sim_url

__all__ = [
    "GEOMETRIES", "MODELS", "BodyVelocity", "Chassis", "FirmwareReceiver", "Geometry",
    "SimConfig", "SimConfigError", "SimUrlError", "format_sim_url", "parse_sim_url", "register",
]


def register() -> None:
    """Let ``serial.serial_for_url`` open ``sim://`` URLs (safe to call more than once)."""
    if __name__ not in serial.protocol_handler_packages:
        serial.protocol_handler_packages.append(__name__)


register()
