"""The sim node's period summaries: the arm tip's vibration about its mean, and the mean apart."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("rclpy")

from trum_ros.nodes.sim.diagnostics import P_IN, PeriodLog  # noqa: E402

LIFT_M = 980e-9  # a static z deviation like the rotor's lift on the wave
AMPLITUDE_M = (2e-9, 0.0, 3e-9)  # x, y, z vibration amplitudes


def period(t0_s: float, scale: float, n: int = 500, dt_s: float = 2e-6):
    """One control period of samples: a 12 kHz sine (12 whole cycles) of ``scale`` times
    :data:`AMPLITUDE_M` about the lift, which the quasi-static deviation carries."""
    t = t0_s + dt_s * np.arange(1, n + 1)
    tip = np.outer(np.sin(2 * np.pi * 12e3 * t), scale * np.array(AMPLITUDE_M))
    zeros = np.zeros(n)
    return SimpleNamespace(t_s=t, input_power_W=zeros, output_power_W=zeros, contact_fraction=zeros,
                           modal_m=np.zeros((n, 4)), arm_tip_vibration_m=np.ascontiguousarray(tip),
                           arm_tip_quasi_static_m=np.tile([0.0, 0.0, LIFT_M], (n, 1)),
                           angular_velocity_rad_s=np.zeros((n, 3)))


@pytest.mark.parametrize("scale", [1.0, 1e-7], ids=["nm", "1e-7 nm: far below the lift's rounding"])
def test_tip_rms_is_about_the_mean_and_the_mean_is_apart(scale):
    log = PeriodLog()
    for k in range(20):
        log.add(period(k * 1e-3, scale), started_s=k * 1e-3, finished_s=k * 1e-3 + 1e-4)
    np.testing.assert_allclose(log.tip_rms_m(), scale * np.array(AMPLITUDE_M) / np.sqrt(2), rtol=1e-5, atol=0)
    np.testing.assert_allclose(log.tip_mean_m(), [0.0, 0.0, LIFT_M], atol=1e-15)
    values = log.tip_values()
    assert [float(v) for v in values["arm_tip_mean_m"].split()][2] == pytest.approx(LIFT_M, rel=1e-3)
    assert [float(v) for v in values["arm_tip_rms_m"].split()][2] == pytest.approx(scale * 3e-9 / np.sqrt(2), rel=1e-3)


def test_no_periods_no_vibration():
    log = PeriodLog()
    assert not log.tip_rms_m().any() and not log.tip_mean_m().any()


def test_the_window_follows_the_ring_across_its_wrap():
    """A window read after the ring has wrapped holds exactly the periods finished within it,
    oldest first, whatever the ring's write position."""
    log = PeriodLog(capacity=50)
    for k in range(137):
        traj = period(k * 1e-3, 1.0, n=4)
        traj.input_power_W = np.full(4, float(k))  # the period's number, to read it back
        log.add(traj, started_s=k * 0.01, finished_s=k * 0.01 + 0.001)
        finished = np.array([j * 0.01 + 0.001 for j in range(max(0, k - 48), k + 1)])
        expected = np.arange(max(0, k - 48), k + 1)[finished >= finished[-1] - 0.2]
        np.testing.assert_array_equal(log.recent(0.2)[:, P_IN], expected)
    assert log.step_percentile(100) == pytest.approx(0.001)
