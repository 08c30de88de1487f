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
