"""Fuzzing kept in the suite (issue 11, point 8): the command line's arguments, the hex text
reader and the send box's parser get hostile input and must answer with a value or their own
one-line error: never a traceback, never a hang, exit 2 for bad input.

A fixed, derandomized profile keeps the suite's share small and repeatable.  For a big run:
``FUZZ_EXAMPLES=20000 QT_QPA_PLATFORM=offscreen python -m pytest tests/test_fuzz.py -q -s``
(each target then tries that many inputs and prints how many it tried; FUZZ_RANDOM=1 draws
new inputs instead of the fixed ones, FUZZ_TRACE=FILE logs every command line run).
"""
from __future__ import annotations

import contextlib
import io
import os
import re
import time

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from wire import MANUAL_COMMAND, MANUAL_UPLINK, uplink

import assistant.cli as cli
import assistant.link
from assistant.cli import main
from assistant.exit_status import BAD_INPUT, CHECK_FAILED, OK, OUTPUT_FAILED, PORT
from assistant.protocol import HexError, parse_hex
from assistant.protocol.compose import (ENCODINGS, ComposeError, Composition, LineEnding,
                                        SendEntry, SendMode, byte_columns, compose)
from assistant.protocol.hextext import parse_hex_tokens

_BIG = os.environ.get("FUZZ_EXAMPLES")


def fuzz(examples: int):
    """The suite's profile: ``examples`` inputs (or FUZZ_EXAMPLES), the same ones every run."""
    return settings(max_examples=int(_BIG) if _BIG else examples, deadline=None,
                    derandomize=not os.environ.get("FUZZ_RANDOM"), database=None, print_blob=True,
                    suppress_health_check=list(HealthCheck))


TRIED: dict[str, int] = {}


def tried(name: str) -> None:
    TRIED[name] = TRIED.get(name, 0) + 1


@pytest.fixture(scope="module", autouse=True)
def report_counts():
    yield
    if _BIG:
        print("\nfuzz inputs tried:", ", ".join(f"{k} {v}" for k, v in sorted(TRIED.items())))


# -- the hex text reader -------------------------------------------------------------------------

HEXISH = "0123456789abcdefABCDEFxX ,\t\n\r\u3000\u00a0\u2028;:-G7"
hex_texts = st.one_of(
    st.text(alphabet=HEXISH, max_size=80),
    st.text(max_size=40),  # any unicode: surrogates, NUL, combining marks, wide separators
    st.lists(st.binary(min_size=1, max_size=4).map(bytes.hex), max_size=20).flatmap(
        lambda toks: st.sampled_from([" ", ",", ", ", "\n", "\t", "\u3000"]).map(
            lambda sep: sep.join(toks))),
    st.lists(st.from_regex(r"(0[xX])?[0-9a-fA-F]{0,5}", fullmatch=True), max_size=12).map(" ".join),
)


def check_hex(text: str) -> bytes | None:
    """parse_hex's answer to ``text``: bytes, or a HexError pointing into the text; the fast
    path and the token walker must agree on both."""
    try:
        data = parse_hex(text)
    except HexError as e:
        assert 1 <= e.column <= len(text) + 1, (text, e.column)
        assert str(e) and "\n" not in str(e)
        with pytest.raises(HexError) as slow:
            parse_hex_tokens(text)
        assert slow.value.column == e.column and str(slow.value) == str(e)
        return None
    assert parse_hex_tokens(text) == data
    return data


@fuzz(3000)
@given(hex_texts)
def test_the_hex_reader_answers_bytes_or_points_at_the_mistake(text):
    tried("hextext")
    check_hex(text)


# -- the send box's parser -----------------------------------------------------------------------

entries = st.builds(SendEntry, st.sampled_from(list(SendMode)),
                    st.one_of(hex_texts, st.just(MANUAL_COMMAND.hex(" ")),
                              st.just(MANUAL_COMMAND[:9].hex(" ")),
                              st.binary(min_size=9, max_size=11).map(lambda b: b"\x7b" + b[1:])
                              .map(lambda b: b.hex(" "))),
                    st.sampled_from(list(LineEnding)), st.sampled_from(ENCODINGS))


@fuzz(3000)
@given(entries)
def test_the_send_box_composes_or_names_the_fault(entry):
    tried("compose")
    try:
        result = compose(entry)
    except ComposeError as e:
        assert str(e)
        if e.column is not None:
            assert 1 <= e.column <= len(entry.text) + 1 and e.width >= 1
        return
    assert isinstance(result, Composition)
    data = result.data
    assert result.added == range(0) or (result.added.start >= 0 and result.added.stop == len(data))
    if entry.mode is SendMode.HEX:
        assert data == parse_hex(entry.text)
        assert len(byte_columns(entry.text)) == len(data)
    elif entry.mode is SendMode.FRAME and data:
        assert len(data) == 11 and data[0] == 0x7B and data[-1] == 0x7D
        bcc = 0
        for b in data[:9]:
            bcc ^= b
        assert data[9] == bcc and result.values is not None and result.describe()
    elif entry.mode is SendMode.TEXT:
        assert data == entry.text.encode(entry.encoding) + entry.ending.value.encode()


@fuzz(1000)
@given(st.dictionaries(st.sampled_from(["mode", "text", "ending", "encoding", "x"]),
                       st.one_of(st.text(max_size=10), st.sampled_from(
                           ["frame", "hex", "text", "lf", "CRLF", "none", "gbk", "utf-8"])),
                       max_size=5))
def test_a_saved_send_entry_is_read_back_or_refused(row):
    tried("send_entry")
    try:
        entry = SendEntry.from_strings(row)
    except ValueError:
        return
    assert SendEntry.from_strings(entry.to_strings()) == entry


# -- the command line ----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    """Paths a fuzzed argument may name: a directory, a FIFO nobody writes to, the endless and
    empty devices, captures, a file of hex text, a missing file."""
    base = tmp_path_factory.mktemp("fuzz")
    capture = base / "capture.bin"
    capture.write_bytes(b"\x00\x7b" + MANUAL_UPLINK * 3 + uplink(vx=5, bcc_delta=1) + b"\x7d")
    text = base / "hex.txt"
    text.write_text(MANUAL_UPLINK.hex(" "))
    found = [str(base), str(capture), str(text), str(base / "missing"), "", "-", ".",
             str(base / "missing") + "/x", str(capture) + "/x"]
    if hasattr(os, "mkfifo"):
        fifo = base / "fifo"
        os.mkfifo(fifo)
        found.append(str(fifo))
    found += [p for p in ("/dev/zero", "/dev/null", "/dev/full", "/dev/urandom", "/proc/self/fd/0")
              if os.path.exists(p)]
    return found


@pytest.fixture(autouse=True)
def quick_and_contained(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)
    monkeypatch.setattr(cli, "FIFO_WAIT_S", 0.01)  # a FIFO nobody writes to: refused at once
    from assistant import app  # no command opens the window: its arguments are checked, no window
    monkeypatch.setattr(app, "run_window", lambda port, lang, **options: 0)


NUMBER_WORDS = ["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e309", "-1e309", "1e-400",
                "0", "-0", "+0.5", ".5", "5.", "0x10", "0o7", "0b1", "1_000", "1__0", "١٢٣",
                "²", "1e3", "3.5", "3.5000001", "-3.5", "6", "255", "256", "-1", "2147483648",
                "9" * 400, "1" * 5000, "", " ", " 1 ", "1,5", "½", "\x00", "0e0", "--1", "abc"]
numbers = st.one_of(
    st.sampled_from(NUMBER_WORDS),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-(10 ** 30), max_value=10 ** 30).map(str),
    st.integers(min_value=-3, max_value=300).map(str),
    st.text(max_size=8),
)
SIM_WORDS = ["sim://", "sim://diff", "sim://akm", "sim://DIFF", "sim://nope", "sim:///mec",
             "sim://diff/x", "sim://diff?rate=", "sim://diff?rate=nan", "sim://diff?rate=1e9",
             "sim://diff?rate=20&rate=20", "sim://diff?seed=1.5", "sim://diff?recharge=2",
             "sim://diff?noise=-1", "sim://diff?&", "sim://diff?bogus", "sim://[", "sim://]",
             "sim://diff#x", "sim://diff?boot=1e308", "sim://%00", "sim:diff", "SIM://omni"]
urls = st.one_of(
    st.sampled_from(SIM_WORDS),
    st.sampled_from(["replay://", "replay://capture.bin", "replay:///nonexistent.cap",
                     "replay://?speed=2", "socket://", "socket://localhost", "socket://:1",
                     "socket://localhost:99999", "socket://[::1", "socket://localhost:0",
                     "socket://localhost:1?x=1", "loop://?bad=1", "loop://?logging=x",
                     "rfc2217://x", "rfc2217://x:70000", "foo://x", "://", "spy://",
                     "alt://x", "hwgrep://\x00", "COM7", "/dev/ttyUSB99", "", " "]),
    st.builds(lambda m, q: f"sim://{m}?{q}",
              st.sampled_from(["diff", "akm", "mec", "omni", "4wd", "x", ""]),
              st.lists(st.tuples(st.sampled_from(["rate", "battery", "boot", "watchdog",
                                                  "bad_bcc", "noise", "seed", "recharge", "x"]),
                                 numbers).map("=".join), max_size=3).map("&".join)),
    st.builds(lambda s, rest: f"{s}://{rest}", st.sampled_from(["sim", "replay", "socket",
                                                                "loop", "zzz"]),
              st.text(max_size=12)),
)
small_durations = st.one_of(st.sampled_from(["0.02", "0.05"]), numbers.filter(
    lambda t: not _runs_long(t)))


def _runs_long(text: str) -> bool:
    try:
        value = float(text)
    except ValueError:
        return False
    return value == value and value > 0.1  # a real drive or watch: kept short


def options(names: dict) -> st.SearchStrategy[list[str]]:
    """Some of the named options, each with a value from its strategy (None: a flag)."""
    def one(name):
        s = names[name]
        return st.just([name]) if s is None else s.map(lambda v: [name, v])
    return st.lists(st.sampled_from(sorted(names)), max_size=len(names), unique=True).flatmap(
        lambda chosen: st.tuples(*[one(n) for n in chosen]).map(
            lambda parts: [a for part in parts for a in part]))


@st.composite
def argvs(draw, paths):
    command = draw(st.sampled_from(["decode", "decode", "encode", "monitor", "send", "sim",
                                    "ports-ish", "junk"]))
    if command == "decode":
        argv = ["decode"] + draw(st.lists(hex_texts, max_size=3))
        argv += draw(options({"--file": st.sampled_from(paths), "--json": None,
                              "--commands": None, "--brief": None,
                              "--lang": st.sampled_from(["en", "zh", "fr", ""])}))
    elif command == "encode":
        argv = ["encode"] + draw(options({"--vx": numbers, "--vy": numbers, "--vz": numbers,
                                          "--mode": numbers, "--flag": numbers}))
    elif command in ("monitor", "send"):
        port = draw(st.one_of(urls, st.sampled_from(paths)))
        argv = [command, port, "--duration", draw(small_durations)]
        common = {"--baud": numbers}
        if command == "send":
            common.update({"--vx": numbers, "--vy": numbers, "--vz": numbers, "--rate": numbers,
                           "--reconnect-for": st.sampled_from(["0", "0.05", "-1", "nan", "1e9",
                                                               "abc"]), "--preamble": None})
        else:
            common.update({"--json": None, "--no-reconnect": None, "--no-stop-frame": None,
                           "--lang": st.sampled_from(["en", "zh", "x"])})
        argv += draw(options(common))
    elif command == "sim":
        # Without --pty/--tcp it never serves: every option is still checked on the way.
        argv = ["sim"] + draw(options({
            "--model": st.sampled_from(["diff", "akm", "x", ""]), "--rate": numbers,
            "--battery": numbers, "--boot": numbers, "--watchdog": numbers,
            "--bad-bcc": numbers, "--noise": numbers, "--seed": numbers, "--recharge": None,
            "--link": st.sampled_from(paths), "--host": st.text(max_size=70)}))
    elif command == "ports-ish":
        argv = draw(st.sampled_from([["udev-rule"], ["--version"], ["decode", "--help"],
                                     ["encode", "--binary", "--vx", "nan"], ["ports", "--x"]]))
    else:
        argv = draw(st.lists(st.one_of(st.text(max_size=10), st.sampled_from(
            ["--", "-", "--file", "--vx", "-h", "--port", "--lang", "zh", "sim://diff",
             "decode", "encode"])), max_size=5))
    return argv


def run_cli(argv: list[str], stdin_text: str = "") -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv, out=out, stdin=io.StringIO(stdin_text))
        except SystemExit as e:  # --help and --version: argparse's own exit, status 0
            code = e.code
    return code, out.getvalue(), err.getvalue()


ERROR_LINE = re.compile(r"^wheeltec-assistant: error: .+$")


def check_cli(argv: list[str], stdin_text: str = "") -> int:
    started = time.monotonic()
    code, out, err = run_cli(argv, stdin_text)
    elapsed = time.monotonic() - started
    if os.environ.get("FUZZ_TRACE"):  # argv, status and first stderr line of every input
        with open(os.environ["FUZZ_TRACE"], "a") as trace:
            trace.write(f"{code}\t{elapsed:.3f}\t{argv!r}\t{err.splitlines()[:1]!r}\n")
    assert "Traceback" not in err and "Exception" not in err, (argv, err)
    # one of the README's exit statuses (a path fuzzed as a port cannot be opened: 3)
    assert code in (OK, CHECK_FAILED, BAD_INPUT, PORT, OUTPUT_FAILED), (argv, code, err)
    if code == 2:
        lines = err.splitlines()
        assert len(lines) == 1 and ERROR_LINE.match(lines[0]), (argv, err)
        assert out == "", (argv, out)
    assert elapsed < 10, (argv, elapsed)  # nothing waits on the input for long
    return code


@fuzz(400)
@given(data=st.data())
def test_the_command_line_never_shows_a_traceback(paths, data):
    tried("cli")
    check_cli(data.draw(argvs(paths)))


@fuzz(400)
@given(st.one_of(hex_texts, st.text(max_size=200)), st.sampled_from([[], ["--json"],
                                                                     ["--commands", "--brief"]]))
def test_decode_of_any_text_on_stdin_is_events_or_one_line(text, flags):
    tried("cli_stdin")
    code = check_cli(["decode", *flags], text)
    if code == 0:
        assert check_hex(text) is not None  # decoded only what the reader accepts
    else:
        assert code == 2


@fuzz(200)
@given(st.one_of(st.sampled_from(["::1", "::", "127.0.0.1", "0.0.0.0", "", "localhost",
                                  "机" * 70, "a" * 64, "a\x00b", "::ffff:127.0.0.1",
                                  "1.2.3.4", "0", "."]),
                 st.text(alphabet="机器人ü\u0301\u200d", min_size=64, max_size=80),
                 st.text(min_size=1, max_size=30).map(lambda t: "\x00" + t),
                 st.ip_addresses().map(str)))
def test_the_simulators_listener_opens_or_refuses_in_words(host):
    """``sim --tcp --host`` with any host: a listening socket, or one ServeError line.  Only
    hosts that need no name server: a name it has to look up waits for the resolver (seconds
    where none answers), which is the resolver's time, not a hang of ours."""
    from assistant.sim.serve import ServeError, _listen
    tried("sim_host")
    try:
        listener = _listen(host, 0)
    except ServeError as e:
        assert str(e).startswith("cannot listen on ") and "\n" not in str(e)
        return
    listener.close()


# -- what the fuzzing found, kept as plain tests --------------------------------------------------

def test_a_pane_line_in_the_send_box_is_marked_at_its_bytes_not_its_clock():
    """byte_columns read a line copied from the traffic pane as plain hex, while parse_hex
    reads only its byte pairs: '--' (a gap line) had a byte column and no byte, and an error
    in a copied frame pointed at the clock's digits."""
    assert byte_columns("--") == []
    line = "12:00:01.250 TX 7C 00 00 00 64 00 00 00 00 1F 7D  vx 0.100 m/s"
    with pytest.raises(ComposeError) as caught:
        compose(SendEntry(SendMode.FRAME, line))
    assert caught.value.column == line.index("7C") + 1
    assert byte_columns(line) == [line.index("7C") + 1 + 3 * i for i in range(11)]


@pytest.mark.parametrize("value", ["1.797693134862316e+305", "-1e306", "1e308"])
def test_a_velocity_too_big_for_the_wire_is_refused_not_overflowed(value, capsys):
    """Found by FUZZ_RANDOM: a finite value times the field's scale became infinite, and
    rounding it raised OverflowError out of encode."""
    code, out, err = run_cli(["encode", f"--vx={value}"])
    assert code == 2 and "outside the int16 range" in err and "Traceback" not in err
