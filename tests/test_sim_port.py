"""``sim://`` as a pyserial port: URL parsing, real-clock reads at the rate, writes, cancel."""
from __future__ import annotations

import threading
import time

import pytest
import serial

import assistant.sim
from assistant.sim import SimConfig, format_sim_url, parse_sim_url
from assistant.sim.protocol_sim import BACKLOG_BYTES
from wire import command, reference_scan


@pytest.fixture
def open_port():
    ports = []

    def opener(url: str, **kwargs) -> serial.SerialBase:
        port = serial.serial_for_url(url, **kwargs)
        ports.append(port)
        return port

    yield opener
    for port in ports:
        port.close()


def good_uplinks(data: bytes) -> list[bytes]:
    return [e[3] for e in reference_scan(data) if e[0] == "frame" and e[1] == "uplink"]


# -- the URL ----------------------------------------------------------------------------------

def test_every_parameter_of_the_url_reaches_the_config():
    config = parse_sim_url("sim://omni?rate=50&battery=12.5&boot=10&watchdog=1.5&bad_bcc=0.01"
                           "&noise=0.02&seed=9&recharge=1")
    assert config == SimConfig(model="omni", rate=50, battery=12.5, boot=10, watchdog=1.5,
                               bad_bcc=0.01, noise=0.02, seed=9, recharge=True)
    assert parse_sim_url("sim://") == SimConfig()
    assert parse_sim_url("sim://diff?recharge=1&dock=2.5&charger_quiet=30&s_series=1") == \
        SimConfig(recharge=True, dock=2.5, charger_quiet=30, s_series=True)
    assert parse_sim_url("sim://4wd").model == "4wd"
    assert parse_sim_url(format_sim_url(config)) == config
    firmware = parse_sim_url("sim://mec?firmware=c50c&motor=ideal&motor_speed=2.5"
                             "&reverse_wheel_encoder=c")
    assert firmware == SimConfig(model="mec", firmware="c50c", motor="ideal", motor_speed=2.5,
                                 reverse_wheel_encoder="C")
    assert parse_sim_url(format_sim_url(firmware)) == firmware
    assert (SimConfig().firmware, SimConfig().motor) == ("c50x", "firmware")
    assert parse_sim_url("sim://diff?dock=-1.5").dock == -1.5  # behind it


@pytest.mark.parametrize("url, message", [
    ("sim://tank", "sim:// has no model 'tank'; models: diff, akm, mec, omni, 4wd"),
    ("sim://diff?speed=3", "sim:// has no parameter 'speed'; parameters: rate, battery, boot, "
                           "watchdog, bad_bcc, noise, seed, recharge"),
    ("sim://diff?rate=fast", "rate must be a finite number, got 'fast'"),
    ("sim://diff?rate=0", "rate must be above 0"),
    ("sim://diff?bad_bcc=1.5", "bad_bcc must be a probability between 0 and 1, got 1.5"),
    ("sim://diff?noise=-0.5", "noise must be a probability between 0 and 1"),
    ("sim://diff?seed=1.5", "seed must be a whole number, got '1.5'"),
    ("sim://diff?recharge=maybe", "recharge must be 0 or 1, got 'maybe'"),
    ("sim://diff?rate=5&rate=6", "rate is given twice"),
    ("sim://diff?rate", "name=value pairs"),
    ("sim://diff?firmware=c30d", "firmware must be c50x or c50c, got 'c30d'"),
    ("sim://diff?motor=stepper", "motor must be firmware or ideal, got 'stepper'"),
    ("sim://diff?reverse_wheel_encoder=c", "reverse_wheel_encoder must be A, B on diff, got 'c'"),
    ("sim://omni?reverse_wheel_encoder=d", "reverse_wheel_encoder must be A, B, C on omni"),
    ("sim://diff?motor_speed=0", "motor_speed must be between 0.5 and 20 m/s, got 0"),
])
def test_a_bad_url_is_refused_with_a_message_naming_the_problem(url, message, open_port):
    with pytest.raises(serial.SerialException) as e:
        parse_sim_url(url)
    assert message in str(e.value) and isinstance(e.value, ValueError)
    with pytest.raises(serial.SerialException) as e:
        open_port(url)
    assert message in str(e.value)


def test_importing_the_package_registers_the_scheme_once():
    assistant.sim.register()
    assistant.sim.register()
    assert serial.protocol_handler_packages.count("assistant.sim") == 1


# -- the port on the real clock ---------------------------------------------------------------

def test_serial_for_url_opens_a_sim_port_whose_frames_arrive_at_the_rate(open_port):
    port = open_port("sim://mec?rate=50", timeout=0.05)
    assert port.chassis.config.model == "mec" and port.chassis.config.rate == 50
    start = time.monotonic()
    data = b""
    while time.monotonic() - start < 0.5:
        data += port.read(4096)
    frames = good_uplinks(data)
    assert len(data) == 24 * len(frames)
    assert 0.7 < len(frames) / 25 < 1.3


def test_a_blocking_read_waits_for_the_next_frame_instead_of_returning_early(open_port):
    port = open_port("sim://?rate=10", timeout=None)
    start = time.monotonic()
    frame = port.read(24)
    waited = time.monotonic() - start
    assert len(good_uplinks(frame)) == 1
    # the first frame is due 0.1 s after power-on: never before (the bound above is only
    # against a hang, and leaves a loaded machine its late wake-ups)
    assert 0.07 < waited < 5
    port.timeout = 0
    assert port.read(24) == b""  # non-blocking: the next one is not due yet
    time.sleep(0.12)
    waiting = port.in_waiting
    assert waiting >= 24 and waiting % 24 == 0  # whole frames, as they came due


def test_a_written_command_changes_the_reported_velocity(open_port):
    port = open_port("sim://diff?rate=50", timeout=1)
    assert port.write(command(vx=400)) == 11
    time.sleep(0.4)
    port.reset_input_buffer()
    frame = good_uplinks(port.read(24))[0]
    assert int.from_bytes(frame[2:4], "big", signed=True) == pytest.approx(400, abs=6)
    assert port.chassis.target.vx == 0.4 and port.chassis.commands_accepted == 1


def test_line_settings_are_accepted_and_change_nothing(open_port):
    port = open_port("sim://", baudrate=115200, timeout=1)
    port.dtr, port.rts = True, False
    port.baudrate = 921600
    assert (port.cts, port.dsr, port.cd, port.ri) == (True, True, True, False)
    assert len(good_uplinks(port.read(48))) == 2


def test_cancel_read_from_another_thread_unblocks_a_blocked_read(open_port):
    port = open_port("sim://?rate=20", timeout=None)
    got = []
    reader = threading.Thread(target=lambda: got.append(port.read(10 ** 6)))
    reader.start()
    try:
        time.sleep(0.2)
        assert reader.is_alive()  # really blocked
        start = time.monotonic()
        port.cancel_read()
        reader.join(5.0)  # at rate 20 a read of 1 MB never ends by itself
        assert not reader.is_alive() and time.monotonic() - start < 5
    finally:
        port.close()
        reader.join(1.0)
    assert len(got) == 1 and len(got[0]) % 24 == 0 and got[0]


def test_close_wakes_a_blocked_reader_and_a_closed_port_refuses_use(open_port):
    port = open_port("sim://?rate=1", timeout=None)
    reader = threading.Thread(target=port.read, args=(100,))
    reader.start()
    time.sleep(0.1)
    port.close()
    reader.join(3.0)  # at rate 1 its 100 bytes take 5 s: only the close can end it sooner
    assert not reader.is_alive()
    for use in (lambda: port.read(1), lambda: port.write(b"x"), lambda: port.in_waiting):
        with pytest.raises(serial.PortNotOpenError):
            use()


def test_a_reader_that_stops_reading_loses_the_oldest_bytes_not_memory(open_port):
    port = open_port("sim://?rate=1000", timeout=0)
    time.sleep(0.3)  # about 7200 bytes came due
    assert port.in_waiting == BACKLOG_BYTES
    assert port.overrun_bytes > 2000
    assert len(port.read(10 ** 6)) == BACKLOG_BYTES


def test_a_writer_thread_and_a_reader_thread_share_the_port(open_port):
    port = open_port("sim://?rate=200", timeout=0.02)
    stop = threading.Event()

    def write_commands() -> None:
        while not stop.is_set():
            port.write(command(vx=250))
            time.sleep(0.005)

    writer = threading.Thread(target=write_commands)
    writer.start()
    try:
        data = b""
        start = time.monotonic()
        # half a second, and on a loaded machine until the writer has had its turns
        while time.monotonic() - start < 0.5 or (port.chassis.commands_accepted <= 20
                                                  and time.monotonic() - start < 20):
            data += port.read(4096)
    finally:
        stop.set()
        writer.join(5.0)
    assert port.chassis.frames_dropped == 0 and port.chassis.commands_accepted > 20
    assert len(data) == 24 * len(good_uplinks(data))
