"""The paths captures are read from and written to (issue 18, points 3 and 8): an export or a
recording never writes over the capture it reads (by any name: a symbolic or a hard link),
every export is written under a temporary name and renamed only when it succeeded, and a
FIFO, a socket, a device or a folder is refused at once with one line instead of an open
that waits for ever."""
from __future__ import annotations

import errno
import os
import socket
import stat
import subprocess
import sys
import time

import pytest
from wire import MANUAL_UPLINK

import assistant.link
from assistant import pathcheck
from assistant.capture import RX, TX, BlackBox, CaptureError, CaptureWriter, Player, export, \
    make_header
from assistant.capture.format import EVENT, event_payload
from assistant.pathcheck import AtomicFile, PathError, StagedFiles, check_input, check_output
from cli_run import run_cli
from symlinks import needs_symlinks

posix_only = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs are POSIX")
ASSISTANT = [sys.executable, "-m", "assistant"]


@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


def run_program(*args: str, timeout: float = 20) -> subprocess.CompletedProcess:
    """In a process of its own: a regression that waits for ever fails the test at the
    timeout instead of hanging the suite."""
    return subprocess.run([*ASSISTANT, *args], capture_output=True, text=True, timeout=timeout)


def one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("wheeltec-assistant: error:"), err
    return lines[0]


def make_capture(path, reads: int = 5) -> bytes:
    """A small capture: reads of the manual's uplink frame, a command, a marker."""
    with CaptureWriter(path, make_header(port="x", mono_ns=10**9, wall_time=1.7e9)) as w:
        for i in range(reads):
            w.write(RX, 10**9 + i * 10**7, MANUAL_UPLINK)
        w.write(TX, 10**9 + 5 * 10**7, bytes.fromhex("7B 00 00 00 C8 00 00 00 00 B3 7D"))
        w.write(EVENT, 10**9 + 6 * 10**7, event_payload("marker", text="m"))
    with open(path, "rb") as f:
        return f.read()


def leftovers(folder) -> list[str]:
    """Temporary files an export left behind."""
    return sorted(n for n in os.listdir(folder) if n.endswith(".tmp"))


# -- 18.3: the output is never the input ---------------------------------------------------------

@pytest.mark.parametrize("fmt", ["pcap", "mcap", "csv"])
def test_an_export_over_its_own_capture_is_refused_and_the_capture_kept(tmp_path, fmt):
    cap = tmp_path / "x.wtcap"
    blob = make_capture(cap)
    # csv writes PREFIX.uplink.csv: a capture with that name is the input too
    target = cap
    if fmt == "csv":
        target = tmp_path / "run.uplink.csv"
        os.replace(cap, target)
    out = str(target) if fmt != "csv" else str(tmp_path / "run")
    code, stdout, err = run_cli("export", str(target), "--to", fmt, "-o", out)
    assert code == 2 and stdout == ""  # it said "0 reads; no frames" and exited 0 before
    line = one_error_line(err)
    assert "the file being read" in line and str(target) in line
    assert target.read_bytes() == blob
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("link", [pytest.param("symlink", marks=needs_symlinks), "hardlink"])
def test_an_export_over_its_capture_through_a_link_is_refused(tmp_path, link):
    cap = tmp_path / "x.wtcap"
    blob = make_capture(cap)
    other = tmp_path / "other.pcap"
    if link == "symlink":
        os.symlink(cap, other)
    else:
        os.link(cap, other)
    code, _, err = run_cli("export", str(cap), "--to", "pcap", "-o", str(other))
    assert code == 2 and "the file being read" in one_error_line(err)
    assert cap.read_bytes() == blob
    # and the other way round: the capture named through the link, the output the file
    code, _, err = run_cli("export", str(other), "--to", "pcap", "-o", str(cap))
    assert code == 2 and "the file being read" in one_error_line(err)
    assert cap.read_bytes() == blob


def test_a_failed_export_leaves_no_file_and_the_old_one_untouched(tmp_path, monkeypatch):
    cap = tmp_path / "x.wtcap"
    make_capture(cap)
    out = tmp_path / "x.pcap"
    out.write_bytes(b"an older export")
    export_module = sys.modules["assistant.capture.export"]

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(export_module, "_interleave", full)  # the disk fills mid-export
    with pytest.raises(CaptureError) as e:
        export(str(cap), "pcap", str(out))
    assert "No space left" in str(e.value)
    assert out.read_bytes() == b"an older export"  # it was truncated at the first write before
    assert leftovers(tmp_path) == []
    monkeypatch.undo()
    fresh = tmp_path / "fresh.pcap"
    monkeypatch.setattr(export_module, "_interleave", full)
    with pytest.raises(CaptureError):
        export(str(cap), "pcap", str(fresh))
    assert not fresh.exists() and leftovers(tmp_path) == []


def test_a_failed_csv_export_leaves_none_of_its_files(tmp_path, monkeypatch):
    cap = tmp_path / "x.wtcap"
    make_capture(cap)
    export_module = sys.modules["assistant.capture.export"]
    calls = []
    real = export_module._write

    def second_fails(f, data, path):
        calls.append(path)
        if len(calls) > 2:  # uplink.csv's header and rows went, then command.csv fails
            raise CaptureError(f"cannot write '{path}': No space left on device")
        return real(f, data, path)
    monkeypatch.setattr(export_module, "_write", second_fails)
    with pytest.raises(CaptureError):
        export(str(cap), "csv", str(tmp_path / "run"))
    assert sorted(os.listdir(tmp_path)) == ["x.wtcap"]


def test_a_missing_mcap_package_leaves_no_file(tmp_path, monkeypatch):
    cap = tmp_path / "x.wtcap"
    make_capture(cap)
    monkeypatch.setitem(sys.modules, "mcap.writer", None)  # the import fails
    code, _, err = run_cli("export", str(cap), "--to", "mcap")
    assert code == 2 and "pip install" in one_error_line(err)
    assert sorted(os.listdir(tmp_path)) == ["x.wtcap"]  # it left an empty x.mcap before


def test_an_export_replaces_its_output_whole_with_the_usual_mode(tmp_path):
    cap = tmp_path / "x.wtcap"
    make_capture(cap)
    out = tmp_path / "x.pcap"
    out.write_bytes(b"old" * 1000)
    result = export(str(cap), "pcap", str(out))
    assert result.paths == [str(out)] and out.read_bytes()[:4] == bytes.fromhex("d4c3b2a1")
    fresh = tmp_path / "fresh.pcap"
    export(str(cap), "pcap", str(fresh))
    if os.name == "posix":
        umask = os.umask(0)
        os.umask(umask)
        assert stat.S_IMODE(fresh.stat().st_mode) == 0o666 & ~umask  # not mkstemp's 0600
    assert fresh.read_bytes() == out.read_bytes()
    assert leftovers(tmp_path) == []


@needs_symlinks
def test_an_export_through_a_symbolic_link_replaces_the_file_it_points_at(tmp_path):
    cap = tmp_path / "x.wtcap"
    make_capture(cap)
    out = tmp_path / "x.pcap"
    export(str(cap), "pcap", str(out))
    real = tmp_path / "real.pcap"
    real.write_bytes(b"old")
    link = tmp_path / "link.pcap"
    os.symlink(real, link)
    export(str(cap), "pcap", str(link))
    assert link.is_symlink() and real.read_bytes() == out.read_bytes()  # the link stays
    assert leftovers(tmp_path) == []


def _replayed(tmp_path):
    cap = tmp_path / "x.wtcap"
    return cap, make_capture(cap, reads=50)


@pytest.mark.parametrize("command", [["monitor", "--duration", "2"],
                                     ["send", "--duration", "0.2"]])
def test_recording_over_the_capture_being_replayed_is_refused(tmp_path, command):
    cap, blob = _replayed(tmp_path)
    link = tmp_path / "link.wtcap"
    os.link(cap, link)
    for record in (cap, link):
        code, _, err = run_cli(command[0], f"replay://{cap}?speed=0", *command[1:],
                               "--record", str(record))
        assert code == 2 and "the file being read" in one_error_line(err), err
        assert cap.read_bytes() == blob  # truncated to nothing before


def test_recording_another_file_while_replaying_works(tmp_path):
    cap, _ = _replayed(tmp_path)
    copy = tmp_path / "copy.wtcap"
    code, _, err = run_cli("monitor", f"replay://{cap}?speed=0", "--record", str(copy))
    assert code == 0, err
    player = Player(str(copy), speed=0)
    try:
        assert player.rx_bytes == 50 * len(MANUAL_UPLINK)
    finally:
        player.close()


def test_the_black_box_is_saved_whole_or_not_at_all(tmp_path, monkeypatch):
    box = BlackBox()
    box.rx(None, time.monotonic(), MANUAL_UPLINK)
    path = tmp_path / "box.wtcap"
    path.write_bytes(b"an older capture")
    import assistant.capture.format as fmt
    real = os.write

    def full(fd, data):
        if fd not in (0, 1, 2) and stat.S_ISREG(os.fstat(fd).st_mode):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)
    monkeypatch.setattr(os, "write", full)
    with pytest.raises(CaptureError) as e:
        box.save(str(path))
    monkeypatch.undo()
    assert "No space left" in str(e.value) and "\n" not in str(e.value)
    assert path.read_bytes() == b"an older capture" and leftovers(tmp_path) == []
    assert box.save(str(path)) == 1
    assert fmt.is_capture_head(path.read_bytes())


# -- 18.8: FIFOs, sockets, devices and folders -----------------------------------------------------

@posix_only
@pytest.mark.parametrize("argv", [
    ["export", "{fifo}", "--to", "pcap"],
    ["export", "{fifo}", "--to", "csv", "-o", "{tmp}/out"],
    ["monitor", "replay://{fifo}", "--duration", "1"],
    ["monitor", "replay://{fifo}?speed=0"],
])
def test_a_fifo_as_a_capture_is_refused_at_once(tmp_path, argv):
    fifo = tmp_path / "fifo.wtcap"
    os.mkfifo(fifo)
    args = [a.format(fifo=fifo, tmp=tmp_path) for a in argv]
    started = time.monotonic()
    proc = run_program(*args, timeout=15)  # each waited for a writer for ever before
    assert time.monotonic() - started < 10
    assert proc.returncode in (1, 2)
    assert "FIFO" in one_error_line(proc.stderr)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


@posix_only
@pytest.mark.parametrize("argv", [
    ["export", "{cap}", "--to", "pcap", "-o", "{fifo}"],
    ["export", "{cap}", "--to", "mcap", "-o", "{fifo}"],
    ["monitor", "sim://diff", "--duration", "0.5", "--record", "{fifo}"],
    ["sim", "--tcp", "0", "--record", "{fifo}"],
])
def test_a_fifo_as_an_output_is_refused_at_once_and_left_a_fifo(tmp_path, argv):
    cap = tmp_path / "x.wtcap"
    make_capture(cap)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    args = [a.format(fifo=fifo, cap=cap) for a in argv]
    started = time.monotonic()
    proc = run_program(*args, timeout=15)
    assert time.monotonic() - started < 10
    assert proc.returncode == 2 and "FIFO" in one_error_line(proc.stderr)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and leftovers(tmp_path) == []


@pytest.mark.skipif(not hasattr(socket, "AF_UNIX"), reason="no Unix sockets")
def test_a_socket_is_refused_as_a_capture_and_as_an_output(tmp_path):
    where = str(tmp_path / "s.sock")
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        server.bind(where)
        cap = tmp_path / "x.wtcap"
        make_capture(cap)
        for argv in (("export", where, "--to", "pcap"), ("monitor", f"replay://{where}"),
                     ("export", str(cap), "--to", "pcap", "-o", where),
                     ("monitor", "sim://diff", "--duration", "0.3", "--record", where)):
            code, _, err = run_cli(*argv)
            assert code in (1, 2) and "it is a socket" in one_error_line(err), argv
    finally:
        server.close()


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_a_device_is_refused_as_a_capture_and_as_an_output_except_the_null_device(tmp_path):
    cap = tmp_path / "x.wtcap"
    make_capture(cap)
    for argv in (("export", "/dev/zero", "--to", "pcap"),
                 ("export", str(cap), "--to", "pcap", "-o", "/dev/zero"),
                 ("monitor", "sim://diff", "--duration", "0.3", "--record", "/dev/zero")):
        code, _, err = run_cli(*argv)
        assert code == 2 and "it is a device" in one_error_line(err), argv
    code, out, err = run_cli("export", str(cap), "--to", "pcap", "-o", os.devnull)
    assert code == 0 and f"wrote {os.devnull}" in out, err
    assert os.path.exists(os.devnull) and not os.path.isfile(os.devnull)  # still the device


def test_a_folder_as_a_recording_or_an_export_is_refused(tmp_path):
    cap = tmp_path / "x.wtcap"
    make_capture(cap)
    folder = tmp_path / "folder"
    folder.mkdir()
    code, _, err = run_cli("export", str(cap), "--to", "pcap", "-o", str(folder))
    assert code == 2 and "it is a directory" in one_error_line(err)
    code, _, err = run_cli("monitor", "sim://diff", "--duration", "0.3", "--record", str(folder))
    assert code == 2 and "it is a directory" in one_error_line(err)
    code, _, err = run_cli("export", str(cap), "--to", "pcap", "-o", str(tmp_path / "no" / "x"))
    assert code == 2 and "does not exist" in one_error_line(err)


# -- the module itself -----------------------------------------------------------------------------

def test_check_input_names_each_kind(tmp_path):
    f = tmp_path / "f"
    f.write_bytes(b"x")
    assert stat.S_ISREG(check_input(f).st_mode)
    with pytest.raises(PathError, match="No such file"):
        check_input(tmp_path / "missing")
    with pytest.raises(PathError, match="it is a directory, not a capture file"):
        check_input(tmp_path, "capture file")
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "p")
        with pytest.raises(PathError, match=r"it is a FIFO \(a named pipe\)"):
            check_input(tmp_path / "p")
        assert check_input(tmp_path / "p", fifo=True)
    if os.path.exists("/dev/zero"):
        with pytest.raises(PathError, match="would never end"):
            check_input("/dev/zero")
        with pytest.raises(PathError, match="would never end"):
            check_input("/dev/zero", null=True)
        assert check_input(os.devnull, null=True)


def test_check_output_returns_the_real_target(tmp_path):
    out = tmp_path / "out.bin"
    assert check_output(out) == os.path.realpath(out)
    with pytest.raises(PathError, match="no file name"):
        check_output("")
    if os.path.exists("/dev/zero"):
        with pytest.raises(PathError, match="it is a device"):
            check_output("/dev/zero", null=True)
        assert check_output("/dev/zero", devices=True) == "/dev/zero"
        assert check_output(os.devnull, null=True) == os.devnull


@needs_symlinks
def test_check_output_of_a_symbolic_link_is_the_file_it_points_at(tmp_path):
    out = tmp_path / "out.bin"
    os.symlink(out, tmp_path / "link")
    assert check_output(tmp_path / "link") == os.path.realpath(out)


def test_staged_files_are_all_kept_or_none(tmp_path):
    with StagedFiles() as stage:
        stage.open(tmp_path / "a").write(b"a")
        stage.open(tmp_path / "b").write(b"b")
        assert leftovers(tmp_path) and not (tmp_path / "a").exists()
    assert (tmp_path / "a").read_bytes() == b"a" and (tmp_path / "b").read_bytes() == b"b"
    with pytest.raises(RuntimeError):
        with StagedFiles() as stage:
            stage.open(tmp_path / "a").write(b"new")
            stage.open(tmp_path / "c").write(b"c")
            raise RuntimeError("the export failed")
    assert (tmp_path / "a").read_bytes() == b"a" and not (tmp_path / "c").exists()
    assert leftovers(tmp_path) == []
    single = AtomicFile(tmp_path / "d")
    single.file.write(b"d")
    single.discard()
    assert not (tmp_path / "d").exists() and leftovers(tmp_path) == []


def test_the_checks_need_no_posix_only_names(tmp_path, monkeypatch):
    """Windows' os.stat_result has no st_rdev: the null device is told by the name it was
    stat'ed by (a stat alone, standard input's, is not the null device there), never
    AttributeError, and a regular file and a folder are told apart as anywhere."""

    class NoRdev:
        def __init__(self, st):
            self._st = st

        def __getattr__(self, name):
            if name == "st_rdev":
                raise AttributeError(name)
            return getattr(self._st, name)

    real_stat = os.stat
    monkeypatch.setattr(os, "stat", lambda p, *a, **k: NoRdev(real_stat(p, *a, **k)))
    f = tmp_path / "f"
    f.write_bytes(b"x")
    assert check_input(f)
    with pytest.raises(PathError, match="directory"):
        check_input(tmp_path)
    if os.path.exists(os.devnull):
        assert pathcheck.is_null_device(NoRdev(real_stat(os.devnull))) is False
        assert pathcheck.is_null_device(NoRdev(real_stat(os.devnull)), os.devnull) is True
        # decode --file NUL and export -o NUL on Windows: read as empty, written in place
        assert check_input(os.devnull, null=True)
        assert check_output(os.devnull, null=True) == os.devnull
    if os.path.exists("/dev/zero"):  # any other device (COM5 there) is still refused
        assert pathcheck.is_null_device(NoRdev(real_stat("/dev/zero")), "/dev/zero") is False
        with pytest.raises(PathError, match="it is a device, not a file, and its bytes"):
            check_input("/dev/zero", null=True)
        with pytest.raises(PathError, match="it is a device, not a file"):
            check_output("/dev/zero", null=True)


def test_a_missing_file_is_said_in_the_same_words_on_every_system(tmp_path, monkeypatch):
    """The words for a missing file are the system's own elsewhere ("The system cannot find
    the file specified" on Windows, "File not found" under Wine): said as on Linux."""
    def missing(path, *args, **kwargs):
        raise FileNotFoundError(2, "File not found", str(path))

    monkeypatch.setattr(os, "stat", missing)
    with pytest.raises(PathError, match="No such file or directory$"):
        check_input(tmp_path / "missing")


def test_an_export_or_a_black_box_never_overwrites_the_capture_being_replayed(tmp_path):
    """The window exports the black box (through a temporary capture) or saves it while it
    replays a capture: that capture is one of the inputs, refused as an output."""
    replayed = tmp_path / "replayed.wtcap"
    blob = make_capture(replayed)
    other = tmp_path / "other.wtcap"
    make_capture(other)
    with pytest.raises(CaptureError, match="the file being read"):
        export(str(other), "pcap", str(replayed), inputs=[str(replayed)])
    box = BlackBox()
    box.rx(None, time.monotonic(), MANUAL_UPLINK)
    with pytest.raises(CaptureError, match="the file being read"):
        box.save(str(replayed), inputs=[str(replayed)])
    assert replayed.read_bytes() == blob and leftovers(tmp_path) == []
