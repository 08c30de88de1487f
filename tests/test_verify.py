"""``wheeltec-assistant verify`` and the check library against the simulated chassis: every
model passes on the good simulator, each simulated fault fails the check it targets (and only
that one), the reports are what they claim (the JSON fits the schema in the repo, the HTML
references nothing outside itself, the JUnit XML has one testcase per check), and Ctrl-C in a
motion step leaves zero last on the wire.

The full runs use the simulator's ``timescale=4`` (its clock and verify's run 4 times real
time) and run three at a time in threads, once per module: ~80 s for ~50 runs.  The simulator
runs its defaults, the C50X firmware's rules (``firmware=c50x``) and its integer speed loop
(``motor=firmware``), unless a scenario says otherwise.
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
from assistant.verify.checks import Step
from assistant.verify.report import to_html, to_junit

# Windows wakes a waiting thread on its timer's tick (up to 15.6 ms; later under Wine), which
# at 4 times real time is a quarter of the 0.5 s the stop check allows: half the speed there.
SCALE = 4 if os.name == "posix" else 2
MODELS = ("diff", "akm", "mec", "omni", "4wd")
# Each fault, the setup that shows it, and the verdicts it changes from the good run's.
FAULTS = {
    # the speed loop drives a motor wired backwards (its encoder seeing it) to full speed
    "reversed=left": ("stand", {"motion.vx.sign": "fail", "motion.vx.gain": "fail",
                                "motion.vz.sign": "fail", "motion.vz.gain": "fail",
                                "motion.stop": "fail"}),
    # a wheel reversed together with its encoder: only the gyro on the floor sees it
    "reverse_wheel_encoder=A": ("floor", {"motion.straight_yaw": "fail",
                                          "floor.yaw_vs_gyro": "fail"}),
    "reverse_wheel_encoder=A&on_stand": ("stand", {}),
    # a slower motor under the firmware's loop: a slow rise and stop, not a wrong gain
    "motor_speed=1": ("stand", {"motion.vx.rise": "fail", "motion.vz.rise": "fail",
                                "motion.stop": "fail"}),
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
    # older firmware: the same verdicts, from flag_stop 0 and no motion
    "selftest_failed=1&firmware=c50c": ("stand", {"motion.selftest": "fail", **{
        f"motion.{a}.{k}": "n/a" for a in ("vx", "vz") for k in ("sign", "gain", "rise")},
        "motion.stop": "n/a", "stand.no_yaw": "n/a", "watchdog": "n/a"}),
    "firmware=c50c": ("stand", {}),
    "motor=ideal": ("stand", {}),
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
    fault = fault.removesuffix("&on_stand")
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
    assert value("reversed=left", "motion.vx.gain") > 5  # run away to full speed
    assert "ran away" in _check(runs[("diff", "stand", "reversed=left")][1],
                                "motion.vx.sign")["why"]["en"]
    # a wheel reversed with its encoder: the body turns at ~2 v / W while vz reads 0
    straight = _check(runs[("diff", "floor", "reverse_wheel_encoder=A")][1], "motion.straight_yaw")
    assert abs(straight["value"]) == pytest.approx(0.49, abs=0.05)
    assert abs(straight["detail"]["reported_vz"]) < 0.01
    assert "motor and its encoder are both reversed" in straight["why"]["en"]
    assert "see motion.straight_yaw" in _check(runs[("diff", "floor", "reverse_wheel_encoder=A")][1],
                                               "floor.yaw_vs_gyro")["why"]["en"]
    # the slow motor is measured once it settles: the firmware loop's own steady value
    for axis in ("vx", "vz"):
        assert value("motor_speed=1", f"motion.{axis}.gain") == pytest.approx(1.0, abs=0.06)
    assert abs(value("wheels_down", "stand.no_yaw")) == pytest.approx(0.5, abs=0.05)
    assert value("bad_bcc=0.01", "link.bcc") < 99.9
    assert value("noise=0.05", "link.stray") > 0
    # the watchdog is information: none on the stock simulator, ~1 s with watchdog=1
    assert _check(runs[("diff", "stand", "")][1], "watchdog")["value"] == "none"
    assert value("watchdog=1", "watchdog") == pytest.approx(1.05, abs=0.2)
    st = _check(runs[("diff", "stand", "selftest_failed=1")][1], "motion.selftest")
    assert "flag_stop is 1 from the start of motion" in st["why"]["en"]
    assert "self-test failed" in st["why"]["en"] and "not the 20 V cut-off" in st["why"]["en"]
    assert st["detail"]["battery_v"] == pytest.approx(24.0, abs=0.1)
    old = _check(runs[("diff", "stand", "selftest_failed=1&firmware=c50c")][1], "motion.selftest")
    assert "flag_stop is 0 but nothing moved" in old["why"]["en"] and "enable" in old["why"]["en"]
    # the good firmware chassis: the integer loop's residue is a stop, and said
    stop = _check(runs[("diff", "stand", "")][1], "motion.stop")
    assert 0.005 < stop["detail"]["residue"]["vz"] <= 0.02 and stop["verdict"] == "pass"


def test_a_stand_report_says_what_a_stand_cannot_see(runs):
    _, report, _ = runs[("diff", "stand", "reverse_wheel_encoder=A&on_stand")]
    assert report["verdict"] == "pass"
    assert any("motion.straight_yaw on the floor" in r and "motor and encoder are both reversed"
               in r for r in report["remarks"])
    _, floor, _ = runs[("diff", "floor", "")]
    assert not any("straight_yaw" in r for r in floor["remarks"])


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


# Watched from power-on (--boot): (model, setup, URL parameters) -> (exit, report, out).
BOOTS = [("diff", "stand", "boot=10"), ("mec", "floor", "boot=10"),
         ("diff", "bench", "boot=10"), ("diff", "stand", "boot=10&selftest_failed=1"),
         ("diff", "stand", "boot=10&firmware=c50c"),
         ("diff", "stand", "boot=10&firmware=c50c&selftest_failed=1"),
         ("diff", "stand", "boot=10&reversed=left"),  # the self-test catches a reversed motor
         ("diff", "stand", "")]  # no boot gate: it was on already


@pytest.fixture(scope="module")
def boots(tmp_path_factory):
    folder = tmp_path_factory.mktemp("boot")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(assistant.link, "install_exit_guards", lambda *a, **k: None)
        with ThreadPoolExecutor(max_workers=3) as pool:
            futures = {key: pool.submit(run_verify, sim_url(key[0], key[1], key[2]), key[1],
                                        folder, f"boot-{i}", "--boot")
                       for i, key in enumerate(BOOTS)}
            return {key: f.result() for key, f in futures.items()}


@pytest.mark.parametrize("key", BOOTS[:3])
def test_a_good_c50x_watched_from_power_on_passes(boots, key):
    code, report, out = boots[key]
    gate = _check(report, "boot.gate")
    assert gate["verdict"] == "pass" and gate["value"] == pytest.approx(10, abs=0.3), out
    assert gate["detail"]["selftest_peak"] == pytest.approx(0.2, abs=0.02)
    # flag_stop is 0 through a C50X's gate, and that is what a good one does
    assert "flag_stop 0 throughout" in gate["why"]["en"]
    assert gate["detail"]["probe"] == (key[1] != "bench")  # no probe command without motion
    assert code == 0 and report["verdict"] == "pass", out


def test_a_c50x_whose_self_test_failed_fails_the_gate_and_the_motors_at_once(boots):
    code, report, out = boots[("diff", "stand", "boot=10&selftest_failed=1")]
    gate, st = _check(report, "boot.gate"), _check(report, "motion.selftest")
    assert gate["verdict"] == "fail" and "flag_stop rose to 1" in gate["why"]["en"], out
    assert gate["value"] == pytest.approx(10, abs=0.3)
    assert st["verdict"] == "fail" and "flag_stop is 1 from the start" in st["why"]["en"]
    assert verdicts(report)["motion.vx.sign"] == "n/a" and code == 1


def test_older_firmware_keeps_its_own_gate_and_its_silent_self_test_failure(boots):
    code, report, out = boots[("diff", "stand", "boot=10&firmware=c50c")]
    gate = _check(report, "boot.gate")
    assert gate["verdict"] == "pass" and "flag_stop 1 through the gate" in gate["why"]["en"], out
    assert gate["detail"]["selftest_peak"] == pytest.approx(0.1, abs=0.02) and code == 0
    code, report, out = boots[("diff", "stand", "boot=10&firmware=c50c&selftest_failed=1")]
    gate, st = _check(report, "boot.gate"), _check(report, "motion.selftest")
    assert gate["verdict"] == "fail" and "No self-test drive" in gate["why"]["en"], out
    assert st["verdict"] == "fail" and "flag_stop is 0 but nothing moved" in st["why"]["en"]


def test_a_motor_wired_backwards_drives_the_self_test_the_wrong_way_and_fails_it(boots):
    code, report, out = boots[("diff", "stand", "boot=10&reversed=left")]
    gate, st = _check(report, "boot.gate"), _check(report, "motion.selftest")
    assert gate["verdict"] == "fail" and "went the wrong way" in gate["why"]["en"], out
    assert gate["value"] == pytest.approx(10, abs=0.3)  # not taken for the probe obeyed
    assert st["verdict"] == "fail" and "flag_stop is 1 from the start" in st["why"]["en"]


def test_a_chassis_that_was_on_already_obeys_the_probe_and_fails_the_gate(boots):
    code, report, out = boots[("diff", "stand", "")]
    gate = _check(report, "boot.gate")
    assert gate["verdict"] == "fail" and "not being ignored" in gate["why"]["en"], out
    assert gate["value"] < 1.0 and code == 1


def _runner_on(url: str, plan: Plan) -> tuple[Runner, list[tuple[object, float]]]:
    """A Runner against a simulated chassis in this process; the events with their time."""
    from assistant.link import Link, LineSettings, LinkListener
    ev = Evidence(SCALE)

    class Feed(LinkListener):
        def on_traffic(self, item):
            ev.add(item)
    link = Link(LineSettings(url), Feed(), reconnect=False, command_rate=100)
    link.set_poll_interval(0.002)
    thread = threading.Thread(target=link.run, daemon=True)
    thread.start()
    events: list[tuple[object, float]] = []
    runner = Runner(link, ev, plan, on_event=lambda e: events.append((e, runner.now())))
    try:
        runner.run()
    finally:
        link.close()
        thread.join(5)
    return runner, events


def test_a_failed_self_test_fails_motion_selftest_within_3_s_of_motion_starting():
    runner, events = _runner_on(f"sim://diff?timescale={SCALE}&stand=1&selftest_failed=1",
                                Plan("stand", "diff", motion=True))
    from assistant.verify import CheckDone
    done = [(e.result, t) for e, t in events
            if isinstance(e, CheckDone) and e.result.id == "motion.selftest"]
    (result, t), = done
    assert result.verdict == "fail" and runner.measured.motion == "flag_stop"
    assert t - runner.measured.rest[1] <= 3.0  # motion starts when the rest phase ends


# -- the checks on synthetic evidence: the stop's residue and the settled gain -------------------

def _evidence(*runs: tuple[float, dict]) -> Evidence:
    """20 frames a second from t = 0: each run is (seconds, uplink fields in wire units)."""
    from wire import uplink
    from assistant.traffic import Received
    from assistant.protocol import StreamParser
    ev, parser, t = Evidence(), StreamParser(), 0.0
    for seconds, fields in runs:
        for _ in range(round(seconds / 0.05)):
            t += 0.05
            data = uplink(**fields)
            ev.add(Received(0.0, t, parser.offset, data, parser.feed(data)))
    return ev


def _judge(check_id: str, ev: Evidence, step: Step):
    from assistant.verify.checks import Measured, catalogue
    check = next(c for c in catalogue(("vx", "vz")) if c.id == check_id)
    return check.evaluate(Measured(ev, "stand", motion="done", steps=[step]))


@pytest.mark.parametrize("residue_mrad, clears_after_s, verdict", [
    (0, 0.0, "pass"), (15, 9.0, "pass"),  # the firmware loop's residue: a stop
    (25, 4.5, "warn"),  # over 0.02, under 0.03, gone by 6 s: the parking check clears it
    (25, 9.0, "fail"),  # never cleared
    (45, 4.5, "fail"),  # too much to be the integer loop's
])
def test_motion_stop_takes_the_integer_loops_residue_and_its_parking_clear(
        residue_mrad, clears_after_s, verdict):
    # a vz step: +0.5 for 1.5 s, −0.5 for 1.5 s, zero at 3.0 s, a 0.25 s ramp down
    ev = _evidence((1.5, {"vz": 500}), (1.5, {"vz": -500}), (0.25, {"vz": -250}),
                   (clears_after_s, {"vz": -residue_mrad}), (8.0 - clears_after_s, {}))
    step = Step("vz", (0, 0, 0.5), (0, 0, -0.5), t_plus=0.0, t_minus=1.5, t_zero=3.0,
                t_end=9.0)
    result = _judge("motion.stop", ev, step)
    assert result.verdict == verdict, result.why.en
    if verdict == "warn":
        assert "parking check" in result.why.en and result.value == pytest.approx(4.75, abs=0.06)


def test_the_gain_is_the_settled_value_not_the_value_at_a_fixed_time():
    # A slow first-order rise (0.6 s) held 4 s a half: at 0.75-1.5 s it is still ~0.86
    import math
    def rise(sign, seconds):
        return [(0.05, {"vx": round(sign * 100 * (1 - math.exp(-(i + 1) * 0.05 / 0.6)))})
                for i in range(round(seconds / 0.05))]
    ev = _evidence(*rise(1, 4.0), *rise(-1, 4.0), (1.0, {}))
    step = Step("vx", (0.1, 0, 0), (-0.1, 0, 0), t_plus=0.0, t_minus=4.0, t_zero=8.0, t_end=9.0)
    result = _judge("motion.vx.gain", ev, step)
    assert result.verdict == "pass" and result.value == pytest.approx(1.0, abs=0.03)
    assert all(1.5 < s < 4.0 for s in result.detail["settled_s"])
    # never flat: an oscillation of ±5 % is not settled, whatever its mean
    wobble = [(0.05, {"vx": 100 + (5 if i % 10 < 5 else -5)}) for i in range(80)]
    ev = _evidence(*wobble, *[(0.05, {"vx": -f["vx"]}) for _, f in wobble], (1.0, {}))
    result = _judge("motion.vx.gain", ev, step)
    assert result.verdict == "warn" and "never held" in result.why.en


# A slow motor's + half as a run recorded it (motor_speed=1 at timescale 4, vx 0.1 m/s): chassis
# seconds from the + step and vx in mm/s.  The runner judged it settled at 2.125 s (43 frames) and
# sent the − step, on the wire at 2.179 s; the 44th frame (97, at 2.176 s) came between, and over
# all 44 "flat to the end" fails by a hair (the criterion sits on its edge during the last creep).
SLOW_CREEP_T = [0.029, 0.077, 0.127, 0.186, 0.231, 0.275, 0.328, 0.375, 0.429, 0.478, 0.524, 0.577,
                0.625, 0.678, 0.726, 0.778, 0.825, 0.878, 0.925, 0.978, 1.027, 1.076, 1.126, 1.177,
                1.226, 1.275, 1.328, 1.379, 1.424, 1.476, 1.527, 1.575, 1.625, 1.678, 1.725, 1.776,
                1.827, 1.881, 1.926, 1.975, 2.034, 2.076, 2.125, 2.176]
SLOW_CREEP_VX = [2, 9, 16, 23, 30, 36, 41, 46, 51, 55, 59, 63, 66, 69, 71, 73, 76, 78, 80, 81, 83,
                 84, 85, 86, 87, 89, 89, 90, 90, 92, 92, 92, 93, 94, 94, 94, 95, 95, 95, 96, 96, 96,
                 96, 97]


def _evidence_at(frames) -> Evidence:
    """(chassis second, uplink fields in wire units) per frame."""
    from wire import uplink
    from assistant.traffic import Received
    from assistant.protocol import StreamParser
    ev, parser = Evidence(), StreamParser()
    for t, fields in frames:
        data = uplink(**fields)
        ev.add(Received(0.0, t, parser.offset, data, parser.feed(data)))
    return ev


def test_the_gain_judges_the_frames_the_runner_judged_settled():
    from assistant.verify.checks import settle_band, settled_at
    half, judged = 2.179, 2.125
    plus = list(zip(SLOW_CREEP_T, SLOW_CREEP_VX))
    ev = _evidence_at([(t, {"vx": v}) for t, v in plus] + [(half + t, {"vx": -v}) for t, v in plus]
                      + [(2 * half + 0.05 * (i + 1), {}) for i in range(20)])
    step = Step("vx", (0.1, 0, 0), (-0.1, 0, 0), t_plus=0.0, t_minus=half, t_zero=2 * half,
                t_end=2 * half + 1.0)
    band = settle_band(_judge_limits("motion.vx.gain"), 0.1)
    assert settled_at(ev.window(0.0, judged + 1e-6), "vx", band, 0.5) is not None  # its judgement
    assert settled_at(ev.window(0.0, half), "vx", band, 0.5) is None  # with the 44th frame
    step.judged_plus, step.judged_minus = judged, half + judged
    result = _judge("motion.vx.gain", ev, step)
    assert result.verdict == "pass", result.why.en
    assert result.value == pytest.approx(0.96, abs=0.01)  # the steady value takes in the 44th
    # no judgement (the runner held the half to max_hold_s): the whole half decides, as before
    step.judged_plus = step.judged_minus = None
    assert _judge("motion.vx.gain", ev, step).verdict == "warn"


def _judge_limits(check_id: str) -> dict:
    from assistant.verify.checks import catalogue
    return next(c for c in catalogue(("vx", "vz")) if c.id == check_id).limits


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


def _runner_on_clock(clock: dict) -> Runner:
    """A runner on a clock the test moves (chassis seconds; Evidence at scale 1)."""
    return Runner(None, Evidence(1.0), Plan("stand"), clock=lambda: clock["t"], poll_s=0.0)


def test_a_silence_the_runner_did_not_watch_is_not_a_lost_link():
    # A loaded machine: the runner's thread (and the link's) did not run for 3 s.  The frames
    # come when they run again; the run goes on instead of ending "the link went away".
    clock = {"t": 100.0}
    runner = _runner_on_clock(clock)
    runner.evidence.last_frame_t = 100.0
    looks = []

    def done() -> bool:
        looks.append(clock["t"])
        if len(looks) == 1:
            clock["t"] += 3.0  # starved between two looks
        elif len(looks) == 2:
            runner.evidence.last_frame_t = clock["t"]  # the link read on as soon as it ran
            clock["t"] += 0.01
        return len(looks) == 3

    assert runner._wait_until(done, 10.0, "waiting") is True
    assert not runner.aborted and not runner.lost


def test_a_silence_the_runner_watched_for_quiet_s_is_a_lost_link():
    from assistant.verify.runner import Aborted
    clock = {"t": 100.0}
    runner = _runner_on_clock(clock)
    runner.evidence.last_frame_t = 100.0

    def done() -> bool:
        clock["t"] += 0.05  # looking every 50 ms; no frame comes
        return False

    with pytest.raises(Aborted):
        runner._wait_until(done, 10.0, "waiting")
    assert runner.lost and "no status frame for 2." in runner.abort_reason
