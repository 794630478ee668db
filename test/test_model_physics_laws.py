"""Tests that stand on physics rather than on agreement between the integrators: a free
rotor obeys Euler's equations, the phase current is the piezo's sensor equation, a spring
mode rings down at ζ·ω. Each tolerance is a few times the agreement measured."""

import math

import numpy as np
import pytest

from conftest import params
from trum_ros.analysis.spectrum import line_phasor
from trum_ros.model import layout as L
from trum_ros.model.api import LoadCommand
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.outputs import output_columns
from trum_ros.model.reference import rhs_reference, rotation_matrix
from trum_ros.model.resolved import ResolvedStepper
from trum_ros.model.rotor_dynamics import rotor_rates
from trum_ros.model.spring import build_spring
from trum_ros.model.system import MotorSystem

COARSE = "contact.nodes_per_tooth=4"


# --- a torque-free rotor ----------------------------------------------------------------

def _free_rotor():
    """The default rotor's packed parameters with spring, preload and loads off, and a state
    lifted 1 mm clear of the teeth (no contact), tilted 0.01 rad, spinning at 300 rad/s
    with a 20 rad/s transverse body rate: a free symmetric top."""
    system = MotorSystem.from_params(params())
    P = system.packed.copy()
    for index in (L.P_KR, L.P_KZ, L.P_KA, L.P_CR, L.P_CZ, L.P_CA, L.P_PRELOAD, L.P_LOAD_TZ, L.P_BIAS_X,
                  L.P_BIAS_Y, L.P_FORCE_X, L.P_FORCE_Y, L.P_VA, L.P_VB):
        P[index] = 0.0
    y = np.zeros(L.N_STATE)
    y[L.S_POS + 2] = P[L.P_H_COM] + 1e-3
    y[L.S_ANG], y[L.S_ANG + 1] = 0.01, -0.004
    y[L.S_OMB:L.S_OMB + 3] = (20.0, 0.0, 300.0)
    return system, P, y


def _rotor_rhs(y, P):
    dy = np.zeros(L.N_STATE)
    rotor_rates(y, P, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, dy)
    return dy


def _rk4(rhs, y, dt_s, steps):
    out = [y.copy()]
    for _ in range(steps):
        k1 = rhs(y)
        k2 = rhs(y + 0.5 * dt_s * k1)
        k3 = rhs(y + 0.5 * dt_s * k2)
        k4 = rhs(y + dt_s * k3)
        y = y + dt_s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(y.copy())
    return np.array(out)


def _momentum(states, P):
    """Angular momentum R·J·ω_body in the stator frame, and the body axis e_z there."""
    J = np.array([P[L.P_I_TILT], P[L.P_I_TILT], P[L.P_I_AXIAL]])
    R = rotation_matrix(states[:, L.S_ANG], states[:, L.S_ANG + 1], states[:, L.S_ANG + 2])
    return np.einsum("nij,nj->ni", R, J * states[:, L.S_OMB:L.S_OMB + 3]), R[:, :, 2]


@pytest.mark.parametrize("which", ["kernel", "reference"])
def test_a_torque_free_spinning_rotor_conserves_momentum_and_precesses_as_euler_says(which):
    """Euler's equations for a symmetric top: the transverse body rate turns about the body
    axis at (I_a − I_t)/I_t · ω_z, and in the stator frame the angular momentum stays
    fixed while the body axis cones around it at |L|/I_t (measured: momentum constant
    to 3e-16, both rates to 2e-15)."""
    system, P, y = _free_rotor()
    if which == "kernel":
        rhs = lambda s: _rotor_rhs(s, P)
    else:
        rhs = lambda s: rhs_reference(s, P, system.nodes.table)[0]
        assert not rhs_reference(y, P, system.nodes.table)[1][L.A_CONTACTS]  # clear of the teeth
    dt, steps = 2e-6, 2000 if which == "kernel" else 400
    states = _rk4(rhs, y, dt, steps)
    t = dt * np.arange(steps + 1)
    momentum, axis = _momentum(states, P)
    np.testing.assert_allclose(momentum, np.broadcast_to(momentum[0], momentum.shape), rtol=0,
                               atol=1e-13 * np.linalg.norm(momentum[0]))
    It, Ia = P[L.P_I_TILT], P[L.P_I_AXIAL]
    transverse = states[:, L.S_OMB] + 1j * states[:, L.S_OMB + 1]
    body_rate = np.polyfit(t, np.unwrap(np.angle(transverse)), 1)[0]
    assert body_rate == pytest.approx((Ia - It) / It * states[0, L.S_OMB + 2], rel=1e-12)
    # the body axis about L: its component across L turns at |L|/I_t
    L_hat = momentum[0] / np.linalg.norm(momentum[0])
    across = axis - np.outer(axis @ L_hat, L_hat)
    u = np.cross(L_hat, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(L_hat, u)
    cone_rate = np.polyfit(t, np.unwrap(np.angle(across @ u + 1j * (across @ v))), 1)[0]
    assert cone_rate == pytest.approx(np.linalg.norm(momentum[0]) / It, rel=1e-12)


# --- the phase current (5.48) -----------------------------------------------------------

@pytest.mark.parametrize("stepper_class", [ResolvedStepper, AveragedStepper], ids=["resolved", "averaged"])
def test_the_phase_current_phasor_is_motional_plus_capacitive(stepper_class):
    """At the drive line, I = Y·jω·Ξ + jω·C_p·V for each phase, with Y and C_p of the
    stator's own model (measured: to 1e-5 resolved, 1e-8 averaged; the capacitive part,
    0.066 A, is larger than the motional 0.044 A)."""
    p = params("hdd_pull_spring", "solver.initial_spin_rad_s=-125", COARSE)
    stepper = stepper_class(p)
    stepper.advance(1e-3)
    tr = stepper.advance(1e-3)
    stator = MotorSystem.from_params(p).stator
    w = 2 * math.pi * p.drive.frequency_Hz
    fs = tr.sample_rate_Hz
    for k in range(2):
        current, modal, voltage = (line_phasor(x[:, k], fs, p.drive.frequency_Hz)
                                   for x in (tr.current_A, tr.modal_m, tr.voltage_V))
        motional, capacitive = stator.coupling_N_V * 1j * w * modal, 1j * w * stator.capacitance_F * voltage
        assert abs(capacitive) > abs(motional)
        assert abs(current - motional - capacitive) < 5e-5 * abs(current)


def test_with_the_modes_still_the_current_is_the_capacitance_charging():
    """Rotor blocked and modes still (ξ̇ = 0): i = C_p·dv/dt, exactly."""
    system = MotorSystem.from_params(params("hdd_pull_spring", "solver.prescribed_spin_rad_s=0"))
    P = system.packed
    n = 64
    states = np.tile(system.initial_state(), (n, 1))
    states[:, L.S_PHASE] = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    columns = output_columns(states, np.zeros((n, L.N_AUX)), P, *system.output_constants)
    current = columns[5]
    psi = states[:, L.S_PHASE]
    w, cap = P[L.P_OMEGA], system.stator.capacitance_F
    expected = np.column_stack([-w * cap * P[L.P_VA] * np.sin(psi), -w * cap * P[L.P_VB] * np.sin(psi + P[L.P_PHI])])
    np.testing.assert_allclose(current, expected, rtol=1e-12, atol=1e-15)


# --- a spring mode rings down at ζ·ω ----------------------------------------------------

@pytest.mark.parametrize("stepper_class", [ResolvedStepper, AveragedStepper], ids=["resolved", "averaged"])
def test_the_lateral_ripple_rings_down_at_zeta_omega_of_the_spring_mode(stepper_class):
    """Held 10 nm sideways by a lateral force on the still teeth without friction (μ = 0: no
    slip damping) and let go, the rotor rings on the spring's radial mode: ω = √(k_r/m),
    decay ζ·ω = c_r/(2m), with k_r and c_r of the spring's own model (measured: frequency
    to 0.04 %, decay to 0.5 %)."""
    p = params("hdd_pull_spring", "contact.friction_coefficient=0", "drive.amplitude_A_V=0",
               "drive.amplitude_B_V=0", "solver.initial_spin_rad_s=-120", COARSE)
    spring = build_spring(p.spring, p.rotor)
    stepper = stepper_class(p)
    stepper.set_load(LoadCommand(force_x_N=1e-8 * spring.radial_stiffness_N_m))
    stepper.advance(2e-3)
    stepper.set_load(LoadCommand())
    tr = stepper.advance(8e-3)
    x = tr.position_m[:, 0]  # about the spring's anchor (no misalignment)
    m = p.rotor.mass_kg
    decay, frequency = _damped_sine(tr.t_s - tr.t_s[0], x)
    assert frequency == pytest.approx(math.sqrt(spring.radial_stiffness_N_m / m) / (2 * math.pi), rel=2e-3)
    assert decay == pytest.approx(spring.radial_damping_N_s_m / (2 * m), rel=0.02)


def _damped_sine(t, x):
    """(σ, f) of x ≈ A·e^{−σt}·cos(2πft + φ): least squares from the zero crossings'
    spacing (f) and the log of the analytic signal's envelope (σ)."""
    from scipy.signal import hilbert

    crossings = t[:-1][np.diff(np.signbit(x)) != 0]
    frequency = 0.5 / np.mean(np.diff(crossings))
    envelope = np.abs(hilbert(x))
    period = 1.0 / frequency
    keep = (t > 2 * period) & (t < t[-1] - 2 * period)  # the transform's ends ring
    sigma = -np.polyfit(t[keep], np.log(envelope[keep]), 1)[0]
    return sigma, frequency
