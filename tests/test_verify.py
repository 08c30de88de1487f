"""``wheeltec-assistant verify`` and the check library against the simulated chassis: every
model passes on the good simulator, each simulated fault fails the check it targets (and only
that one), the reports are what they claim (the JSON fits the schema in the repo, the HTML
references nothing outside itself, the JUnit XML has one testcase per check), and Ctrl-C in a
motion step leaves zero last on the wire.

The full runs use the simulator's ``timescale=4`` (its clock and verify's run 4 times real
time) and run three at a time in threads, once per module: ~45 s for ~30 runs.
"""
from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import threading
import xml.etree.ElementTree as ET
from concurrent.futures import ThreadPoolExecutor

import pytest
from wire import STOP_COMMAND

import assistant.link
from assistant.cli import main
from assistant.sim import SimConfig
from assistant.sim.serve import serve_pty
from assistant.verify import Evidence, Plan, Runner, load_schema, validate
from assistant.verify.report import to_html, to_junit

# Windows wakes a waiting thread on its timer's tick (up to 15.6 ms; later under Wine), which
# at 4 times real time is a quarter of the 0.5 s the stop check allows: half the speed there.
SCALE = 4 if os.name == "posix" else 2
MODELS = ("diff", "akm", "mec", "omni", "4wd")
# Each fault, the setup that shows it, and the verdicts it changes from the good run's.
FAULTS = {
    "reversed=left": ("stand", {"motion.vx.sign": "fail", "motion.vx.gain": "fail",
                                "motion.vz.sign": "fail", "motion.vz.gain": "fail",
                                "motion.vx.rise": "n/a", "motion.vz.rise": "n/a"}),
    "reverse_z=1": ("stand", {"motion.vz.sign": "fail"}),
    "model_scale=1.3": ("floor", {"floor.yaw_vs_gyro": "fail"}),
    "model_scale=1.3&on_stand": ("stand", {}),  # command and feedback scale alike: unseen here
    "imu_axes=xy-z": ("floor", {"floor.yaw_vs_gyro": "fail"}),
    "imu_axes=zyx": ("floor", {"floor.yaw_vs_gyro": "fail"}),
    "battery=20.9": ("stand", {"battery": "warn"}),
    "battery=19.5": ("bench", {"battery": "fail"}),
    "selftest_failed=1": ("stand", {"motion.selftest": "fail", **{
        f"motion.{a}.{k}": "n/a" for a in ("vx", "vz") for k in ("sign", "gain", "rise")},
        "motion.stop": "n/a", "stand.no_yaw": "n/a", "watchdog": "n/a"}),
    "rate=30": ("stand", {"link.rate": "fail"}),
    "watchdog=1": ("stand", {}),  # info either way; its value changes (below)
    "gyro_bias=0.05": ("stand", {"imu.gyro_bias": "fail"}),
    "bad_bcc=0.01": ("bench", {"link.bcc": "fail"}),
    "noise=0.05": ("bench", {"link.stray": "warn"}),
    "wheels_down": ("stand", {"stand.no_yaw": "fail"}),  # a stand run with the wheels on the floor
}


@pytest.fixture(autouse=True)
def no_process_wide_guards(monkeypatch):
    monkeypatch.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)


def sim_url(model: str, setup: str, fault: str = "") -> str:
    params = [f"timescale={SCALE}"]
    on_stand = setup == "stand" and fault != "wheels_down"
    if fault.endswith("&on_stand"):
        fault = fault.split("&")[0]
    if on_stand:
        params.append("stand=1")
    if fault and fault != "wheels_down":
        params.append(fault)
    return f"sim://{model}?{'&'.join(params)}"


def run_verify(url: str, setup: str, folder, name: str, *extra: str) -> tuple[int, dict, str]:
    report = os.path.join(folder, f"{name}.json")
    out = io.StringIO()
    code = main(["verify", url, "--setup", setup, "--yes", "--json", report, *extra], out=out,
                stdin=io.StringIO(""))
    with open(report, encoding="utf-8") as f:
        return code, json.load(f), out.getvalue()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every scenario once, side by side: (model, setup, fault) -> (exit status, report, out)."""
    folder = tmp_path_factory.mktemp("verify")
    scenarios = [(m, s, "") for m in MODELS for s in ("stand", "floor")]
    scenarios += [("diff", s, "") for s in ("bench",)]
    scenarios += [("diff", setup, fault) for fault, (setup, _) in FAULTS.items()]
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)
        with ThreadPoolExecutor(max_workers=3) as pool:
            futures = {key: pool.submit(run_verify, sim_url(*key), key[1], folder,
                                        f"{key[0]}-{key[1]}-{i}")
                       for i, key in enumerate(scenarios)}
            return {key: f.result() for key, f in futures.items()}


def verdicts(report: dict) -> dict[str, str]:
    return {c["id"]: c["verdict"] for c in report["checks"]}


OPTIONAL_NA = {"boot.gate", "imu.tilt", "floor.distance"}


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("setup", ("stand", "floor"))
def test_every_model_passes_every_applicable_check_on_the_good_simulator(runs, model, setup):
    code, report, out = runs[(model, setup, "")]
    v = verdicts(report)
    bad = {k: (x, next(c["why"]["en"] for c in report["checks"] if c["id"] == k))
           for k, x in v.items() if x not in ("pass", "info") and k not in OPTIONAL_NA}
    assert not bad, out
    assert code == 0 and report["verdict"] == "pass"
    axes = {"diff": ["vx", "vz"], "akm": ["vx", "vz"], "mec": ["vx", "vy", "vz"],
            "omni": ["vx", "vy", "vz"], "4wd": ["vx", "vz"]}[model]
    assert report["model"] == {"name": model, "source": "url", "axes": axes}
    assert [s["axis"] for s in report["steps"]] == axes
    assert {f"motion.{a}.{k}" for a in axes for k in ("sign", "gain", "rise")} <= set(v)
    assert ("stand.no_yaw" in v) == (setup == "stand")
    assert ("floor.yaw_vs_gyro" in v) == (setup == "floor")
    assert "".join(out.splitlines()[-1:]).startswith("PASS")


def test_bench_runs_no_motion_and_passes(runs):
    code, report, _ = runs[("diff", "bench", "")]
    assert code == 0 and report["motion"]["state"] == "not planned"
    assert not any(c["id"].startswith("motion.") for c in report["checks"])
    assert report["steps"] == []


@pytest.mark.parametrize("fault", FAULTS)
def test_each_fault_fails_its_own_check_and_leaves_the_others(runs, fault):
    setup, changes = FAULTS[fault]
    _, good, _ = runs[("diff", setup, "")]
    code, report, out = runs[("diff", setup, fault)]
    expected = {**verdicts(good), **changes}
    assert verdicts(report) == expected, out
    assert code == (1 if "fail" in changes.values() else 0)


def _check(report: dict, check_id: str) -> dict:
    return next(c for c in report["checks"] if c["id"] == check_id)


def test_the_faults_are_measured_with_the_values_that_name_them(runs):
    def value(fault, check_id):
        return _check(runs[("diff", FAULTS[fault][0], fault)][1], check_id)["value"]
    assert value("rate=30", "link.rate") == pytest.approx(30, rel=0.03)
    assert value("model_scale=1.3", "floor.yaw_vs_gyro") == pytest.approx(1.3, abs=0.06)
    assert value("imu_axes=xy-z", "floor.yaw_vs_gyro") == pytest.approx(-1.0, abs=0.06)
    assert abs(value("imu_axes=zyx", "floor.yaw_vs_gyro")) < 0.1
    assert value("gyro_bias=0.05", "imu.gyro_bias") == pytest.approx(0.05, abs=0.005)
    assert value("battery=20.9", "battery") == pytest.approx(20.9, abs=0.05)
    assert value("battery=19.5", "battery") < 20.0
    assert value("reverse_z=1", "motion.vz.sign") == pytest.approx(-0.5, abs=0.03)
    assert value("reversed=left", "motion.vx.gain") < 0.1
    assert abs(value("wheels_down", "stand.no_yaw")) == pytest.approx(0.5, abs=0.05)
    assert value("bad_bcc=0.01", "link.bcc") < 99.9
    assert value("noise=0.05", "link.stray") > 0
    # the watchdog is information: none on the stock simulator, ~1 s with watchdog=1
    assert _check(runs[("diff", "stand", "")][1], "watchdog")["value"] == "none"
    assert value("watchdog=1", "watchdog") == pytest.approx(1.05, abs=0.2)
    st = _check(runs[("diff", "stand", "selftest_failed=1")][1], "motion.selftest")
    assert "self-test" in st["why"]["en"] and "enable" in st["why"]["en"]


def test_every_report_fits_the_schema_kept_in_the_repo(runs):
    for key, (_, report, _) in runs.items():
        assert validate(report) == [], key
    _, report, _ = runs[("diff", "stand", "")]
    broken = json.loads(json.dumps(report))
    broken["checks"][0]["verdict"] = "maybe"
    del broken["firmware"]
    errors = validate(broken)
    assert any("verdict" in e for e in errors) and any("firmware" in e for e in errors)
    assert load_schema()["properties"]["schema"] == {"const": 1}


def test_html_is_self_contained_bilingual_and_shows_each_step(runs):
    _, report, _ = runs[("mec", "stand", "")]
    for lang, word in (("en", "PASS"), ("zh", "通过")):
        page = to_html(report, lang)
        low = page.lower()
        for reference in ("http:", "https:", "src=", "href=", "url(", "@import", "<script",
                          "<link", "=\"//", "<iframe", "<img", "<object"):
            assert reference not in low, reference
        assert page.index(word) < page.index("<table")  # the verdict first
        assert page.count("<svg") == 3 and "@media print" in page and "A4" in page
    _, failed, _ = runs[("diff", "stand", "reverse_z=1")]
    assert "不通过" in to_html(failed, "zh")


def test_junit_has_one_testcase_per_check_and_skips_the_na(runs):
    _, report, _ = runs[("diff", "stand", "selftest_failed=1")]
    suite = ET.fromstring(to_junit(report))
    cases = suite.findall("testcase")
    assert [c.get("name") for c in cases] == [c["id"] for c in report["checks"]]
    skipped = [c.get("name") for c in cases if c.find("skipped") is not None]
    failed = [c.get("name") for c in cases if c.find("failure") is not None]
    assert skipped == [c["id"] for c in report["checks"] if c["verdict"] == "n/a"]
    assert failed == ["motion.selftest"]
    assert suite.get("tests") == str(len(cases)) and suite.get("failures") == "1"


def test_the_firmware_file_operator_and_notes_are_recorded(tmp_path):
    fw = tmp_path / "C50X.hex"
    fw.write_bytes(b":10000000" * 100)
    import hashlib
    code, report, _ = run_verify(f"sim://diff?timescale={SCALE}", "bench", tmp_path, "fw",
                                 "--firmware", str(fw), "--operator", "Li Wei", "--notes", "line 3",
                                 "--junit", str(tmp_path / "r.xml"), "--html",
                                 str(tmp_path / "r.html"), "--capture", str(tmp_path / "r.wtcap"))
    assert code == 0
    assert report["firmware"] == {"name": "C50X.hex", "bytes": 900,
                                  "sha256": hashlib.sha256(fw.read_bytes()).hexdigest()}
    assert report["operator"] == "Li Wei" and report["notes"] == "line 3"
    from assistant.capture import RX, Capture
    with Capture(str(tmp_path / "r.wtcap")) as cap:
        assert sum(1 for r in cap.records() if r.kind == RX) > 5  # the reads of the run
    assert (tmp_path / "r.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_without_yes_or_a_terminal_motion_is_na_and_nothing_moves(tmp_path, capsys):
    report = tmp_path / "r.json"
    code = main(["verify", f"sim://diff?timescale={SCALE}&stand=1", "--setup", "stand",
                 "--json", str(report)], out=io.StringIO(), stdin=io.StringIO(""))
    r = json.loads(report.read_text(encoding="utf-8"))
    assert code == 0 and r["motion"] == {"planned": True, "confirmed": False,
                                         "confirmed_by": "", "state": "not confirmed"}
    assert all(c["verdict"] == "n/a" for c in r["checks"] if c["id"].startswith("motion."))
    assert "motion checks are n/a" in capsys.readouterr().err


def test_an_unknown_model_drives_vx_and_vz_only():
    assert [a for a, _, _ in Plan("stand", "unknown", motion=True).steps()] == ["vx", "vz"]
    assert [a for a, _, _ in Plan("floor", "akm", motion=True).steps()] == ["vx", "vz"]
    assert Plan("bench", "mec").steps() == []


@pytest.mark.parametrize("argv", [
    ["verify", "sim://diff", "--setup", "roof"],
    ["verify", "sim://diff", "--setup", "bench", "--model", "tank"],
    ["verify", "sim://diff", "--setup", "bench", "--firmware", "/nonexistent/fw.hex"],
    ["verify", "sim://diff?reversed=up", "--setup", "bench"],
    ["verify", "sim://diff", "--setup", "bench", "--json", "/nonexistent/dir/r.json"],
])
def test_bad_input_is_exit_2(argv, capsys):
    assert main(argv, out=io.StringIO(), stdin=io.StringIO("")) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.strip()


def test_a_port_that_cannot_be_opened_is_exit_3(tmp_path, capsys):
    code = main(["verify", str(tmp_path / "ttyUSB9"), "--setup", "bench"], out=io.StringIO(),
                stdin=io.StringIO(""))
    assert code == 3 and "cannot open" in capsys.readouterr().err


class _Tape:
    """The operator of floor.distance: agrees, and reads the tape as the encoders say × k."""

    def __init__(self, runner_box, k: float) -> None:
        self.box, self.k = runner_box, k

    def confirm(self, text) -> bool:
        return "floor.distance" in text.en

    def ask_number(self, text) -> float:
        m = self.box[0].measured
        import numpy as np
        drive = m.evidence.window(m.steps[-1].t_end)
        return float(np.trapezoid(drive["vx"], drive.t)) * self.k


def _run_floor_with_tape(k: float) -> dict:
    from assistant.link import Link, LineSettings, LinkListener
    ev = Evidence(SCALE)

    class Feed(LinkListener):
        def on_traffic(self, item):
            ev.add(item)
    link = Link(LineSettings(f"sim://diff?timescale={SCALE}"), Feed(), reconnect=False,
                command_rate=100)
    link.set_poll_interval(0.002)
    thread = threading.Thread(target=link.run, daemon=True)
    thread.start()
    box = [None]
    runner = Runner(link, ev, Plan("floor", "diff", motion=True), operator=_Tape(box, k))
    box[0] = runner
    try:
        results = runner.run()
    finally:
        link.close()
        thread.join(5)
    return {r.id: r for r in results}


def test_floor_distance_compares_the_encoders_with_the_operators_tape():
    assert _run_floor_with_tape(1.0)["floor.distance"].verdict == "pass"
    r = _run_floor_with_tape(1.25)["floor.distance"]
    assert r.verdict == "fail" and r.value == pytest.approx(0.5, abs=0.03)


def test_boot_watches_the_gate_and_the_self_test_drive(tmp_path):
    code, report, out = run_verify(f"sim://diff?timescale={SCALE}&stand=1&boot=10", "stand",
                                   tmp_path, "boot", "--boot")
    gate = _check(report, "boot.gate")
    assert gate["verdict"] == "pass" and gate["value"] == pytest.approx(10, abs=0.3), out
    assert gate["detail"]["selftest_peak"] == pytest.approx(0.2, abs=0.02)
    assert code == 0
    code, report, out = run_verify(
        f"sim://diff?timescale={SCALE}&stand=1&boot=10&selftest_failed=1", "stand", tmp_path,
        "boot-failed", "--boot")
    v = verdicts(report)
    assert v["boot.gate"] == "fail" and v["motion.selftest"] == "fail" and code == 1
    assert v["motion.vx.sign"] == "n/a"


# -- Ctrl-C in a real process, against a simulated chassis on a pty --------------------------------

@pytest.mark.skipif(os.name != "posix", reason="pty pairs are POSIX")
def test_sigint_during_a_motion_step_leaves_zero_last_on_the_wire(tmp_path):
    got = bytearray()
    lock = threading.Condition()

    def tap(direction, data):
        if direction == "tx":
            with lock:
                got.extend(data)
                lock.notify_all()
    ready, stop = [], threading.Event()
    server = threading.Thread(target=serve_pty, args=(SimConfig(stand=True),),
                              kwargs={"on_ready": ready.append, "stop": stop, "tap": tap},
                              daemon=True)
    server.start()
    moving = bytes.fromhex("7B 00 00 00 64 00 00 00 00 1F 7D")  # vx 0.1 m/s
    try:
        with lock:
            assert lock.wait_for(lambda: ready, 5)
        proc = subprocess.Popen([sys.executable, "-m", "assistant", "verify", ready[0],
                                 "--setup", "stand", "--yes", "--model", "diff"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            with lock:
                assert lock.wait_for(lambda: moving in got, 20), bytes(got).hex(" ")
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=10)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        with lock:
            lock.wait_for(lambda: False, 0.3)
            wire = bytes(got)
        assert wire.endswith(STOP_COMMAND), wire[-40:].hex(" ")
        assert proc.returncode == 130, err
        assert "Traceback" not in err and "zero was sent" in err
    finally:
        stop.set()
        server.join(5)
