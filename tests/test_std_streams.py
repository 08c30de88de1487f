"""Standard output and error: UTF-8 when redirected on every platform, the console's own
encoding otherwise, and never a failed command over a character the console lacks."""
from __future__ import annotations

import io
import os
import subprocess
import sys

from assistant.std_streams import utf8_when_redirected
from wire import MANUAL_UPLINK

MANUAL_HEX = MANUAL_UPLINK.hex(" ").upper().split()


def _decode_into_a_file(tmp_path, *options):
    """``decode`` as Windows runs it: PYTHONIOENCODING=cp1252 is what a Windows Python gives
    redirected output (the ANSI code page), reproduced on any platform."""
    path = tmp_path / "decoded.txt"
    env = dict(os.environ, PYTHONIOENCODING="cp1252")
    with open(path, "wb") as f:
        result = subprocess.run([sys.executable, "-m", "assistant", "decode", *options,
                                 *MANUAL_HEX], stdout=f, stderr=subprocess.PIPE, env=env,
                                timeout=60)
    return result, path.read_bytes()


def test_decode_into_a_file_is_utf8_under_an_ansi_code_page(tmp_path):
    result, data = _decode_into_a_file(tmp_path)
    assert result.returncode == 0, result.stderr
    assert "raw ≈ 16384" in data.decode("utf-8")


def test_decode_into_a_file_in_chinese_is_utf8_under_an_ansi_code_page(tmp_path):
    result, data = _decode_into_a_file(tmp_path, "--lang", "zh")
    assert result.returncode == 0, result.stderr
    assert "上行状态帧" in data.decode("utf-8")


class _Console(io.BytesIO):
    def isatty(self):
        return True


def _stream(raw, encoding):
    return io.TextIOWrapper(raw, encoding=encoding, errors="strict", newline="\n",
                            write_through=True)


def test_a_console_keeps_its_encoding_and_replaces_what_it_cannot_show(monkeypatch):
    out, err = _Console(), _Console()
    monkeypatch.setattr(sys, "stdout", _stream(out, "latin-1"))
    monkeypatch.setattr(sys, "stderr", _stream(err, "latin-1"))
    utf8_when_redirected()
    assert sys.stdout.encoding == "latin-1" and sys.stderr.encoding == "latin-1"
    print("raw ≈ 16384 °", file=sys.stdout)
    print("bad ≈", file=sys.stderr)
    assert out.getvalue() == "raw ? 16384 °\n".encode("latin-1")
    assert err.getvalue() == b"bad \\u2248\n"


def test_redirected_streams_become_utf8(monkeypatch):
    out, err = io.BytesIO(), io.BytesIO()
    monkeypatch.setattr(sys, "stdout", _stream(out, "cp1252"))
    monkeypatch.setattr(sys, "stderr", _stream(err, "cp936"))
    utf8_when_redirected()
    print("≈ 上行", file=sys.stdout)
    print("≈ 下行", file=sys.stderr)
    assert out.getvalue().decode("utf-8").strip() == "≈ 上行"
    assert err.getvalue().decode("utf-8").strip() == "≈ 下行"


def test_no_stream_or_a_closed_one_is_left_alone(monkeypatch):
    closed = _stream(io.BytesIO(), "cp1252")
    closed.close()
    monkeypatch.setattr(sys, "stdout", None)  # pythonw, a windowed build
    monkeypatch.setattr(sys, "stderr", closed)
    utf8_when_redirected()
    assert sys.stdout is None and sys.stderr is closed
