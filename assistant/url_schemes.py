"""The ports a URL names besides a device: ``sim://`` (the simulated chassis) and ``replay://``
(a capture played back), made known to pyserial by the program's entry points (``cli.main``,
``app.run_window``) before any port opens.  The link beneath opens every URL the same way and
imports neither the simulator nor the capture files that serve these two."""
from __future__ import annotations

import serial

# pyserial opens ``SCHEME://`` with ``<package>.protocol_<scheme>`` of the first package in
# serial.protocol_handler_packages that has one, imported only when such a URL is opened; a
# name here costs nothing until then.  (The PyInstaller spec lists the same modules.)
HANDLER_PACKAGES: dict[str, str] = {
    "sim": "assistant.sim",  # sim/protocol_sim.py
    "replay": "assistant.capture",  # capture/protocol_replay.py
}


def register() -> None:
    """Let ``serial.serial_for_url`` open ``sim://`` and ``replay://`` (safe to call again)."""
    for package in HANDLER_PACKAGES.values():
        if package not in serial.protocol_handler_packages:
            serial.protocol_handler_packages.append(package)
