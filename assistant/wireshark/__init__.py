"""The Wireshark dissector for WHEELTEC frames, shipped beside the code: ``wheeltec.lua``.

It reads the pcap files ``wheeltec-assistant export --to pcap`` writes (LINKTYPE_RTAC_SERIAL):
the byte stream of each direction reassembled, every frame with its fields in SI units, the
BCC checked, stray bytes and the capture's events (markers, port opens and closes, a link lost
and back) shown.  Its field tables are generated from ``assistant/protocol/fields.py``
(``generate.py``), so the dissector and the decoder read the same tables.

Read through ``importlib.resources``, so it is found in a wheel, an editable install and a
PyInstaller bundle alike.  Qt-free.
"""
from __future__ import annotations

from importlib import resources

PLUGIN_FILE = "wheeltec.lua"


def plugin_file():
    """The shipped dissector (a Traversable; ``str()`` of it is a path in every install)."""
    return resources.files(__name__).joinpath(PLUGIN_FILE)


def plugin_text() -> str:
    return plugin_file().read_text(encoding="utf-8")
