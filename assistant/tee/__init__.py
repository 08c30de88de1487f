"""``wheeltec-assistant tee PORT``: watch (and record) a chassis while another program drives
it.  The chassis port is opened here and offered again as ptys and TCP listeners that other
programs (the vendor's ROS driver, the window) open as if they were the chassis: every uplink
byte goes to each of them, one chosen writer's commands go to the chassis, and every way out
puts zero on the chassis last.  Qt-free.
"""
from .endpoints import EndpointError, PtyEndpoint, TcpListener
from .hub import Tee, TeeRecording, TeeResult

__all__ = ["EndpointError", "PtyEndpoint", "TcpListener", "Tee", "TeeRecording", "TeeResult"]
