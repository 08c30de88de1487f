"""The Chinese README is the whole README (issue 21, point 6): README.zh-CN.md has a section
for each of README.md's, in the same order, and each says the same things: every inline code
span (a command, an option, a file, a field) and every figure of the English section is in the
Chinese one (large figures may be said in 万: 1.73 M is 173 万).  The same holds for the
performance notes in docs/ and their Chinese page."""
from __future__ import annotations

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
# What the Chinese says in its own words: the folder names a Chinese desktop shows, and the
# placeholders of a message (<why>, MODEL, SECONDS) written in Chinese.
SAID_IN_CHINESE = {"`Documents/WHEELTEC captures`", "`Documents/WHEELTEC verify`",
                   "`INCOMPLETE: … the run did not finish: <why>`", "`start=SECONDS`",
                   "`\"sim MODEL\"`", "`WHEELTEC_STARTUP_PROBE=<file>`"}


def sections(text: str) -> list[str]:
    return re.split(r"\n(?=#{1,4} )", text)


def facts(section: str) -> set[str]:
    """Inline code spans and figures, outside the code blocks (those are compared whole by
    test_platform's test of the commands)."""
    prose = re.sub(r"```.*?```", "", section, flags=re.S)
    prose = re.sub(r"[ \t]*\n[ \t]*", " ", prose)  # a span wrapped over two lines is one
    return (set(re.findall(r"`[^`\n]+`", prose))
            | set(re.findall(r"(?<![\w.])\d+(?:[.,]\d+)*(?![\w.])", prose)))


def in_wan(figure: str) -> set[str]:
    """1.73 (M) -> 173 万, 660 (k) -> 66 万: how a Chinese text may write a large figure."""
    try:
        x = float(figure.replace(",", ""))
    except ValueError:
        return set()
    out = set()
    for scale in (1e6, 1e3):  # the English figure in M or in k
        wan = x * scale / 1e4
        out.add(f"{wan:g} 万")
    return out


@pytest.mark.parametrize("en, zh", [("README.md", "README.zh-CN.md"),
                                    ("docs/performance.md", "docs/performance.zh-CN.md")])
def test_every_section_of_the_english_is_in_the_chinese(en, zh):
    english = sections((ROOT / en).read_text(encoding="utf-8"))
    chinese = sections((ROOT / zh).read_text(encoding="utf-8"))
    assert len(chinese) == len(english), (
        [s.splitlines()[0] for s in english], [s.splitlines()[0] for s in chinese])
    missing = {}
    for e, z in zip(english, chinese):
        lost = sorted(f for f in facts(e) - SAID_IN_CHINESE
                      if f not in z and not any(w in z for w in in_wan(f)))
        if lost:
            missing[e.splitlines()[0]] = lost
    assert not missing, missing
