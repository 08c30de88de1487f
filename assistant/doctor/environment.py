"""Everything the port doctor looks at, in one value: where sysfs, /proc and /dev are, who the
user is and which groups they have now and at their next login, how to read the kernel log,
list the COM ports, stat a node and find a port's holder.  ``system()`` is this machine; a
test builds one with a fake tree under a temporary directory and fake lists.

Qt-free; POSIX-only modules (grp, pwd) are imported where they are used.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from typing import Callable, Iterable

from ..link.exclusive import Holder, holders_of
from ..link.ports import CONTROLLER_LINK
from ..link.sysfs import SYSFS

# Where udev reads rules from, in the order it prefers a file of the same name.
RULES_DIRS = ("/etc/udev/rules.d", "/run/udev/rules.d", "/usr/lib/udev/rules.d",
              "/lib/udev/rules.d")
KERNEL_LOG_LINES = 5000  # the newest lines of this boot's kernel log that are read
KERNEL_LOG_TIMEOUT_S = 5.0


@dataclass(frozen=True)
class PnpDevice:
    """A USB device Windows' Plug and Play knows of (SetupAPI), whether or not a driver
    took it: a chassis whose driver is missing shows here and nowhere else."""
    vid: int
    pid: int
    name: str
    problem: int = 0  # its CM_PROB_* code; 28: no driver installed


def _never() -> list:
    return []


@dataclass(frozen=True)
class Environment:
    platform: str = sys.platform
    sysfs: str = SYSFS
    proc: str = "/proc"
    dev: str = "/dev"
    rules_dirs: tuple[str, ...] = RULES_DIRS
    controller_link: str = CONTROLLER_LINK
    lock_dirs: tuple[str, ...] | None = None  # None: the usual UUCP lock directories
    uid: int = 0
    user: str = "$USER"
    session_groups: frozenset[int] = frozenset()  # what this login session has (os.getgroups)
    login_groups: frozenset[int] | None = None  # what the next login gets; None: unknown
    group_name: Callable[[int], str] = str
    stat: Callable[[str], os.stat_result] = os.stat
    kernel_log: Callable[[], list[str] | None] = _never  # None: not readable here
    comports: Callable[[], Iterable] = _never  # pyserial's list_ports.comports
    pnp_devices: Callable[[], list[PnpDevice]] = _never  # Windows only
    holders: Callable[[str], list[Holder]] | None = None  # None: holders_of with proc above
    self_pid: int = field(default_factory=os.getpid)

    def holders_of(self, device: str) -> list[Holder]:
        if self.holders is not None:
            return self.holders(device)
        return holders_of(device, proc=self.proc, lock_dirs=self.lock_dirs)


def system() -> Environment:
    """This machine as it is now."""
    from serial.tools import list_ports
    if sys.platform == "win32":
        return Environment(platform=sys.platform, comports=list_ports.comports,
                           pnp_devices=windows_pnp_devices, user=_user())
    user = _user()
    uid = os.getuid() if hasattr(os, "getuid") else 0
    session = set(os.getgroups()) if hasattr(os, "getgroups") else set()
    if hasattr(os, "getgid"):
        session.add(os.getgid())
    return Environment(platform=sys.platform, uid=uid, user=user,
                       session_groups=frozenset(session), login_groups=_login_groups(user),
                       group_name=_group_name, kernel_log=read_kernel_log,
                       comports=list_ports.comports)


def _user() -> str:
    try:
        import pwd
        return pwd.getpwuid(os.getuid()).pw_name
    except (ImportError, KeyError, AttributeError):
        return os.environ.get("USER") or os.environ.get("USERNAME") or "$USER"


def _login_groups(user: str) -> frozenset[int] | None:
    """The groups the login database gives ``user`` (what a new login session would have),
    or None when it cannot say (no such user there: a container's made-up uid)."""
    try:
        import pwd
        entry = pwd.getpwnam(user)
        return frozenset(os.getgrouplist(user, entry.pw_gid))
    except (ImportError, KeyError, AttributeError, OSError):
        return None


def _group_name(gid: int) -> str:
    try:
        import grp
        return grp.getgrgid(gid).gr_name
    except (ImportError, KeyError):
        return str(gid)


def read_kernel_log() -> list[str] | None:
    """This boot's kernel log, newest lines last: ``journalctl -k``, else ``dmesg``; None when
    neither can be read here (not installed, no journal, not allowed: kernel.dmesg_restrict)."""
    commands = (["journalctl", "-k", "-b", "-o", "cat", "--no-pager", "-q",
                 "-n", str(KERNEL_LOG_LINES)], ["dmesg"])
    for argv in commands:
        if shutil.which(argv[0]) is None:
            continue
        try:
            done = subprocess.run(argv, capture_output=True, timeout=KERNEL_LOG_TIMEOUT_S,
                                  stdin=subprocess.DEVNULL)
        except (OSError, subprocess.SubprocessError):
            continue
        lines = done.stdout.decode("utf-8", "replace").splitlines()
        # journalctl says "-- No entries --" when there is no journal to read
        lines = [line for line in lines if line and not line.startswith("-- ")]
        if done.returncode == 0 and lines:
            return lines[-KERNEL_LOG_LINES:]
    return None


def windows_pnp_devices() -> list[PnpDevice]:
    """Every USB device present, from SetupAPI, with its problem code; [] when SetupAPI cannot
    be asked (not Windows, or Wine, which lists none)."""
    try:
        from ._windows_pnp import present_usb_devices
        return present_usb_devices()
    except Exception:  # noqa: BLE001 - this list only sharpens the advice; never fail on it
        return []
