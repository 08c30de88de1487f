"""The port picker's list refreshes on hotplug, from a thread of its own."""
from __future__ import annotations

import os
import threading

import pytest

from assistant.ui.hotplug import PortWatcher
from assistant.link.ports import PortInfo, UsbIdentity


def test_plugging_and_unplugging_an_adapter_changes_the_list_once_each(qtbot):
    lock = threading.Lock()
    present = [PortInfo("/dev/ttyS0")]
    scans = []

    def scan():
        scans.append(threading.current_thread())
        with lock:
            return list(present)

    watcher = PortWatcher(scan=scan, interval_ms=20)
    seen = []
    watcher.ports_changed.connect(lambda ports: seen.append([p.device for p in ports]))
    try:
        with qtbot.waitSignal(watcher.ports_changed, timeout=3000):
            watcher.start()
        with lock:
            present.append(PortInfo("/dev/ttyUSB0", "USB Single Serial",
                                    UsbIdentity(0x1A86, 0x55D4, "5434")))
        qtbot.waitUntil(lambda: len(seen) == 2, timeout=3000)
        assert watcher.ports[-1].likely_chassis
        qtbot.wait(100)  # several polls with nothing new: no signal
        assert len(seen) == 2
        with lock:
            present.pop()
        qtbot.waitUntil(lambda: len(seen) == 3, timeout=3000)
    finally:
        watcher.stop()
    assert seen == [["/dev/ttyS0"], ["/dev/ttyS0", "/dev/ttyUSB0"], ["/dev/ttyS0"]]
    assert threading.main_thread() not in scans  # never on the GUI thread


def test_a_failing_scan_is_reported_not_raised(qtbot):
    def scan():
        raise OSError("the driver fell over")

    watcher = PortWatcher(scan=scan, interval_ms=50)
    try:
        with qtbot.waitSignal(watcher.error, timeout=3000) as blocker:
            watcher.start()
    finally:
        watcher.stop()
    assert "driver fell over" in blocker.args[0]


def test_the_list_is_scanned_only_when_where_ports_appear_changed(qtbot):
    """A poll looks at the stamp first; a scan (1.4 ms of pyserial's work) runs only when it
    changed, or once FULL_SCAN_S has passed, and a change is still seen at the next poll."""
    from assistant.ui import hotplug

    lock = threading.Lock()
    state = {"stamp": 1, "now": 0.0, "scans": 0, "present": [PortInfo("/dev/ttyS0")]}

    def scan():
        with lock:
            state["scans"] += 1
            return list(state["present"])

    def stamp():
        with lock:
            return state["stamp"]

    def clock():
        with lock:
            return state["now"]

    watcher = PortWatcher(scan=scan, interval_ms=10, stamp=stamp, clock=clock)
    seen = []
    watcher.ports_changed.connect(lambda ports: seen.append([p.device for p in ports]))
    try:
        with qtbot.waitSignal(watcher.ports_changed, timeout=3000):
            watcher.start()
        qtbot.wait(150)  # many polls, the stamp still
        assert state["scans"] == 1
        with lock:  # an adapter plugged in: its node changes the stamp
            state["present"].append(PortInfo("/dev/ttyUSB0"))
            state["stamp"] = 2
        qtbot.waitUntil(lambda: len(seen) == 2, timeout=3000)
        assert state["scans"] == 2
        with lock:  # nothing changed where it looks, but the full-scan time has come
            state["now"] = hotplug.FULL_SCAN_S + 1
        qtbot.waitUntil(lambda: state["scans"] == 3, timeout=3000)
        qtbot.wait(100)
        assert state["scans"] == 3
    finally:
        watcher.stop()
    assert seen == [["/dev/ttyS0"], ["/dev/ttyS0", "/dev/ttyUSB0"]]


def test_pyserials_scan_on_linux_is_stamped_by_dev_any_other_scan_is_not(monkeypatch):
    from assistant.ui import hotplug
    from assistant.link.ports import list_ports

    monkeypatch.setattr(hotplug.sys, "platform", "linux")
    assert PortWatcher()._poller._stamp is hotplug.dev_stamp
    assert PortWatcher(scan=list_ports)._poller._stamp is hotplug.dev_stamp
    assert PortWatcher(scan=lambda: [])._poller._stamp is None  # a test's or a tool's scan
    monkeypatch.setattr(hotplug.sys, "platform", "win32")
    assert PortWatcher()._poller._stamp is None


@pytest.mark.skipif(os.name != "posix", reason="/dev and its symbolic links are POSIX (Windows has no dev_stamp)")
def test_dev_stamp_changes_when_a_node_comes_and_goes(tmp_path, monkeypatch):
    """What dev_stamp relies on: a directory's mtime moves when an entry is added or removed
    (the real /dev is not touched: the same stat on a directory of the test's)."""
    import os

    from assistant.ui import hotplug

    real_stat = os.stat
    # (os.stat itself is patched, which pathlib and pytest call too: pass their arguments on)
    monkeypatch.setattr(hotplug.os, "stat", lambda path, *args, **kwargs: real_stat(
        str(tmp_path) if path == "/dev" else path, *args, **kwargs))
    node = tmp_path / "ttyUSB0"
    os.utime(tmp_path, ns=(0, 0))  # an old mtime, so the change shows at any clock resolution
    before = hotplug.dev_stamp()
    node.symlink_to("/dev/null")
    plugged = hotplug.dev_stamp()
    assert plugged != before
    os.utime(tmp_path, ns=(0, 0))
    before = hotplug.dev_stamp()
    node.unlink()
    assert hotplug.dev_stamp() != before
