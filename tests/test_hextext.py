"""Hex text as people type it; mistakes are named with their position."""
from __future__ import annotations

import pytest
from hypothesis import given, strategies as st

from assistant.protocol import HexError, format_hex, parse_hex


@pytest.mark.parametrize("text", [
    "7B 00 9B", "7b,00,9b", "0x7B 0x00 0x9B", "7B009B", "  7B\t00\n9B\r\n", "0x7B,0x00, 0x9B",
    "7B00 9b",
])
def test_the_usual_spellings(text):
    assert parse_hex(text) == b"\x7b\x00\x9b"


def test_empty_text_is_no_bytes():
    assert parse_hex("") == b"" and parse_hex(" ,\n") == b""


@pytest.mark.parametrize("text, words, column", [
    ("7B 0", "odd number of hex digits", 4),
    ("7B 0G", "'G' at column 5 is not a hex digit", 5),
    ("7B 0x", "'0x' at column 4 has no digits", 4),
    ("7B 00x7B", "'x' at column 6", 6),
    ("7B\n00 9Z", "line 2, column 5", 8),
    ("7B；00", "not a hex digit", 3),
])
def test_mistakes_are_named_where_they_are(text, words, column):
    with pytest.raises(HexError) as err:
        parse_hex(text)
    assert words in str(err.value) and err.value.column == column


@given(st.binary(max_size=200), st.sampled_from([" ", ",", ", ", "\n", ""]), st.booleans())
def test_format_and_parse_round_trip(data, sep, prefix):
    text = sep.join(("0x" if prefix else "") + f"{b:02x}" for b in data) if sep else data.hex()
    assert parse_hex(text) == data
    assert parse_hex(format_hex(data)) == data


def test_format_is_spaced_upper_case():
    assert format_hex(bytes([0x7B, 0x0A, 0xFF])) == "7B 0A FF"


def test_an_ideographic_space_from_a_chinese_keyboard_separates_too():
    assert parse_hex("7B\u300000\u30009B") == b"\x7b\x00\x9b"


@given(st.text(alphabet="0123456789abcdefABCDEFxXg ,\t\n\u3000", max_size=60))
def test_the_fast_path_accepts_and_refuses_exactly_what_the_token_walk_does(text):
    from assistant.protocol.hextext import parse_hex_tokens
    try:
        expected = parse_hex_tokens(text)
    except HexError:
        expected = None
    try:
        got = parse_hex(text)
    except HexError:
        got = None
    assert got == expected


PANE_LINES = """12:00:01.250 RX 7B 00 00 9B 00 00 FF DF 00 60 00 0C 40 A8 FF FD 00 06 00 1E 5B 87 82 7D  flag_stop 0  vx 0.155 m/s  battery 23.431 V
12:00:01.260 TX 7B 00 00 00 64 00 00 00 00 1F 7D  mode 0  flag 0  vx 0.100 m/s
12:00:01.270 ?? 68 69 0D 0A                                                                                            |hi..|
12:00:01.280 -- link lost for 2.5 s --
RX 7D
"""


def test_lines_copied_from_the_traffic_pane_give_their_bytes_only():
    manual = bytes.fromhex("7B 00 00 9B 00 00 FF DF 00 60 00 0C 40 A8 FF FD 00 06 00 1E 5B 87 82 7D")
    command = bytes.fromhex("7B 00 00 00 64 00 00 00 00 1F 7D")
    assert parse_hex(PANE_LINES) == manual + command + b"hi\r\n\x7d"
    assert parse_hex(PANE_LINES, ("RX", "??")) == manual + b"hi\r\n\x7d"
    assert parse_hex(PANE_LINES, ("TX",)) == command


def test_a_mistake_in_a_copied_line_is_named_where_it_is():
    with pytest.raises(HexError) as err:
        parse_hex("12:00:01.250 RX 7B 0G  vx 0.1 m/s\n7B 00")
    assert "'G' at line 1, column 21" in str(err.value) and err.value.column == 21
    with pytest.raises(HexError):
        parse_hex("RXX 7B")  # not a tag: no line of the pane
