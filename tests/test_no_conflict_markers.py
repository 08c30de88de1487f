"""No file of the repository holds a merge's conflict markers: a README once shipped with
both sides of a conflict in it, and nothing else would have said so."""
from __future__ import annotations

import pathlib
import re
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
MARKER = re.compile(rb"^(<{7} |>{7} |={7}$)", re.MULTILINE)


def tracked_text_files() -> list[pathlib.Path]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True,
                             check=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError):
        pytest.skip("not a git checkout (or no git): the tracked files cannot be listed")
    names = [n for n in out.decode("utf-8", "replace").split("\0") if n]
    return [ROOT / n for n in names
            if not n.endswith((".qm", ".png", ".ico", ".wtcap", ".pcap", ".mcap"))]


def test_no_tracked_file_holds_conflict_markers():
    found = []
    for path in tracked_text_files():
        try:
            data = path.read_bytes()
        except OSError:
            continue  # deleted in the work tree, not yet in the index
        if b"\0" in data[:4096]:
            continue  # binary
        for m in MARKER.finditer(data):
            line = data.count(b"\n", 0, m.start()) + 1
            found.append(f"{path.relative_to(ROOT)}:{line}")
    assert not found, "conflict markers left by a merge: " + ", ".join(found)
