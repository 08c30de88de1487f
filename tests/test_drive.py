"""The drive command model without Qt: axes per chassis, the operator's limits, keys, and the
Ackermann preview (numbers worked out by hand from protocol.md: R = vx/vz, angle = atan(L/R),
clamped at 30 degrees)."""
from __future__ import annotations

import math

import pytest

from assistant.session.drive import (CHASSIS_MODELS, AckermannWarning, DriveKey, DriveLimits,
                                     DriveModel, Velocity, ackermann_preview)
from assistant.sim.kinematics import GEOMETRIES

AKM_L = 0.322  # the akm axle spacing the simulator and the preview use (kinematics.GEOMETRIES)


def test_the_akm_geometry_is_the_one_these_numbers_were_worked_out_for():
    assert GEOMETRIES["akm"].axle_spacing == AKM_L


def test_the_defaults_are_a_bench_pace():
    model = DriveModel()
    assert model.chassis == "diff"
    assert model.limits == DriveLimits(0.3, 1.0)
    assert model.velocity == Velocity(0.0, 0.0, 0.0) and model.velocity.is_zero


@pytest.mark.parametrize("chassis, lateral", [("diff", False), ("akm", False), ("mec", True),
                                              ("omni", True), ("4wd", False)])
def test_only_mecanum_and_omni_can_move_sideways(chassis, lateral):
    model = DriveModel(chassis)
    assert model.lateral is lateral
    assert model.request(0.1, 0.2, 0.3) == Velocity(0.1, 0.2 if lateral else 0.0, 0.3)


def test_every_model_of_the_firmware_is_offered():
    assert set(CHASSIS_MODELS) == {"diff", "akm", "mec", "omni", "4wd"}
    with pytest.raises(ValueError, match="unknown chassis model 'tank'"):
        DriveModel("tank")


def test_every_input_is_clamped_to_the_operators_limits():
    model = DriveModel("mec")
    assert model.request(1.0, -2.0, 5.0) == Velocity(0.3, -0.3, 1.0)
    assert model.request(-0.31, 0.29, -1.01) == Velocity(-0.3, 0.29, -1.0)
    assert model.velocity == Velocity(-0.3, 0.29, -1.0)


def test_a_non_number_is_refused_not_sent():
    with pytest.raises(ValueError, match="vx"):
        DriveModel().request(float("nan"))


def test_limits_never_exceed_the_firmwares_clamp():
    model = DriveModel()
    model.set_limits(10.0, 99.0)
    assert model.limits == DriveLimits(3.5, 3.5)
    assert model.request(4.0, 0.0, -4.0) == Velocity(3.5, 0.0, -3.5)
    model.set_limits(0.0, -1.0)  # a zero limit would make every input silently dead
    assert model.limits == DriveLimits(0.01, 0.01)
    with pytest.raises(ValueError):
        DriveLimits(3.6, 1.0)
    with pytest.raises(ValueError):
        DriveLimits(0.3, 0.0)


def test_lowering_a_limit_pulls_a_running_request_down_with_it():
    model = DriveModel()
    model.set_limits(1.0, 2.0)
    model.request(0.8, 0.0, 1.5)
    assert model.set_limits(0.5, 1.0) == Velocity(0.5, 0.0, 1.0)
    assert model.velocity == Velocity(0.5, 0.0, 1.0)


def test_leaving_a_holonomic_model_drops_the_sideways_speed():
    model = DriveModel("omni")
    model.request(0.1, 0.2, 0.0)
    assert model.set_chassis("diff") == Velocity(0.1, 0.0, 0.0)


def test_stop_is_zero_on_every_axis():
    model = DriveModel("mec")
    model.request(0.2, 0.2, 0.5)
    assert model.stop().is_zero and model.velocity.is_zero


def test_held_keys_drive_at_the_limit_and_combine():
    model = DriveModel("diff")
    assert model.key_velocity({DriveKey.FORWARD}) == Velocity(0.3, 0.0, 0.0)
    assert model.key_velocity({DriveKey.FORWARD, DriveKey.TURN_LEFT}) == Velocity(0.3, 0.0, 1.0)
    assert model.key_velocity({DriveKey.BACK, DriveKey.TURN_RIGHT}) == Velocity(-0.3, 0.0, -1.0)
    assert model.key_velocity({DriveKey.FORWARD, DriveKey.BACK}).is_zero  # they cancel
    assert model.key_velocity(set()).is_zero
    assert model.key_velocity({DriveKey.FORWARD}, 0.5) == Velocity(0.15, 0.0, 0.0)
    with pytest.raises(ValueError):
        model.key_velocity({DriveKey.FORWARD}, 1.5)


def test_strafe_keys_only_move_a_holonomic_chassis():
    assert DriveModel("diff").key_velocity({DriveKey.STRAFE_LEFT}).is_zero
    assert DriveModel("mec").key_velocity({DriveKey.STRAFE_LEFT}) == Velocity(0.0, 0.3, 0.0)
    assert DriveModel("omni").key_velocity({DriveKey.STRAFE_RIGHT}) == Velocity(0.0, -0.3, 0.0)


def test_only_an_ackermann_chassis_has_a_steering_preview():
    model = DriveModel("diff")
    model.request(0.3, 0.0, 0.5)
    assert model.preview() is None
    model.set_chassis("akm")
    assert model.preview() is not None


def test_ackermann_preview_of_a_turn_within_the_steering_limit():
    model = DriveModel("akm")
    model.request(0.3, 0.0, 0.5)  # R = 0.6 m, angle = atan(0.322 / 0.6) = 28.22 degrees
    p = model.preview()
    assert p.requested_radius == pytest.approx(0.6)
    assert math.degrees(p.steering_angle) == pytest.approx(28.221, abs=1e-3)
    assert p.turning_radius == pytest.approx(0.6)
    assert p.yaw_rate == pytest.approx(0.5)
    assert p.warnings == () and not p.clamped and not p.pure_rotation


def test_ackermann_preview_says_what_a_too_tight_turn_is_clamped_to():
    model = DriveModel("akm")
    model.request(0.3, 0.0, 1.0)  # R = 0.3 m would need 47.03 degrees
    p = model.preview()
    assert math.degrees(p.requested_angle) == pytest.approx(47.026, abs=1e-3)
    assert math.degrees(p.steering_angle) == pytest.approx(30.0)
    assert p.turning_radius == pytest.approx(0.5577, abs=1e-4)  # L / tan 30
    assert p.yaw_rate == pytest.approx(0.5379, abs=1e-4)  # vx tan 30 / L, not the 1.0 asked
    assert p.warnings == (AckermannWarning.STEERING_CLAMPED,) and p.clamped


def test_ackermann_signs_follow_the_turning_centre():
    right = ackermann_preview(GEOMETRIES["akm"], 0.3, -0.5)
    assert math.degrees(right.steering_angle) == pytest.approx(-28.221, abs=1e-3)
    assert right.turning_radius == pytest.approx(-0.6)
    # Reversing while turning counter-clockwise: the wheels point right, the centre is on the right.
    reverse = ackermann_preview(GEOMETRIES["akm"], -0.3, 0.5)
    assert reverse.steering_angle < 0 and reverse.turning_radius == pytest.approx(-0.6)
    assert reverse.yaw_rate == pytest.approx(0.5)


def test_a_pure_rotation_does_nothing_on_an_ackermann_chassis():
    p = ackermann_preview(GEOMETRIES["akm"], 0.0, 0.8)
    assert p.pure_rotation and p.warnings == (AckermannWarning.PURE_ROTATION,)
    assert p.steering_angle == 0.0 and p.yaw_rate == 0.0 and p.turning_radius is None


def test_straight_and_standing_still_have_no_warning_and_no_circle():
    for vx in (0.0, 0.3, -0.2):
        p = ackermann_preview(GEOMETRIES["akm"], vx, 0.0)
        assert p.warnings == () and p.turning_radius is None and p.steering_angle == 0.0
