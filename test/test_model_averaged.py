"""The averaged model against the resolved one on the same configs.

Each comparison runs both integrators on the same parameters. Operating points hold the
spin (see trum_ros.analysis.speed_torque): the torque at a held speed is the load torque
under which that speed is steady, so agreeing speed–torque curves mean agreeing steady
speeds under load.
"""


import functools

import numpy as np
import pytest

from conftest import params, run, warm_start
from trum_ros.analysis.spectrum import line_amplitude, peak_in_band
from trum_ros.analysis.speed_torque import no_load_speed_rad_s, torque_at_speed
from trum_ros.model.api import DriveCommand, LoadCommand
from trum_ros.model.averaged import AveragedStepper, simulate_averaged
from trum_ros.model.layout import S_POS
from trum_ros.model.resolved import ResolvedStepper

CONFIGS = ["hdd_pull_spring", "hdd_cylinder_spring", "thesis_case1", "thesis_case2", "thesis_case3", "thesis_case4"]
F_DRIVE = 121e3
#: the resolved reference with 4 instead of 8 circumferential nodes per tooth: the period
#: means do not depend on it (1 and 8 agree to 1e-5), and it halves the test time
COARSE = ("contact.nodes_per_tooth=4",)


#: held-spin points as fractions of the resolved no-load speed; with the no-load point
#: itself these are four load torques from stall to zero
SPEED_FRACTIONS = (0.0, 0.6, 0.9)


@pytest.mark.parametrize("name", CONFIGS)
def test_steady_speed_axial_position_and_power_agree(name):
    """Steady speed within 3 % at four loads (stall to none), axial compression within
    3 %, input power within 5 %.

    A held-spin point gives the load torque under which that speed is steady; the
    averaged model's steady speed under the same load differs by ΔT / (dT/dω), with the
    slope of the resolved speed–torque curve. At stall (ω = 0) the torque itself is
    compared, within 3 % of the stall torque.
    """
    p = params(name, *COARSE)
    w0 = {m: no_load_speed_rad_s(p, -100.0, model=m) for m in ("resolved", "averaged")}
    assert w0["averaged"] == pytest.approx(w0["resolved"], rel=0.03)
    speeds = [f * w0["resolved"] for f in SPEED_FRACTIONS]
    resolved = [torque_at_speed(p, w) for w in speeds]
    averaged = [torque_at_speed(p, w, model="averaged") for w in speeds]
    curve_w = np.array(speeds + [w0["resolved"]])
    curve_t = np.array([r["torque_Nm"] for r in resolved] + [0.0])
    slope = np.gradient(curve_t, curve_w)
    stall = abs(curve_t[0])
    touch = p.rotor.com_height_m
    for k, (r, a) in enumerate(zip(resolved, averaged)):
        difference = a["torque_Nm"] - r["torque_Nm"]
        if speeds[k] == 0.0:
            assert abs(difference) <= 0.03 * stall
        else:
            assert abs(difference / slope[k]) <= 0.03 * abs(speeds[k]), f"speed error at {speeds[k]:.1f} rad/s"
        assert a["axial_position_m"] - touch == pytest.approx(r["axial_position_m"] - touch, rel=0.03)
        assert a["input_power_W"] == pytest.approx(r["input_power_W"], rel=0.05)


RIPPLE_BAND_HZ = (100.0, 3000.0)


@functools.lru_cache(maxsize=None)
def _ripple_peaks(name):
    """The largest line of y in the ripple band over 5–30 ms, resolved and averaged, from a
    warm start below the no-load speed."""
    overrides = (warm_start(name),)
    _, resolved = run(name, overrides, 0.03)
    averaged, _ = simulate_averaged(params(name, *overrides), 0.03)
    return [peak_in_band(tr.window(0.005).position_m[:, 1], tr.sample_rate_Hz, RIPPLE_BAND_HZ)
            for tr in (resolved.trajectory, averaged)]


def _disagrees(name, why):
    return pytest.param(name, marks=pytest.mark.xfail(strict=True, reason=why))


#: with the bias (cases 3, 4) the resolved y has its largest line at the band's 100 Hz edge,
#: a slow drift over the spring mode (measured from 0.8 and 0.95 of the no-load speed)
_BAND_EDGE = "resolved ripple at the 100 Hz band edge (a slow drift with the bias)"


@pytest.mark.parametrize("name", ["thesis_case1", "thesis_case2",
                                  _disagrees("thesis_case3", _BAND_EDGE + "; averaged: 100 Hz too"),
                                  _disagrees("thesis_case4", _BAND_EDGE + "; averaged: 308 Hz")])
def test_ripple_frequency_agrees(name):
    """The spring's radial mode in both (measured 1024 and 335 Hz resolved, cases 1, 2)."""
    peaks = _ripple_peaks(name)
    assert peaks[0].frequency_Hz > 1.05 * RIPPLE_BAND_HZ[0]
    assert peaks[1].frequency_Hz == pytest.approx(peaks[0].frequency_Hz, rel=0.05)


@pytest.mark.parametrize("name", ["thesis_case1", "thesis_case2",
                                  _disagrees("thesis_case3", _BAND_EDGE), _disagrees("thesis_case4", _BAND_EDGE)])
def test_ripple_amplitude_agrees(name):
    """Within 25 % (with 6 points over each whole arc, the former fixed quadrature, the
    averaged ripple was 1.35–1.40× the resolved one's)."""
    peaks = _ripple_peaks(name)
    assert peaks[0].frequency_Hz > 1.05 * RIPPLE_BAND_HZ[0]  # the spring mode, not a drift
    assert peaks[1].amplitude == pytest.approx(peaks[0].amplitude, rel=0.25)


def _time_to_fraction(tr, fraction):
    speed = np.abs(tr.angular_velocity_rad_s[:, 2])
    return float(tr.t_s[np.argmax(speed >= fraction * speed[-200:].mean())])


def test_start_up_time_agrees():
    """Start from rest (Figs 7.1–7.2): stator amplitude and speed rise alike."""
    p = params("hdd_pull_spring", *COARSE)
    resolved = run("hdd_pull_spring", COARSE, 0.06)[1].trajectory
    averaged, _ = simulate_averaged(p, 0.06)
    assert _time_to_fraction(averaged, 0.9) == pytest.approx(_time_to_fraction(resolved, 0.9), rel=0.10)
    # the stator envelope builds up over the first ~0.3 ms (Q/πf) in both
    for t in (1e-4, 3e-4, 1e-3):
        amp = [np.hypot(*tr.window(t - 2e-5, t + 2e-5).modal_m.T).max() for tr in (resolved, averaged)]
        assert amp[1] == pytest.approx(amp[0], rel=0.05)


def _transient(stepper_class):
    """Spin up, load step, switch-off with coast-down (Fig 7.4), through the streaming API."""
    stepper = stepper_class(params("hdd_pull_spring", "solver.initial_spin_rad_s=-120", *COARSE))
    phases = [stepper.advance(4e-3)]
    stepper.set_load(LoadCommand(1.2e-3))
    phases.append(stepper.advance(6e-3))
    stepper.set_load(LoadCommand())
    stepper.set_drive(DriveCommand.off(F_DRIVE))
    phases.append(stepper.advance(5e-3))
    return phases


def test_load_step_and_switch_off_agree():
    resolved, averaged = _transient(ResolvedStepper), _transient(AveragedStepper)
    for r, a in zip(resolved, averaged):
        assert a.angular_velocity_rad_s[-1, 2] == pytest.approx(r.angular_velocity_rad_s[-1, 2], rel=0.03, abs=0.5)
        assert a.t_s[-1] == pytest.approx(r.t_s[-1])
    speed = lambda tr: abs(tr.angular_velocity_rad_s[-1, 2])
    # the load step (2/3 of stall) slows the rotor, a little: near no load the torque
    # rises steeply as the rotor falls behind the wave crests
    assert speed(resolved[1]) < 0.98 * speed(resolved[0])
    p = params()
    coulomb = p.contact.friction_coefficient * p.spring.preload_N * p.teeth.inner_radius_m / p.rotor.inertia_axial_kg_m2
    for tr in (resolved[2], averaged[2]):
        # switched off, the stator rings down (Q/πf ≈ 0.3 ms); 1.5 ms later it is near the
        # threshold of the friction-pumped wave (test below), which on this coarse mesh
        # the resolved model falls below (≈ 6 nm and dying) and the averaged one, like
        # the resolved model on the full mesh, climbs back into (≈ 40 nm) ...
        residual = np.hypot(*tr.window(tr.t_s[0] + 1.5e-3).modal_m.T).max()
        assert residual < 0.15 * np.hypot(*resolved[1].modal_m[-50:].T).max()
        # ... and the rotor coasts down on the still teeth, braked by Coulomb friction
        tail = tr.window(tr.t_s[0] + 2e-3)
        deceleration = abs(np.polyfit(tail.t_s, tail.angular_velocity_rad_s[:, 2], 1)[0])
        assert 0.9 * coulomb < deceleration < 1.1 * coulomb * p.teeth.outer_radius_m / p.teeth.inner_radius_m



def _slide(stepper_class, *overrides: str):
    """The last 5 ms of 10 ms with the drive off, after 2 ms of it on from −70 rad/s (the
    resolved model on its full mesh); with ``drive.amplitude_*_V=0`` the rotor, seated in
    the contact layer, slides from the start."""
    p = params("hdd_pull_spring", "solver.initial_spin_rad_s=-70", *overrides)
    stepper = stepper_class(p)
    stepper.advance(2e-3)
    stepper.set_drive(DriveCommand.off(p.drive.frequency_Hz, p.drive.phase_rad))
    tr = stepper.advance(10e-3)
    return tr.window(tr.t_s[0] + 5e-3)


def _line_Hz(tr, signal):
    """The strongest line of ``signal`` (the mean taken off, Hann window), Hz."""
    x = signal - signal.mean()
    spectrum = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    return float(np.fft.rfftfreq(x.size, 1.0 / tr.sample_rate_Hz)[np.argmax(spectrum)])


def test_the_sliding_rotor_pumps_the_same_travelling_wave_in_both_models():
    """Switched off at speed, the rotor sliding over the teeth keeps a travelling wave in the
    stator at its contact-loaded frequency (the motor run backwards: friction at the crests
    pumps it) and bounces on it axially, until it has nearly stopped. The pump needs
    the wave above the rotor's sink into the contact layer (contact over arcs, not the whole
    period): seated and sliding from the start, with the stator still, no wave arises."""
    resolved, averaged = _slide(ResolvedStepper), _slide(AveragedStepper)
    amplitude = {}
    for name, tr in (("resolved", resolved), ("averaged", averaged)):
        modal = tr.modal_m - tr.modal_m.mean(axis=0)
        amplitude[name] = np.sqrt(2.0 * np.mean(modal**2, axis=0))
        # the stator's Q/πf ≈ 0.3 ms ring-down would leave < 1e-12 m after 7 ms
        assert amplitude[name].min() > 20e-9, name
        # a travelling wave: A and B equal and in quadrature
        assert amplitude[name][1] == pytest.approx(amplitude[name][0], rel=0.02), name
        assert abs(np.corrcoef(modal.T)[0, 1]) < 0.05, name
        # stiffened by the contact: above the free (0,4) frequency, 121.4 kHz
        assert 122e3 < _line_Hz(tr, tr.modal_m[:, 0]) < 128e3, name
    # measured: 43.65/43.67 nm resolved, 43.68/43.68 averaged; both at 124.6 kHz; the rotor's
    # bounce 36.9 against 41.1 nm RMS at 16.6 against 15.8 kHz
    assert amplitude["averaged"] == pytest.approx(amplitude["resolved"], rel=0.05)
    assert _line_Hz(averaged, averaged.modal_m[:, 0]) == pytest.approx(_line_Hz(resolved, resolved.modal_m[:, 0]),
                                                                       rel=0.005)
    bounce = [tr.position_m[:, 2] for tr in (resolved, averaged)]
    assert np.std(bounce[1]) == pytest.approx(np.std(bounce[0]), rel=0.25)
    assert _line_Hz(averaged, bounce[1]) == pytest.approx(_line_Hz(resolved, bounce[0]), rel=0.1)
    assert averaged.angular_velocity_rad_s[-1, 2] == pytest.approx(resolved.angular_velocity_rad_s[-1, 2], rel=0.01)
    for stepper_class in (ResolvedStepper, AveragedStepper):
        seated = _slide(stepper_class, "drive.amplitude_A_V=0", "drive.amplitude_B_V=0")
        assert np.abs(seated.modal_m).max() < 1e-12, stepper_class.__name__
        assert seated.angular_velocity_rad_s[-1, 2] < -30.0  # it was sliding all along

def test_drive_line_amplitude_at_the_arm_tip_agrees():
    overrides = ("teeth.height_error_rms_m=10e-9", "teeth.height_error_seed=7", warm_start())
    resolved = run("hdd_pull_spring", overrides, 5e-3)[1].trajectory.window(3e-3)
    averaged = simulate_averaged(params("hdd_pull_spring", *overrides), 5e-3)[0].window(3e-3)
    for k in range(3):
        line = [line_amplitude(tr.arm_tip_vibration_m[:, k], tr.sample_rate_Hz, F_DRIVE) for tr in (resolved, averaged)]
        # measured: 0.25 %, 1.3 %, 0.40 % (x, y, z)
        assert line[1] == pytest.approx(line[0], rel=0.04), f"axis {'xyz'[k]}"


def test_detuning_has_the_resonance_shape_and_never_blows_up():
    free = 121414.49  # computed (0,4) frequency, teeth included
    freqs = [100e3, 115e3, 119e3, 120e3, free, 122e3, 123e3, 125e3, 140e3]
    amps = []
    for f in freqs:
        tr = simulate_averaged(params("hdd_pull_spring", "solver.prescribed_spin_rad_s=-60", f"drive.frequency_Hz={f}"), 3e-3)[0]
        assert np.all(np.isfinite(tr.modal_m))
        amps.append(np.hypot(*tr.window(2e-3).modal_m.T).mean())
    peak = int(np.argmax(amps))
    assert 119e3 <= freqs[peak] <= 123e3
    assert all(np.diff(amps[:peak + 1]) > 0) and all(np.diff(amps[peak:]) < 0)
    assert amps[0] < 0.1 * amps[peak] and amps[-1] < 0.1 * amps[peak]


@pytest.mark.parametrize("step_s", [1e-5, 1e-4, 1e-3])
def test_drive_off_rotor_rests_on_still_teeth(step_s):
    """0 V from rest: the rotor sinks into the friction layer until it carries the preload
    and stays there, also at a largest step far beyond the ≈ 25 kHz full-contact axial
    mode (0.1 ms: ω·h ≈ 16; 1 ms, the quiet step: 160), which the Rosenbrock-W step takes
    implicitly."""
    stepper = AveragedStepper(params("hdd_pull_spring", "drive.amplitude_A_V=0", "drive.amplitude_B_V=0",
                                     f"averaged.time_step_s={step_s}", f"averaged.quiet_time_step_s={step_s}"))
    tr = stepper.advance(0.02)
    steps = stepper.integrate(0.01)[0].size
    assert steps == pytest.approx(0.01 / step_s, abs=2)  # at rest the step-size control takes the largest step
    assert np.abs(tr.angular_velocity_rad_s[:, 2]).max() < 1e-20
    p = stepper.params
    area = stepper.system.nodes.row("area").sum()
    sink = p.spring.preload_N / (p.contact.stiffness_N_m3 * area)
    assert p.rotor.com_height_m - tr.position_m[-1, 2] == pytest.approx(sink, rel=1e-3)
    assert p.rotor.com_height_m - stepper.state[S_POS + 2] == pytest.approx(sink, rel=1e-3)


def test_step_refinement_converges():
    """The Rosenbrock-W step under its step-size control against a ten times shorter largest
    step and a hundred times tighter tolerance, from rest through start-up to 20 ms (case 1:
    tilt, ripple and whirl): speed within 0.5 %, lateral ripple and tilt within 5 %."""
    runs = [simulate_averaged(params("thesis_case1", *extra), 0.02)[0] for extra in
            ((), ("averaged.time_step_s=2e-5", "averaged.tolerance=1e-4"))]
    coarse, fine = (tr.window(0.01) for tr in runs)
    assert coarse.angular_velocity_rad_s[-1, 2] == pytest.approx(fine.angular_velocity_rad_s[-1, 2], rel=5e-3)
    for field in ("position_m", "tilt_rad"):
        spread = [np.std(getattr(tr, field)[:, :2], axis=0).sum() for tr in (coarse, fine)]
        assert spread[0] == pytest.approx(spread[1], rel=0.05), field


def _steps_s(*overrides):
    """Step lengths over 10 ms of steady spin on the default motor."""
    stepper = AveragedStepper(params("hdd_pull_spring", "solver.initial_spin_rad_s=-81", *overrides))
    stepper.advance(20e-3)
    return np.diff(stepper.integrate(10e-3)[0])


def test_long_steps_only_while_the_rotor_is_laterally_still():
    """The perfect motor spins laterally still (by symmetry) and steps up to
    ``averaged.quiet_time_step_s``; a 10 nm tooth-height scatter or a 1 µm misaligned axis
    make the rotor ripple, and the step stays within the ripple step ``averaged.time_step_s``."""
    a = params().averaged
    assert _steps_s().max() > 0.5 * a.quiet_time_step_s > a.time_step_s
    for imperfection in ("teeth.height_error_rms_m=1e-8", "imperfection.radial_misalignment_m=1e-6"):
        assert _steps_s(imperfection).max() <= a.time_step_s * (1 + 1e-9), imperfection


def test_long_steps_and_the_samples_between_them_follow_a_fine_reference():
    """Start-up from rest on the perfect motor in 1 ms chunks, as the sim node runs it,
    against a largest step of 20 µs at a hundred times tighter tolerance: speed within
    1e-4, and θz at every output sample within 5e-5 rad (1 µm at the arm tip; measured
    4.3e-5 and 1.4e-5 rad). Spinning up at ≈ 3000 rad/s², long steps that watched only the
    spin angle drifted 3.2e-4 and 1.9e-4 rad in 30 ms (0.4–0.65 ms steps from 17 ms on),
    and 0.2 ms ripple steps 1.0e-4 and 6.8e-5 rad (docs/numerics.md)."""
    runs = [simulate_averaged(params("hdd_pull_spring", *extra), 0.03, chunk_s=1e-3)[0] for extra in
            ((), ("averaged.time_step_s=2e-5", "averaged.quiet_time_step_s=2e-5", "averaged.tolerance=1e-4"))]
    default, fine = runs
    np.testing.assert_array_equal(default.t_s, fine.t_s)
    speed = [tr.angular_velocity_rad_s[-1, 2] for tr in runs]
    assert speed[0] == pytest.approx(speed[1], rel=1e-4)
    assert np.abs(default.theta_z_rad - fine.theta_z_rad).max() < 5e-5


def test_contact_linearisation_matches_finite_differences():
    """The stiffness the implicit step takes (accumulated with the period means) against
    central differences of the period means themselves, running, on case 1 (tilted):
    axial and tilt stiffness and the contact's stiffening of the stator mode."""
    from trum_ros.model.averaged.contact import rhs_averaged
    from trum_ros.model.averaged.linearisation import N_COORDS, N_STIFF
    from trum_ros.model.layout import AA_FORCE, AA_MOMENT, AA_QMODAL, N_AUX_AVERAGED, N_STATE, S_ANG, S_XI

    stepper = AveragedStepper(params("thesis_case1", "solver.initial_spin_rad_s=-100"))
    stepper.advance(5e-3)
    y0, P, nodes = stepper.state.copy(), stepper.system.packed, stepper.system.nodes.table

    def means(y, stiff=np.empty(0)):
        aux = np.empty(N_AUX_AVERAGED)
        rhs_averaged(y, P, nodes, stepper.gauss_x, stepper.gauss_w, np.empty(N_STATE), aux, stiff)
        return aux

    stiff = np.empty(N_STIFF)
    means(y0, stiff)
    K = np.triu(stiff[:N_COORDS ** 2].reshape(N_COORDS, N_COORDS))
    K = K + np.triu(K, 1).T

    def slope(index, step, output):
        plus, minus = y0.copy(), y0.copy()
        plus[index] += step
        minus[index] -= step
        return (means(plus)[output] - means(minus)[output]) / (2 * step)

    # the rotor's force is −K·u; the envelopes' modal force is −2·K·X (period means). The
    # linearisation leaves out the viscous pressure where the arc's ends move (≈ c_V·ω /
    # (2·k_R·α): measured 10 %) and, for the mode, the friction (19 %); the W-method keeps
    # its order with any J, the test guards sign and size.
    assert -slope(S_POS + 2, 1e-10, AA_FORCE + 2) == pytest.approx(K[2, 2], rel=0.25)
    assert -slope(S_ANG, 1e-8, AA_MOMENT) == pytest.approx(K[3, 3], rel=0.25)
    assert -slope(S_XI, 1e-10, AA_QMODAL) == pytest.approx(2 * K[6, 6], rel=0.25)


@pytest.mark.parametrize("name", ["hdd_pull_spring", "thesis_case1"])
def test_new_drive_amplitudes_phase_and_load_on_a_carried_evaluation_are_a_new_evaluation(name):
    """The drive's amplitudes and phase and the load do not enter the contact, so a carried
    evaluation brought to new ones (``reapply_inputs``, what the steppers do on a command
    at the same frequency) is bit for bit a new evaluation; and the stepper that carries it
    gives the same trajectory as one that evaluates afresh."""
    from trum_ros.model.averaged.contact import reapply_inputs, rhs_averaged
    from trum_ros.model.averaged.linearisation import N_STIFF
    from trum_ros.model.layout import N_AUX_AVERAGED, N_STATE

    stepper = AveragedStepper(params(name, "solver.initial_spin_rad_s=-100"))
    stepper.advance(2e-3)
    y, P, nodes = stepper.state.copy(), stepper.system.packed.copy(), stepper.system.nodes.table

    def evaluation(P):
        dy, aux = np.empty(N_STATE), np.empty(N_AUX_AVERAGED)
        rhs_averaged(y, P, nodes, stepper.gauss_x, stepper.gauss_w, dy, aux, np.empty(N_STIFF))
        return dy, aux

    carried = evaluation(P)
    stepper.system.set_drive(DriveCommand(23.0, 41.0, 1.2, F_DRIVE))
    stepper.system.set_load(LoadCommand(torque_z_Nm=-2e-3, bias_x_Nm=1e-4, force_y_N=0.3))
    reapply_inputs(y, stepper.system.packed, *carried)
    fresh = evaluation(stepper.system.packed)
    np.testing.assert_array_equal(carried[0], fresh[0])
    np.testing.assert_array_equal(carried[1], fresh[1])
    assert not np.array_equal(carried[0], evaluation(P)[0])  # the commands did change the rates

    runs = []
    for evaluate_afresh in (False, True):
        s = AveragedStepper(params(name, "solver.initial_spin_rad_s=-100"))
        s.advance(1e-3)
        parts = []
        for k in range(6):
            s.set_drive(DriveCommand(50.0 - 5 * k, 50.0, -1.5 + 0.1 * k, F_DRIVE))
            s.set_load(LoadCommand(torque_z_Nm=-1e-3 * k))
            s._fresh = s._fresh and not evaluate_afresh
            parts.append(np.r_[s.advance(2e-4).theta_z_rad, s.state])
        runs.append(np.concatenate(parts))
    np.testing.assert_array_equal(runs[0], runs[1])


def _flat_and_point_by_point(name, press_m, tilt_rad=0.0):
    """The averaged rates, averages and linearisation of a running state, pressed in by
    ``press_m`` and tilted by ``tilt_rad``, by the flat face's node-parallel path and by the
    point-by-point sums (a cone of 1e-300 selects them: the same face to rounding)."""
    from trum_ros.model import layout as L
    from trum_ros.model.averaged.contact import rhs_averaged
    from trum_ros.model.averaged.linearisation import N_STIFF

    stepper = AveragedStepper(params(name, "solver.initial_spin_rad_s=-100"))
    stepper.advance(3e-3)
    y = stepper.state.copy()
    y[S_POS + 2] -= press_m
    y[L.S_ANG] += tilt_rad

    def evaluate(cone):
        P = stepper.system.packed.copy()
        P[L.P_CONE] = cone
        dy, aux, stiff = np.empty(L.N_STATE), np.empty(L.N_AUX_AVERAGED), np.empty(N_STIFF)
        rhs_averaged(y, P, stepper.system.nodes.table, stepper.gauss_x, stepper.gauss_w, dy, aux, stiff)
        return dy, aux, stiff

    return stepper, evaluate(0.0), evaluate(1e-300)


@pytest.mark.parametrize("name", ["hdd_pull_spring", "thesis_case1"])
@pytest.mark.parametrize("press_m", [0.0, 3e-6])
def test_flat_face_moments_match_the_point_by_point_sums(name, press_m):
    """The flat face's period means by moments (averaged.flat_face.flat_face_means) against the
    point-by-point sums over node_contact (_general_arc, which a cone of 1e-300 selects:
    the same face to rounding), on partial arcs (running) and, pressed in, over the whole
    period: means, first harmonics, energies, rates and the linearisation agree to rounding."""
    from trum_ros.model import layout as L
    from trum_ros.model.averaged.linearisation import N_COORDS, STIFF_MODAL_SLIP

    stepper, (dy, aux, stiff), (dy_ref, aux_ref, stiff_ref) = _flat_and_point_by_point(name, press_m)
    assert aux_ref[L.AA_CONTACTS] > (100.0 if press_m else 5.0)
    force = abs(aux_ref[L.AA_FORCE + 2])
    # rounding-level scales: the perfect motor's lateral force and tilting moment vanish
    scale = np.full(L.N_AUX_AVERAGED, force)
    scale[L.AA_MOMENT:L.AA_MOMENT + 3] = force * stepper.params.rotor.face_reference_radius_m
    scale[L.AA_MOMENT_H1:L.AA_MOMENT_H1 + 6] = scale[L.AA_MOMENT]
    assert np.all(np.abs(aux - aux_ref) <= 1e-10 * np.abs(aux_ref) + 1e-12 * scale)
    # the rest of the rates follow from aux; these two are the contact's own sums
    for k in (L.S_D_FRICTION, L.S_D_CONTACT):
        assert dy[k] == pytest.approx(dy_ref[k], rel=1e-10)
    # the stiffness entry (i, j) on the scale √(K_ii·K_jj), the slip damping per entry
    n = N_COORDS
    diagonal = np.sqrt(np.abs(stiff_ref[::n + 1][:n]))
    scale = np.abs(stiff_ref.copy())
    scale[:n * n] = np.outer(diagonal, diagonal).ravel()
    scale[STIFF_MODAL_SLIP + 1] = np.sqrt(stiff_ref[STIFF_MODAL_SLIP] * stiff_ref[STIFF_MODAL_SLIP + 2])
    # + the 1e-300 cone's own terms (≈ 1e-312 where the flat face has exact zeros: its
    # lateral normal stiffness, which one sector's turned sums keep)
    assert np.all(np.abs(stiff - stiff_ref) <= 1e-10 * scale + 1e-290)


@pytest.mark.parametrize("press_m, tilt_rad", [(-1e-4, 0.0), (1e-6, 3e-4)])
def test_flat_face_node_parallel_edges_match_the_point_by_point_sums(press_m, tilt_rad):
    """The flat face's node-parallel evaluation (averaged.flat_face.flat_face_means: blocks of 8
    nodes, only the touching ones after the arcs) at its edges, against the point-by-point
    sums (a cone of 1e-300): the rotor lifted off (no node touches: all contact sums 0) and
    tilted and pressed in (some nodes off the face, some on partial arcs, some over the
    whole period, in one evaluation)."""
    from trum_ros.model import layout as L

    _, (dy, aux, stiff), (dy_ref, aux_ref, stiff_ref) = _flat_and_point_by_point("hdd_pull_spring", press_m, tilt_rad)
    if press_m < 0.0:
        assert aux_ref[L.AA_CONTACTS] == 0.0
        assert np.all(aux[L.AA_FORCE:L.AA_FORCE + 3] == 0.0) and np.all(stiff == 0.0)
    else:
        assert 10.0 < aux_ref[L.AA_CONTACTS] < 100.0
    for new, ref in ((dy, dy_ref), (aux, aux_ref), (stiff, stiff_ref)):
        assert np.all(np.abs(new - ref) <= 1e-10 * np.max(np.abs(ref)))
