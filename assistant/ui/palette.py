"""Field colours: one per field of a frame (header, flag, each velocity, accelerations,
angular rates, battery, BCC, tail), shared by the hex pane, the decoded table and the plots,
so a colour means the same thing everywhere."""
from __future__ import annotations

from PySide6.QtGui import QColor

from ..protocol.fields import Field

# Chosen to stay readable on a light background and distinct from one another.
_BY_KEY = {
    "header": "#7a7a7a",
    "tail": "#7a7a7a",
    "flag": "#b35900",
    "vx": "#1f5fbf",
    "vy": "#0f8a8a",
    "vz": "#7b3fbf",
    "accel": "#2e7d32",
    "gyro": "#a0307a",
    "battery": "#b8860b",
    "bcc": "#444444",
    "current": "#b8860b",
    "distance": "#1f5fbf",
    "mode": "#b35900",
    "colour": "#c2185b",
    "raw": "#6b6b6b",
}
DEFAULT = "#202020"
STRAY = "#6b6b6b"
STRAY_TEXT = "#00796b"
BAD = "#c62828"
SENT = "#1565c0"
TIME = "#8a8a8a"
GAP = "#c62828"


def field_key(f: Field) -> str:
    """Velocities each get their axis's colour (vx and dock_vx alike); other fields share
    their group's."""
    if f.group == "velocity":
        return f"v{f.name[-1]}" if f.name[-1] in "xyz" else f.name
    if f.kind == "const":
        return "header" if f.offset == 0 else "tail"
    return f.group or f.name


def field_color_name(f: Field) -> str:
    return _BY_KEY.get(field_key(f), _BY_KEY.get(f.name, DEFAULT))


def field_color(f: Field) -> QColor:
    return QColor(field_color_name(f))
