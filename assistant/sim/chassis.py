"""The simulated chassis: firmware receive, motion control, wheels, IMU, battery and uplink.

Time-driven and deterministic: nothing here reads a clock.  ``advance_to(t)`` simulates up to
``t`` seconds after power-on in fixed 10 ms control ticks (the firmware's control period) and
returns the uplink bytes that became due; the same config and the same calls give the same
bytes.  The serial URL handler and the pty/TCP servers put a real clock in front of it.
"""
from __future__ import annotations

import dataclasses
import math
import random

from ..protocol.codec import encode
from ..protocol.fields import ACCEL_LSB_PER_MS2, GYRO_LSB_PER_RADS, RECHARGE, ULTRASONIC, UPLINK
from .config import WHEEL_LETTERS, SimConfig, imu_axis_map
from .kinematics import (GEOMETRIES, VELOCITY_LIMIT, BodyVelocity, ackermann_yaw_rate, forward,
                         inverse, steering_angle)
from .motor import AKM_RESET_BELOW, SpeedLoop, motor_step
from .receiver import FirmwareReceiver

CONTROL_HZ = 100
CONTROL_PERIOD = 1.0 / CONTROL_HZ
# The firmware smooths its targets at about 2 m/s²; it steps vz by the same amount per tick,
# so the yaw rate ramps at 2 rad/s².
LINEAR_RAMP = 2.0  # m/s²
ANGULAR_RAMP = 2.0  # rad/s²
SELF_TEST_SECONDS = 2.0
SELF_TEST_SPEED = {"c50x": 0.2, "c50c": 0.1}  # m/s
# After the self-test drive the firmware waits 0.3 s more (CONTROL_DELAY + 230 ticks) before
# host commands drive; commands that arrive from the end of the boot gate on are kept.
SELF_TEST_PAUSE = 0.3
# robot_mode_check: a wheel whose encoder counts a quarter turn backwards during the self-test
# drive (wiring, direction, a wrong model) fails it; a quarter turn of a 0.125 m wheel.
SELF_TEST_BACKWARDS_M = 0.1
LOW_BATTERY_VOLTS = 20.0

# motor=ideal: each wheel follows its setpoint with this time constant; motor=firmware: each
# motor follows its PWM with it (motor.py).  Encoders read with a small relative error (zero at
# standstill, as a real encoder reads no counts).
WHEEL_LAG_S = 0.03
ENCODER_NOISE = 0.004

# The IMU on a ±2 g range reads 16384 LSB per g; gravity is on +Z at rest.
GRAVITY_RAW = 16384
ACCEL_NOISE_RAW = 6.0
ACCEL_BIAS_RAW = 40.0  # bound of the per-axis bias drawn at power-on
GYRO_NOISE_RAW = 2.0
GYRO_BIAS_RAW = 4.0

# The pack: a resting (open-circuit) voltage that falls with the charge drawn and an internal
# resistance, so the reading sags while the motors accelerate or run fast.
INTERNAL_RESISTANCE = 0.12  # ohm
IDLE_CURRENT = 0.25  # A: the board, the IMU, the servo holding
CURRENT_PER_SPEED = 1.5  # A per m/s of mean wheel speed
CURRENT_PER_ACCEL = 3.0  # A per m/s² of body acceleration
VOLTS_PER_AMP_SECOND = 5.2 / (5.0 * 3600)  # a 5 Ah 6S pack spans 25.2 -> 20.0 V
BATTERY_NOISE_V = 0.004

# Auto-recharge (C50C/C50X usartx.c receive handler and the recharge logic; protocol.md).  The
# firmware drops recharge mode when the charger board has been silent this long.
CHARGER_SILENCE_S = 1.0
# The dock's IR reaches this far; at DOCK_IR_NEAR all four receivers see it, before that two.
DOCK_IR_RANGE = 0.6  # m
DOCK_IR_NEAR = 0.2  # m
DOCK_CONTACT = 0.03  # m: the contacts touch, the battery charges
CHARGE_CURRENT = 1.8  # A into the pack while on the dock
FULL_VOLTS = 25.2
# The docking speeds (mode 3 sets them) before a host sets any, and again whenever the
# charger board has been silent for CHARGER_SILENCE_S (C50X auto_recharge_reset: Dock_MoveX
# -0.1, Dock_MoveZ 0.2).  The charger board hands them back as its IR steering; the simulated
# dock lies on the robot's straight line, so it reverses onto it at X, without turning.
DEFAULT_DOCK_SPEED = BodyVelocity(-0.1, 0.0, 0.2)
S_SERIES_WATCHDOG_S = 1.0  # the S-series' command watchdog, on unless a frame's flag turns it off
ULTRASONIC_CLEAR_MM = 5100  # what an S-series sensor reports with nothing in range
BUZZER_TOGGLE = 0xF0  # byte 2 of a mode-0x0F frame

# A noise burst before a frame is this many random bytes.
NOISE_BURST_BYTES = (3, 40)

_STOPPED = BodyVelocity()
_TICK_EPSILON = 1e-9  # so that a tick or a frame due exactly at t is not lost to rounding


def _approach(value: float, goal: float, step: float) -> float:
    if value < goal:
        return min(goal, value + step)
    return max(goal, value - step)


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


def _side_wheels(model: str, side: str) -> frozenset[int]:
    """The wheel indices of one side (A, B left and C, D right on four wheels; A left and B
    right on two; omni's B left and C right)."""
    if not side:
        return frozenset()
    sides = {"diff": ((0,), (1,)), "akm": ((0,), (1,)), "mec": ((0, 1), (2, 3)),
             "4wd": ((0, 1), (2, 3)), "omni": ((1,), (2,))}[model]
    return frozenset(sides[0] if side == "left" else sides[1])


def _wheel_signs(config: SimConfig, wheels: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Per wheel: the sign of its motor's drive and of its encoder (−1 = wired backwards)."""
    reversed_side = _side_wheels(config.model, config.reversed)
    letter = config.reverse_wheel_encoder
    both = WHEEL_LETTERS.index(letter) if letter else -1
    drive = tuple(-1.0 if i in reversed_side or i == both else 1.0 for i in range(wheels))
    encoder = tuple(-1.0 if i == both else 1.0 for i in range(wheels))
    return drive, encoder


def _i16(raw: float) -> int:
    """A raw sensor reading as the int16 register holds it: rounded and saturated."""
    return max(-0x8000, min(0x7FFF, round(raw)))


class Chassis:
    """One simulated WHEELTEC chassis, powered on at time 0.

    Introspection (read-only unless said otherwise): ``time``; ``target`` (the latched host
    command, clamped); ``setpoint`` (the ramped velocity being driven); ``velocity`` (what the
    uplink reports, from the wheel encoders); ``wheel_speeds``; ``steering_angle`` (rad,
    Ackermann); ``flag_stop``; ``motors_enabled``; ``selftest_error`` (the boot self-test
    failed); ``speed_loop`` (motor=firmware: the PIs, ``output`` their PWMs); ``obeying`` (host
    commands drive); ``estop`` (settable); ``battery_volts``; ``last_mode``;
    ``commands_accepted``/``commands_ignored``; the receiver's ``frames_dropped`` and
    ``receiver_in_window``; and the fault counters ``frames_sent``, ``corrupted_frames``,
    ``noise_bursts``, ``noise_bytes``.  Auto-recharge: ``recharge_on`` (0x7C byte 5),
    ``nav_walk`` (mode 1: the host's speeds drive), ``docking_speed`` (mode 3),
    ``ir_receivers``, ``charging``, ``position`` (x, y, yaw from power-on), ``dock_distance``;
    S-series: ``rgb`` (None = the firmware's own lighting) and ``buzzer``; ``status()`` has
    them all.
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config if config is not None else SimConfig()
        # What the firmware computes with, and the real chassis (they differ by model_scale).
        self._body = GEOMETRIES[self.config.model]
        k = self.config.model_scale
        self.geometry = self._body if k == 1.0 else dataclasses.replace(
            self._body, wheel_spacing=self._body.wheel_spacing * k,
            axle_spacing=self._body.axle_spacing * k, half_spacings=self._body.half_spacings * k,
            omni_radius=self._body.omni_radius * k)
        self._imu_map = imu_axis_map(self.config.imu_axes)
        self._drive_sign, self._encoder_sign = _wheel_signs(self.config, self.geometry.wheels)
        self._firmware_motor = self.config.motor == "firmware"
        self.speed_loop = SpeedLoop(self.geometry.wheels, reset_below=(
            AKM_RESET_BELOW if self.config.model == "akm" else 0.0))
        self.receiver = FirmwareReceiver()
        # Separate streams so that switching faults on does not change the sensor noise.
        self._sensor_rng = random.Random(f"{self.config.seed}:sensors")
        self._fault_rng = random.Random(f"{self.config.seed}:faults")
        self._accel_bias = tuple(self._sensor_rng.uniform(-ACCEL_BIAS_RAW, ACCEL_BIAS_RAW)
                                 for _ in range(3))
        self._gyro_bias = tuple(self._sensor_rng.uniform(-GYRO_BIAS_RAW, GYRO_BIAS_RAW)
                                for _ in range(3))

        self.time = 0.0
        self._ticks = 0
        self._frames_due = 0  # uplink frames whose time has come (sent or not)

        self.target = _STOPPED
        self.setpoint = _STOPPED
        self.steering_angle = 0.0
        self._wheels = (0.0,) * self.geometry.wheels  # true wheel speeds
        self.wheel_speeds = self._wheels  # as the encoders read them (what the PI sees)
        self.velocity = _STOPPED  # reported: forward kinematics of the encoder readings
        self._motion = _STOPPED  # true body velocity, what the IMU feels
        self._accel = (0.0, 0.0)  # true body acceleration x, y (m/s²)

        self.last_mode = 0
        self.last_flag = 0
        self.recharge_on = False
        self.nav_walk = False
        self._up_move = _STOPPED  # the host's speeds of the last mode-1/2 frame
        self.docking_speed = DEFAULT_DOCK_SPEED
        self.ir_receivers = 0
        self.charging = False
        self.position = (0.0, 0.0, 0.0)  # x, y (m) and yaw (rad) from where it powered on
        self.rgb: tuple[int, int, int] | None = None
        self.buzzer = False
        # The board was last heard at power-on (never, without one: recharge mode is dropped
        # at the first control tick after it is turned on).
        self._charger_heard = 0.0 if self.config.recharge else -math.inf
        self.last_command_time: float | None = None
        self.commands_accepted = 0
        self.commands_ignored = 0  # valid frames that arrived during the boot gate

        self._estop = False
        # robot_check.errorflag: the boot self-test failed; the motors stay off until power-off.
        # Without a boot gate there is no self-test to watch: a failed one is there from the start.
        self.selftest_error = self.config.selftest_failed and self.config.boot == 0
        self._selftest_travel = [0.0] * self.geometry.wheels
        self._resting_volts = self.config.battery
        # The low-voltage cut-off latches until power-off: a pack that sagged below 20 V once
        # would otherwise recover at rest and restart the motors, over and over.
        self._current = IDLE_CURRENT
        self.low_battery = self.battery_volts < LOW_BATTERY_VOLTS  # checked before any motion
        self.frames_sent = 0
        self.corrupted_frames = 0
        self.noise_bursts = 0
        self.noise_bytes = 0

    # -- state ---------------------------------------------------------------------------------

    @property
    def estop(self) -> bool:
        """The enable/e-stop switch: True = pressed (motors disabled, flag_stop = 1)."""
        return self._estop

    @estop.setter
    def estop(self, pressed: bool) -> None:
        self._estop = bool(pressed)

    @property
    def flag_stop(self) -> int:
        """Byte 1 of the status frame.  C50X (Turn_Off): 1 when the e-stop is pressed, the
        self-test failed, or the battery is below 20 V and auto-recharge is off; 0 through the
        boot gate.  C50C-style (the software flag): 1 during the boot gate, below 20 V or on the
        e-stop; a failed self-test leaves it 0."""
        if self.config.firmware == "c50x":
            return int(self._estop or self.selftest_error
                       or (self.low_battery and not self.recharge_on))
        return int(self._estop or self.low_battery or self.booting)

    @property
    def motors_enabled(self) -> bool:
        """The firmware drives the wheels: flag_stop 0 and, on older firmware, no failed
        self-test (it disables the motors without a flag)."""
        return not self.flag_stop and not self.selftest_error

    @property
    def booting(self) -> bool:
        """True during the boot gate, before the self-test drive."""
        return 0 < self.config.boot and self.time < self.config.boot

    @property
    def battery_volts(self) -> float:
        """The pack's terminal voltage now: resting voltage minus the sag under load."""
        return self._resting_volts - INTERNAL_RESISTANCE * self._current

    @property
    def frames_dropped(self) -> int:
        """Command windows the firmware receiver discarded (bad tail or BCC)."""
        return self.receiver.frames_dropped

    @property
    def receiver_in_window(self) -> bool:
        return self.receiver.in_window

    @property
    def accepting_commands(self) -> bool:
        """False during the boot gate (the receive interrupt drops everything before it ends);
        a command taken during the self-test drive is kept and drives once it is over."""
        boot = self.config.boot
        return boot == 0 or self.time >= boot

    @property
    def obeying(self) -> bool:
        """Host commands drive: after the boot gate, the self-test and its pause."""
        boot = self.config.boot
        return boot == 0 or self.time >= boot + SELF_TEST_SECONDS + SELF_TEST_PAUSE

    @property
    def self_testing(self) -> bool:
        boot = self.config.boot
        return boot > 0 and boot <= self.time < boot + SELF_TEST_SECONDS

    @property
    def next_frame_time(self) -> float:
        """When the next uplink frame is due (seconds after power-on)."""
        return (self._frames_due + 1) / self.config.rate

    # -- the host side -------------------------------------------------------------------------

    def receive(self, data: bytes) -> None:
        """Bytes from the host arriving now (at ``self.time``), through the firmware receiver."""
        for frame in self.receiver.feed(data):
            if not self.accepting_commands:
                self.commands_ignored += 1
                continue
            self.commands_accepted += 1
            self.last_command_time = self.time
            self.last_mode, self.last_flag = frame[1], frame[2]
            self._command(frame)

    def _command(self, frame: bytes) -> None:
        """The firmware's receive handler, by mode.  Only mode 0 turns recharge off; modes 3
        and 4 leave it as it is."""
        mode = frame[1]
        vx, vy, vz = (int.from_bytes(frame[i:i + 2], "big", signed=True) / 1000.0
                      for i in (3, 5, 7))
        speeds = BodyVelocity(_clamp(vx, VELOCITY_LIMIT), _clamp(vy, VELOCITY_LIMIT),
                              _clamp(vz, VELOCITY_LIMIT))
        if mode == 0:
            self.recharge_on = False
            self.nav_walk = False
            self.target = speeds
        elif mode in (1, 2):
            self.recharge_on = True
            # Mode 1 hands the host's speeds the wheel until the dock's IR is seen (the
            # C50X's Ackermann build reads the two modes the other way round: not simulated).
            if mode == 1 and self.ir_receivers == 0:
                self.nav_walk = True
            self._up_move = speeds
        elif mode == 3:
            self.docking_speed = speeds
        elif self.config.s_series and mode == 4:
            self.rgb = (frame[3], frame[4], frame[5]) if frame[2] == 1 else None
        elif self.config.s_series and mode == 0x0F and frame[2] == BUZZER_TOGGLE:
            self.buzzer = not self.buzzer

    def advance_to(self, t: float) -> bytes:
        """Simulate up to ``t`` seconds after power-on; the uplink bytes that became due, frame
        ``k`` being due at exactly ``k / rate`` (k = 1, 2, ...)."""
        if t < self.time:
            raise ValueError(f"time runs forward: at {self.time:g} s, asked for {t:g} s")
        rate = self.config.rate
        out = bytearray()
        while (self._frames_due + 1) / rate <= t + _TICK_EPSILON:
            self._frames_due += 1
            due = self._frames_due / rate
            self._run_until(due)
            out += self._uplink()
        self._run_until(t)
        return bytes(out)

    # -- the firmware's control loop -----------------------------------------------------------

    def _run_until(self, t: float) -> None:
        while (self._ticks + 1) * CONTROL_PERIOD <= t + _TICK_EPSILON:
            self._ticks += 1
            self.time = self._ticks * CONTROL_PERIOD
            self._control_tick()
        self.time = max(self.time, t)

    def _drive_goal(self) -> BodyVelocity:
        if self.self_testing:
            return BodyVelocity(SELF_TEST_SPEED[self.config.firmware])
        if not self.obeying:
            return _STOPPED
        watchdog = self.config.watchdog
        if self.config.s_series:
            # On by default on the S-series; a non-zero flag byte turns it off.
            watchdog = 0.0 if self.last_flag else (watchdog or S_SERIES_WATCHDOG_S)
        if (watchdog > 0 and self.last_command_time is not None
                and self.time - self.last_command_time >= watchdog):
            self.target = _STOPPED
            self._up_move = _STOPPED
        if self.recharge_on:
            return self._recharge_goal()
        return self.target

    # -- auto-recharge -------------------------------------------------------------------------

    @property
    def charger_answering(self) -> bool:
        """The charger board is fitted and still talks to the main board."""
        quiet = self.config.charger_quiet
        return self.config.recharge and not (quiet > 0 and self.time >= quiet)

    @property
    def dock_distance(self) -> float | None:
        """Metres from the robot to the dock's contacts; None without a dock."""
        if self.config.dock == 0:
            return None
        x, y, _ = self.position
        return math.hypot(self.config.dock - x, y)

    def _recharge_goal(self) -> BodyVelocity:
        """What the recharge logic drives: the host's speeds while mode 1 walks to the dock,
        the charger board's docking speed once the IR is seen (X of the docking speeds:
        backwards by default, the contacts being at the robot's back), nothing on the dock or
        without the IR (mode 2, or a dock the robot has backed out of reach of)."""
        if self.ir_receivers and self.nav_walk:
            self.nav_walk = False  # the dock is in sight: the recharge logic takes over
        if self.nav_walk:
            return self._up_move
        if self.ir_receivers and not self.charging:
            return BodyVelocity(self.docking_speed.vx)
        return _STOPPED

    def _update_charger(self) -> None:
        """The charger board's view: the IR receivers, the contacts; and the firmware's rule
        that once the board has been silent for CHARGER_SILENCE_S the recharge state is reset,
        every tick (a mode 1 or 2 frame then holds for one tick at most)."""
        if self.charger_answering:
            self._charger_heard = self.time
            distance = self.dock_distance
            if distance is None:
                self.ir_receivers, self.charging = 0, False
            else:
                self.ir_receivers = (4 if distance <= DOCK_IR_NEAR else 2
                                     if distance <= DOCK_IR_RANGE else 0)
                self.charging = distance <= DOCK_CONTACT
        elif not self.config.recharge:  # no board: recharge mode is simply refused
            self.recharge_on = self.nav_walk = False
        elif self.time - self._charger_heard > CHARGER_SILENCE_S:
            # auto_recharge_reset (C50X; C50C clears all but the docking speeds)
            self.recharge_on = self.nav_walk = self.charging = False
            self.ir_receivers = 0
            self._up_move = _STOPPED
            if self.config.firmware == "c50x":
                self.docking_speed = DEFAULT_DOCK_SPEED

    def status(self) -> dict[str, object]:
        """What the simulated chassis is doing, for a person or a test."""
        return {
            "time": self.time, "target": self.target, "velocity": self.velocity,
            "flag_stop": self.flag_stop, "battery": self.battery_volts,
            "firmware": self.config.firmware, "selftest_error": self.selftest_error,
            "last_mode": self.last_mode, "last_flag": self.last_flag,
            "recharge_on": self.recharge_on, "nav_walk": self.nav_walk,
            "docking_speed": self.docking_speed, "ir_receivers": self.ir_receivers,
            "charging": self.charging, "charger_answering": self.charger_answering,
            "position": self.position, "dock_distance": self.dock_distance,
            "rgb": self.rgb, "buzzer": self.buzzer,
        }

    def _control_tick(self) -> None:
        dt = CONTROL_PERIOD
        if self.self_testing and self.config.selftest_failed:
            self.selftest_error = True  # the fault: it fails as soon as it starts
        goal = self._drive_goal()
        enabled = self.motors_enabled
        if not enabled:
            self.setpoint = _STOPPED  # motors disabled: the smoothing restarts from zero
        else:
            vy_goal = goal.vy if self.geometry.holonomic else 0.0
            if self.recharge_on:  # Drive_Motor does not smooth while auto-recharge is on
                self.setpoint = BodyVelocity(goal.vx, vy_goal, goal.vz)
            else:
                sp = self.setpoint
                self.setpoint = BodyVelocity(_approach(sp.vx, goal.vx, LINEAR_RAMP * dt),
                                             _approach(sp.vy, vy_goal, LINEAR_RAMP * dt),
                                             _approach(sp.vz, goal.vz, ANGULAR_RAMP * dt))
        drive = self.setpoint
        if self.geometry.model == "akm":
            self.steering_angle = steering_angle(self.geometry, drive.vx, drive.vz)
            drive = BodyVelocity(drive.vx, 0.0,
                                 ackermann_yaw_rate(self.geometry, drive.vx, self.steering_angle))

        wanted = inverse(self.geometry, drive)
        if self._firmware_motor:
            if enabled:
                pwm = self.speed_loop.tick(wanted, self.wheel_speeds)
            else:
                self.speed_loop.reset()
                pwm = self.speed_loop.output
            self._wheels = motor_step(self._wheels, pwm, self._drive_sign,
                                      self.config.motor_speed, WHEEL_LAG_S, dt)
        else:
            # Each wheel follows its setpoint; a motor wired backwards turns it the other way.
            follow = dt / WHEEL_LAG_S
            self._wheels = tuple(w + (sign * s - w) * follow
                                 for w, s, sign in zip(self._wheels, wanted, self._drive_sign))
        rng = self._sensor_rng
        self.wheel_speeds = tuple(sign * w * (1.0 + rng.gauss(0.0, ENCODER_NOISE)) if w else 0.0
                                  for w, sign in zip(self._wheels, self._encoder_sign))
        self.velocity = forward(self.geometry, self.wheel_speeds)
        if self.self_testing:
            self._watch_selftest(dt)

        before, now = self._motion, forward(self._body, self._wheels)
        self._motion = now
        x, y, yaw = self.position
        self.position = (x + (now.vx * math.cos(yaw) - now.vy * math.sin(yaw)) * dt,
                         y + (now.vx * math.sin(yaw) + now.vy * math.cos(yaw)) * dt,
                         yaw + now.vz * dt)
        self._update_charger()
        # Body-frame acceleration: the change of velocity plus the centripetal terms.
        self._accel = ((now.vx - before.vx) / dt - now.vy * now.vz,
                       (now.vy - before.vy) / dt + now.vx * now.vz)

        mean_speed = sum(abs(w) for w in self._wheels) / len(self._wheels)
        # Accelerating the robot's mass costs current; on a stand the wheels spin free and
        # only their speed does.
        accel = 0.0 if self.config.stand else math.hypot(*self._accel)
        self._current = IDLE_CURRENT + CURRENT_PER_SPEED * mean_speed + CURRENT_PER_ACCEL * accel
        self._resting_volts -= self._current * dt * VOLTS_PER_AMP_SECOND
        if self.charging and self._resting_volts < FULL_VOLTS:
            self._resting_volts = min(FULL_VOLTS, self._resting_volts
                                      + CHARGE_CURRENT * dt * VOLTS_PER_AMP_SECOND)
        if self.battery_volts < LOW_BATTERY_VOLTS:
            self.low_battery = True

    def _watch_selftest(self, dt: float) -> None:
        """robot_mode_check, its direction rule: a wheel whose encoder counts more than a
        quarter turn against the way the self-test drive turns it (a motor or encoder wired
        backwards, a wrong model) fails the self-test.  A wheel reversed together with its
        encoder counts the right way: the self-test cannot see it."""
        forward_way = inverse(self.geometry, BodyVelocity(SELF_TEST_SPEED[self.config.firmware]))
        for i, (speed, way) in enumerate(zip(self.wheel_speeds, forward_way)):
            self._selftest_travel[i] += speed * dt * (1.0 if way >= 0 else -1.0)
            if abs(way) < 1e-9:  # omni's A: it must not turn at all
                failed = abs(self._selftest_travel[i]) > SELF_TEST_BACKWARDS_M
            else:
                failed = self._selftest_travel[i] < -SELF_TEST_BACKWARDS_M
            if failed:
                self.selftest_error = True

    # -- the uplink ----------------------------------------------------------------------------

    def _uplink(self) -> bytes:
        rng = self._sensor_rng
        # What the body feels (nothing on a stand), through the chip's axis remap; the boot
        # calibration leaves gravity on reported +Z whatever the remap (protocol.md).
        ax, ay = (0.0, 0.0) if self.config.stand else self._accel
        wz = 0.0 if self.config.stand else self._motion.vz
        felt_accel = (ax * ACCEL_LSB_PER_MS2, ay * ACCEL_LSB_PER_MS2, 0.0)
        felt_gyro = (0.0, 0.0, wz * GYRO_LSB_PER_RADS)
        accel = [sign * felt_accel[axis] for axis, sign in self._imu_map]
        accel[2] += GRAVITY_RAW
        accel_raw = [_i16(a + b + rng.gauss(0.0, ACCEL_NOISE_RAW))
                     for a, b in zip(accel, self._accel_bias)]
        gyro = [sign * felt_gyro[axis] for axis, sign in self._imu_map]
        gyro[2] += self.config.gyro_bias * GYRO_LSB_PER_RADS
        gyro_raw = [_i16(g + b + rng.gauss(0.0, GYRO_NOISE_RAW))
                    for g, b in zip(gyro, self._gyro_bias)]
        flag_stop = self.flag_stop
        if flag_stop:
            gyro_raw[2] = 0  # the firmware blanks the yaw rate while stopped
        v = self.velocity
        vz = -v.vz if self.config.reverse_z else v.vz  # a sign bug in the uplink's encoding
        values = {
            "flag_stop": flag_stop, "vx": v.vx, "vy": v.vy, "vz": vz,
            **{name: raw / ACCEL_LSB_PER_MS2 for name, raw in zip(("ax", "ay", "az"), accel_raw)},
            **{name: raw / GYRO_LSB_PER_RADS for name, raw in zip(("gx", "gy", "gz"), gyro_raw)},
            "battery": max(0.0, self.battery_volts + rng.gauss(0.0, BATTERY_NOISE_V)),
        }
        out = self._with_faults(encode(UPLINK, values))
        if self.config.recharge:
            recharge = {"charge_current": CHARGE_CURRENT if self.charging else 0.0,
                        "ir_receivers": self.ir_receivers, "charging": int(self.charging),
                        "recharge_mode": int(self.recharge_on)}
            out += self._with_faults(encode(RECHARGE, recharge))
            if self.config.firmware == "c50x":
                # data_task.c: the USART1 send task writes its copy of the 0x7C frame to USART3
                # too, just before USART3's own status frame: on the ROS port each 0x7B frame
                # has a 0x7C before it and one after.
                out = self._with_faults(encode(RECHARGE, recharge)) + out
        if self.config.s_series:
            out += self._with_faults(encode(ULTRASONIC, {
                **{f"distance{i}": ULTRASONIC_CLEAR_MM / 1000 for i in range(1, 7)},
                "faults": 0}))
        return out

    def _with_faults(self, frame: bytes) -> bytes:
        self.frames_sent += 1
        rng = self._fault_rng
        noise = b""
        if self.config.noise and rng.random() < self.config.noise:
            noise = rng.randbytes(rng.randint(*NOISE_BURST_BYTES))
            self.noise_bursts += 1
            self.noise_bytes += len(noise)
        if self.config.bad_bcc and rng.random() < self.config.bad_bcc:
            damaged = bytearray(frame)
            damaged[-2] ^= rng.randrange(1, 256)
            frame = bytes(damaged)
            self.corrupted_frames += 1
        return noise + frame
