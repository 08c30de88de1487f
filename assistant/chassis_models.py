"""The chassis models WHEELTEC makes and which of them a port's URL names: one list and one
answer for every floor that asks (the capture header, the drive panel, verify, the simulator),
kept below all of them so none has to import the simulator to read a URL."""
from __future__ import annotations

import urllib.parse

# The chassis models of the C50X firmware, in the order the panel offers them.
CHASSIS_MODELS: tuple[str, ...] = ("diff", "akm", "mec", "omni", "4wd")


def model_from_url(url: str) -> str | None:
    """The chassis model a port names (``sim://mec?rate=50`` → ``"mec"``), None when it names
    none (a device, a socket, a capture).  Read as ``sim/url.py`` reads it, so the name is the
    model the simulator behind the port runs."""
    scheme, sep, _ = url.partition("://")
    if not sep or scheme.lower() != "sim":
        return None
    try:
        parts = urllib.parse.urlsplit(url)
    except ValueError:  # a '[' in the model's place: no port opens it
        return None
    host, path = parts.netloc, parts.path.strip("/")
    if host and path:
        return None  # two names (sim://mec/akm): the simulator refuses it
    name = (host or path).lower() or "diff"  # sim:// alone is the diff
    return name if name in CHASSIS_MODELS else None
