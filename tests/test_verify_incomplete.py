"""A verify run that cannot finish is "incomplete", never a pass (issue 18, point 2): the port
lost at rest or in a motion step gives exit 3, "INCOMPLETE" in the summary line, the JSON
(which the schema in the repo only allows so), the HTML and the JUnit XML (an <error>), with
the link's reason said once.  And every output path is checked before the port is opened: a
report verify could not write (a folder, a missing folder, a FIFO, /dev/full, a full or
read-only disk, the firmware file itself) is one line and exit 2, with nothing sent."""
from __future__ import annotations

import io
import json
from pathlib import Path
import os
import subprocess
import sys
import threading
import xml.etree.ElementTree as ET

import pytest

import assistant.link
from assistant.cli import main
from assistant.verify import validate
from pty_chassis import Chassis
from symlinks import WHY_NOT as WHY_NO_SYMLINKS

posix_only = pytest.mark.skipif(os.name != "posix", reason="pty pairs and FIFOs are POSIX")
MOVING = bytes.fromhex("7B 00 00 00 64 00 00 00 00 1F 7D")  # vx 0.1 m/s: the first step


# Windows wakes a waiting thread on its timer's tick (15.6 ms, later under Wine): at 8 times real
# time the bench's rate check sees that jitter as a wrong frame rate (a "fail" under Wine)
BENCH_SCALE = 8 if os.name == "posix" else 2

@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


class Lines(io.StringIO):
    """verify's stdout, watched from the test's thread."""

    def __init__(self) -> None:
        super().__init__()
        self.changed = threading.Condition()

    def write(self, text: str) -> int:
        with self.changed:
            n = super().write(text)
            self.changed.notify_all()
            return n

    def wait_for(self, words: str, timeout: float = 20.0) -> None:
        with self.changed:
            assert self.changed.wait_for(lambda: words in self.getvalue(), timeout), \
                self.getvalue()


def _verify_in_thread(argv: list[str], out: io.StringIO):
    result: dict = {}
    thread = threading.Thread(target=lambda: result.setdefault(
        "code", main(argv, out=out, stdin=io.StringIO(""))), daemon=True)
    thread.start()
    return thread, result


@posix_only
@pytest.mark.parametrize("when", ["at rest", "in a motion step"])
def test_a_run_whose_port_is_lost_is_incomplete_in_every_report(tmp_path, capsys, when):
    paths = {k: str(tmp_path / f"r.{k}") for k in ("json", "html", "xml")}
    out = Lines()
    with Chassis() as chassis:
        thread, result = _verify_in_thread(
            ["verify", chassis.path, "--setup", "stand", "--yes", "--model", "diff",
             "--json", paths["json"], "--html", paths["html"], "--junit", paths["xml"]], out)
        try:
            if when == "at rest":  # judged as the first frames are in: the rest comes next
                out.wait_for("boot.gate")
            else:
                chassis.wait_sent(lambda sent: MOVING in sent)
            chassis.unplug()
        finally:
            thread.join(20)
    assert not thread.is_alive() and result["code"] == 3
    text = out.getvalue()
    summary = text.splitlines()[-1]
    assert summary.startswith("INCOMPLETE: ") and "PASS" not in text, text
    assert "the run did not finish: the port went away (" in summary

    report = json.loads(Path(paths["json"]).read_text(encoding="utf-8"))
    assert report["verdict"] == "incomplete" and validate(report) == []
    assert report["aborted"].startswith("the port went away (")
    assert report["aborted"].count("the port went away") == 1, report["aborted"]
    assert report["motion"]["state"] == "aborted"
    motion = [c for c in report["checks"] if c["id"].startswith("motion.vx")]
    assert all(c["verdict"] == "n/a" and "aborted" in c["why"]["en"] for c in motion), motion

    page = Path(paths["html"]).read_text(encoding="utf-8")
    assert ">INCOMPLETE</div>" in page and ">PASS</div>" not in page
    assert "The run did not finish: the port went away (" in page

    suite = ET.parse(paths["xml"]).getroot()
    assert suite.get("errors") == "1"
    errors = suite.findall("./testcase/error")
    assert len(errors) == 1 and "the port went away" in errors[0].get("message")
    assert {p.get("name"): p.get("value") for p in suite.iter("property")}["verdict"] == \
        "incomplete"
    assert "Traceback" not in capsys.readouterr().err


def test_the_schema_allows_incomplete_only_for_an_aborted_run(tmp_path):
    """The JSON's verdict and its aborted field agree, or the report does not validate."""
    code = main(["verify", f"sim://diff?timescale={BENCH_SCALE}", "--setup", "bench",
                 "--json", str(tmp_path / "r.json")], out=io.StringIO(), stdin=io.StringIO(""))
    report = json.loads((tmp_path / "r.json").read_text(encoding="utf-8"))
    assert code == 0 and report["verdict"] == "pass" and validate(report) == []
    aborted_but_pass = dict(report, aborted="the port went away (EIO)")
    assert validate(aborted_but_pass) == ["$.verdict: 'pass' is not 'incomplete'"]
    assert validate(dict(aborted_but_pass, verdict="incomplete")) == []
    assert validate(dict(report, verdict="incomplete")) != []


# -- the output paths, before the port is opened -------------------------------------------------

@posix_only
def test_an_unwritable_report_is_refused_before_anything_is_sent(capsys):
    """``--json /dev/full`` used to drive the whole stand run, then fail: now the port is never
    opened (the chassis hears not one byte) and the one line says why."""
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    with Chassis() as chassis:
        code = main(["verify", chassis.path, "--setup", "stand", "--yes", "--model", "diff",
                     "--json", "/dev/full"], out=io.StringIO(), stdin=io.StringIO(""))
        sent = bytes(chassis.sent)
    err = capsys.readouterr().err
    assert code == 2 and sent == b"" and MOVING not in sent
    assert err.count("\n") == 1 and "--json '/dev/full' is a device" in err, err
    assert "verifying" not in err  # it never began


def _bad_outputs(tmp_path) -> dict[str, tuple[str, str]]:
    """name -> (path, words of the one line)."""
    firmware = tmp_path / "C50X.hex"
    firmware.write_bytes(b":00000001FF\n")
    cases = {
        "a folder": (str(tmp_path), "is a folder"),
        "a missing folder": (str(tmp_path / "no" / "r.out"), "no folder"),
        "the firmware file": (str(firmware), "is the --firmware file"),
        "a link to the firmware file": (str(tmp_path / "fw-link"), "is the --firmware file"),
    }
    if WHY_NO_SYMLINKS is None:
        os.symlink(firmware, tmp_path / "fw-link")
    else:  # (Windows, Wine): a hard link is the same file to the check, by (st_dev, st_ino)
        os.link(firmware, tmp_path / "fw-link")
    if os.name == "posix":
        os.mkfifo(tmp_path / "fifo")
        cases["a FIFO"] = (str(tmp_path / "fifo"), "is a FIFO, not a file")
        if os.path.exists("/dev/full"):
            cases["/dev/full"] = ("/dev/full", "is a device, not a file")
        if os.geteuid() != 0:  # root writes anywhere a permission bit would forbid
            locked = tmp_path / "locked"
            locked.mkdir(mode=0o500)
            cases["a read-only folder"] = (str(locked / "r.out"), "Permission denied")
    return cases


@pytest.mark.parametrize("option", ["--json", "--html", "--junit", "--capture"])
def test_every_output_that_cannot_be_written_is_one_line_and_exit_2(tmp_path, option):
    """In a subprocess with a timeout: opening a FIFO to write would block for ever."""
    for name, (path, words) in _bad_outputs(tmp_path).items():
        argv = ["verify", "sim://diff", "--setup", "bench", "--firmware",
                str(tmp_path / "C50X.hex"), option, path]
        proc = subprocess.run([sys.executable, "-m", "assistant", *argv], capture_output=True,
                              text=True, timeout=30, stdin=subprocess.DEVNULL)
        assert proc.returncode == 2, (name, proc.stderr)
        assert proc.stderr.count("\n") == 1 and words in proc.stderr, (name, proc.stderr)
        assert "verifying" not in proc.stderr and proc.stdout == "", name
    assert (tmp_path / "C50X.hex").read_bytes() == b":00000001FF\n"


def test_two_outputs_naming_one_file_are_refused(tmp_path, capsys):
    same = str(tmp_path / "report")
    code = main(["verify", "sim://diff", "--setup", "bench", "--json", same,
                 "--html", os.path.join(str(tmp_path), ".", "report")], out=io.StringIO(),
                stdin=io.StringIO(""))
    assert code == 2 and "--json and --html name the same file" in capsys.readouterr().err
    assert not os.path.exists(same)  # the check leaves no file behind


def test_a_full_disk_is_said_before_the_run(tmp_path, capsys, monkeypatch):
    import shutil
    from assistant.verify import outputs
    real = shutil.disk_usage
    monkeypatch.setattr(outputs.shutil, "disk_usage",
                        lambda p: real(p)._replace(free=300 * 1024))
    code = main(["verify", "sim://diff", "--setup", "bench", "--junit",
                 str(tmp_path / "r.xml")], out=io.StringIO(), stdin=io.StringIO(""))
    err = capsys.readouterr().err
    assert code == 2 and "the disk is full (300 kB free" in err and "verifying" not in err
    assert not (tmp_path / "r.xml").exists()


def test_the_null_device_and_an_existing_report_are_fine(tmp_path):
    old = tmp_path / "r.json"
    old.write_text("yesterday's\n", encoding="utf-8")
    code = main(["verify", f"sim://diff?timescale={BENCH_SCALE}", "--setup", "bench", "--json", str(old),
                 "--html", os.devnull], out=io.StringIO(), stdin=io.StringIO(""))
    assert code == 0 and json.loads(old.read_text(encoding="utf-8"))["verdict"] == "pass"


def test_a_report_the_disk_fails_after_the_run_is_exit_4(tmp_path, capsys, monkeypatch):
    """Checked before the run, full by its end: every report that can be written is, and the
    status says an output failed (not bad input)."""
    import builtins
    real_open = builtins.open
    html = str(tmp_path / "r.html")

    def full_disk_for_html(path, mode="r", *args, **kwargs):
        if path == html and "w" in mode:
            raise OSError(28, "No space left on device")
        return real_open(path, mode, *args, **kwargs)
    monkeypatch.setattr(builtins, "open", full_disk_for_html)
    code = main(["verify", f"sim://diff?timescale={BENCH_SCALE}", "--setup", "bench", "--html", html,
                 "--json", str(tmp_path / "r.json")], out=io.StringIO(), stdin=io.StringIO(""))
    err = capsys.readouterr().err
    assert code == 4 and f"cannot write {html}: No space left on device" in err
    assert json.loads((tmp_path / "r.json").read_text(encoding="utf-8"))["verdict"] == "pass"


def test_a_read_only_disk_is_said_before_the_run(tmp_path, capsys, monkeypatch):
    """Root writes through permission bits, not through a read-only mount (EROFS), which a
    test cannot make without privileges: the open is made to answer as such a mount does."""
    import errno
    from assistant.verify import outputs
    real_open = os.open
    target = str(tmp_path / "r.json")

    def read_only(path, flags, *args):
        if path == target and flags & os.O_WRONLY:
            raise OSError(errno.EROFS, os.strerror(errno.EROFS), path)
        return real_open(path, flags, *args)
    monkeypatch.setattr(outputs.os, "open", read_only)
    code = main(["verify", "sim://diff", "--setup", "bench", "--json", target],
                out=io.StringIO(), stdin=io.StringIO(""))
    err = capsys.readouterr().err
    assert code == 2 and "--json" in err and "the disk is read-only" in err, err
    assert "verifying" not in err and err.count("\n") == 1
