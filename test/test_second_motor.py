"""A second motor, a 60 mm-class n = 9, 40 kHz TRUM given by modal data
(config/usr60_class.yaml), runs with the default numerics: the averaged model's torque at
held speeds falls monotonically with speed and agrees with the resolved model's and with
its own finest quadrature."""

import functools

import numpy as np
import pytest

from conftest import params
from trum_ros.analysis.summary import steady_summary
from trum_ros.model.runs import run_model

#: held speeds from stall to ~80 % of the no-load speed (≈ −19 rad/s), rad/s
SPEEDS = (0.0, -5.0, -10.0, -15.0)


@functools.lru_cache(maxsize=None)
def held_torque(model: str, spin_rad_s: float, *overrides: str) -> float:
    """Mean motor torque over the last 30 % of a run at a held spin (the wave settles in
    ≈ 2Q/ω = 1.6 ms)."""
    p = params("usr60_class", f"solver.prescribed_spin_rad_s={spin_rad_s}", *overrides)
    traj, _ = run_model(model, p, 8e-3 if model == "resolved" else 12e-3)
    return steady_summary(traj, 0.3, p.rotor.com_height_m)["motor_torque_Nm"]


def test_the_motor_is_the_size_it_claims():
    p = params("usr60_class")
    assert p.stator.nodal_diameters == 9 and p.teeth.count == 90
    assert p.spring.preload_N == 170.0 and p.drive.frequency_Hz == 40e3
    stall = held_torque("averaged", 0.0)
    assert 0.3 < abs(stall) < 3.0  # N·m: a 60 mm-class motor's stall torque


def test_averaged_torque_falls_monotonically_with_speed():
    torques = np.array([held_torque("averaged", w) for w in SPEEDS])
    assert np.all(torques < 0.0)  # the motor drives towards −z at these speeds
    assert np.all(np.diff(np.abs(torques)) < 0.0)


@pytest.mark.parametrize("spin_rad_s", [0.0, -15.0])
def test_default_quadrature_agrees_with_the_finest(spin_rad_s):
    finest = held_torque("averaged", spin_rad_s, "averaged.arc_points=64")
    assert held_torque("averaged", spin_rad_s) == pytest.approx(finest, rel=0.02)


@pytest.mark.parametrize("spin_rad_s", [0.0, -12.0])
def test_averaged_torque_agrees_with_the_resolved_model(spin_rad_s):
    resolved = held_torque("resolved", spin_rad_s)
    assert held_torque("averaged", spin_rad_s) == pytest.approx(resolved, rel=0.02)
