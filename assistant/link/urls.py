"""What is wrong with a port URL (``sim://``, ``socket://``, a scheme nobody knows), in plain
words, for the open error to say instead of what pyserial says.

pyserial reports a bad URL as a ValueError (an unknown scheme), as a TypeError from comparing
a missing port, or as a KeyError from formatting its own message; none of them is a problem
with the line settings, and none reads as the fix.
"""
from __future__ import annotations

import urllib.parse


KNOWN_PORTS = ("a device path (/dev/ttyUSB0, COM7), sim://MODEL, replay://CAPTURE, "
               "socket://HOST:PORT, rfc2217://HOST:PORT or loop://")
_HOST_PORT = ("socket", "rfc2217")
_OPTIONS = {"rfc2217": "logging, ign_set_control, poll_modem and timeout"}


def url_problem(url: str, error: BaseException) -> str | None:
    """What is wrong with ``url`` itself, given the error opening it raised; None when the URL
    is well formed and the error is about something else (a refused connection, the line)."""
    if getattr(error, "url_problem", False):
        return str(error)  # the handler's own words (sim://, replay://) name what is at fault
    if "://" not in url:
        return None
    scheme = url.split("://", 1)[0].lower()
    text = str(error)
    if isinstance(error, ValueError) and "protocol" in text and "not known" in text:
        return f"'{scheme}://' is not a kind of port this program opens; it opens {KNOWN_PORTS}"
    if scheme in _HOST_PORT:
        try:
            parts = urllib.parse.urlsplit(url)
            host, port = parts.hostname, parts.port
        except ValueError:  # a port that is no number or out of range, a broken [IPv6]
            host, port = None, None
        if not host or not port:
            return f"the form is {scheme}://HOST:PORT, with PORT a number from 1 to 65535"
    if isinstance(error, KeyError) or "debug|info|warning|error" in text:
        # pyserial's message for an option it does not take breaks while being formatted
        return f"{scheme}:// takes no such option (it takes {_OPTIONS.get(scheme, 'logging')})"
    return None
