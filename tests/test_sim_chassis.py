"""The simulated chassis behaves like the firmware: what a host sends, what it gets back.

All on simulated time (``Chassis.advance_to``), so these are exact and fast.  Wire bytes are
built and checked with ``wire.py`` (struct and XOR), never with the project's codec.
"""
from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given, settings, strategies as st

from assistant.protocol import StreamParser
from assistant.sim import BodyVelocity, Chassis, FirmwareReceiver, SimConfig, SimConfigError
from wire import STOP_COMMAND, command, reference_scan, xor_all

ACCEL_LSB = 1672  # per m/s², protocol.md
GYRO_LSB = 3753  # per rad/s
UPLINK_FIELDS = ("flag_stop", "vx", "vy", "vz", "ax", "ay", "az", "gx", "gy", "gz", "battery")


def uplinks(data: bytes) -> list[dict[str, int]]:
    """Every good 0x7B status frame's raw fields; asserts the stream holds nothing else."""
    events = reference_scan(data)
    assert all(e[0] == "frame" for e in events), [e for e in events if e[0] != "frame"][:3]
    out = []
    for _, name, _, frame in events:
        if name != "uplink":
            continue
        assert frame[22] == xor_all(frame[:22]) and frame[23] == 0x7D
        out.append(dict(zip(UPLINK_FIELDS, struct.unpack(">BhhhhhhhhhH", frame[1:22]))))
    return out


def run(chassis: Chassis, until: float, send: bytes = b"") -> list[dict[str, int]]:
    chassis.receive(send)
    return uplinks(chassis.advance_to(until))


def mean(values) -> float:
    values = list(values)
    return sum(values) / len(values)


# -- the uplink stream ----------------------------------------------------------------------

def test_status_frames_are_due_at_exactly_k_over_rate_and_all_valid():
    c = Chassis(SimConfig(rate=20))
    assert c.advance_to(0.049) == b""
    first = c.advance_to(0.05)
    assert len(first) == 24 and first[0] == 0x7B
    data = c.advance_to(1.0)
    assert len(data) == 19 * 24
    assert len(uplinks(first + data)) == 20
    assert c.advance_to(1.0) == b""  # nothing is due twice
    assert c.next_frame_time == pytest.approx(1.05)
    with pytest.raises(ValueError, match="time runs forward"):
        c.advance_to(0.5)


def test_the_same_config_and_calls_give_the_same_bytes_however_time_is_sliced():
    whole = Chassis(SimConfig(model="mec", seed=7, noise=0.2, bad_bcc=0.2))
    whole.receive(command(vx=300, vy=-200, vz=400))
    a = whole.advance_to(3.0)
    sliced = Chassis(SimConfig(model="mec", seed=7, noise=0.2, bad_bcc=0.2))
    sliced.receive(command(vx=300, vy=-200, vz=400))
    b = b"".join(sliced.advance_to(i * 0.013) for i in range(1, 231)) + sliced.advance_to(3.0)
    assert a == b
    other = Chassis(SimConfig(model="mec", seed=8, noise=0.2, bad_bcc=0.2))
    other.receive(command(vx=300, vy=-200, vz=400))
    assert other.advance_to(3.0) != a


def test_at_rest_gravity_is_on_z_and_nothing_moves():
    frames = run(Chassis(SimConfig()), 5.0)
    assert len(frames) == 100
    assert abs(mean(f["az"] for f in frames) - 16384) < 80
    for axis in ("ax", "ay", "gx", "gy", "gz"):
        assert abs(mean(f[axis] for f in frames)) < 50, axis
    assert len({f["az"] for f in frames}) > 5  # the IMU is noisy, as a real one is
    assert all(f["vx"] == f["vy"] == f["vz"] == 0 and f["flag_stop"] == 0 for f in frames)
    assert abs(mean(f["battery"] for f in frames) - 24000) < 60


# -- motion ---------------------------------------------------------------------------------

def test_a_command_changes_vx_through_the_ramp_not_at_once():
    # The ramp and the wheels' 30 ms lag alone (motor=ideal): the firmware's speed loop, which
    # adds its own settling, has its tests below.
    c = Chassis(SimConfig(motor="ideal"))
    frames = run(c, 1.0, command(vx=500))
    by_time = {round((i + 1) * 0.05, 2): f for i, f in enumerate(frames)}
    assert by_time[0.05]["vx"] < 150  # 2 m/s² gives 0.1 m/s after 50 ms
    assert 100 < by_time[0.1]["vx"] < 250
    assert by_time[0.25]["vx"] < 495  # the ramp just ends; the wheels lag a little
    assert all(abs(f["vx"] - 500) <= 5 for t, f in by_time.items() if t >= 0.4)
    # the accelerometer feels the ramp: about 2 m/s² forward while it lasts
    assert abs(mean(by_time[t]["ax"] for t in (0.1, 0.15, 0.2)) / ACCEL_LSB - 2.0) < 0.3
    assert c.target.vx == 0.5 and c.velocity.vx == pytest.approx(0.5, abs=0.005)


def test_velocities_are_clamped_at_3_5():
    c = Chassis(SimConfig(model="mec"))
    frames = run(c, 3.0, command(vx=5000, vy=-9000, vz=0))
    assert (c.target.vx, c.target.vy) == (3.5, -3.5)
    assert abs(frames[-1]["vx"] - 3500) < 30 and abs(frames[-1]["vy"] + 3500) < 30
    c = Chassis(SimConfig(model="diff"))
    frames = run(c, 3.0, command(vz=-8000))
    assert c.target.vz == -3.5 and abs(frames[-1]["vz"] + 3500) < 30


@pytest.mark.parametrize("model, moves_sideways",
                         [("diff", False), ("akm", False), ("4wd", False),
                          ("mec", True), ("omni", True)])
def test_only_mecanum_and_omni_move_sideways(model, moves_sideways):
    frames = run(Chassis(SimConfig(model=model)), 1.0, command(vy=300))
    if moves_sideways:
        assert abs(frames[-1]["vy"] - 300) <= 5
    else:
        assert all(f["vy"] == 0 and f["vx"] == 0 for f in frames)


def forward_per_protocol_md(model: str, chassis: Chassis) -> tuple[float, float, float]:
    """protocol.md's forward kinematics table, written out again for the test."""
    g, w = chassis.geometry, chassis.wheel_speeds
    if model in ("diff", "akm"):
        a, b = w
        return (a + b) / 2, 0.0, (b - a) / g.wheel_spacing
    if model in ("mec", "4wd"):
        a, b, c, d = w
        vy = (a - b + c - d) / 4 if model == "mec" else 0.0
        return (a + b + c + d) / 4, vy, (-a - b + c + d) / 4 / g.half_spacings
    a, b, c = w
    return (c - b) / 2 / (math.sqrt(3) / 2), (2 * a - b - c) / 3, (a + b + c) / 3 / g.omni_radius


@pytest.mark.parametrize("model", ["diff", "akm", "mec", "omni", "4wd"])
def test_reported_velocity_is_the_forward_kinematics_of_the_wheels(model):
    c = Chassis(SimConfig(model=model))
    c.receive(command(vx=400, vy=200, vz=300))
    c.advance_to(0.975)
    assert len(set(c.wheel_speeds)) == len(c.wheel_speeds)  # the wheels really differ
    frame = uplinks(c.advance_to(1.0))[-1]
    vx, vy, vz = forward_per_protocol_md(model, c)
    assert abs(frame["vx"] - vx * 1000) <= 0.5 + 1e-9
    assert abs(frame["vy"] - vy * 1000) <= 0.5 + 1e-9
    assert abs(frame["vz"] - vz * 1000) <= 0.5 + 1e-9
    # and the motion controller got there: the wheels carry out the command
    assert abs(frame["vx"] - 400) <= 5
    if model in ("mec", "omni"):
        assert abs(frame["vy"] - 200) <= 5
    if model != "akm":
        assert abs(frame["vz"] - 300) <= 5
    # the gyro sees the same yaw rate
    assert abs(frame["gz"] / GYRO_LSB - frame["vz"] / 1000) < 0.01
    # turning with forward speed: the centripetal acceleration vx * vz to the left
    assert abs(frame["ay"] / ACCEL_LSB - (frame["vx"] / 1000) * (frame["vz"] / 1000)) < 0.05


def test_ackermann_pure_rotation_does_nothing():
    c = Chassis(SimConfig(model="akm"))
    frames = run(c, 2.0, command(vz=1000))
    assert c.target.vz == 1.0
    assert c.steering_angle == 0.0
    assert all(f["vx"] == f["vz"] == 0 for f in frames)
    assert abs(mean(f["gz"] for f in frames)) < 10


def test_ackermann_turns_the_yaw_rate_into_a_steering_angle_clamped_at_30_degrees():
    # The steering geometry to the mrad/s (motor=ideal: the firmware loop's integer dead band
    # would add up to 15 mrad/s on this wheelbase; see the speed-loop tests).
    c = Chassis(SimConfig(model="akm", motor="ideal"))
    length = c.geometry.axle_spacing
    frames = run(c, 2.0, command(vx=500, vz=500))
    # R = vx / vz = 1 m; angle = atan(L / R)
    assert c.steering_angle == pytest.approx(math.atan(length / 1.0))
    assert abs(frames[-1]["vz"] - 500) <= 5
    c.receive(command(vx=500, vz=3000))  # R = 0.17 m would need about 62 degrees
    frames = run(c, 4.0)
    assert c.steering_angle == pytest.approx(math.radians(30))
    assert abs(frames[-1]["vz"] - 500 * math.tan(math.radians(30)) / length) <= 8
    c.receive(command(vx=-500, vz=-3000))  # reversing: the same clamp, on the other side
    run(c, 6.0)
    assert c.steering_angle == pytest.approx(math.radians(30))


# -- the firmware's integer speed loop (motor=firmware, the default) ---------------------------

def vz_after_a_turn(config: SimConfig, until: float) -> list[dict[str, int]]:
    """A 0.5 rad/s turn for 1.5 s, then zero: the frames from the zero command to ``until``."""
    c = Chassis(config)
    run(c, 1.5, command(vz=500))
    return run(c, until, STOP_COMMAND)


def test_after_a_zero_command_the_integer_loop_leaves_a_residue_the_parking_check_clears():
    frames = vz_after_a_turn(SimConfig(), 9.0)  # zero sent at 1.5 s
    by_time = {round(1.5 + (i + 1) * 0.05, 2): f for i, f in enumerate(frames)}
    assert abs(by_time[2.0]["vz"]) <= 20  # within 0.5 s it is down to 0.02 rad/s...
    # ...but not to 0: a speed error the PI's int truncation cannot see (|300 e| < 1 per
    # wheel: 2/(300 W) = 0.016 rad/s at most on this wheelbase) keeps it turning
    residue = [by_time[t]["vz"] for t in by_time if 2.5 <= t <= 6.5]
    assert all(5 <= abs(v) <= 17 for v in residue) and len(set(residue)) <= 3
    # the parking check: 5 s after the targets reached 0 (1.75 s) it walks the PWM to 0
    assert all(f["vz"] == 0 for t, f in by_time.items() if t >= 7.2)
    assert any(f["vz"] != 0 for t, f in by_time.items() if t >= 6.7)


def test_the_ideal_motor_stops_dead_and_the_ackermann_build_resets_its_pi():
    frames = vz_after_a_turn(SimConfig(motor="ideal"), 3.0)
    assert all(f["vz"] == 0 and f["vx"] == 0 for f in frames[-10:])
    c = Chassis(SimConfig(model="akm"))
    run(c, 1.5, command(vx=300, vz=200))
    frames = run(c, 3.0, STOP_COMMAND)
    # under a 0.01 m/s wheel target the Ackermann build zeroes the PI: no residue
    assert all(f["vz"] == 0 and f["vx"] == 0 for f in frames[-10:])


def test_a_slower_motor_closes_the_same_loop_slower_to_the_same_speed():
    def vx(config: SimConfig) -> dict[float, int]:
        frames = run(Chassis(config), 4.0, command(vx=100))
        return {round((i + 1) * 0.05, 2): f["vx"] for i, f in enumerate(frames)}
    stock, weak = vx(SimConfig()), vx(SimConfig(motor_speed=1.0))
    assert stock[0.5] >= 95 and weak[0.5] < 70  # the weak motor lags far behind
    assert abs(stock[4.0] - 100) <= 4 and abs(weak[4.0] - 100) <= 4  # both get there


@pytest.mark.parametrize("model, wheel", [("diff", "A"), ("mec", "C"), ("omni", "B")])
def test_a_wheel_reversed_with_its_encoder_reports_right_but_the_body_turns(model, wheel):
    good = run(Chassis(SimConfig(model=model)), 2.0, command(vx=100))[-1]
    bad_chassis = Chassis(SimConfig(model=model, reverse_wheel_encoder=wheel))
    bad = run(bad_chassis, 2.0, command(vx=100))[-1]
    # the speed loop closes around the reversed pair: the reported speeds are a good one's
    for axis in ("vx", "vy", "vz"):
        assert abs(bad[axis] - good[axis]) <= 6, axis
    assert abs(good["gz"]) < 60 and abs(bad["gz"]) > 0.15 * GYRO_LSB  # the gyro feels the turn
    on_stand = run(Chassis(SimConfig(model=model, reverse_wheel_encoder=wheel, stand=True)),
                   2.0, command(vx=100))[-1]
    assert abs(on_stand["gz"]) < 60 and abs(on_stand["vx"] - 100) <= 6  # nothing on a stand


# -- flag_stop, e-stop and the battery ----------------------------------------------------

def test_below_20_volts_flag_stop_is_set_gyro_z_is_0_and_nothing_moves():
    c = Chassis(SimConfig(battery=19.5))
    frames = run(c, 2.0, command(vx=500, vz=1000))
    assert c.flag_stop == 1 and c.target.vx == 0.5
    assert all(f["flag_stop"] == 1 and f["gz"] == 0 and f["vx"] == 0 and f["vz"] == 0
               for f in frames)
    assert abs(mean(f["battery"] for f in frames) - 19470) < 60


def test_the_e_stop_sets_flag_stop_blanks_gyro_z_and_stops_then_driving_resumes():
    c = Chassis(SimConfig())
    frames = run(c, 1.0, command(vx=300, vz=1000))
    assert frames[-1]["flag_stop"] == 0 and abs(frames[-1]["gz"] - GYRO_LSB) < 60
    c.estop = True
    frames = run(c, 2.0)
    assert c.estop and c.flag_stop == 1
    assert all(f["flag_stop"] == 1 and f["gz"] == 0 for f in frames)
    assert frames[-1]["vx"] == frames[-1]["vz"] == 0  # the motors were cut
    c.estop = False
    frames = run(c, 3.5)
    assert frames[-1]["flag_stop"] == 0 and abs(frames[-1]["vx"] - 300) <= 5


def test_the_battery_sags_under_load_and_drains_slowly():
    c = Chassis(SimConfig(battery=24.0))
    rest = mean(f["battery"] for f in run(c, 1.0))
    accelerating = mean(f["battery"] for f in run(c, 1.8, command(vx=1500)))
    cruising = mean(f["battery"] for f in run(c, 3.0)[-10:])
    assert accelerating < cruising - 100 < rest - 200
    c.receive(STOP_COMMAND)
    c.advance_to(5.0)
    start = c.battery_volts
    c.advance_to(65.0)
    assert 0 < start - c.battery_volts < 0.02  # a minute at rest costs millivolts


def test_sagging_below_20_volts_under_load_trips_the_cut_off_and_it_stays_tripped():
    c = Chassis(SimConfig(battery=20.9))
    frames = run(c, 3.0, command(vx=3500))
    tripped = next(i for i, f in enumerate(frames) if f["flag_stop"])
    assert tripped > 3 and frames[tripped - 1]["vx"] > 300
    assert all(f["flag_stop"] == 1 for f in frames[tripped:])
    assert frames[-1]["vx"] == 0 and c.battery_volts > 20.0  # resting again, still stopped


# -- the firmware receiver and the mis-sync hazard ------------------------------------------

def test_the_receiver_accepts_clean_frames_and_drops_bad_ones_silently():
    rx = FirmwareReceiver()
    good = command(vx=100)
    accepted = rx.feed(good + command(vx=200, bcc_delta=1) + good[:-1] + b"\x00" + good)
    assert accepted == [good, good]
    assert (rx.frames_accepted, rx.frames_dropped, rx.in_window) == (2, 2, False)


def test_a_0x7b_inside_a_window_does_not_restart_it():
    rx = FirmwareReceiver()
    good = command(vx=100)
    # The window opened at the stray 0x7B and swallows the frame's first nine bytes; a receiver
    # that restarted at the second 0x7B would have caught the frame.
    assert rx.feed(b"\x7b\x00" + good) == []
    assert rx.frames_dropped == 1 and not rx.in_window
    assert rx.feed(good) == [good]


def test_listening_from_the_stop_frames_bcc_it_stays_out_of_phase_for_ever():
    c = Chassis(SimConfig())
    c.receive(STOP_COMMAND[9:] + STOP_COMMAND * 200)
    assert c.commands_accepted == 0 and c.frames_dropped == 200 and c.receiver_in_window
    assert c.receiver.window == bytes([0x7B, 0x7D])
    # A frame with no 0x7B in its payload is lost once, then the receiver is back in phase.
    c.receive(command(vx=300) * 3)
    assert c.commands_accepted == 2 and c.frames_dropped == 201 and c.target.vx == 0.3


def test_listening_from_vx_123_locks_onto_its_0x7b_payload_byte():
    frame = command(vx=123)
    assert frame[4] == 0x7B
    rx = FirmwareReceiver()
    assert rx.feed(frame[4:] + frame * 100) == []
    assert rx.frames_dropped == 100 and rx.window == frame[4:]


@pytest.mark.parametrize("gap, cured", [(8, False), (9, True)])
def test_nine_bytes_that_are_not_0x7b_realign_the_receiver_and_eight_do_not(gap, cured):
    c = Chassis(SimConfig())
    c.receive(STOP_COMMAND[9:] + STOP_COMMAND * 3)  # out of phase, two bytes into a window
    c.receive(b"\x00" * gap + command(vx=300))
    assert (c.commands_accepted == 1) is cured
    assert c.target.vx == (0.3 if cured else 0.0)
    # The stale window is dropped either way; with 8 zeros the command's header is its
    # 11th byte, so the command goes down with it.
    assert c.frames_dropped == 4 and not c.receiver_in_window


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(-3500, 3500), st.integers(-3500, 3500),
                          st.integers(-3500, 3500)), min_size=1, max_size=4),
       st.integers(0, 43), st.integers(9, 20))
def test_after_any_frames_heard_from_any_byte_nine_zero_bytes_always_realign(frames, start,
                                                                              gap):
    stream = b"".join(command(*v) for v in frames)
    rx = FirmwareReceiver()
    rx.feed(stream[min(start, len(stream) - 1):])
    last = command(vx=321, vz=-45)
    assert rx.feed(b"\x00" * gap + last) == [last]


# -- the boot gate, the watchdog and the mode byte -----------------------------------------

def test_the_boot_gate_ignores_commands_then_self_tests_at_0_2_then_obeys():
    c = Chassis(SimConfig(boot=1.0))
    frames = run(c, 0.9, command(vx=500))  # the uplink streams from power-on
    assert len(frames) == 18 and all(f["vx"] == 0 for f in frames)
    assert c.commands_ignored == 1 and c.commands_accepted == 0 and c.target.vx == 0
    assert all(f["flag_stop"] == 0 for f in frames)  # C50X: Turn_Off() is 0 through the gate
    frames = run(c, 2.5)
    assert c.self_testing
    assert all(abs(f["vx"] - 200) <= 3 for f in frames[-10:])
    # During the self-test a command is taken but does not drive until 0.3 s after it
    run(c, 2.6, command(vx=-300))
    assert c.commands_ignored == 1 and c.commands_accepted == 1 and c.target.vx == -0.3
    frames = run(c, 3.25)
    assert not c.self_testing and abs(frames[-1]["vx"]) <= 10  # the self-test drive's end
    frames = run(c, 4.5)
    assert abs(frames[-1]["vx"] + 300) <= 5


@pytest.mark.parametrize("firmware, flag_in_gate, speed", [("c50x", 0, 200), ("c50c", 1, 100)])
def test_the_flag_through_the_boot_gate_and_the_self_test_speed_follow_the_firmware(
        firmware, flag_in_gate, speed):
    c = Chassis(SimConfig(boot=1.0, firmware=firmware))
    gate = run(c, 0.95)
    assert all(f["flag_stop"] == flag_in_gate for f in gate)
    drive = run(c, 2.9)
    assert all(f["flag_stop"] == 0 for f in drive)
    assert max(f["vx"] for f in drive) == pytest.approx(speed, abs=4)


def test_c50x_a_failed_self_test_sets_flag_stop_for_good_and_nothing_moves():
    c = Chassis(SimConfig(boot=1.0, selftest_failed=True))
    assert all(f["flag_stop"] == 0 for f in run(c, 0.95))  # a good gate: 0
    frames = run(c, 3.0)
    assert all(f["flag_stop"] == 1 and f["vx"] == 0 and f["gz"] == 0 for f in frames)
    frames = run(c, 6.0, command(vx=300))
    assert c.selftest_error and all(f["flag_stop"] == 1 and f["vx"] == 0 for f in frames)
    # without a boot gate the failed self-test is there from power-on
    assert run(Chassis(SimConfig(selftest_failed=True)), 0.1)[0]["flag_stop"] == 1


def test_c50c_a_failed_self_test_leaves_flag_stop_0_with_the_motors_off():
    c = Chassis(SimConfig(boot=1.0, selftest_failed=True, firmware="c50c"))
    assert all(f["flag_stop"] == 1 for f in run(c, 0.95))  # the software flag's boot gate
    run(c, 3.5)
    frames = run(c, 6.0, command(vx=300))
    assert all(f["flag_stop"] == 0 and f["vx"] == 0 for f in frames)
    assert c.target.vx == 0.3 and not c.motors_enabled


def test_the_self_test_fails_a_wheel_that_turns_backwards_but_not_one_reversed_with_its_encoder():
    c = Chassis(SimConfig(boot=1.0, reversed="left"))
    run(c, 3.5)
    assert c.selftest_error and run(c, 4.0)[-1]["flag_stop"] == 1
    c = Chassis(SimConfig(boot=1.0, reverse_wheel_encoder="A"))
    frames = run(c, 3.5)
    assert not c.selftest_error and all(f["flag_stop"] == 0 for f in frames)
    assert max(f["vx"] for f in frames) == pytest.approx(200, abs=4)


def test_without_a_watchdog_the_last_command_is_kept_for_ever():
    c = Chassis(SimConfig(watchdog=0))
    frames = run(c, 120.0, command(vx=300))
    assert c.target.vx == 0.3 and abs(frames[-1]["vx"] - 300) <= 5


def test_a_watchdog_zeroes_the_target_when_commands_stop():
    c = Chassis(SimConfig(watchdog=0.5))
    for i in range(10):  # a command every 0.2 s keeps it driving
        c.advance_to(i * 0.2)
        c.receive(command(vx=300))
    frames = run(c, 2.2)
    assert c.target.vx == 0.3 and abs(frames[-1]["vx"] - 300) <= 5
    frames = run(c, 3.5)
    # zeroed; the firmware's integer speed loop may leave a wheel turning at up to 1/300 m/s
    # until its parking check (below)
    assert c.target.vx == 0 and abs(frames[-1]["vx"]) <= 3


def recharge_frames(data: bytes) -> list[tuple[int, int, int, int]]:
    """(current mA, IR receivers, charging, recharge mode) of every 0x7C frame (protocol.md)."""
    return [struct.unpack(">hBBB", e[3][1:6]) for e in reference_scan(data)
            if e[0] == "frame" and e[1] == "recharge"]


def test_mode_1_turns_recharge_on_and_its_speeds_drive_until_the_dock_is_seen():
    c = Chassis(SimConfig(recharge=True, dock=-2.0))  # 2 m behind: it docks reversing
    data = c.advance_to(0.5)
    assert recharge_frames(data)[-1] == (0, 0, 0, 0)
    frames = run(c, 2.5, command(vx=-300, mode=1))
    assert c.recharge_on and c.nav_walk
    assert abs(frames[-1]["vx"] + 300) <= 5  # the host's speed drives (it did not, before)
    assert recharge_frames(c.advance_to(2.6))[-1][3] == 1  # byte 5 confirms it
    # Within the IR's reach the recharge logic takes the wheel: the docking speed, whatever
    # the host asked for, and on the contacts it stops and charges.
    c.advance_to(9.0)
    assert not c.nav_walk and c.ir_receivers > 0
    assert c.velocity.vx == pytest.approx(-0.1, abs=0.005)
    c.advance_to(30.0)
    assert c.charging and abs(c.velocity.vx) < 0.01
    current, ir, charging, mode = recharge_frames(c.advance_to(30.1))[-1]
    assert current == 1800 and ir == 4 and charging == 1 and mode == 1


def test_mode_1_at_0_1_with_the_ir_seen_reverses_onto_the_dock_at_the_docking_speed():
    c = Chassis(SimConfig(recharge=True, dock=-0.5))  # behind it, in the IR's reach
    frames = run(c, 0.5, command(vx=100, mode=1))
    assert c.ir_receivers and not c.nav_walk  # the IR is seen: the host's +0.1 is not used
    assert frames[-1]["vx"] == pytest.approx(-100, abs=5)
    c.advance_to(8.0)
    assert c.charging and abs(c.velocity.vx) < 0.01


def test_mode_1_drives_the_frames_speeds_unramped_until_the_ir_is_seen():
    c = Chassis(SimConfig(recharge=True, dock=-1.0))
    c.receive(command(vx=-150, mode=1))
    ramped = Chassis(SimConfig(recharge=True, dock=-1.0))
    ramped.receive(command(vx=-150))
    c.advance_to(0.05)
    ramped.advance_to(0.05)
    # no 2 m/s² ramp while recharging: the whole speed at once, where mode 0 has 0.1 m/s
    assert c.setpoint.vx == -0.15 and ramped.setpoint.vx == pytest.approx(-0.1)
    assert c.velocity.vx < ramped.velocity.vx - 0.02
    c.advance_to(2.5)
    assert c.nav_walk and c.velocity.vx == pytest.approx(-0.15, abs=0.005)
    c.advance_to(3.5)  # 0.6 m from the dock: its IR is seen, the docking speed takes over
    assert c.ir_receivers and not c.nav_walk
    assert c.velocity.vx == pytest.approx(-0.1, abs=0.005)


def test_mode_2_turns_recharge_on_ignores_the_speeds_and_docks_once_the_ir_is_seen():
    c = Chassis(SimConfig(recharge=True, dock=-1.0))
    frames = run(c, 2.0, command(vx=-300, mode=2))
    assert c.recharge_on and not c.nav_walk and all(f["vx"] == 0 for f in frames)
    # Driven into the IR's reach in mode 0 (which ends recharge), then mode 2 again: it docks.
    run(c, 3.6, command(vx=-300))
    assert not c.recharge_on and c.ir_receivers > 0
    run(c, 3.7, command(mode=2))
    c.advance_to(10.0)
    assert c.recharge_on and c.charging


def test_a_low_battery_does_not_stop_the_motors_while_recharging():
    c = Chassis(SimConfig(battery=19.5, recharge=True))
    frames = run(c, 1.0, command(vx=200))
    assert all(f["flag_stop"] == 1 and f["vx"] == 0 for f in frames)
    frames = run(c, 3.0, command(vx=200, mode=1))
    assert c.recharge_on and frames[-1]["flag_stop"] == 0
    assert frames[-1]["vx"] == pytest.approx(200, abs=5)
    frames = run(c, 4.0, command(vx=200))  # mode 0 ends recharge: the cut-off is back
    assert frames[-1]["flag_stop"] == 1 and frames[-1]["vx"] == 0


def test_modes_3_and_4_leave_recharge_as_it_is_and_only_mode_0_turns_it_off():
    c = Chassis(SimConfig(recharge=True, s_series=True))
    run(c, 0.2, command(mode=1))
    assert c.recharge_on
    run(c, 0.4, command(vx=-200, vy=10, vz=300, mode=3))  # docking speeds: no motion
    assert c.recharge_on and c.docking_speed.vx == -0.2 and c.docking_speed.vz == 0.3
    assert c.target.vx == 0
    run(c, 0.6, command(vx=0x1234, vy=0x5600, mode=4, flag=1))  # lights: R, G, B = 12 34 56
    assert c.recharge_on and c.rgb == (0x12, 0x34, 0x56)
    run(c, 0.8, command(mode=4, flag=0))
    assert c.rgb is None  # back to the firmware's lighting
    run(c, 1.0, command(mode=0x0F, flag=0xF0))
    assert c.buzzer and c.recharge_on and c.status()["buzzer"]
    run(c, 1.2, command(mode=0x0F, flag=0xF0))
    assert not c.buzzer
    frames = run(c, 2.0, command(vx=200))
    assert not c.recharge_on and recharge_frames(c.advance_to(2.1))[-1][3] == 0
    assert abs(frames[-1]["vx"] - 200) <= 5


def test_without_a_charger_board_recharge_is_dropped_and_no_0x7c_frame_comes():
    c = Chassis(SimConfig())
    data = c.advance_to(0.1)
    c.receive(command(vx=300, mode=1))
    assert c.recharge_on  # taken, for a moment
    data += c.advance_to(2.0)
    assert not c.recharge_on
    assert [e[1] for e in reference_scan(data)] == ["uplink"] * 40


def test_a_charger_that_goes_quiet_drops_recharge_a_second_later():
    c = Chassis(SimConfig(recharge=True, charger_quiet=2.0))
    run(c, 0.5, command(mode=2))
    run(c, 0.6, command(vx=-200, vz=300, mode=3))
    assert c.docking_speed.vx == -0.2
    assert recharge_frames(c.advance_to(2.9))[-1][3] == 1  # quiet for less than a second
    assert recharge_frames(c.advance_to(3.2))[-1][3] == 0  # dropped by the chassis
    assert not c.recharge_on and not c.charger_answering
    assert c.docking_speed == BodyVelocity(-0.1, 0.0, 0.2)  # reset to the firmware's default
    c.receive(command(mode=2))  # asking again holds for one tick: the reset runs every tick
    assert c.recharge_on
    c.advance_to(c.time + 0.01)
    assert not c.recharge_on
    assert recharge_frames(c.advance_to(3.4))[-1][3] == 0


@pytest.mark.parametrize("firmware, per_status", [("c50x", ["recharge", "uplink", "recharge"]),
                                                   ("c50c", ["uplink", "recharge"])])
def test_the_charger_boards_frame_comes_twice_per_status_frame_on_c50x(firmware, per_status):
    c = Chassis(SimConfig(recharge=True, firmware=firmware))
    # C50X data_task.c: the USART1 task's copy of the 0x7C frame goes out on USART3 as well
    assert [e[1] for e in reference_scan(c.advance_to(0.5))] == per_status * 10


def test_the_s_series_sends_ultrasonic_frames_and_its_watchdog_yields_to_the_flag():
    c = Chassis(SimConfig(s_series=True))
    data = c.advance_to(0.1)
    assert [e[1] for e in reference_scan(data)] == ["uplink", "ultrasonic"] * 2
    run(c, 0.2, command(vx=200))
    assert c.advance_to(1.0) and c.target.vx == 0.2
    c.advance_to(1.3)
    assert c.target.vx == 0  # 1 s without a command: the S-series' watchdog stopped it
    run(c, 1.4, command(vx=200, flag=1))
    c.advance_to(5.0)
    assert c.target.vx == 0.2  # a non-zero flag byte turned the watchdog off


# -- faults -----------------------------------------------------------------------------------

def test_bad_bcc_corrupts_frames_at_about_the_asked_probability():
    c = Chassis(SimConfig(rate=100, bad_bcc=0.1, seed=3))
    parser = StreamParser()
    parser.parse(c.advance_to(20.0))  # 2000 frames
    bad = parser.bad_checksum["uplink"]
    assert bad == c.corrupted_frames and 140 < bad < 260
    assert parser.frames["uplink"] == 2000 - bad
    assert parser.stray_bytes == 24 * bad


def test_noise_bursts_come_before_frames_at_about_the_asked_probability():
    c = Chassis(SimConfig(rate=100, noise=0.1, seed=4))
    parser = StreamParser()
    batch = parser.parse(c.advance_to(20.0))
    assert 140 < c.noise_bursts < 260
    assert parser.frames["uplink"] == 2000  # noise costs no good frame
    assert parser.stray_bytes == c.noise_bytes
    assert len(batch.stray) == c.noise_bursts
    assert all(3 <= s.length <= 40 for s in batch.stray)


def test_without_faults_the_stream_is_clean():
    c = Chassis(SimConfig(rate=100, recharge=True))
    parser = StreamParser()
    parser.parse(c.advance_to(5.0))
    assert parser.frames["uplink"] == parser.frames["recharge"] / 2 == 500
    assert parser.stray_bytes == 0 and sum(parser.bad_checksum.values()) == 0


# -- configuration --------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, message", [
    ({"model": "tank"}, "no model 'tank'; models: diff, akm, mec, omni, 4wd"),
    ({"rate": 0}, "rate must be above 0 and at most 1000 Hz"),
    ({"rate": math.inf}, "rate must be a finite number"),
    ({"bad_bcc": 1.5}, "bad_bcc must be a probability between 0 and 1"),
    ({"noise": -0.1}, "noise must be a probability between 0 and 1"),
    ({"boot": -1}, "boot must be between 0 and 3600 s"),
    ({"seed": 1.5}, "seed must be a whole number"),
])
def test_a_config_out_of_range_is_refused_with_the_reason(kwargs, message):
    with pytest.raises(SimConfigError, match=message.replace("(", r"\(")) as e:
        SimConfig(**kwargs)
    assert isinstance(e.value, ValueError) and e.value.setting == next(iter(kwargs))
