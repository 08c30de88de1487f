"""What a person types in the send box becomes exactly the bytes protocol.md says, or a clear
error that points at the mistake.  Expected bytes come from tests/wire.py, never the encoder."""
from __future__ import annotations

import pytest
from wire import MANUAL_COMMAND, STOP_COMMAND, VX02_VZ05_COMMAND, command

from assistant.protocol.compose import (ComposeError, LineEnding, SendEntry, SendMode,
                                        byte_columns, compose, compose_frame, compose_hex,
                                        compose_text)

MANUAL_BODY = "7B 00 00 00 64 00 00 00 00"  # the manual's example without BCC and tail


# -- frame mode -----------------------------------------------------------------------------

def test_the_manuals_nine_bytes_get_their_bcc_and_tail():
    comp = compose_frame(MANUAL_BODY)
    assert comp.data == bytes.fromhex("7B 00 00 00 64 00 00 00 00 1F 7D")
    assert comp.data == MANUAL_COMMAND
    assert list(comp.added) == [9, 10]
    assert "0x1F" in comp.note and "appended" in comp.note


def test_a_composed_frame_is_explained_in_si_units():
    comp = compose_frame(MANUAL_BODY)
    assert comp.values == {"mode": 0, "flag": 0, "vx": 0.1, "vy": 0.0, "vz": 0.0}
    text = comp.describe()
    assert text.startswith("vx 0.100 m/s, vy 0.000 m/s, vz 0.000 rad/s")
    assert "mode 0 (velocity control)" in text
    assert "速度控制" in comp.describe("zh")


@pytest.mark.parametrize("frame", [MANUAL_COMMAND, STOP_COMMAND, VX02_VZ05_COMMAND,
                                   command(vx=-123, vy=45, vz=-500, mode=3, flag=1)])
def test_the_first_nine_bytes_of_any_frame_compose_to_that_frame(frame):
    assert compose_frame(frame[:9].hex(" ")).data == frame


def test_the_whole_frame_is_accepted_as_typed_and_nothing_is_added():
    comp = compose_frame("7B 00 00 00 64 00 00 00 00 1F 7D")
    assert comp.data == MANUAL_COMMAND
    assert len(comp.added) == 0
    assert "checked" in comp.note
    assert comp.values["vx"] == pytest.approx(0.1)


def test_a_wrong_typed_bcc_names_the_right_one_and_its_column():
    text = "7B 00 00 00 64 00 00 00 00 20 7D"
    with pytest.raises(ComposeError) as e:
        compose_frame(text)
    assert "0x1F" in e.value.message and "0x20" in e.value.message
    assert e.value.column == text.index("20 7D") + 1 == 28
    assert e.value.width == 2


def test_a_wrong_tail_is_refused_at_its_column():
    text = "7B 00 00 00 64 00 00 00 00 1F 7E"
    with pytest.raises(ComposeError, match="tail must be 7D") as e:
        compose_frame(text)
    assert e.value.column == 31


@pytest.mark.parametrize("text, column", [("7B 00 0", 7), ("7B 7G", 5), ("7B 00 00 00 6G", 14),
                                          ("0x 7B", 1)])
def test_hex_mistakes_carry_their_column(text, column):
    with pytest.raises(ComposeError) as e:
        compose_frame(text)
    assert e.value.column == column
    assert f"column {column}" in e.value.message


def test_a_wrong_character_is_marked_alone_and_odd_digits_as_a_whole_token():
    with pytest.raises(ComposeError) as bad_char:
        compose_frame("7B 7G00")
    assert (bad_char.value.column, bad_char.value.width) == (5, 1)
    with pytest.raises(ComposeError) as odd:
        compose_frame("7B 000 00")
    assert (odd.value.column, odd.value.width) == (4, 3)


@pytest.mark.parametrize("n", [1, 7, 8, 10, 12])
def test_a_frame_of_another_length_says_what_is_expected(n):
    text = " ".join(["7B"] + ["00"] * (n - 1))
    with pytest.raises(ComposeError) as e:
        compose_frame(text)
    assert e.value.message == (f"a command frame is 9 bytes before its BCC (or 11 with BCC and "
                               f"tail); you typed {n}")
    assert e.value.column is None


def test_a_frame_must_start_with_7b():
    with pytest.raises(ComposeError, match="starts with 7B; you typed 7C") as e:
        compose_frame("  7C 00 00 00 64 00 00 00 00")
    assert e.value.column == 3


def test_the_separators_parse_hex_accepts_are_accepted():
    assert compose_frame("0x7b,0x00\u300000 00 64 00,00 00 00").data == MANUAL_COMMAND
    assert compose_frame("7B0000006400000000").data == MANUAL_COMMAND


@pytest.mark.parametrize("text", ["", "   ", "\u3000"])
def test_nothing_typed_is_empty_not_an_error(text):
    for mode in (SendMode.FRAME, SendMode.HEX, SendMode.TEXT):
        if mode is SendMode.TEXT and text:
            continue  # spaces are text
        comp = compose(SendEntry(mode, text))
        assert comp.empty and comp.data == b"" and comp.note == ""


def test_byte_columns_point_at_each_bytes_first_digit():
    assert byte_columns("7B 0x00,1F2E") == [1, 6, 9, 11]


# -- raw hex mode ---------------------------------------------------------------------------

def test_raw_hex_is_sent_exactly_as_typed():
    assert compose_hex("01 02 FF").data == b"\x01\x02\xff"
    assert compose_hex("7B 00").data == b"\x7b\x00"  # a frame that is not one: still sent


def test_raw_hex_keeps_a_deliberately_broken_frame_and_warns():
    broken = command(vx=100, bcc_delta=0x3F)
    comp = compose_hex(broken.hex(" "))
    assert comp.data == broken
    assert comp.values is None
    assert "0x1F" in comp.note and "drop" in comp.note


def test_raw_hex_explains_a_valid_frame():
    assert compose_hex(STOP_COMMAND.hex()).describe().startswith("vx 0.000 m/s")


def test_raw_hex_mistakes_carry_their_column():
    with pytest.raises(ComposeError) as e:
        compose_hex("01 0Z")
    assert e.value.column == 5


# -- text mode ------------------------------------------------------------------------------

@pytest.mark.parametrize("ending, tail", [(LineEnding.NONE, b""), (LineEnding.LF, b"\n"),
                                          (LineEnding.CR, b"\r"), (LineEnding.CRLF, b"\r\n")])
def test_text_gets_its_line_ending(ending, tail):
    comp = compose_text("AT+RST", ending)
    assert comp.data == b"AT+RST" + tail
    assert list(comp.added) == list(range(6, 6 + len(tail)))


def test_chinese_text_in_gbk_and_utf8():
    assert compose_text("你好", LineEnding.NONE, "gbk").data == b"\xc4\xe3\xba\xc3"
    assert compose_text("你好", LineEnding.LF, "utf-8").data == b"\xe4\xbd\xa0\xe5\xa5\xbd\n"


def test_a_character_gbk_cannot_write_is_named_with_its_column():
    with pytest.raises(ComposeError) as e:
        compose_text("ok 😀", LineEnding.NONE, "gbk")
    assert "U+1F600" in e.value.message and "GBK" in e.value.message
    assert e.value.column == 4


def test_an_empty_line_with_an_ending_is_a_line_ending_to_send():
    assert compose_text("", LineEnding.CRLF).data == b"\r\n"
    assert compose_text("", LineEnding.NONE).empty


# -- entries, as kept in settings -------------------------------------------------------------

def test_an_entry_survives_its_plain_string_form():
    entry = SendEntry(SendMode.TEXT, "你好, 7B", LineEnding.CRLF, "gbk")
    strings = entry.to_strings()
    assert all(isinstance(v, str) for v in strings.values())
    assert SendEntry.from_strings(strings) == entry


@pytest.mark.parametrize("bad", [{}, {"mode": "morse"}, {"mode": "text", "ending": "lfcr"},
                                 {"mode": "text", "encoding": "latin-1"}])
def test_a_mangled_entry_is_refused(bad):
    with pytest.raises(ValueError):
        SendEntry.from_strings(bad)


def test_the_chinese_meaning_of_a_frame_is_all_chinese():
    # "mode 0 (速度控制)" was the send pane's preview in Chinese: English names, Chinese values
    text = compose_frame(MANUAL_BODY).describe("zh")
    assert text == "X 轴速度 0.100 m/s，Y 轴速度 0.000 m/s，Z 轴速度 0.000 rad/s，模式 0（速度控制），标志 0"
    words = text.replace("rad/s", "").replace("m/s", "")
    assert not any(w in words for w in ("vx", "vy", "vz", "mode", "flag", "("))
