"""One table of exit statuses for every command (issue 18, point 10): the README's table (both
languages) lists exactly the statuses ``assistant.exit_status`` defines, and the commands keep
to it where they used to say the wrong thing — a full disk under ``--record`` is an output
that failed (4), not bad input (2); ``replay://`` of a capture cut off inside a record says so
in the one line decode says and exits 2 as decode does, where it exited 0 without a word."""
from __future__ import annotations

import os
import pathlib
import re
import signal
import subprocess
import sys
import time

import pytest

from assistant import exit_status
from assistant.capture import RX, make_header
from assistant.capture.format import RECORD, encode_header

ROOT = pathlib.Path(__file__).resolve().parent.parent
ASSISTANT = [sys.executable, "-m", "assistant"]
# A disk that fills part-way: the child may write at most this many bytes to any file
# (RLIMIT_FSIZE; Python ignores SIGXFSZ, so a write past it fails with EFBIG).  /dev/full
# cannot stand in: a device is refused as an output before anything starts (bad input, 2).
FILE_LIMIT = 4096
needs_file_limit = pytest.mark.skipif(os.name != "posix", reason="RLIMIT_FSIZE is POSIX")


def _limit_files() -> None:
    import resource
    resource.setrlimit(resource.RLIMIT_FSIZE, (FILE_LIMIT, FILE_LIMIT))


def run(*argv: str, timeout: float = 30, disk_fills: bool = False) -> subprocess.CompletedProcess:
    return subprocess.run([*ASSISTANT, *argv], capture_output=True, text=True, timeout=timeout,
                          cwd=ROOT, stdin=subprocess.DEVNULL,
                          preexec_fn=_limit_files if disk_fills else None)


def _table_statuses(readme: str, heading: str) -> set[str]:
    """The first column of the table that follows ``heading``."""
    text = (ROOT / readme).read_text(encoding="utf-8")
    after = text[text.index(heading):]
    rows = re.findall(r"^\| *([0-9+N]+) *\|", after.split("\n\n", 2)[1], flags=re.M)
    return set(rows)


@pytest.mark.parametrize("readme, heading", [("README.md", "**Exit statuses**"),
                                             ("README.zh-CN.md", "**退出码**")])
def test_the_readme_table_lists_exactly_the_statuses_the_code_defines(readme, heading):
    defined = {str(v) for k, v in vars(exit_status).items()
               if k.isupper() and isinstance(v, int) and k != "SIGNALLED"}
    assert _table_statuses(readme, heading) == defined | {f"{exit_status.SIGNALLED}+N"}


@needs_file_limit
@pytest.mark.parametrize("command", [["monitor", "sim://diff?rate=100", "--duration", "1.5"],
                                     ["send", "sim://diff?rate=100", "--duration", "1.5"]])
def test_a_full_disk_under_record_is_an_output_failure_not_bad_input(command, tmp_path):
    path = str(tmp_path / "full.wtcap")
    proc = run(*command, "--record", path, disk_fills=True)
    assert proc.returncode == exit_status.OUTPUT_FAILED == 4, proc.stderr
    assert f"recording stopped: cannot write '{path}'" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr


@needs_file_limit
def test_the_simulator_recording_to_a_full_disk_ends_with_status_4(tmp_path):
    path = str(tmp_path / "full.wtcap")
    proc = subprocess.Popen([*ASSISTANT, "sim", "--pty", "--rate", "100", "--record", path],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_limit_files)
    try:
        pty = proc.stdout.readline().strip()
        assert pty.startswith("/dev/")  # serving: where to connect
        # a client that reads for a while: the simulator's frames are recorded past the limit
        with open(pty, "rb", buffering=0) as client:
            deadline = time.monotonic() + 20
            while os.path.getsize(path) < FILE_LIMIT and time.monotonic() < deadline:
                client.read(64)
        proc.send_signal(signal.SIGTERM)  # its documented way to stop
        _, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 4, err
    assert f"cannot write '{path}'" in err and "Traceback" not in err


@needs_file_limit
def test_an_export_the_disk_fails_part_way_is_status_4(tmp_path):
    p = tmp_path / "ok.wtcap"
    p.write_bytes(_capture([(RX, 1 + i, UPLINK) for i in range(1000)]))
    out = tmp_path / "x.pcap"
    proc = run("export", str(p), "--to", "pcap", "-o", str(out), disk_fills=True)
    assert proc.returncode == 4 and proc.stderr.count("\n") == 1, proc.stderr
    assert not out.exists() and os.listdir(tmp_path) == ["ok.wtcap"]  # nothing left behind
    proc = run("export", str(p), "--to", "pcap", "-o", str(tmp_path / "no" / "x.pcap"))
    assert proc.returncode == 2, proc.stderr  # a folder that is not there: refused up front


def _capture(records) -> bytes:
    body = encode_header(make_header(port="x", mono_ns=0, wall_time=1000.0))
    return body + b"".join(RECORD.pack(k, m, len(d)) + d for k, m, d in records)


UPLINK = bytes.fromhex("7B 00 00 9B 00 00 FF DF 00 60 00 0C 40 A8 FF FD 00 06 00 1E 5B 87 82 7D")


def test_a_replay_of_a_cut_capture_says_so_in_one_line_and_exits_as_decode_does(tmp_path):
    p = tmp_path / "cut.wtcap"
    whole = _capture(((RX, 1_000_000, UPLINK), (RX, 2_000_000, UPLINK)))
    p.write_bytes(whole[:-5])  # the program was killed inside its last write
    decode = run("decode", "--file", str(p))
    replay = run("monitor", f"replay://{p}")
    assert replay.returncode == decode.returncode == exit_status.BAD_INPUT, replay.stderr
    line = [x for x in replay.stderr.splitlines() if "error" in x]
    assert len(line) == 1 and "ends inside a record" in line[0] and "(replayed)" in line[0]
    assert "uplink" in replay.stdout  # what was there before the cut was played
    p.write_bytes(whole)  # the same capture, whole: not a word, status 0
    whole_run = run("monitor", f"replay://{p}")
    assert whole_run.returncode == 0 and "error" not in whole_run.stderr, whole_run.stderr


def test_a_port_that_cannot_be_opened_is_3_and_a_wrong_url_is_2(tmp_path, monkeypatch):
    import io
    import assistant.link
    from assistant.cli import main
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)
    for command in ("monitor", "send"):
        assert main([command, str(tmp_path / "ttyUSB9")], out=io.StringIO()) == exit_status.PORT
        assert main([command, "sim://tank"], out=io.StringIO()) == exit_status.BAD_INPUT
    assert main(["verify", str(tmp_path / "ttyUSB9"), "--setup", "bench"], out=io.StringIO(),
                stdin=io.StringIO("")) == exit_status.PORT
