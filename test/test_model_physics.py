"""Physics of the resolved model: wave, symmetry, drive line, rippling, bounds, energy,
preload, step refinement, divergence handling."""

import math

import numpy as np
import pytest

from conftest import WARM_FRACTION, no_load_rad_s, params, run, warm_start
from trum_ros.analysis.spectrum import line_amplitude, line_phasor, peak_in_band
from trum_ros.analysis.speed_torque import no_load_speed_rad_s, stall_torque_Nm, torque_at_speed
from trum_ros.model import layout as L
from trum_ros.model.api import DivergenceError
from trum_ros.model.parameter import ParameterError
from trum_ros.model.resolved import energy_balance, simulate_resolved
from trum_ros.model.spring import build_spring
from trum_ros.model.system import MotorSystem

F_DRIVE = 121e3


def _steady(name, overrides, duration_s, settle_s):
    system, result = run(name, tuple(overrides), duration_s)
    return system, result.trajectory.window(settle_s)


# --- travelling wave ---------------------------------------------------------------------

def test_pure_travelling_wave_conditions():
    """Equal amplitudes at 90°: the two modes respond with equal amplitude, 90° apart (3.5)."""
    system, tr = _steady("hdd_pull_spring", ("solver.prescribed_spin_rad_s=-100",), 2.5e-3, 1.5e-3)
    a, b = tr.modal_m[:, 0], tr.modal_m[:, 1]
    fs = tr.sample_rate_Hz
    assert line_amplitude(a, fs, F_DRIVE) == pytest.approx(line_amplitude(b, fs, F_DRIVE), rel=1e-3)
    # ξ_B = ŵ cos(ωt + φ) with φ = +90°: B leads A by a quarter period
    assert np.angle(line_phasor(b, fs, F_DRIVE) / line_phasor(a, fs, F_DRIVE)) == pytest.approx(math.pi / 2, abs=1e-3)


def test_wave_drives_rotor_and_phase_sign_sets_direction():
    _, forward = _steady("hdd_pull_spring", (), 3e-3, 1.5e-3)
    _, reverse = _steady("hdd_pull_spring", ("drive.phase_rad=-1.5707963267948966",), 3e-3, 1.5e-3)
    w_fwd = forward.angular_velocity_rad_s[-1, 2]
    w_rev = reverse.angular_velocity_rad_s[-1, 2]
    assert abs(w_fwd) > 5.0
    # mirror image up to the wave's start phase (half a period apart): equal and opposite
    assert w_rev == pytest.approx(-w_fwd, rel=1e-4)
    # The rotor turns against the wave: φ = +90° is a wave in +θ, the rotor turns −z.
    assert w_fwd < 0


def test_standing_wave_does_not_drive():
    _, forward = _steady("hdd_pull_spring", (), 3e-3, 1.5e-3)
    # One phase alone: a standing wave sin nθ·cos ωt. The teeth are mirror-symmetric about
    # its node at θ = 0, so the steady torque vanishes; what is left is the start-up
    # transient's push before the response became periodic.
    _, single = _steady("hdd_pull_spring", ("drive.amplitude_B_V=0",), 3e-3, 1.5e-3)
    assert abs(single.angular_velocity_rad_s[-1, 2]) < 1e-4 * abs(forward.angular_velocity_rad_s[-1, 2])
    assert abs(single.motor_torque_Nm.mean()) < 1e-4 * abs(forward.motor_torque_Nm.mean())
    # Both phases in phase: the standing wave sin(nθ + π/4)·cos ωt. Its nodes fall between
    # tooth centres, so the discrete teeth leave a residual push, far below the travelling wave's.
    _, both = _steady("hdd_pull_spring", ("drive.phase_rad=0",), 3e-3, 1.5e-3)
    assert abs(both.angular_velocity_rad_s[-1, 2]) < 0.01 * abs(forward.angular_velocity_rad_s[-1, 2])
    assert abs(both.motor_torque_Nm.mean()) < 0.01 * abs(forward.motor_torque_Nm.mean())


# --- symmetry and the drive line ---------------------------------------------------------

def _drive_lines(tr):
    """Drive-frequency amplitudes: contact force and moment, rotor pose in the stator frame
    (x, y, z, tilt_x, tilt_y) and the arm tip (x, y, z)."""
    fs = tr.sample_rate_Hz
    amp = lambda sig: line_amplitude(sig, fs, F_DRIVE)
    return {"force": np.array([amp(tr.contact_force_N[:, k]) for k in range(3)]),
            "moment": np.array([amp(tr.contact_moment_Nm[:, k]) for k in range(2)]),
            "pose": np.array([amp(tr.position_m[:, k]) for k in range(3)] + [amp(tr.tilt_rad[:, k]) for k in range(2)]),
            "tip": np.array([amp(tr.arm_tip_vibration_m[:, k]) for k in range(3)])}


def _with_tooth_errors(rms_m, name="hdd_pull_spring"):
    _, tr = _steady(name, (f"teeth.height_error_rms_m={rms_m}", "teeth.height_error_seed=7",
                           warm_start(name)), 5e-3, 3e-3)
    return _drive_lines(tr)


@pytest.mark.parametrize("name", ["hdd_pull_spring", "hdd_cylinder_spring"])
def test_perfect_motor_has_no_lateral_motion_tilt_or_drive_line(name):
    system, tr = _steady(name, (warm_start(name),), 5e-3, 3e-3)
    assert np.abs(tr.position_m[:, :2]).max() < 1e-18
    assert np.abs(tr.tilt_rad).max() < 1e-15
    assert np.abs(tr.arm_tip_vibration_m[:, :2]).max() < 1e-16
    lines = _drive_lines(tr)
    reference = _with_tooth_errors(1e-9, name)  # a 1 nm tooth-height scatter, for scale
    # Lateral force and tilt moment at the drive frequency: rounding only.
    assert np.all(lines["force"][:2] < 1e-12) and np.all(lines["moment"] < 1e-14)
    # Axial force and tip: the node discretisation's noise floor, far below 1 nm of scatter.
    assert lines["force"][2] < 1e-4 * system.spring.preload_N
    assert lines["force"][2] < 0.02 * reference["force"][2]
    # (thesis Tables 6.2–6.5: 6.7 nm at 119 kHz in every case; here below 0.5 pm)
    assert lines["tip"][2] < 5e-13 and lines["tip"][2] < 0.2 * reference["tip"][2]
    # The axial force does oscillate, at the 9th harmonic (m·n ≡ 0 mod N: 9·4 = 36),
    # which the trapezoidal sample averages keep off the drive line.
    full = run(name, (warm_start(name), "solver.output_decimation=1"), 1.5e-3)[1].trajectory.window(1e-3)
    assert line_amplitude(full.contact_force_N[:, 2], full.sample_rate_Hz, 9 * F_DRIVE) > 1e-3


def test_tooth_height_error_gives_a_drive_line_growing_with_its_rms():
    small, large = _with_tooth_errors(5e-9), _with_tooth_errors(10e-9)
    for key in ("force", "moment", "pose", "tip"):
        assert np.all(small[key] > 0)
        np.testing.assert_allclose(large[key] / small[key], 2.0, rtol=0.1, err_msg=key)


# --- rippling (chapter 6, Table 6.7) ----------------------------------------------------

def _ripple(name):
    """The lateral ring's line, from the zero-padded spectrum: it decays over the 25 ms
    record, and the steady-sine interpolation placed the cylinder's at 333 or 307 Hz for
    starts 1 % apart (zero-padded: 320 and 318 Hz)."""
    _, tr = _steady(name, (warm_start(name),), 0.03, 0.005)
    return peak_in_band(tr.position_m[:, 1], tr.sample_rate_Hz, (100.0, 3000.0), padding=16)


def _spring_radial_mode_Hz(name):
    p = params(name)
    return math.sqrt(build_spring(p.spring, p.rotor).radial_stiffness_N_m / p.rotor.mass_kg) / (2.0 * math.pi)


def test_tilt_rings_the_spring_radial_mode():
    """Table 4.6's radial column on the 3 g rotor: 1031.5 Hz (pull), 327.6 Hz (cylinder);
    measured 1026 and 318 Hz (the friction's lateral coupling, and a record of 8–25 periods)."""
    pull, cylinder = _ripple("thesis_case1"), _ripple("thesis_case2")
    assert pull.frequency_Hz == pytest.approx(_spring_radial_mode_Hz("thesis_case1"), rel=0.05)
    assert cylinder.frequency_Hz == pytest.approx(_spring_radial_mode_Hz("thesis_case2"), rel=0.05)
    assert pull.frequency_Hz > cylinder.frequency_Hz
    assert cylinder.amplitude > pull.amplitude


# --- bounds -------------------------------------------------------------------------------

def test_stall_torque_is_as_documented_and_below_the_coulomb_limit():
    p = params()
    stall = abs(stall_torque_Nm(p))
    assert stall == pytest.approx(1.83e-3, rel=0.02)  # README's figure; measured 1.832 mN·m
    assert stall <= p.contact.friction_coefficient * p.spring.preload_N * p.teeth.outer_radius_m


def test_no_load_speed_is_as_documented_and_below_the_wave_crest_speed():
    p = params()
    omega0 = no_load_speed_rad_s(p, guess_rad_s=-65.0)
    assert omega0 == pytest.approx(-82.1, rel=0.02)  # README's figure; measured −82.13 rad/s
    point = torque_at_speed(p, omega0)
    assert abs(point["torque_Nm"]) < 2e-5
    system = MotorSystem.from_params(p)
    r = system.nodes.row("r")
    R = system.nodes.row("R")
    lever_t = system.nodes.row("lever_t")
    crest_angular = 2 * math.pi * F_DRIVE * np.abs(lever_t) * point["stator_amplitude_m"] / r
    assert abs(omega0) <= crest_angular.max()
    assert R.min() > 0
    # and a free rotor started there stays there
    free = simulate_resolved(MotorSystem.from_params(params("hdd_pull_spring", f"solver.initial_spin_rad_s={omega0}")),
                             4e-3).trajectory.window(1.5e-3)
    assert free.angular_velocity_rad_s[:, 2].mean() == pytest.approx(omega0, rel=0.02)


def test_preload_up_lowers_no_load_speed_and_raises_stall_torque():
    low, high = params("hdd_pull_spring", "spring.preload_N=0.7"), params("hdd_pull_spring", "spring.preload_N=1.4")
    assert abs(no_load_speed_rad_s(high, -100.0)) < abs(no_load_speed_rad_s(low, -100.0))
    assert abs(stall_torque_Nm(high)) > abs(stall_torque_Nm(low))


# --- energy -------------------------------------------------------------------------------

def test_energy_balance_within_one_percent():
    p = params("thesis_case3", "load.torque_z_Nm=3e-4", "teeth.height_error_rms_m=10e-9",
               "solver.initial_spin_rad_s=-60", "imperfection.radial_misalignment_m=1e-6")
    system = MotorSystem.from_params(p)
    y0 = system.initial_state()
    from trum_ros.model.resolved.rhs import rhs
    aux0 = np.empty(L.N_AUX)
    rhs(y0.copy(), system.packed, system.nodes.table, np.empty(L.N_STATE), aux0)
    result = simulate_resolved(system, 4e-3, state=y0.copy())
    e = energy_balance(system, y0, aux0[L.A_ELASTIC], result)
    assert e["input"] > 0 and e["output"] > 0 and e["friction"] > 0 and e["contact_viscous"] > 0
    assert e["spring_damping"] > 0
    assert abs(e["residual"]) < 0.01 * e["input"]
    # the sampled v·i integrates to the same input
    tr = result.trajectory
    sampled = np.trapezoid(tr.input_power_W, tr.t_s)
    assert sampled == pytest.approx(e["input"], rel=0.02)


# --- step refinement ------------------------------------------------------------------------

def test_halving_the_step_changes_speed_ripple_and_drive_line_below_one_percent():
    base = params()
    fine = params("hdd_pull_spring", "solver.steps_per_period=72", "solver.output_decimation=8")
    assert torque_at_speed(fine, -100.0)["torque_Nm"] == pytest.approx(torque_at_speed(base, -100.0)["torque_Nm"], rel=0.01)
    w_base = no_load_speed_rad_s(base, -100.0)
    assert no_load_speed_rad_s(fine, w_base) == pytest.approx(w_base, rel=0.01)

    def ripple_and_line(steps, decimation):
        extra = (f"solver.steps_per_period={steps}", f"solver.output_decimation={decimation}",
                 warm_start("thesis_case1"), "teeth.height_error_rms_m=10e-9", "teeth.height_error_seed=7")
        _, tr = _steady("thesis_case1", extra, 0.012, 0.002)
        ripple = peak_in_band(tr.position_m[:, 1], tr.sample_rate_Hz, (100.0, 3000.0))
        line = line_amplitude(tr.arm_tip_vibration_m[:, 2], tr.sample_rate_Hz, F_DRIVE)
        return ripple, line

    (r36, l36), (r72, l72) = ripple_and_line(36, 4), ripple_and_line(72, 8)
    assert r72.frequency_Hz == pytest.approx(r36.frequency_Hz, rel=0.01)
    assert r72.amplitude == pytest.approx(r36.amplitude, rel=0.01)
    assert l72 == pytest.approx(l36, rel=0.01)


# --- divergence -----------------------------------------------------------------------------

def test_divergence_names_time_and_state():
    # a lightly damped stator driven hard at its resonance, the rotor lifted off: the wave
    # grows past its bound
    p = params("hdd_pull_spring", "stator.quality_factor=1e5", "drive.frequency_Hz=121425",
               "drive.amplitude_A_V=1000", "drive.amplitude_B_V=1000", "spring.preload_N=0")
    with pytest.raises(DivergenceError, match=r"diverged at t = [0-9.e-]+ s: xi_. = [-0-9.e]+ m \(limit ±0.0001 m\)"):
        simulate_resolved(MotorSystem.from_params(p), 2e-3)


def test_a_step_too_long_for_the_contact_is_refused_before_the_run():
    p = params("hdd_pull_spring", "solver.steps_per_period=8", "contact.stiffness_N_m3=1e17")
    with pytest.raises(ParameterError, match=r"cannot take the stator mode in contact .* raise solver.steps_per_period"):
        simulate_resolved(MotorSystem.from_params(p), 2e-3)


def test_above_the_loaded_resonance_preload_raises_the_amplitude():
    """Why the default drive sits below resonance: above it, a higher preload stiffens the
    contact, pulls the loaded resonance onto the drive frequency and raises the amplitude,
    which outweighs the deeper immersion into the wave (section 7.3.1's trend then reverses)."""
    points = {pre: torque_at_speed(params("hdd_pull_spring", f"spring.preload_N={pre}", "drive.frequency_Hz=123e3"), -100.0)
              for pre in (0.7, 1.4)}
    assert points[1.4]["stator_amplitude_m"] > 1.05 * points[0.7]["stator_amplitude_m"]
    below = {pre: torque_at_speed(params("hdd_pull_spring", f"spring.preload_N={pre}"), -100.0) for pre in (0.7, 1.4)}
    assert below[1.4]["stator_amplitude_m"] < 0.95 * below[0.7]["stator_amplitude_m"]


def test_forty_thousand_nodes_work_and_the_default_grid_is_converged():
    """The thesis's 40,000 nodes run; the default 3 radial nodes per tooth already give the
    torque within 1.5 % and the input power within 3 % of 20 radial nodes (checked on the
    averaged model, which shares the node-contact physics and is cheap at fine grids)."""
    from trum_ros.model.resolved.rhs import rhs
    _, warm = run("hdd_pull_spring", (warm_start(),), 1.5e-3)
    system = MotorSystem.from_params(params("hdd_pull_spring", "contact.nodes_per_tooth=111", "contact.nodes_radial=10"))
    assert system.nodes.count == 39960
    aux = np.empty(L.N_AUX)
    rhs(warm.states[-1].copy(), system.packed, system.nodes.table, np.empty(L.N_STATE), aux)
    assert np.all(np.isfinite(aux)) and aux[L.A_CONTACTS] > 0.03 * system.nodes.count
    running = WARM_FRACTION * no_load_rad_s()
    coarse = torque_at_speed(params(), running, model="averaged")
    fine = torque_at_speed(params("hdd_pull_spring", "contact.nodes_radial=20"), running, model="averaged")
    assert coarse["torque_Nm"] == pytest.approx(fine["torque_Nm"], rel=0.015)
    assert coarse["input_power_W"] == pytest.approx(fine["input_power_W"], rel=0.03)


def test_friction_regularisation_is_converged():
    """Halving the Coulomb regularisation speed (5.101) changes the torque by < 1 %."""
    base = torque_at_speed(params(), -100.0)["torque_Nm"]
    sharp = torque_at_speed(params("hdd_pull_spring", "contact.slip_regularization_m_s=1e-3"), -100.0)["torque_Nm"]
    assert sharp == pytest.approx(base, rel=0.01)
