"""Ports, line settings and the serial link, free of Qt (the window runs a link on a QThread
through ``assistant.ui.link_worker``).  What a link hands on (``Received``, ``Sent``, ``Gap``)
is ``assistant.traffic``'s."""
from .core import (DEFAULT_COMMAND_RATE_HZ, PREAMBLE, Command, Link, LinkListener, LinkState,
                   LinkStatus, live_links, stop_all_links)
from .line import COMMON_BAUDS, LineSettings, PortOpenError, describe_open_error, open_port
from .ports import CHASSIS_ADAPTERS, CONTROLLER_LINK, PortInfo, UsbIdentity, list_ports
from .safety import install_exit_guards

__all__ = [
    "CHASSIS_ADAPTERS", "COMMON_BAUDS", "CONTROLLER_LINK", "Command", "DEFAULT_COMMAND_RATE_HZ",
    "LineSettings", "Link", "LinkListener", "LinkState", "LinkStatus", "PREAMBLE",
    "PortInfo", "PortOpenError", "UsbIdentity",
    "describe_open_error", "install_exit_guards", "list_ports", "live_links", "open_port",
    "stop_all_links",
]
