"""No load that passes cmd/load's check stops the model: the load from 0 to the limits, both
signs, the drive on and off, on every packaged config (averaged model, plus a cheap resolved check)."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from conftest import CONFIG_DIR
from trum_ros.model.api import CommandLimits, DivergenceError, DriveCommand, LoadCapacity, LoadCommand, check_load
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.params import load_params
from trum_ros.model.resolved import ResolvedStepper
from trum_ros.model.system import DIVERGENCE_LIMITS

CONFIGS = sorted(path.stem for path in CONFIG_DIR.glob("*.yaml"))
LIMITS = CommandLimits()
#: cmd/load wrenches as (force, torque) in shares of the accepted limits: torque.z alone at
#: both signs, the lateral force alone, and a corner of all of them at once
LOADS = {
    "none": ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    "+torque.z": ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "-torque.z": ((0.0, 0.0, 0.0), (0.0, 0.0, -1.0)),
    "force.x": ((1.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    "corner": ((-0.5 / math.sqrt(2), 0.5 / math.sqrt(2), 0.0), (1 / math.sqrt(2), -1 / math.sqrt(2), 0.5)),
}
#: the default motor's no-load speed is ≈ 82 rad/s; a runaway passes this within 0.1 s
SPEED_BOUND_RAD_S = 400.0


def limit_load(params, name: str) -> LoadCommand:
    """The ``LOADS`` entry scaled to the limits of ``params``' motor, through check_load."""
    capacity = LoadCapacity.of_params(params)
    force, torque = LOADS[name]
    friction, tilt = 0.999 * LIMITS.max_friction_share, 0.999 * LIMITS.max_tilt_share
    return check_load([friction * capacity.lateral_N * f for f in force],
                      [tilt * capacity.tilt_Nm * torque[0], tilt * capacity.tilt_Nm * torque[1],
                       friction * capacity.torque_z_Nm * torque[2]], LIMITS, capacity)


@functools.lru_cache(maxsize=None)
def averaged_stepper(config: str) -> AveragedStepper:
    """One stepper per config, reset for every run (building one costs more than a run)."""
    return AveragedStepper(load_params(CONFIG_DIR / f"{config}.yaml"))


def run_with(stepper, load: LoadCommand, drive_on: bool, duration_s: float, chunk_s: float):
    """ωz and tilt of a run from rest under ``load``, the config's drive on or off."""
    stepper.reset()
    drive = DriveCommand.of_params(stepper.params)
    stepper.set_drive(drive if drive_on else DriveCommand.off(drive.frequency_Hz))
    stepper.set_load(load)
    parts = [stepper.advance(chunk_s) for _ in range(round(duration_s / chunk_s))]
    return (np.concatenate([p.angular_velocity_rad_s[:, 2] for p in parts]),
            np.concatenate([p.tilt_rad for p in parts]))


@pytest.mark.parametrize("drive_on", (True, False), ids=("drive_on", "drive_off"))
@pytest.mark.parametrize("load", LOADS)
@pytest.mark.parametrize("config", CONFIGS)
def test_averaged_model_runs_at_the_load_limits(config, load, drive_on):
    stepper = averaged_stepper(config)
    speed, tilt = run_with(stepper, limit_load(stepper.params, load), drive_on, 0.2, 0.01)
    assert np.all(np.isfinite(speed)) and np.max(np.abs(speed)) < SPEED_BOUND_RAD_S
    assert np.max(np.abs(tilt)) < DIVERGENCE_LIMITS[2]


@pytest.mark.parametrize("drive_on", (True, False), ids=("drive_on", "drive_off"))
@pytest.mark.parametrize("load", ("+torque.z", "-torque.z", "corner"))
def test_resolved_model_runs_at_the_load_limits(load, drive_on):
    params = load_params(None, ["contact.nodes_per_tooth=2", "contact.nodes_radial=1"])
    speed, tilt = run_with(ResolvedStepper(params), limit_load(params, load), drive_on, 4e-3, 1e-3)
    assert np.all(np.isfinite(speed)) and np.max(np.abs(speed)) < SPEED_BOUND_RAD_S
    assert np.max(np.abs(tilt)) < DIVERGENCE_LIMITS[2]


def test_past_the_friction_capacity_the_rotor_wobbles_off_its_seat():
    """What the limits keep out: 3 mN·m (twice μ·F·r_in) with the drive off spins the default
    rotor up at ≈ 2100 rad/s² (torque less the sliding friction μ·F·r ≈ 1.73 mN·m, over
    600 g·mm²; measured 2140 over the first 10 ms). The sliding rotor's tilt mode is unstable
    (test_model_instability: ≈ 610 /s at 120 rad/s; ≈ 540 /s here), so a 1 nrad tilt grows
    until the friction's tilt moment wobbles the rotor past the tilt bound (measured: 0.25 s);
    the error names the bound, not a step or a speed. The seed stands for a real rotor's
    tilt: the perfect motor's tilt is round-off, below the ≈ 1e-11 rad the averaged step
    resolves (docs/numerics.md), and stays there for over a second."""
    seeded = load_params(CONFIG_DIR / "hdd_pull_spring.yaml", ["imperfection.initial_tilt_x_rad=1e-9"])
    stepper = AveragedStepper(seeded)
    stepper.set_drive(DriveCommand.off(stepper.params.drive.frequency_Hz))
    stepper.set_load(LoadCommand(3e-3))
    early = stepper.advance(0.01).angular_velocity_rad_s[-1, 2]
    assert early / 0.01 == pytest.approx((3e-3 - 1.73e-3) / 6e-7, rel=0.05)
    grown = stepper.advance(0.01).tilt_rad[-1]
    assert np.hypot(*grown) > 1e-5  # from 1e-9 in 20 ms: the unstable tilt mode (measured 4.5e-5)
    with pytest.raises(DivergenceError, match=r"averaged integration diverged .*tilt_[xy] = \S+ rad \(limit ±0.05 rad\)"):
        for _ in range(100):
            stepper.advance(0.01)
