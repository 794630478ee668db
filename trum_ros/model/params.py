"""Typed, validated model parameters loaded from YAML.

Every field carries what it means, its unit, its allowed range and where its default comes
from (thesis table, equation or section, or "assumed" and why). A parameter file need list
only the keys that differ from the defaults; the rest take their defaults. Loading rejects
unknown keys and values out of range with an error that names the key, the value and the
range. ``--set KEY=VALUE`` overrides use dotted keys, e.g. ``spring.preload_N=1.5``.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml

from trum_ros.model.parameter import ParameterError, Plausible, build, param, spec_of



@dataclass
class StatorParams:
    """Annular stator: metal substrate with a PZT ring bonded underneath, clamped at the hub."""

    inner_radius_m: float = param(
        1.5e-3, 1e-4, 0.1, description="inner radius of the annular stator, where the hub clamps it",
        source="assumed: Fig 4.4 fixes the stator at its centre")
    outer_radius_m: float = param(
        6.5e-3, 1e-3, 0.2, description="outer radius of the stator",
        source="assumed: 13 mm over 2.0 mm (plate 1.365 mm + teeth 0.635 mm): diameter/thickness = 6.5 "
               "(design brief, chapter 8)")
    substrate_thickness_m: float = param(
        1.115e-3, 1e-5, 0.02, description="thickness of the metal substrate plate",
        source="assumed: the one dimension fitted: with the teeth's inertia it puts the (0,4) mode at 121.4 kHz, "
               "1 % below Table 4.3's 122.5 kHz FEM (133 kHz measured; 1.20 mm would give 134 kHz)")
    piezo_thickness_m: float = param(
        0.25e-3, 1e-5, 0.01, description="thickness of the PZT ring bonded under the substrate",
        source="assumed: typical TRUM PZT ring thickness")
    substrate_density_kg_m3: float = param(
        8000.0, 100.0, 30000.0, description="density of the substrate",
        source="Table 4.1, stainless steel 304 (stator washer material; assumed for the stator)")
    substrate_youngs_modulus_Pa: float = param(
        193e9, 1e8, 1e12, description="Young's modulus of the substrate", source="Table 4.1, stainless steel 304")
    substrate_poisson_ratio: float = param(
        0.29, 0.0, 0.49, unit="1", description="Poisson's ratio of the substrate",
        source="Table 4.1, stainless steel 304")
    piezo_density_kg_m3: float = param(7800.0, 100.0, 30000.0, description="density of the PZT",
                                       source="Table 4.2, PIC181")
    piezo_c11_Pa: float = param(15.2e10, 1e9, 1e12, description="PZT elastic stiffness c11 at constant field",
                                source="Table 4.2, PIC181 c^E")
    piezo_c12_Pa: float = param(8.91e10, 0.0, 1e12, description="PZT elastic stiffness c12 at constant field",
                                source="Table 4.2, PIC181 c^E")
    piezo_c13_Pa: float = param(8.54e10, 0.0, 1e12, description="PZT elastic stiffness c13 at constant field",
                                source="Table 4.2, PIC181 c^E")
    piezo_c33_Pa: float = param(13.1e10, 1e9, 1e12, description="PZT elastic stiffness c33 at constant field",
                                source="Table 4.2, PIC181 c^E")
    piezo_c44_Pa: float = param(2.83e10, 1e8, 1e12, description="PZT shear stiffness c44 at constant field",
                                source="Table 4.2, PIC181 c^E")
    piezo_d31_C_N: float = param(-1.2e-10, -3e-9, 3e-9,
                                 description="PZT piezoelectric charge constant d31 (in-plane strain per field "
                                             "across the thickness)", source="Table 4.2, PIC181 d")
    piezo_d33_C_N: float = param(2.65e-10, -3e-9, 3e-9,
                                 description="PZT piezoelectric charge constant d33 (thickness strain per field "
                                             "across the thickness)", source="Table 4.2, PIC181 d")
    piezo_d15_C_N: float = param(4.75e-10, -5e-9, 5e-9, description="PZT piezoelectric charge constant d15 (shear; "
                                                                     "the range: up to a PMN-PT crystal's, as d31, d33)",
                                 source="Table 4.2, PIC181 d")
    piezo_eps11_rel: float = param(1500.0, 1.0, 1e5, unit="1",
                                   description="PZT relative permittivity ε11 at constant stress",
                                   source="Table 4.2, PIC181 eps^T")
    piezo_eps33_rel: float = param(1200.0, 1.0, 1e5, unit="1",
                                   description="PZT relative permittivity ε33 at constant stress",
                                   source="Table 4.2, PIC181 eps^T")
    nodal_diameters: int = param(4, 1, 32, unit="1",
                                 description="nodal diameters n of the travelling wave's modes (3.1–3.2)",
                                 source="Table 4.3 / Fig 4.11: the (0,4) travelling mode")
    radial_basis_size: int = param(
        6, 1, 16, unit="1", description="polynomial terms of the Rayleigh–Ritz radial shape R(r)",
        source="assumed: 6 converges the (0,4) frequency to < 0.1 %")
    quality_factor: float = param(
        120.0, 2.0, 1e5, unit="1", description="quality factor Q of the stator's mode (sets the modal damping)",
        source="assumed: loaded PZT stator Q; the thesis gives none. Sets ~1 µm wave amplitude at 100 Vpp",
        plausible=Plausible(50.0, 500.0, "PZT-on-steel stators pressed by a rotor: Q ≈ 50–500 (free ones "
                                         "500–2000); the thesis gives none"))
    modal_frequency_Hz: float = param(
        0.0, 0.0, 1e7, description="natural frequency of the mode given directly (another motor); "
                                   "0: computed by Rayleigh–Ritz from the geometry and materials",
        source="0: this motor is computed")
    modal_mass_kg: float = param(0.0, 0.0, 10.0, description="modal mass of the mode given directly "
                                                             "(with modal_frequency_Hz > 0)",
                                 source="unused while modal_frequency_Hz = 0")
    coupling_N_V: float = param(0.0, -10.0, 10.0, description="electromechanical coupling Y of (5.35) per phase "
                                                              "(with modal_frequency_Hz > 0)",
                                source="unused while modal_frequency_Hz = 0")
    capacitance_F: float = param(0.0, 0.0, 1e-3, description="clamped capacitance C_p of (5.41) per phase "
                                                             "(with modal_frequency_Hz > 0)",
                                 source="unused while modal_frequency_Hz = 0")
    rim_slope_per_m: float = param(0.0, -1e6, 1e6, description="radial slope dR/dr of the mode shape at the tooth "
                                                               "radius (with modal_frequency_Hz > 0)",
                                   source="unused while modal_frequency_Hz = 0")


@dataclass
class TeethParams:
    """Teeth on the top face of the substrate, tips shaped by the surface function (5.50)."""

    count: int = param(36, 3, 1000, unit="1", description="number of evenly spaced teeth N (at least 3, the "
                                                          "fewest a rotor rests on without tipping over)",
                       source="assumed: the thesis gives no tooth count; 36 ≫ n + 1 keeps the perfect motor free "
                              "of a drive line")
    height_m: float = param(
        0.635e-3, 0.0, 0.02, description="tooth height above the substrate",
        source="assumed: the rest of the 2.0 mm stator (13 mm / 6.5, chapter 8) over the substrate and PZT")
    span_fraction: float = param(0.7, 0.01, 1.0, unit="1",
                                 description="angular span of a tooth over the tooth pitch",
                                 source="assumed (section 7.3.3 sweeps it)")
    inner_radius_m: float = param(5.0e-3, 0.0, 0.2, description="inner radius of the teeth",
                                  source="assumed: teeth on the outer rim of the stator")
    outer_radius_m: float = param(6.5e-3, 1e-4, 0.2, description="outer radius of the teeth",
                                  source="assumed: teeth reach the stator rim")
    height_error_rms_m: float = param(0.0, 0.0, 5e-6, description="rms of a random per-tooth height error "
                                                                  "(an imperfection; up to 5 µm, several wave "
                                                                  "amplitudes: beyond, the rotor rocks off the "
                                                                  "tallest teeth and tips over)",
                                      source="the perfect motor",
                                      plausible=Plausible(0.0, 100e-9, "lapped tips are flat to ≈ 0.1–1 µm; the "
                                                                       "friction layer wears in to them, leaving a "
                                                                       "scatter below the contact's tens of nm of "
                                                                       "penetration"))
    height_error_seed: int = param(0, 0, 2 ** 31 - 1, unit="1",
                                   description="random seed of the per-tooth height errors",
                                   source="any: no errors by default")
    height_errors_m: list = param([], None, None,
                                  description="explicit height error of each tooth (overrides the random ones "
                                              "when not empty)", source="the perfect motor")


@dataclass
class RotorParams:
    """Rigid rotor plus actuator arm, 6 DOF (section 5.6)."""

    mass_kg: float = param(3.0e-3, 1e-6, 10.0, description="mass of the rotor with the actuator arm",
                           source="section 4.4: HDD actuator mass 3 g")
    inertia_axial_kg_m2: float = param(600e-9, 1e-10, 1.0, description="moment of inertia about the spin axis "
                                                                       "(from 1e-10: a millimetre rotor's)",
                                       source="section 4.4: 600 g·mm²")
    inertia_tilt_kg_m2: float = param(
        300e-9, 1e-10, 1.0, description="moment of inertia about a diameter (tilt) (from 1e-10: a millimetre rotor's)",
        source="assumed: flat axisymmetric rotor+arm, perpendicular-axis theorem I_tilt = I_axial/2",
        plausible=Plausible(200e-9, 450e-9, "a flat body has I_x + I_y = I_axial; the arm makes the two unequal "
                                            "(the model takes one): 1/3 to 3/4 of I_axial"))
    com_height_m: float = param(0.5e-3, -0.05, 0.05, description="height of the centre of mass above the contact "
                                                                 "face", source="assumed",
                                plausible=Plausible(0.0, 2e-3, "a rotor disc about 1 mm thick with the arm on top: "
                                                               "0–2 mm above its face"))
    face_cone_angle_rad: float = param(
        0.0, -0.7, 0.7, description="slope of a conical contact face (0: flat)",
        source="assumed flat (a conical rotor face is in Table 4.1)")
    face_reference_radius_m: float = param(
        5.75e-3, 0.0, 0.2, description="radius where a conical or curved face touches the undeformed tooth tips",
        source="assumed: the middle of the teeth")
    face_curvature_1_m: float = param(
        0.0, -1e3, 1e3, description="quadratic profile term c of the face, z = c·(r − r_ref)² (any surface of "
                                    "revolution to second order; |c| up to 1000 1/m, the range both models are "
                                    "run over)", source="assumed flat")
    arm_length_m: float = param(20e-3, 1e-4, 1.0, description="moment arm from the motor axis to the arm tip",
                                source="chapter 6: nominal 20 mm")


@dataclass
class SpringParams:
    """Preload spring: axial, radial and angular stiffness and damping (5.128–5.133)."""

    preset: str = param("pull", choices=("pull", "cylinder", "custom"),
                        description="spring whose stiffnesses apply: the new flat pull spring, the cylinder "
                                    "spring, or custom (the three stiffnesses given)",
                        source="Table 4.5: the new flat pull spring")
    axial_stiffness_N_m: float = param(-1.0, -1.0, 1e9, description="axial stiffness (−1: the preset's)",
                                       source="Table 4.5 via the preset")
    radial_stiffness_N_m: float = param(-1.0, -1.0, 1e9, description="radial stiffness (−1: the preset's)",
                                        source="Table 4.5 via the preset")
    angular_stiffness_Nm_rad: float = param(-1.0, -1.0, 1e4, description="tilt stiffness (−1: the preset's)",
                                            source="Table 4.5 via the preset")
    damping_ratio: float = param(0.02, 0.0, 2.0, unit="1", description="damping ratio of each spring mode",
                                 source="assumed: light structural damping",
                                 plausible=Plausible(0.005, 0.1, "a steel flexure alone 0.1–1 %; its clamps, the "
                                                                 "arm's pivot and air add up to a few %"))
    preload_N: float = param(1.0, 0.0, 2000.0, description="axial force pressing the rotor onto the teeth (up to "
                                                         "the hundreds of newtons of a 60–100 mm motor)",
                             source="design brief: 1 N preload")


@dataclass
class SupportParams:
    """The rotor's support beside the spring: bearings on the shaft, the arm's crash stops.

    The thesis's assembly (Figs 4.5–4.6) runs the rotor on a shaft in ball bearings; its
    model, and this one by default, holds it by the spring alone and lets it turn freely.
    """

    bearing_radial_stiffness_N_m: float = param(
        0.0, 0.0, 1e9, description="radial stiffness of the bearings on the rotor's axis, added to the spring's "
                                   "(0: no bearing)",
        source="assumed 0: the thesis's model holds the rotor by the spring alone; a preloaded miniature "
               "ball-bearing pair plausibly gives 1e6–2e7 N/m")
    bearing_tilt_stiffness_Nm_rad: float = param(
        0.0, 0.0, 1e4, description="tilt stiffness of the bearing pair, added to the spring's (0: no bearing)",
        source="assumed 0 (no bearing); k_r·L²/2 of a pair L = 2–4 mm apart: plausibly 1–100 N·m/rad")
    bearing_damping_ratio: float = param(
        0.02, 0.0, 2.0, unit="1", description="damping ratio of each bearing mode (on the bearing's own stiffness)",
        source="assumed: light structural damping, as the spring's; plausibly 0.005–0.1")
    stroke_rad: float = param(
        0.0, 0.0, 2 * math.pi, description="rotation of the arm between its two crash stops, centred on the "
                                           "start angle (0: free rotation, a speed–torque bench)",
        source="0: free; the servo runs use HDD_STROKE_RAD (trum_ros.servo.loop, assumed 0.8 rad)")
    stop_stiffness_Nm_rad: float = param(
        10.0, 1e-3, 1e6, description="angular stiffness of a crash stop once the arm presses into it",
        source="assumed: an elastomer bumper, 0.5 mrad (10 µm at the tip) under a few mN·m; plausibly 1–100 N·m/rad")
    stop_damping_ratio: float = param(
        0.3, 0.0, 2.0, unit="1", description="damping ratio of the arm on a crash stop (on the axial inertia)",
        source="assumed: an elastomer bumper absorbs most of the impact; plausibly 0.1–1")


@dataclass
class ContactParams:
    """Stator–rotor contact through the rotor's viscoelastic friction layer (5.63, 5.101)."""

    stiffness_N_m3: float = param(2.0e12, 1e6, 1e17, description="k_R: contact pressure per penetration (5.63; "
                                                                 "up to 1e17: at 1e18 the averaged model's step meets "
                                                                 "its 1 ns floor at the first contact)",
                                  source="assumed: E/t of a friction layer, E = 0.2 GPa, t = 0.1 mm",
                                  plausible=Plausible(5e11, 2e13, "E/t of polymer friction layers: E 0.1–2 GPa, "
                                                                  "t 0.1–0.2 mm"))
    damping_Pa_s_m: float = param(2.0e5, 0.0, 1e8, description="c_V: contact pressure per penetration rate (5.63; "
                                                                "up to 1e8, a damping time c_V/k_R of 50 µs at the "
                                                                "default k_R: stiffer damping makes the averaged "
                                                                "model's step underflow)",
                                  source="assumed: a contact damping time c_V/k_R = 0.1 µs (≈ 1/80 wave period)",
                                  plausible=Plausible(5e4, 2e6, "c_V = η·k_R/ω: polymer loss factors η 0.02–0.2 "
                                                                "between the 25 kHz contact modes and the 120 kHz "
                                                                "wave, at the default k_R"))
    friction_coefficient: float = param(0.3, 0.0, 2.0, unit="1", description="Coulomb friction coefficient μ",
                                        source="section 7.2: μ = 0.3")
    slip_regularization_m_s: float = param(
        2.0e-3, 1e-6, 1.0, description="slip speed over which the Coulomb friction's sign is smoothed",
        source="assumed: < 1 % of the crest speed; step-refinement tests show it converged")
    nodes_radial: int = param(3, 1, 64, unit="1", description="contact nodes across each tooth (radially; up to "
                                                             "64: with nodes_per_tooth the thesis's 40,000 nodes "
                                                             "in all fit)",
                              source="assumed (thesis: 40,000 nodes in all)")
    nodes_per_tooth: int = param(8, 1, 512, unit="1",
                                 description="contact nodes along each tooth (circumferentially), resolved model "
                                             "(up to 512)",
                                 source="assumed (thesis: 40,000 nodes in all)")


@dataclass
class DriveParams:
    """Two-phase drive v_A = V_A cos ωt, v_B = V_B cos(ωt + φ)."""

    amplitude_A_V: float = param(50.0, 0.0, 1000.0, description="voltage amplitude V_A of phase A",
                                 source="design brief: 100 V peak-to-peak per phase")
    amplitude_B_V: float = param(50.0, 0.0, 1000.0, description="voltage amplitude V_B of phase B",
                                 source="design brief: 100 V peak-to-peak per phase")
    phase_rad: float = param(math.pi / 2, -2 * math.pi, 2 * math.pi,
                             description="phase φ of B relative to A; its sign sets the direction",
                             source="90° apart: a pure travelling wave (3.5)")
    frequency_Hz: float = param(
        121.0e3, 1e3, 1e6, description="drive frequency of both phases (1 kHz–1 MHz: every TRUM's drive)",
        source="assumed: just below the (0,4) resonance (121.4 kHz free, ≈122 kHz in contact), as the thesis "
               "drives at 119 kHz below its 122.5 kHz mode (Tables 4.3, 6.2)")


@dataclass
class LoadParams:
    """External wrench on the rotor in the stator frame (a brake on a +z spin has torque_z < 0)."""

    torque_z_Nm: float = param(0.0, -20.0, 20.0, description="external torque about the spin axis (up to the "
                                                              "several N·m of a 100 mm motor's stall torque)",
                               source="no load")
    bias_torque_x_Nm: float = param(0.0, -20.0, 20.0, description="constant external torque about x (tilting)",
                                    source="none (Table 6.1 cases 3 and 4 have one)")
    bias_torque_y_Nm: float = param(0.0, -20.0, 20.0, description="constant external torque about y (tilting)",
                                    source="none (Table 6.1 cases 3 and 4 have one)")
    force_x_N: float = param(0.0, -2000.0, 2000.0, description="external lateral force along x", source="no load")
    force_y_N: float = param(0.0, -2000.0, 2000.0, description="external lateral force along y", source="no load")


@dataclass
class ImperfectionParams:
    """Assembly imperfections (chapter 6): each is zero for the perfect motor."""

    initial_tilt_x_rad: float = param(0.0, -1e-3, 1e-3, description="rotor tilt about x at t = 0 (up to 1 mrad: "
                                                                     "a rotor released more tilted slams onto the "
                                                                     "teeth, which neither model follows)",
                                      source="the perfect motor (chapter 6's cases: 1e-5 rad)")
    initial_tilt_y_rad: float = param(0.0, -1e-3, 1e-3, description="rotor tilt about y at t = 0 (up to 1 mrad, "
                                                                     "as initial_tilt_x_rad)",
                                      source="the perfect motor (chapter 6's cases: 1e-5 rad)")
    radial_misalignment_m: float = param(
        0.0, -1e-2, 1e-2, description="offset of the spring's anchor along x: the rotor axis off the stator axis "
                                      "(with the lateral loads' deflection at most half the lateral bound, which "
                                      "scales with the stator: 0.5 mm on a 6.5 mm stator)",
        source="the perfect motor",
        plausible=Plausible(0.0, 5e-6, "shaft-to-bore fits of a precision assembly: a few µm"))
    axial_clearance_m: float = param(0.0, 0.0, 1e-4, description="free play of the axial spring (the preload "
                                                                 "still acts)", source="the perfect motor",
                                     plausible=Plausible(0.0, 2e-6, "free play of a preloaded spring's seat: "
                                                                    "0–2 µm"))


@dataclass
class SolverParams:
    """Numerics of the resolved integrator."""

    steps_per_period: int = param(36, 8, 4096, unit="1", description="RK4 steps per drive period",
                                  source="assumed: step-refinement tests show < 1 % change at 2×")
    output_decimation: int = param(4, 1, 100000, unit="1", description="integration steps per output sample",
                                   source="assumed: 36/4 = 9 samples per period (1.09 MHz)")
    initial_spin_rad_s: float = param(0.0, -1e4, 1e4, description="rotor spin at t = 0", source="at rest")
    prescribed_spin_rad_s: float = param(
        math.nan, None, None, nan_means="free rotor",
        description="a spin the rotor is held at (speed–torque points); NaN: the rotor is free",
        source="a free rotor")
    steady_window_fraction: float = param(0.5, 0.05, 1.0, unit="1",
                                          description="share of a run, at its end, that steady-state means use",
                                          source="assumed: the second half")


@dataclass
class AveragedParams:
    """Numerics of the averaged (real-time) integrator."""

    time_step_s: float = param(100e-6, 1e-7, 1e-3,
                               description="largest step of the step-size control while the rotor moves "
                                           "laterally, axially or in tilt",
                               source="measured: see docs/numerics.md")
    quiet_time_step_s: float = param(1e-3, 1e-7, 1e-2,
                                     description="largest step while the rotor's lateral offset and tilt are "
                                                 "still", source="measured: see docs/numerics.md")
    rotor_steps_per_period: int = param(
        16, 4, 1000, unit="1",
        description="steps per period of the rotor's fastest lateral or tilt mode (on its spring and the contact "
                    "layer) while the rotor moves laterally or in tilt: a step that does not resolve a lightly "
                    "damped mode damps it, and would suppress a growing tilt",
        source="measured: see docs/numerics.md")
    tolerance: float = param(1e-2, 1e-5, 1.0, unit="1",
                             description="local error per step (of the embedded first-order solution) as a "
                                         "fraction of each state's natural scale (from 1e-5: tighter, the step "
                                         "meets its 1 ns floor on the contact's stiff modes)",
                             source="measured: see docs/numerics.md")
    nodes_per_tooth: int = param(1, 1, 64, unit="1",
                                 description="circumferential contact nodes per tooth of the period averages "
                                             "(radially: contact.nodes_radial; up to 64: 1 and 8 agree to 1e-5)",
                                 source="measured: see docs/numerics.md")
    arc_points: int = param(0, 0, 64, unit="1",
                            description="Gauss points on each panel of a contact arc (the arc cut at the stick "
                                        "points and where the pressure ends); 0: chosen by the model from an "
                                        "error estimate at the running motor",
                            source="0: chosen by the model (see docs/numerics.md)")
    output_rate_Hz: float = param(500e3, 1e3, 1e7, description="output samples per second",
                                  source="assumed: > 2× the drive frequency keeps the rebuilt drive line")


@dataclass
class ModelParams:
    """All parameters of one motor and one run."""

    name: str = "unnamed"
    stator: StatorParams = field(default_factory=StatorParams)
    teeth: TeethParams = field(default_factory=TeethParams)
    rotor: RotorParams = field(default_factory=RotorParams)
    spring: SpringParams = field(default_factory=SpringParams)
    support: SupportParams = field(default_factory=SupportParams)
    contact: ContactParams = field(default_factory=ContactParams)
    drive: DriveParams = field(default_factory=DriveParams)
    load: LoadParams = field(default_factory=LoadParams)
    imperfection: ImperfectionParams = field(default_factory=ImperfectionParams)
    solver: SolverParams = field(default_factory=SolverParams)
    averaged: AveragedParams = field(default_factory=AveragedParams)


_SECTION_TYPES = {name: cls for name, cls in (
    ("stator", StatorParams), ("teeth", TeethParams), ("rotor", RotorParams),
    ("spring", SpringParams), ("support", SupportParams), ("contact", ContactParams), ("drive", DriveParams),
    ("load", LoadParams), ("imperfection", ImperfectionParams), ("solver", SolverParams),
    ("averaged", AveragedParams))}


def params_from_dict(data: dict) -> ModelParams:
    """Build and validate :class:`ModelParams` from a nested mapping."""
    if not isinstance(data, dict):
        raise ParameterError(f"a parameter file must hold a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_SECTION_TYPES) - {"name"})
    if unknown:
        raise ParameterError(f"unknown key {unknown[0]} (allowed: name, {', '.join(_SECTION_TYPES)})")
    sections = {name: build(cls, data.get(name), f"{name}.") for name, cls in _SECTION_TYPES.items()}
    params = ModelParams(name=str(data.get("name", "unnamed")), **sections)
    _check_consistency(params)
    return params


def _check_consistency(p: ModelParams) -> None:
    """Cross-field checks that a single range cannot express."""
    s, t = p.stator, p.teeth
    if s.outer_radius_m <= s.inner_radius_m:
        raise ParameterError(f"stator.outer_radius_m = {s.outer_radius_m} must exceed stator.inner_radius_m = {s.inner_radius_m}")
    if not (s.inner_radius_m <= t.inner_radius_m < t.outer_radius_m <= s.outer_radius_m):
        raise ParameterError(
            f"teeth.inner_radius_m = {t.inner_radius_m}, teeth.outer_radius_m = {t.outer_radius_m} must satisfy "
            f"stator.inner_radius_m <= inner < outer <= stator.outer_radius_m = {s.outer_radius_m}")
    if not (s.piezo_c11_Pa > abs(s.piezo_c12_Pa) and s.piezo_c33_Pa * (s.piezo_c11_Pa + s.piezo_c12_Pa)
            > 2 * s.piezo_c13_Pa ** 2):
        raise ParameterError(f"stator.piezo_c11_Pa, c12, c13, c33 = {s.piezo_c11_Pa:g}, {s.piezo_c12_Pa:g}, "
                             f"{s.piezo_c13_Pa:g}, {s.piezo_c33_Pa:g} are not a stable material (needs c11 > |c12| "
                             f"and c33·(c11 + c12) > 2·c13²)")
    if t.height_errors_m and len(t.height_errors_m) != t.count:
        raise ParameterError(f"teeth.height_errors_m has {len(t.height_errors_m)} entries; teeth.count = {t.count}")
    if s.modal_frequency_Hz > 0 and (s.modal_mass_kg <= 0 or s.capacitance_F <= 0 or s.coupling_N_V == 0):
        raise ParameterError("stator.modal_frequency_Hz > 0 needs stator.modal_mass_kg > 0, stator.coupling_N_V != 0 "
                             "and stator.capacitance_F > 0")
    stiffnesses = ("axial_stiffness_N_m", "radial_stiffness_N_m", "angular_stiffness_Nm_rad")
    for name in stiffnesses:
        value = getattr(p.spring, name)
        if -1.0 < value < 0.0:
            raise ParameterError(f"spring.{name} = {value!r} must be -1 (the preset's) or >= 0")
    missing = [name for name in stiffnesses if getattr(p.spring, name) < 0.0]
    if p.spring.preset == "custom" and missing:
        raise ParameterError(f"spring.preset = custom needs spring.{missing[0]} (and every stiffness) given >= 0; "
                             f"it is -1 (the preset's)")
    if p.solver.output_decimation > p.solver.steps_per_period * 1_000_000:
        raise ParameterError(f"solver.output_decimation = {p.solver.output_decimation} is absurdly large")


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``section.key=value`` into the key path and a YAML-parsed value."""
    if "=" not in text:
        raise ParameterError(f"override {text!r} must look like section.key=value")
    key, raw = text.split("=", 1)
    path = key.strip().split(".")
    if len(path) != 2 and path != ["name"]:
        raise ParameterError(f"override key {key!r} must be section.key (for example spring.preload_N)")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ParameterError(f"override {text!r}: value is not valid YAML ({exc})") from None
    return path, value


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Return a copy of ``data`` with ``section.key=value`` overrides applied."""
    merged = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    for text in overrides:
        path, value = parse_override(text)
        if path == ["name"]:
            merged["name"] = str(value)
            continue
        section = merged.setdefault(path[0], {})
        if not isinstance(section, dict):
            raise ParameterError(f"{path[0]} must be a mapping")
        section[path[1]] = value
    return merged


def load_params(path: str | Path | None = None, overrides: list[str] | None = None) -> ModelParams:
    """Load parameters from a YAML file (default: the packaged default config) plus overrides.

    Raises
    ------
    ParameterError
        Malformed YAML, unknown keys or values out of range; the message names the key.
    """
    if path is None:
        from trum_ros.resources import config_path
        path = config_path("hdd_pull_spring.yaml")
    path = Path(path)
    try:
        data = _parsed_yaml(path, path.stat().st_mtime_ns)
    except yaml.YAMLError as exc:
        raise ParameterError(f"{path}: malformed YAML: {exc}") from None
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read: {exc.strerror}") from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: top level must be a mapping of sections")
    return params_from_dict(apply_overrides(copy.deepcopy(data), overrides or []))


@lru_cache(maxsize=32)
def _parsed_yaml(path: Path, mtime_ns: int) -> Any:
    """A YAML file's contents, parsed once per version of the file (the commented default
    config takes ≈ 40 ms to parse); callers copy before changing it."""
    return yaml.safe_load(path.read_text()) or {}


def params_to_dict(params: ModelParams) -> dict:
    """Plain nested mapping of all parameter values (for logs and JSON)."""
    return dataclasses.asdict(params)


def parameter_sources() -> dict[str, str]:
    """Map ``section.key`` to where its default comes from."""
    out = {}
    for name, cls in _SECTION_TYPES.items():
        for f in dataclasses.fields(cls):
            out[f"{name}.{f.name}"] = spec_of(f).source
    return out


def uncertain_parameters() -> dict[str, Plausible]:
    """Map ``section.key`` to the plausible range of every parameter that has one (the
    parameters without a thesis or datasheet value; `trum sweep uncertainty` samples them)."""
    return {f"{name}.{f.name}": spec_of(f).plausible for name, cls in _SECTION_TYPES.items()
            for f in dataclasses.fields(cls) if spec_of(f).plausible is not None}


def _yaml_scalar(value: Any) -> str:
    """One value as YAML text (NaN as .nan, lists inline)."""
    if isinstance(value, float) and math.isnan(value):
        return ".nan"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(repr(float(v)) for v in value) + "]"
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def params_to_yaml(params: ModelParams, header: str = "") -> str:
    """Parameter file text with every value; above it, as a comment, what it means and its
    unit, and beside it where its default comes from."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines.append(f"name: {params.name}")
    for name, cls in _SECTION_TYPES.items():
        lines.append(f"{name}:  # {cls.__doc__.splitlines()[0]}")
        section = getattr(params, name)
        for f in dataclasses.fields(cls):
            spec = spec_of(f)
            unit = spec.unit_of(f.name)
            lines.append(f"  # {spec.description}" + (f" [{unit}]" if unit else ""))
            if spec.plausible is not None:
                lines.append(f"  # plausible {spec.plausible}: {spec.plausible.why}")
            lines.append(f"  {f.name}: {_yaml_scalar(getattr(section, f.name))}  # {spec.source}")
    return "\n".join(lines) + "\n"


#: the header of ``config/hdd_pull_spring.yaml``
DEFAULT_CONFIG_HEADER = """\
trum_ros parameter file: the default motor, every parameter at its default (SI units).
Generated from trum_ros/model/params.py by default_config_yaml(); edit the defaults there.
Each value has, above it, what it means and its unit, and beside it where it comes from
(thesis table, equation or section, or "assumed" and why). Thesis: "Dynamic study of piezo
driven arm in HDD" (NUS, 2015). The other configs are overlays: they list only the keys that
differ from these. Load with `trum simulate --config FILE`; override any key with
`--set section.key=value`.

The thesis's HDD actuator with the new flat pull spring (Table 4.5), perfect assembly,
100 V peak-to-peak per phase, 90° apart, no load."""


def default_config_yaml() -> str:
    """The text of ``config/hdd_pull_spring.yaml``: the defaults, commented."""
    return params_to_yaml(ModelParams(name="hdd_pull_spring"), DEFAULT_CONFIG_HEADER)
