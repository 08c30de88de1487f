"""The command line and the window write one report: the remarks about a run and the port and
line it ran on come from verify/report.py for both, so neither front end forgets one."""
from __future__ import annotations

from assistant.link import LineSettings, UsbIdentity
from assistant.verify.checks import STAND_REMARK
from assistant.verify.report import port_and_line, run_remarks


def test_a_stand_run_is_remarked_on_from_either_front_end():
    for front in ("command line", "window"):
        assert run_remarks("diff", 1.0, "stand", "en", front=front) == [STAND_REMARK.en]
        assert run_remarks("diff", 1.0, "bench", "en", front=front) == []
    assert run_remarks("diff", 1.0, "stand", "zh", front="window") == [STAND_REMARK.zh]


def test_an_unknown_model_and_a_fast_sim_are_remarked_in_each_front_ends_words():
    cli = run_remarks("unknown", 4.0, "bench", "en", front="command line")
    window = run_remarks("unknown", 4.0, "bench", "en", front="window")
    assert cli[0].startswith("The model is unknown (no --model): ") and "give --model" in cli[0]
    assert window[0].startswith("The model is unknown: ") and "pick the model" in window[0]
    assert cli[1] == window[1] == ("Simulated chassis at 4× real time; every time in this "
                                   "report is the chassis's.")


def test_the_port_and_line_say_the_adapter_and_the_framing():
    settings = LineSettings("/dev/ttyUSB0", baud=115200, parity="even", stop_bits=2)
    identity = UsbIdentity(0x1a86, 0x7523, "A1", "1-1.2")
    port, line = port_and_line("/dev/ttyUSB0", "/dev/ttyUSB1", settings, identity)
    assert port == {"url": "/dev/ttyUSB0", "device": "/dev/ttyUSB1",
                    "usb": {"vid": "1a86", "pid": "7523", "serial_number": "A1",
                            "location": "1-1.2"}}
    assert line["baud"] == 115200 and line["framing"] == "8E2"
    sim_port, _ = port_and_line("sim://diff", "sim://diff", LineSettings("sim://diff"), None)
    assert sim_port["usb"] is None
