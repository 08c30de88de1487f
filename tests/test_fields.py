"""The field tables are the single source of every field's layout, unit and words."""
from __future__ import annotations

import re

import pytest

from assistant.protocol import ALL_SPECS, COMMAND, RECHARGE, ULTRASONIC, UPLINK

CJK = re.compile(r"[\u4e00-\u9fff]")


@pytest.mark.parametrize("spec", ALL_SPECS, ids=lambda s: s.name)
def test_each_table_covers_its_frame_byte_for_byte(spec):
    assert spec.dtype.itemsize == spec.length
    covered = [i for f in spec.fields for i in f.span]
    assert covered == list(range(spec.length))
    bcc_field = spec.fields[-2]
    assert bcc_field.kind == "bcc" and bcc_field.offset == spec.bcc_index == spec.length - 2
    assert spec.fields[0].value == spec.header and spec.fields[-1].value == spec.tail


@pytest.mark.parametrize("spec", ALL_SPECS, ids=lambda s: s.name)
def test_every_field_is_labelled_and_explained_in_both_languages(spec):
    for text in [spec.label, spec.explain] + [t for f in spec.fields for t in (f.label, f.explain)]:
        assert text.en.strip() and text.zh.strip()
        assert CJK.search(text.zh), text.zh
        assert not CJK.search(text.en), text.en


def test_the_frame_layouts_of_protocol_md():
    assert (UPLINK.length, UPLINK.header, UPLINK.tail) == (24, 0x7B, 0x7D)
    assert (RECHARGE.length, RECHARGE.header, RECHARGE.tail) == (8, 0x7C, 0x7F)
    assert (ULTRASONIC.length, ULTRASONIC.header, ULTRASONIC.tail) == (19, 0xFA, 0xFC)
    assert (COMMAND.length, COMMAND.header, COMMAND.tail) == (11, 0x7B, 0x7D)
    assert [f.name for f in UPLINK.exported_fields] == [
        "flag_stop", "vx", "vy", "vz", "ax", "ay", "az", "gx", "gy", "gz", "battery", "bcc"]
    assert [f.name for f in COMMAND.exported_fields] == ["mode", "flag", "vx", "vy", "vz"]
    assert UPLINK.field("battery").kind == "u16"  # unsigned, whatever the firmware declares
    assert (UPLINK.field("ax").divisor, UPLINK.field("gz").divisor) == (1672, 3753)


def test_the_sign_of_z_is_explained_as_the_firmware_uses_it():
    assert "counter-clockwise" in UPLINK.field("vz").explain.en
    assert "逆时针" in UPLINK.field("vz").explain.zh


def test_named_values_read_as_words():
    assert UPLINK.field("flag_stop").meaning(0) == "motors enabled"
    assert UPLINK.field("flag_stop").meaning(1).startswith("stopped")
    assert COMMAND.field("mode").meaning(4, "zh").startswith("RGB")


def test_every_value_field_is_in_exactly_one_group_of_the_line_summary():
    from assistant.protocol.fields import SUMMARY_GROUPS
    for spec in ALL_SPECS:
        for f in spec.value_fields:
            owners = [g.key for g in SUMMARY_GROUPS if f.group in g.groups]
            assert len(owners) == 1, (spec.name, f.name, owners)
