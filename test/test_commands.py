"""Command validation (model/api.py, no ROS): every slot of cmd/drive and every field of
cmd/load is checked, each failure under its own reason, and the load limits scale with the motor."""

from __future__ import annotations

import math

import pytest

from trum_ros.model.api import REASONS, CommandLimits, CommandRejected, LoadCapacity, check_drive, check_load
from trum_ros.model.params import load_params

LIMITS = CommandLimits()
DRIVE = [50.0, 50.0, math.pi / 2, 121e3]
DRIVE_SLOTS = ("V_A", "V_B", "phase", "frequency")
#: cmd/load's six fields in the (force, torque) order check_load takes them
LOAD_FIELDS = ("force.x", "force.y", "force.z", "torque.x", "torque.y", "torque.z")
NON_FINITE = (math.nan, math.inf, -math.inf)


@pytest.fixture(scope="module")
def capacity() -> LoadCapacity:
    return LoadCapacity.of_params(load_params(None))


def load_with(field: str, value: float) -> tuple[list[float], list[float]]:
    """A zero wrench with ``field`` set to ``value``: (force, torque)."""
    wrench = [0.0] * 6
    wrench[LOAD_FIELDS.index(field)] = value
    return wrench[:3], wrench[3:]


def rejection(call) -> CommandRejected:
    with pytest.raises(CommandRejected) as info:
        call()
    assert info.value.reason in REASONS
    return info.value


@pytest.mark.parametrize("value", NON_FINITE, ids=str)
@pytest.mark.parametrize("slot", range(4), ids=DRIVE_SLOTS)
def test_non_finite_drive_slot_rejected(slot, value):
    drive = list(DRIVE)
    drive[slot] = value
    error = rejection(lambda: check_drive(drive, LIMITS))
    assert error.reason == "non_finite"
    assert DRIVE_SLOTS[slot] in str(error)


@pytest.mark.parametrize("value", NON_FINITE, ids=str)
@pytest.mark.parametrize("field", LOAD_FIELDS)
def test_non_finite_load_field_rejected(field, value, capacity):
    error = rejection(lambda: check_load(*load_with(field, value), LIMITS, capacity))
    assert error.reason == "non_finite"
    part, axis = field.split(".")
    forces, torques = str(error).split(";")
    assert f"{axis} = {value}" in (forces if part == "force" else torques)


@pytest.mark.parametrize(("slot", "value", "reason"), [
    (0, -1.0, "voltage"), (1, LIMITS.max_voltage_V * 1.01, "voltage"), (2, 2.01 * math.pi, "phase"),
    (2, -2.01 * math.pi, "phase"), (3, LIMITS.min_frequency_Hz * 0.99, "frequency"),
    (3, LIMITS.max_frequency_Hz * 1.01, "frequency"),
], ids=lambda v: str(v))
def test_drive_out_of_range_rejected(slot, value, reason):
    drive = list(DRIVE)
    drive[slot] = value
    assert rejection(lambda: check_drive(drive, LIMITS)).reason == reason


def test_drive_length_rejected():
    assert rejection(lambda: check_drive(DRIVE[:3], LIMITS)).reason == "length"
    assert check_drive(DRIVE, LIMITS).values() == DRIVE


@pytest.mark.parametrize("sign", (1.0, -1.0))
@pytest.mark.parametrize(("field", "scale", "reason"), [
    ("torque.z", "torque_z_Nm", "friction"), ("force.x", "lateral_N", "friction"),
    ("force.y", "lateral_N", "friction"), ("torque.x", "tilt_Nm", "torque"), ("torque.y", "tilt_Nm", "torque"),
])
def test_load_limits_scale_with_the_motor(field, scale, reason, sign, capacity):
    """Just within its share of the motor's capacity a load field passes, just beyond it is
    rejected; a motor with 10× the preload takes 10× the load."""
    share = LIMITS.max_tilt_share if reason == "torque" else LIMITS.max_friction_share
    limit = share * getattr(capacity, scale)
    assert check_load(*load_with(field, sign * 0.999 * limit), LIMITS, capacity)
    assert rejection(lambda: check_load(*load_with(field, sign * 1.001 * limit), LIMITS, capacity)).reason == reason
    strong = LoadCapacity.of_params(load_params(None, ["spring.preload_N=10"]))
    assert getattr(strong, scale) == pytest.approx(10 * getattr(capacity, scale))
    assert check_load(*load_with(field, sign * 5 * limit), LIMITS, strong)


def test_torque_and_lateral_force_share_the_friction(capacity):
    """torque.z and the lateral force draw on one friction capacity: each at 60 % of its
    own passes alone, not together."""
    torque = 0.6 * LIMITS.max_friction_share * capacity.torque_z_Nm
    force = 0.6 * LIMITS.max_friction_share * capacity.lateral_N
    check_load([0.0, 0.0, 0.0], [0.0, 0.0, torque], LIMITS, capacity)
    check_load([force, 0.0, 0.0], [0.0, 0.0, 0.0], LIMITS, capacity)
    error = rejection(lambda: check_load([force, 0.0, 0.0], [0.0, 0.0, torque], LIMITS, capacity))
    assert error.reason == "friction"


def test_axial_force_and_frictionless_motor_rejected(capacity):
    assert rejection(lambda: check_load(*load_with("force.z", 0.1), LIMITS, capacity)).reason == "force"
    frictionless = LoadCapacity.of_params(load_params(None, ["contact.friction_coefficient=0"]))
    assert rejection(lambda: check_load(*load_with("torque.z", 1e-9), LIMITS, frictionless)).reason == "friction"
    assert check_load([0.0] * 3, [0.0] * 3, LIMITS, frictionless).torque_z_Nm == 0.0
