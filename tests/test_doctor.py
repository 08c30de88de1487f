"""The port doctor finds each cause of "no port / cannot open it" on a fake machine (a sysfs
tree, /proc, /dev and udev rules under a temporary directory, made-up groups, a kernel log,
a Windows port list) and names the one fix; exit 0 only when a chassis port can be opened."""
from __future__ import annotations

import io
import json
import os
from types import SimpleNamespace

import pytest
from fake_sysfs import ALICE, DIALOUT, Machine

import assistant.doctor
from assistant.cli import main
from assistant.doctor import NOTE, OK, PROBLEM, Environment, examine
from assistant.doctor.environment import PnpDevice
from assistant.doctor.render import render_text, user_language

BRLTTY_LOG = ["usb 1-1: new full-speed USB device number 5 using xhci_hcd",
              "ch341 1-1:1.0: ch341-uart converter detected",
              "usb 1-1: ch341-uart converter now attached to ttyUSB0",
              "usb 1-1: usbfs: interface 0 claimed by ch341 while 'brltty' sets config #1",
              "ch341-uart ttyUSB0: ch341-uart converter now disconnected from ttyUSB0"]


linux_fake = pytest.mark.skipif(os.name != "posix", reason="the fake tree uses symlinks")


@pytest.fixture
def machine(tmp_path):
    return Machine(tmp_path)


def _only(report, cause, level=None):
    found = [f for f in report.findings if f.cause == cause and (level is None or f.level == level)]
    assert len(found) == 1, [(f.cause, f.level, f.said.en) for f in report.findings]
    return found[0]


# -- Linux -------------------------------------------------------------------------------------

@linux_fake
def test_a_chassis_port_that_opens_is_exit_0_and_says_what_it_saw(machine):
    machine.sysfs.add_adapter(0x1A86, 0x55D4, socket="1-2", driver="cdc_acm", tty="ttyACM0",
                              serial="54340123")
    report = examine(machine.env())
    node = machine.node("ttyACM0")
    assert report.usable == (node,) and report.exit_status == 0
    usb = _only(report, "usb", OK)
    assert "CH9102" in usb.said.en and "cdc_acm" in usb.said.en and node in usb.said.en
    assert usb.facts["usb"] == "1-2" and usb.facts["serial_number"] == "54340123"
    assert _only(report, "permission").level == OK
    assert not report.problems


@linux_fake
def test_brltty_holding_a_ch340_is_named_from_its_process_and_the_kernel_log(machine):
    machine.sysfs.add_adapter(0x1A86, 0x7523, socket="1-1", driver="usbfs")  # no tty left
    machine.process(812, "brltty", ["/usr/bin/brltty", "--no-daemon"])
    machine.log = BRLTTY_LOG
    report = examine(machine.env())
    finding = _only(report, "brltty", PROBLEM)
    assert "PID 812" in finding.said.en and "CH340" in finding.said.en and "1-1" in finding.said.en
    assert "sudo apt remove brltty" in finding.fix.en and "sudo apt remove brltty" in finding.fix.zh
    assert finding.facts["claimed_in_kernel_log"] == {"1-1": "ch341"}
    assert report.exit_status == 1 and report.usable == ()
    assert not [f for f in report.findings if f.cause == "driver"]  # not "load the driver"


@linux_fake
def test_brltty_is_still_found_when_the_kernel_log_cannot_be_read(machine):
    machine.sysfs.add_adapter(0x10C4, 0xEA60, socket="2-1")  # unbound after brltty's grab
    machine.process(900, "brltty")
    machine.log = None  # no journalctl, or not allowed to read it
    report = examine(machine.env())
    finding = _only(report, "brltty", PROBLEM)
    assert "CP2102" in finding.said.en and finding.facts["kernel_log_readable"] is False


@linux_fake
def test_brltty_in_the_kernel_log_while_the_port_is_back_is_a_warning_not_a_blocker(machine):
    machine.sysfs.add_adapter(0x1A86, 0x7523, socket="1-1", driver="ch341", tty="ttyUSB0")
    machine.log = BRLTTY_LOG  # brltty grabbed it earlier; it has since gone
    report = examine(machine.env())
    assert _only(report, "brltty").level == NOTE
    assert report.exit_status == 0


@linux_fake
def test_an_adapter_no_driver_took_is_told_which_driver_to_load(machine):
    machine.sysfs.add_adapter(0x10C4, 0xEA60, socket="2-1")
    report = examine(machine.env())
    finding = _only(report, "driver", PROBLEM)
    assert finding.fix.en.startswith("Load the driver: sudo modprobe cp210x")
    assert report.exit_status == 1


@linux_fake
def test_a_ch9102_under_wchs_driver_is_found_by_its_ch343_name(machine):
    machine.sysfs.add_adapter(0x1A86, 0x55D4, driver="usb_ch343", tty="ttyCH343USB0")
    report = examine(machine.env())
    node = machine.node("ttyCH343USB0")
    assert report.usable == (node,)
    note = _only(report, "listing", NOTE)
    assert node in note.said.en and "ch343ser" in note.said.en and "pyserial" in note.said.en
    assert _only(report, "usb", OK).facts["driver"] == "usb_ch343"


@linux_fake
def test_not_in_the_ports_group_says_usermod_with_the_nodes_group(machine):
    machine.sysfs.add_adapter(0x1A86, 0x7523, driver="ch341", tty="ttyUSB0")
    machine.own("ttyUSB0", uid=0, gid=DIALOUT, mode=0o660)
    machine.session = machine.login = {ALICE}
    report = examine(machine.env())
    finding = _only(report, "permission", PROBLEM)
    assert "group dialout" in finding.said.en and "crw-rw----" in finding.said.en
    assert finding.fix.en.startswith("sudo usermod -aG dialout alice")
    assert report.exit_status == 1


@linux_fake
def test_added_to_dialout_but_not_logged_in_again_is_told_to_log_out(machine):
    machine.sysfs.add_adapter(0x1A86, 0x7523, driver="ch341", tty="ttyUSB0")
    machine.session = {ALICE}  # this session started before usermod
    machine.login = {ALICE, DIALOUT}  # the login database has it
    report = examine(machine.env())
    finding = _only(report, "permission", PROBLEM)
    assert "this login session started before" in finding.said.en
    assert "Log out and back in" in finding.fix.en and "newgrp dialout" in finding.fix.en
    assert "usermod" not in finding.fix.en
    assert "注销后重新登录" in finding.fix.zh


@linux_fake
def test_a_port_held_by_the_ros_driver_names_it_and_how_to_stop_it(machine):
    machine.sysfs.add_adapter(0x1A86, 0x55D4, driver="cdc_acm", tty="ttyACM0")
    node = machine.node("ttyACM0")
    machine.process(4242, "wheeltec_robot_", ["/opt/ros/lib/turn_on_wheeltec_robot/"
                                             "wheeltec_robot_node", "__name:=wheeltec_robot"],
                    holding=node)
    report = examine(machine.env())
    finding = _only(report, "holder", PROBLEM)
    assert "wheeltec_robot_node (PID 4242)" in finding.said.en
    assert "Ctrl-C" in finding.fix.en and "kill 4242" in finding.fix.en
    assert report.usable == () and report.exit_status == 1


@linux_fake
def test_a_port_held_by_another_tool_is_told_to_close_it(machine):
    machine.sysfs.add_adapter(0x1A86, 0x7523, driver="ch341", tty="ttyUSB0")
    machine.process(777, "cutecom", ["cutecom"], holding=machine.node("ttyUSB0"))
    finding = _only(examine(machine.env()), "holder", PROBLEM)
    assert finding.fix.en == "Close cutecom, or end it: kill 777"


@linux_fake
def test_no_udev_rule_offers_the_rule_for_the_chip_it_sees_and_does_not_block(machine):
    machine.sysfs.add_adapter(0x1A86, 0x7523, driver="ch341", tty="ttyUSB0")
    report = examine(machine.env())
    finding = _only(report, "udev", NOTE)
    assert "udev-rule --chip 1a86:7523 | sudo tee /etc/udev/rules.d/99-wheeltec.rules" \
        in finding.fix.en
    assert report.exit_status == 0


@linux_fake
def test_the_vendors_ttyusb_only_rule_does_not_apply_to_a_ttyacm_port(machine):
    machine.sysfs.add_adapter(0x1A86, 0x55D4, driver="cdc_acm", tty="ttyACM0")
    (machine.rules / "wheeltec.rules").write_text(
        'KERNEL=="ttyUSB*", ATTRS{idVendor}=="1a86", ATTRS{idProduct}=="55d4", MODE:="0777", '
        'SYMLINK+="wheeltec_controller"\n', encoding="utf-8")
    finding = _only(examine(machine.env()), "udev", NOTE)
    assert 'KERNEL=="ttyUSB*"' in finding.said.en and "ttyACM0" in finding.said.en
    assert "--chip 1a86:55d4" in finding.fix.en


@linux_fake
def test_an_installed_rule_and_its_link_are_ok(machine):
    machine.sysfs.add_adapter(0x1A86, 0x55D4, driver="cdc_acm", tty="ttyACM0")
    from assistant.resources import udev_rule
    (machine.rules / "99-wheeltec.rules").write_text(udev_rule(), encoding="utf-8")
    os.symlink("ttyACM0", machine.sysfs.dev / "wheeltec_controller")
    assert _only(examine(machine.env()), "udev").level == OK


@linux_fake
def test_nothing_on_usb_points_at_the_cable(machine):
    report = examine(machine.env())
    finding = _only(report, "usb", PROBLEM)
    assert "charge-only cable" in finding.fix.en and "只能充电的线" in finding.fix.zh
    assert report.exit_status == 1


@linux_fake
def test_asking_about_a_port_that_does_not_exist(machine):
    report = examine(machine.env(), port=machine.node("ttyUSB7"))
    assert _only(report, "port", PROBLEM).fix.en.startswith("Pick a port that exists")
    assert report.exit_status == 1


# -- Windows -----------------------------------------------------------------------------------

def _com(device, vid=None, pid=None, description="", manufacturer=None):
    return SimpleNamespace(device=device, vid=vid, pid=pid, description=description,
                           manufacturer=manufacturer, hwid=f"USB VID:PID={vid}:{pid}")


def test_windows_lists_the_chassis_com_port_with_its_driver():
    env = Environment(platform="win32", comports=lambda: [
        _com("COM1", description="Communications Port (COM1)"),
        _com("COM7", 0x1A86, 0x55D4, "USB-Enhanced-SERIAL CH9102 (COM7)", "wch.cn")])
    report = examine(env)
    finding = _only(report, "usb", OK)
    assert finding.port == "COM7" and "CH9102" in finding.said.en and "wch.cn" in finding.said.en
    assert report.usable == ("COM7",) and report.exit_status == 0


def test_windows_names_the_driver_to_install_for_the_chip_with_no_com_port():
    env = Environment(platform="win32", comports=lambda: [_com("COM1")],
                      pnp_devices=lambda: [PnpDevice(0x1A86, 0x7523, "USB2.0-Serial", 28)])
    report = examine(env)
    finding = _only(report, "driver", PROBLEM)
    assert "CH340" in finding.said.en and "code 28" in finding.said.en
    assert "WCH CH341SER" in finding.fix.en and "WCH CH341SER" in finding.fix.zh
    assert report.exit_status == 1
    env = Environment(platform="win32", comports=lambda: [],
                      pnp_devices=lambda: [PnpDevice(0x10C4, 0xEA60, "CP2102 USB to UART", 28),
                                           PnpDevice(0x1A86, 0x55D4, "USB Serial", 28)])
    fixes = " ".join(f.fix.en for f in examine(env).findings if f.cause == "driver")
    assert "Silicon Labs CP210x VCP" in fixes and "WCH CH343SER" in fixes


def test_windows_with_nothing_plugged_in_suspects_a_charge_only_cable():
    env = Environment(platform="win32", comports=lambda: [_com("COM1", description="COM1")])
    finding = _only(examine(env), "usb", PROBLEM)
    assert "charge-only cable" in finding.fix.en and "COM1" in finding.said.en


def test_windows_with_no_com_port_at_all_says_so_in_each_language():
    """Found by the translation walk under Wine (no COM ports there): the Chinese finding
    said "COM 口：none"."""
    finding = _only(examine(Environment(platform="win32", comports=lambda: [])), "usb", PROBLEM)
    assert "COM ports: none." in finding.said.en
    assert "COM 口：无。" in finding.said.zh and "none" not in finding.said.zh


def test_windows_asked_about_a_com_port_that_is_not_there():
    env = Environment(platform="win32", comports=lambda: [
        _com("COM7", 0x1A86, 0x7523, "USB-SERIAL CH340 (COM7)", "wch.cn")])
    assert examine(env, port="com7").exit_status == 0
    report = examine(env, port="COM9")
    assert _only(report, "port", PROBLEM).port == "COM9" and report.exit_status == 1


# -- the command line --------------------------------------------------------------------------

@linux_fake
def test_the_doctor_command_prints_the_report_in_either_language_and_as_json(machine,
                                                                              monkeypatch):
    machine.sysfs.add_adapter(0x1A86, 0x7523, driver="ch341", tty="ttyUSB0")
    machine.session = machine.login = {ALICE}
    monkeypatch.setattr(assistant.doctor, "system", machine.env)
    out = io.StringIO()
    assert main(["doctor", "--lang", "en"], out=out) == 1
    text = out.getvalue()
    assert "PROBLEM" in text and "fix: sudo usermod -aG dialout alice" in text
    out = io.StringIO()
    assert main(["doctor", "--lang", "zh"], out=out) == 1
    assert "问题" in out.getvalue() and "解决：sudo usermod -aG dialout alice" in out.getvalue()
    out = io.StringIO()
    assert main(["doctor", "--json"], out=out) == 1
    report = json.loads(out.getvalue())
    assert report["exit_status"] == 1 and report["usable"] == []
    problem = next(f for f in report["findings"] if f["level"] == "problem")
    assert problem["cause"] == "permission" and problem["fix"]["zh"].startswith("sudo usermod")
    machine.session = {ALICE, DIALOUT}
    assert main(["doctor", "--json"], out=io.StringIO()) == 0


def test_the_doctor_refuses_a_url_and_baud_without_a_port(capsys):
    assert main(["doctor", "sim://diff"]) == 2
    assert main(["doctor", "--baud"]) == 2
    err = capsys.readouterr().err
    assert "not a URL" in err and "--baud needs the PORT" in err and "Traceback" not in err


def test_the_report_speaks_the_users_language():
    assert user_language({"LANG": "zh_CN.UTF-8"}, "linux") == "zh"
    assert user_language({"LC_ALL": "C", "LANG": "zh_CN.UTF-8"}, "linux") == "en"
    assert user_language({"LANGUAGE": "zh_TW:en", "LANG": ""}, "linux") == "zh"
    assert user_language({}, "linux") == "en"


def test_udev_rule_for_one_chip_holds_that_chips_line_only(capsys):
    out = io.StringIO()
    assert main(["udev-rule", "--chip", "1a86:7523"], out=out) == 0
    rules = [line for line in out.getvalue().splitlines() if line.startswith("SUBSYSTEM")]
    assert rules == ['SUBSYSTEM=="tty", ATTRS{idVendor}=="1a86", ATTRS{idProduct}=="7523", '
                     'GROUP="dialout", MODE="0660", SYMLINK+="wheeltec_controller"']
    out = io.StringIO()
    assert main(["udev-rule", "--chip", "1a86:5523"], out=out) == 0  # a CH341: same form
    assert 'ATTRS{idProduct}=="5523"' in out.getvalue()
    assert main(["udev-rule", "--chip", "ch340"]) == 2


def test_render_text_puts_the_fix_under_its_finding():
    from assistant.doctor.findings import Finding, Report
    from assistant.protocol.fields import Text
    report = Report("linux", (Finding("usb", PROBLEM, Text("gone", "不见了"), Text("plug", "插上")),),
                    ())
    assert render_text(report, "en").splitlines()[1:3] == ["  PROBLEM  gone",
                                                           "           fix: plug"]
    assert "  问题  不见了" in render_text(report, "zh")


def test_the_doctor_imports_and_runs_where_the_posix_only_modules_are_missing():
    """Windows has no grp, pwd, fcntl, termios or /proc: the doctor must not need them."""
    import subprocess
    import sys
    import textwrap
    code = textwrap.dedent("""
        import sys
        import serial, serial.tools.list_ports  # pyserial's POSIX back end may have them; ours not
        for name in ("grp", "pwd", "fcntl", "termios", "tty", "pty"):
            sys.modules[name] = None  # importing it now raises ImportError
        from types import SimpleNamespace
        from assistant.doctor import Environment, examine
        from assistant.doctor.render import render_text
        from assistant.doctor.environment import _group_name, _login_groups
        assert _login_groups("alice") is None and _group_name(20) == "20"
        com = SimpleNamespace(device="COM4", vid=0x10C4, pid=0xEA60, manufacturer="Silicon Labs",
                              description="Silicon Labs CP210x USB to UART Bridge (COM4)")
        report = examine(Environment(platform="win32", comports=lambda: [com]))
        assert report.usable == ("COM4",), report
        print(render_text(report, "zh").splitlines()[-1])
    """)
    # PYTHONIOENCODING: it prints Chinese, which Windows would write into the pipe in cp1252
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=60, cwd=os.path.dirname(os.path.dirname(__file__)),
                            encoding="utf-8", env=dict(os.environ, PYTHONIOENCODING="utf-8"))
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "结论：COM4 可以打开。"
