"""The WHEELTEC serial protocol, free of Qt: field tables, codec, hex text and stream parser."""
from .codec import (STOP_FRAME, ProtocolError, battery_percent, bcc, check_frame, decode,
                    encode, encode_command, raw_values)
from .fields import (ALL_SPECS, COMMAND, COMMAND_VARIANTS, DOWNLINK_SPECS, RECHARGE, ULTRASONIC,
                     UPLINK, UPLINK_SPECS, Field, FrameSpec, Text, command_spec, decoding_spec,
                     spec_by_name)
from .hextext import HexError, format_hex, parse_hex
from .parser import BadChecksum, Event, Frame, FrameBlock, ParseBatch, Stray, StreamParser

__all__ = [
    "ALL_SPECS", "COMMAND", "COMMAND_VARIANTS", "DOWNLINK_SPECS", "RECHARGE", "ULTRASONIC", "UPLINK", "UPLINK_SPECS",
    "STOP_FRAME", "BadChecksum", "Event", "Field", "Frame", "FrameBlock", "FrameSpec", "HexError",
    "ParseBatch", "ProtocolError", "Stray", "StreamParser", "Text", "battery_percent", "bcc",
    "check_frame", "command_spec", "decode", "decoding_spec", "encode", "encode_command", "format_hex", "parse_hex", "raw_values",
    "spec_by_name",
]
