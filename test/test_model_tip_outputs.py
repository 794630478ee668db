"""The arm tip's outputs: the vibration about the quasi-static deviation, and that deviation
(z: the lift) apart."""

import numpy as np
import pytest

from conftest import params
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.outputs import QUASI_STATIC_TIME_CONSTANT_S, split_quasi_static
from trum_ros.model.resolved import ResolvedStepper
from trum_ros.model.trajectory import Trajectory

COARSE = "contact.nodes_per_tooth=4"


def _run(stepper_class, chunks: int, chunk_s: float) -> Trajectory:
    stepper = stepper_class(params("hdd_pull_spring", "solver.initial_spin_rad_s=-65", COARSE))
    return Trajectory.concatenate([stepper.advance(chunk_s) for _ in range(chunks)])


@pytest.mark.parametrize("stepper_class", [ResolvedStepper, AveragedStepper], ids=["resolved", "averaged"])
def test_the_vibration_is_about_the_lift_which_is_reported_apart(stepper_class):
    """Driven and steady, the quasi-static z is the rotor's lift on the wave (measured
    0.64 µm in both models), the displacement's mean; the vibration about it has a mean
    below 1 % of the lift (measured 0.5 %, the lift still settling after 50 ms), and the
    two add up to the tip's displacement from a rigid arm."""
    p = params()
    traj = _run(stepper_class, 60, 1e-3)
    tail = traj.window(0.05)
    deviation_z = tail.arm_tip_position_m[:, 2] - p.rotor.com_height_m
    total = tail.arm_tip_vibration_m + tail.arm_tip_quasi_static_m
    np.testing.assert_allclose(total[:, 2], deviation_z, rtol=0, atol=1e-15)
    lift = tail.arm_tip_quasi_static_m[:, 2]
    assert lift.mean() == pytest.approx(deviation_z.mean(), rel=0.01)
    assert 0.58e-6 < lift.mean() < 0.70e-6
    assert abs(tail.arm_tip_vibration_m[:, 2].mean()) < 0.01 * lift.mean()


def test_the_split_continues_across_chunks_and_follows_a_ramp_as_a_first_order_lag():
    """Split in one call or in uneven chunks, a ramp with a 1 kHz vibration on it gives the
    same parts; the quasi-static part lags the ramp by τ as a one-pole low-pass does."""
    t = np.sort(np.random.default_rng(3).uniform(0.0, 0.2, 20000))
    slope = np.array([1e-6, -2e-6, 5e-6])  # m/s
    ramp = np.outer(t, slope)
    signal = ramp + np.outer(np.sin(2 * np.pi * 1e3 * t), [1e-9, 2e-9, 3e-9])
    whole = signal.copy()
    static = split_quasi_static(t, whole, np.full(7, np.nan))
    memory, parts = np.full(7, np.nan), []
    for rows in np.array_split(np.arange(t.size), [1, 7, 5000, 5001, 12000]):
        piece = signal[rows].copy()
        parts.append(split_quasi_static(t[rows], piece, memory))
    np.testing.assert_allclose(np.concatenate(parts), static, rtol=0, atol=1e-21)
    np.testing.assert_allclose(static + whole, signal, rtol=0, atol=1e-21)
    tau = QUASI_STATIC_TIME_CONSTANT_S
    late = t > 10 * tau
    # the ramp's lag: x(t) − τ·slope, and 1 kHz passes at 1/|1 + iωτ| ≈ 1.6 %
    lag = static[late] - (ramp[late] - tau * slope)
    assert np.abs(lag).max() < 0.02 * 3e-9


def test_a_reset_starts_the_split_afresh():
    stepper = AveragedStepper(params("hdd_pull_spring", "solver.initial_spin_rad_s=-120"))
    first = stepper.advance(2e-3)
    stepper.reset()
    again = stepper.advance(2e-3)
    np.testing.assert_array_equal(first.arm_tip_quasi_static_m, again.arm_tip_quasi_static_m)
