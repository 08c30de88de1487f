"""The C50X's wheel speed loop and the motors behind it (``motor=firmware``).

Facts from the C50X firmware (balance_task.c): every 10 ms each wheel's PWM is updated by an
incremental PI, ``Output += kp·(e − e₁) + ki·e``, where the increment is computed in floats but
lands in an ``int`` (C truncates toward zero), at most ±2000 a tick and ±16800 (full duty) in
all.  So a speed error e with |kp·Δe + ki·e| < 1 moves nothing: once the wheel is near its
target the loop stops correcting, and after a zero command a wheel can keep turning at up to
1/ki m/s (the reported vz of a two-wheel chassis at up to 2/(ki·W) rad/s: 0.016 on the
simulated diff).  ``Robot_ParkingCheck`` clears that residue: once every wheel's target has
been exactly 0 for 5 s it walks each PWM to 0, one count a tick.  The Ackermann build resets a
wheel's PI outright under a 0.01 m/s target, so it has no residue.  A disabled chassis
(flag_stop) resets the PIs and sends PWM 0: the wheels coast to a stop.

The motor: the wheel speed follows PWM × (motor_speed / 16800) with a first-order lag.  The
stock gains are the firmware's VEL_KP = VEL_KI = 300 (CarType/Inc/robot_init.h); a weaker
motor or a heavier gearbox (a lower motor_speed) makes the same loop close slower.
"""
from __future__ import annotations

SPEED_KP = 300  # VEL_KP, the stock proportional gain (PWM counts per m/s of error change)
SPEED_KI = 300  # VEL_KI, the stock integral gain (PWM counts per m/s of error, per tick)
FULL_DUTY = 16800  # FULL_DUTYCYCLE (motor.h): the PWM's full scale
STEP_LIMIT = 2000  # Incremental_MOTOR: one tick moves the PWM by at most this
PARK_TICKS = 500  # Robot_ParkingCheck: 5 s at 100 Hz with every wheel target exactly 0
CLEAR_BELOW = 2  # PI_Clear_Output: a PWM this close to 0 is set to 0
AKM_RESET_BELOW = 0.01  # m/s: the Ackermann build resets a wheel's PI under this target


def _truncate(x: float) -> int:
    """A float assigned to a C ``int``: toward zero."""
    return int(x)


class SpeedLoop:
    """The firmware's per-wheel PI and its parking check, one ``tick`` per 10 ms."""

    def __init__(self, wheels: int, kp: int = SPEED_KP, ki: int = SPEED_KI,
                 reset_below: float = 0.0) -> None:
        self.kp, self.ki, self.reset_below = kp, ki, reset_below
        self.output = [0] * wheels  # PWM counts, as the firmware's PI_CONTROLLER.Output
        self._last_bias = [0.0] * wheels
        self._park_armed = False  # a target was non-zero since the last parking check
        self._park_ticks = 0
        self._clearing = False

    def reset(self) -> None:
        """UnResponseControl(UN_LOCK): the PIs start again from nothing, PWM 0."""
        self.output = [0] * len(self.output)
        self._last_bias = [0.0] * len(self.output)

    def tick(self, targets: tuple[float, ...], measured: tuple[float, ...]) -> list[int]:
        """One control period: the parking check, then each wheel's PI; the new PWMs."""
        self._park(targets)
        kp, ki, below = self.kp, self.ki, self.reset_below
        output, last = self.output, self._last_bias
        for i, target in enumerate(targets):
            if below and -below < target < below:
                output[i], last[i] = 0, 0.0
                continue
            bias = target - measured[i]
            step = kp * (bias - last[i]) + ki * bias
            out = output[i] + (STEP_LIMIT if step > STEP_LIMIT else -STEP_LIMIT
                               if step < -STEP_LIMIT else _truncate(step))
            output[i] = FULL_DUTY if out > FULL_DUTY else -FULL_DUTY if out < -FULL_DUTY else out
            last[i] = bias
        return list(output)

    def _park(self, targets: tuple[float, ...]) -> None:
        if any(targets):
            self._park_armed, self._park_ticks, self._clearing = True, 0, False
        elif self._park_armed:
            self._park_ticks += 1
            if self._park_ticks >= PARK_TICKS:
                self._park_armed, self._park_ticks, self._clearing = False, 0, True
        if self._clearing:
            done = True
            for i, out in enumerate(self.output):
                out -= (out > 0) - (out < 0)
                if -CLEAR_BELOW < out < CLEAR_BELOW:
                    out = 0
                else:
                    done = False
                self.output[i] = out
            self._clearing = not done


def motor_step(speeds: tuple[float, ...], pwm: list[int], signs: tuple[float, ...],
               top_speed: float, lag_s: float, dt: float) -> tuple[float, ...]:
    """Each wheel's true speed after ``dt``: it follows sign × PWM × top_speed / full duty with
    the time constant ``lag_s`` (sign −1: the motor's leads are swapped)."""
    k = top_speed / FULL_DUTY
    follow = dt / lag_s
    return tuple(w + (s * k * p - w) * follow for w, p, s in zip(speeds, pwm, signs))
