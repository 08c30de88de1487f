"""The port picker's list refreshes on hotplug, from a thread of its own."""
from __future__ import annotations

import threading

from assistant.link.hotplug import PortWatcher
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
