"""The port list shows the USB serial ports pyserial's Linux list misses (WCH's own drivers'
``ttyCH343USB*``, ``ttyCH9344USB*``, ...), with their identity from sysfs, chassis marked."""
from __future__ import annotations

import json
import sys
from types import SimpleNamespace

import pytest
from fake_sysfs import FakeSysfs

from assistant.link import sysfs
from assistant.link.ports import CONTROLLER_LINK, find_again, list_ports, missed_ports

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="sysfs is Linux's")


def _pyserial(device, vid=None, pid=None):
    return SimpleNamespace(device=device, vid=vid, pid=pid, serial_number=None, location=None,
                           description="n/a", manufacturer=None)


@pytest.fixture
def tree(tmp_path):
    return FakeSysfs(tmp_path)


@linux_only
def test_a_ch9102_under_wchs_ch343ser_driver_is_listed_as_likely_chassis(tree):
    tree.add_adapter(0x1A86, 0x55D4, socket="1-2", driver="usb_ch343", tty="ttyCH343USB0",
                     serial="5434012345", product="USB Single Serial")
    tree.add_adapter(0x1A86, 0x7523, socket="1-3", driver="ch341", tty="ttyUSB0")
    # pyserial saw only the ttyUSB0 (and a built-in ttyS0)
    ports = list_ports(lambda: [_pyserial("/dev/ttyS0"),
                                _pyserial(str(tree.dev / "ttyUSB0"), 0x1A86, 0x7523)],
                       sysfs=str(tree.root), dev=str(tree.dev))
    devices = [p.device for p in ports if p.device != CONTROLLER_LINK]
    ch343 = str(tree.dev / "ttyCH343USB0")
    assert devices == [ch343, str(tree.dev / "ttyUSB0"), "/dev/ttyS0"]
    port = ports[0]
    assert port.likely_chassis and port.adapter == "CH9102"
    assert (port.usb.vid, port.usb.pid, port.usb.serial_number, port.usb.location) == \
        (0x1A86, 0x55D4, "5434012345", "1-2")
    assert port.description == "USB Single Serial" and port.manufacturer == "wch.cn"
    assert "likely chassis: CH9102" in port.label() and "5434012345" in port.label()
    # and the same adapter is found again by its identity, as a pyserial port would be
    assert find_again(port.usb, ports) == ch343


@linux_only
def test_every_wch_driver_name_is_picked_up_and_pyserials_own_are_not_listed_twice(tree):
    tree.add_adapter(0x1A86, 0xE018, socket="1-1", driver="usb_ch9344", tty="ttyCH9344USB0")
    tree.add_adapter(0x1A86, 0xE018, socket="1-2", driver="usb_ch9344", tty="ttyWCHUSB0")
    tree.add_adapter(0x1A86, 0x7523, socket="1-3", driver="usb_ch341", tty="ttyCH341USB0")
    tree.add_adapter(0x1A86, 0x55D3, socket="1-4", driver="cdc_acm", tty="ttyACM0")
    names = sorted(p.device.rsplit("/", 1)[1] for p in missed_ports(str(tree.root), str(tree.dev)))
    assert names == ["ttyCH341USB0", "ttyCH9344USB0", "ttyWCHUSB0"]  # ttyACM0 is pyserial's
    assert [sysfs.wch_driver_of(n) for n in names] == ["ch341ser", "ch9344ser", "ch9344ser"]
    # a name pyserial lists already is not added again
    acm = str(tree.dev / "ttyACM0")
    listed = list_ports(lambda: [_pyserial(acm, 0x1A86, 0x55D3)], sysfs=str(tree.root),
                        dev=str(tree.dev))
    assert [p.device for p in listed].count(acm) == 1
    ch341 = next(p for p in listed if p.device.endswith("ttyCH341USB0"))
    assert ch341.adapter == "CH340"


@linux_only
def test_a_tty_the_kernel_has_but_udev_made_no_node_for_is_not_offered(tree):
    tree.add_adapter(0x1A86, 0x55D4, driver="usb_ch343", tty="ttyCH343USB0", node=False)
    assert missed_ports(str(tree.root), str(tree.dev)) == []


@linux_only
def test_sysfs_names_the_driver_bound_to_each_interface_and_the_ttys(tree):
    tree.add_adapter(0x1A86, 0x7523, socket="3-1", driver="ch341", tty="ttyUSB0")
    tree.add_adapter(0x1A86, 0x7523, socket="3-2", driver="usbfs")  # brltty took it
    tree.add_adapter(0x10C4, 0xEA60, socket="3-3")  # no driver at all
    by_name = {d.name: d for d in sysfs.usb_devices(str(tree.root))}
    assert by_name["3-1"].drivers == ("ch341",)
    assert [(t.name, t.interface, t.driver) for t in by_name["3-1"].ttys] == \
        [("ttyUSB0", "3-1:1.0", "ch341")]
    assert by_name["3-2"].drivers == ("usbfs",) and by_name["3-2"].ttys == ()
    assert by_name["3-3"].interfaces == (("3-3:1.0", None),)
    assert by_name["usb1"].vid == 0x1D6B  # the root hub is a USB device too


def test_the_ports_command_json_carries_a_missed_ports_identity(tree, monkeypatch):
    if not sys.platform.startswith("linux"):
        pytest.skip("sysfs is Linux's")
    import io

    import assistant.link
    from assistant.cli import main
    tree.add_adapter(0x1A86, 0x55D4, driver="usb_ch343", tty="ttyCH343USB0", serial="77")
    monkeypatch.setattr(assistant.link, "list_ports", lambda: list_ports(
        lambda: [], sysfs=str(tree.root), dev=str(tree.dev)))
    out = io.StringIO()
    assert main(["ports", "--json"], out=out) == 0
    rows = [json.loads(line) for line in out.getvalue().splitlines()]
    row = next(r for r in rows if r["device"].endswith("ttyCH343USB0"))
    assert (row["vid"], row["pid"], row["serial_number"], row["adapter"], row["likely_chassis"]) \
        == (0x1A86, 0x55D4, "77", "CH9102", True)
