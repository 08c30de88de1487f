"""Whether this machine can make symbolic links, and if not why: the reason of the tests'
skips.  Windows makes them only with a privilege (Developer Mode, or as an administrator);
Wine 8's CreateSymbolicLink reports success and makes nothing (os.symlink returns, and the
link is not there: seen under tools/windows/check.sh)."""
from __future__ import annotations

import os
import tempfile

import pytest


def _why_not() -> str | None:
    """None when a symbolic link can be made and followed here; else the reason, one line."""
    if not hasattr(os, "symlink"):
        return "this Python has no os.symlink"
    with tempfile.TemporaryDirectory() as folder:
        target, link = os.path.join(folder, "target"), os.path.join(folder, "link")
        with open(target, "wb"):
            pass
        try:
            os.symlink(target, link)
        except OSError as e:  # Windows without the privilege: WinError 1314
            return f"symbolic links cannot be made here: {e}"
        try:
            followed = os.path.islink(link) and os.path.samefile(link, target)
        except OSError:
            followed = False
        if not followed:
            return ("symbolic links cannot be made here: os.symlink returned and made none "
                    "(Wine 8's CreateSymbolicLink)")
    return None


WHY_NOT = _why_not()
needs_symlinks = pytest.mark.skipif(WHY_NOT is not None, reason=WHY_NOT or "")
