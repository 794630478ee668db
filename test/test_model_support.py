"""The rotor's support beside the spring: a bearing pair in parallel, the arm's crash stops."""

import math

import numpy as np
import pytest

from conftest import params, run
from trum_ros.model import layout as L
from trum_ros.model.averaged import simulate_averaged
from trum_ros.model.reference import rhs_reference
from trum_ros.model.rotor_dynamics import rotor_rates
from trum_ros.model.system import MotorSystem

BEARING = ("support.bearing_radial_stiffness_N_m=4e6", "support.bearing_tilt_stiffness_Nm_rad=20",
           "support.bearing_damping_ratio=0.03")
#: the rotor's rigid-body coordinates: position, velocity, angles, body angular velocity
ROTOR = np.r_[L.S_POS:L.S_POS + 6, L.S_ANG:L.S_ANG + 2, L.S_OMB:L.S_OMB + 2]


def _rotor_jacobian(rates, y0: np.ndarray) -> np.ndarray:
    """Central-difference Jacobian of the rotor's rates (contact-free) over :data:`ROTOR`."""
    J = np.empty((ROTOR.size, ROTOR.size))
    for j, index in enumerate(ROTOR):
        step = 1e-9 if index < L.S_VEL or L.S_ANG <= index < L.S_OMB else 1e-6
        plus, minus = y0.copy(), y0.copy()
        plus[index] += step
        minus[index] -= step
        J[:, j] = (rates(plus)[ROTOR] - rates(minus)[ROTOR]) / (2 * step)
    return J


@pytest.mark.parametrize("rates_of", ["kernel", "reference"])
def test_bearing_and_spring_resonate_at_their_summed_stiffness(rates_of):
    """Lifted off the teeth, the rotor's lateral and tilt modes have ω = √((k_spring + k_bearing)/m)
    and √((k_a + k_a,bearing)/I_t), damped at ζ = Σc / (2√(Σk·m)), in the shared kernel and in
    the NumPy reference."""
    p = params("hdd_pull_spring", *BEARING, "spring.preload_N=0")
    system = MotorSystem.from_params(p)
    y0 = np.zeros(L.N_STATE)
    y0[L.S_POS + 2] = p.rotor.com_height_m + 1e-3  # a millimetre above the tooth tips: no contact
    if rates_of == "kernel":
        def rates(y):
            dy = np.zeros(L.N_STATE)
            rotor_rates(y, system.packed, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, dy)
            return dy
    else:
        def rates(y):
            return rhs_reference(y, system.packed, system.nodes.table)[0]
    eigenvalues = np.linalg.eigvals(_rotor_jacobian(rates, y0))
    spring = system.params.spring
    m, It = p.rotor.mass_kg, p.rotor.inertia_tilt_kg_m2
    kr = 126e3 + 4e6  # Table 4.5 pull spring + bearing
    ka = 0.02725 + 20.0
    cr = 2 * spring.damping_ratio * math.sqrt(126e3 * m) + 2 * 0.03 * math.sqrt(4e6 * m)
    ca = 2 * spring.damping_ratio * math.sqrt(0.02725 * It) + 2 * 0.03 * math.sqrt(20.0 * It)
    for k, c, inertia in ((kr, cr, m), (ka, ca, It)):
        omega_n, zeta = math.sqrt(k / inertia), c / (2 * math.sqrt(k * inertia))
        expected = complex(-zeta * omega_n, omega_n * math.sqrt(1 - zeta ** 2))
        assert np.sum(np.abs(eigenvalues - expected) < 1e-4 * omega_n) == 2  # the x and y pair
    assert system.spring.radial_stiffness_N_m == pytest.approx(kr)


def test_crash_stop_torque_in_the_kernel_matches_the_reference():
    """In a stop, through the Euler-angle map (tilted rotor), kernel and reference agree."""
    p = params("hdd_pull_spring", "support.stroke_rad=0.2", "spring.preload_N=0")
    system = MotorSystem.from_params(p)
    rng = np.random.default_rng(3)
    for c, spin in ((0.13, 5.0), (0.13, -5.0), (-0.105, 2.0), (-0.105, -40.0), (0.05, 3.0)):
        y = np.zeros(L.N_STATE)
        y[L.S_POS + 2] = p.rotor.com_height_m + 1e-3
        y[L.S_ANG:L.S_ANG + 3] = (*(rng.standard_normal(2) * 1e-3), c)
        y[L.S_OMB:L.S_OMB + 3] = (*(rng.standard_normal(2) * 1e-1), spin)
        dy = np.zeros(L.N_STATE)
        rotor_rates(y, system.packed, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, dy)
        ref = rhs_reference(y, system.packed, system.nodes.table)[0]
        np.testing.assert_allclose(dy[L.S_OMB:L.S_OMB + 3], ref[L.S_OMB:L.S_OMB + 3], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(dy[L.S_D_SPRING], ref[L.S_D_SPRING], rtol=1e-9, atol=1e-12)
        depth = max(abs(c) - 0.1, 0.0)
        if depth == 0.0:
            assert dy[L.S_OMB + 2] == pytest.approx(0.0, abs=1e-6)
        else:  # pushes back, never pulls
            assert -math.copysign(1.0, c) * dy[L.S_OMB + 2] >= 0.0


def _stop_checks(tr, half_rad: float, torque_Nm: float, stiffness: float) -> None:
    """The arm ends on the stop at ±``half_rad``, pressed in by ``torque_Nm``/k, and still."""
    end = tr.window(tr.t_s[-1] - 1e-3)
    depth = np.abs(end.theta_z_rad) - half_rad
    assert np.all(np.isfinite(tr.theta_z_rad))
    assert np.all(depth > 0)  # on the stop
    assert depth.mean() == pytest.approx(abs(torque_Nm) / stiffness, rel=0.05)
    assert np.abs(end.angular_velocity_rad_s[:, 2]).max() < 0.05


def test_drive_into_a_crash_stop_stops_there_averaged():
    """Full drive from rest towards the stop 10 mrad away: it hits at ≈ 5 rad/s, bounces and
    rests on the stop, pressed in by the stall torque over the stop's stiffness."""
    p = params("hdd_pull_spring", "support.stroke_rad=0.02")
    tr = simulate_averaged(p, 10e-3)[0]
    stall = float(np.mean(tr.window(tr.t_s[-1] - 1e-3).motor_torque_Nm))
    assert 1e-3 < abs(stall) < 3e-3
    _stop_checks(tr, 0.01, stall, p.support.stop_stiffness_Nm_rad)
    per_speed = math.sqrt(p.rotor.inertia_axial_kg_m2 / p.support.stop_stiffness_Nm_rad)
    # hit at ≈ 5.5 rad/s: the impact presses in by less than v·√(I/k) (damping)
    assert 0.01 + 3.0 * per_speed < np.abs(tr.theta_z_rad).max() < 0.01 + 7.0 * per_speed


def test_load_above_stall_drives_the_arm_to_the_stop_averaged():
    """A load torque of 1.6× the stall torque overpowers the drive and pushes the arm back
    onto the opposite stop: it rests there with k·δ = load + motor torque."""
    p = params("hdd_pull_spring", "support.stroke_rad=0.02", "load.torque_z_Nm=3e-3")
    tr = simulate_averaged(p, 12e-3)[0]
    end = tr.window(tr.t_s[-1] - 1e-3)
    assert np.all(end.theta_z_rad > 0.01)
    net = 3e-3 + float(np.mean(end.motor_torque_Nm))
    assert 0 < net < 3e-3
    _stop_checks(tr, 0.01, net, p.support.stop_stiffness_Nm_rad)


def test_drive_into_a_crash_stop_resolved():
    """The resolved model, driven from rest into the stop 2 mrad away (hit at ≈ 3 rad/s):
    after a bounce it rests on the stop without divergence, and the energy balance, the stop's elastic
    energy and damping included, closes."""
    from trum_ros.model.resolved import energy_balance, simulate_resolved
    from trum_ros.model.resolved.rhs import rhs

    p = params("hdd_pull_spring", "support.stroke_rad=0.004")
    system = MotorSystem.from_params(p)
    y0 = system.initial_state()
    aux0 = np.empty(L.N_AUX)
    rhs(y0.copy(), system.packed, system.nodes.table, np.empty(L.N_STATE), aux0)
    result = simulate_resolved(system, 4e-3, state=y0.copy())
    tr = result.trajectory
    assert np.all(np.isfinite(tr.theta_z_rad))
    assert np.all(tr.window(tr.t_s[-1] - 1e-3).theta_z_rad < -0.002)  # on the stop
    impact = 3.5 * math.sqrt(p.rotor.inertia_axial_kg_m2 / p.support.stop_stiffness_Nm_rad)
    assert np.abs(tr.theta_z_rad).max() < 0.002 + impact
    e = energy_balance(system, y0, aux0[L.A_ELASTIC], result)
    assert abs(e["residual"]) < 0.01 * e["input"]
