"""Typed, validated model parameters loaded from YAML.

Every field carries its allowed range and where its default comes from (thesis table,
equation or section, or "assumed" and why). Loading rejects unknown keys and values out of
range with an error that names the key, the value and the range. ``--set KEY=VALUE``
overrides use dotted keys, e.g. ``spring.preload_N=1.5``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from trum_ros.model.parameter import ParameterError, build, param, spec_of



@dataclass
class StatorParams:
    """Annular stator: metal substrate with a PZT ring bonded underneath, clamped at the hub."""

    inner_radius_m: float = param(1.5e-3, 1e-4, 0.1, source="assumed: hub clamp radius (Fig 4.4 fixes the stator at its centre)")
    outer_radius_m: float = param(6.5e-3, 1e-3, 0.2, source="assumed: 13 mm over 2.0 mm (plate 1.15 mm + teeth 0.85 mm): diameter/thickness = 6.5 (design brief)")
    substrate_thickness_m: float = param(0.9e-3, 1e-5, 0.02, source="assumed: chosen so the (0,4) mode computes near 120 kHz (Table 4.3: 122.5 kHz FEM)")
    piezo_thickness_m: float = param(0.25e-3, 1e-5, 0.01, source="assumed: typical TRUM PZT ring thickness")
    substrate_density_kg_m3: float = param(8000.0, 100.0, 30000.0, source="Table 4.1, stainless steel 304 (stator washer material; assumed for the stator)")
    substrate_youngs_modulus_Pa: float = param(193e9, 1e8, 1e12, source="Table 4.1, stainless steel 304")
    substrate_poisson_ratio: float = param(0.29, 0.0, 0.49, source="Table 4.1, stainless steel 304")
    piezo_density_kg_m3: float = param(7800.0, 100.0, 30000.0, source="Table 4.2, PIC181")
    piezo_c11_Pa: float = param(15.2e10, 1e9, 1e12, source="Table 4.2, PIC181 c^E")
    piezo_c12_Pa: float = param(8.91e10, 0.0, 1e12, source="Table 4.2, PIC181 c^E")
    piezo_c13_Pa: float = param(8.54e10, 0.0, 1e12, source="Table 4.2, PIC181 c^E")
    piezo_c33_Pa: float = param(13.1e10, 1e9, 1e12, source="Table 4.2, PIC181 c^E")
    piezo_c44_Pa: float = param(2.83e10, 1e8, 1e12, source="Table 4.2, PIC181 c^E")
    piezo_d31_C_N: float = param(-1.2e-10, -1e-8, 1e-8, source="Table 4.2, PIC181 d")
    piezo_d33_C_N: float = param(2.65e-10, -1e-8, 1e-8, source="Table 4.2, PIC181 d")
    piezo_d15_C_N: float = param(4.75e-10, -1e-8, 1e-8, source="Table 4.2, PIC181 d")
    piezo_eps11_rel: float = param(1500.0, 1.0, 1e5, source="Table 4.2, PIC181 eps^T")
    piezo_eps33_rel: float = param(1200.0, 1.0, 1e5, source="Table 4.2, PIC181 eps^T")
    nodal_diameters: int = param(4, 1, 32, source="Table 4.3 / Fig 4.11: the (0,4) travelling mode")
    radial_basis_size: int = param(6, 1, 16, source="assumed: polynomial Ritz terms; 6 converges the (0,4) frequency to < 0.1 %")
    quality_factor: float = param(120.0, 2.0, 1e5, source="assumed: loaded PZT stator Q; the thesis gives none. Sets ~1 µm wave amplitude at 100 Vpp")
    modal_frequency_Hz: float = param(0.0, 0.0, 1e7, source="0 = compute by Rayleigh–Ritz; > 0 gives the modal data directly (other motors)")
    modal_mass_kg: float = param(0.0, 0.0, 10.0, source="only with modal_frequency_Hz > 0")
    coupling_N_V: float = param(0.0, -10.0, 10.0, source="only with modal_frequency_Hz > 0: Y of (5.35) per phase")
    capacitance_F: float = param(0.0, 0.0, 1e-3, source="only with modal_frequency_Hz > 0: C_p of (5.41) per phase")
    rim_slope_per_m: float = param(0.0, -1e6, 1e6, source="only with modal_frequency_Hz > 0: dR/dr at the tooth radius, per metre")


@dataclass
class TeethParams:
    """Teeth on the top face of the substrate, tips shaped by the surface function (5.50)."""

    count: int = param(36, 1, 1000, source="assumed: the thesis gives no tooth count; 36 ≫ n + 1 keeps the perfect motor free of a drive line")
    height_m: float = param(0.85e-3, 0.0, 0.02, source="assumed: amplifies the tip's tangential stroke (section 7.3.2); makes the stator 2.0 mm thick")
    span_fraction: float = param(0.7, 0.01, 1.0, source="assumed: tooth angular span / tooth pitch (section 7.3.3 sweeps it)")
    inner_radius_m: float = param(5.0e-3, 0.0, 0.2, source="assumed: teeth on the outer rim of the stator")
    outer_radius_m: float = param(6.5e-3, 1e-4, 0.2, source="assumed: teeth reach the stator rim")
    height_error_rms_m: float = param(0.0, 0.0, 1e-5, source="imperfection: per-tooth height scatter (0 for the perfect motor)")
    height_error_seed: int = param(0, 0, 2 ** 31 - 1, source="seed of the per-tooth height scatter")
    height_errors_m: list = param([], None, None, source="imperfection: explicit per-tooth height errors (overrides the scatter when not empty)")


@dataclass
class RotorParams:
    """Rigid rotor plus actuator arm, 6 DOF (section 5.6)."""

    mass_kg: float = param(3.0e-3, 1e-6, 10.0, source="section 4.4: HDD actuator mass 3 g")
    inertia_axial_kg_m2: float = param(600e-9, 1e-12, 1.0, source="section 4.4: 600 g·mm²")
    inertia_tilt_kg_m2: float = param(300e-9, 1e-12, 1.0, source="assumed: flat axisymmetric rotor+arm, perpendicular-axis theorem I_tilt = I_axial/2")
    com_height_m: float = param(0.5e-3, -0.05, 0.05, source="assumed: centre of mass 0.5 mm above the contact face")
    face_cone_angle_rad: float = param(0.0, -0.7, 0.7, source="assumed flat face; a conical face (rotor cone, Table 4.1) has its slope here")
    face_reference_radius_m: float = param(5.75e-3, 0.0, 0.2, source="radius where a conical face touches the undeformed tooth tips")
    face_curvature_1_m: float = param(0.0, -1e4, 1e4, source="quadratic profile term z = c·(r − r_ref)²: any surface of revolution to 2nd order")
    arm_length_m: float = param(20e-3, 1e-4, 1.0, source="chapter 6: nominal 20 mm moment arm to the tip")


@dataclass
class SpringParams:
    """Preload spring: axial, radial and angular stiffness and damping (5.128–5.133)."""

    preset: str = param("pull", choices=("pull", "cylinder", "custom"), source="Table 4.5: 'pull' = new flat pull spring, 'cylinder' = cylinder spring")
    axial_stiffness_N_m: float = param(-1.0, -1.0, 1e9, source="Table 4.5 via preset (−1 = from preset)")
    radial_stiffness_N_m: float = param(-1.0, -1.0, 1e9, source="Table 4.5 via preset (−1 = from preset)")
    angular_stiffness_Nm_rad: float = param(-1.0, -1.0, 1e4, source="Table 4.5 via preset (−1 = from preset)")
    damping_ratio: float = param(0.02, 0.0, 2.0, source="assumed: light structural damping of each spring mode")
    preload_N: float = param(1.0, 0.0, 100.0, source="design brief: 1 N preload")


@dataclass
class ContactParams:
    """Stator–rotor contact through the rotor's viscoelastic friction layer (5.63, 5.101)."""

    stiffness_N_m3: float = param(2.0e12, 1e6, 1e18, source="assumed: k_R = E/t of a friction layer, E = 0.2 GPa, t = 0.1 mm")
    damping_Pa_s_m: float = param(2.0e5, 0.0, 1e12, source="assumed: c_V with a contact damping time c_V/k_R = 0.1 µs (≈ 1/80 wave period)")
    friction_coefficient: float = param(0.3, 0.0, 2.0, source="section 7.2: μ = 0.3")
    slip_regularization_m_s: float = param(2.0e-3, 1e-6, 1.0, source="assumed: Coulomb regularisation speed, < 1 % of the crest speed; step-refinement tests show it converged")
    nodes_radial: int = param(3, 1, 400, source="assumed: radial contact nodes per tooth (thesis: 40,000 nodes in all)")
    nodes_per_tooth: int = param(8, 1, 4000, source="assumed: circumferential contact nodes per tooth")


@dataclass
class DriveParams:
    """Two-phase drive v_A = V_A cos ωt, v_B = V_B cos(ωt + φ)."""

    amplitude_A_V: float = param(50.0, 0.0, 1000.0, source="design brief: 100 V peak-to-peak per phase")
    amplitude_B_V: float = param(50.0, 0.0, 1000.0, source="design brief: 100 V peak-to-peak per phase")
    phase_rad: float = param(math.pi / 2, -2 * math.pi, 2 * math.pi, source="90° apart: pure travelling wave (3.5)")
    frequency_Hz: float = param(121.0e3, 1.0, 1e7, source="assumed: just below the (0,4) resonance (121.4 kHz free, ≈122 kHz in contact), as the thesis drives at 119 kHz below its 122.5 kHz mode (Tables 4.3, 6.2)")


@dataclass
class LoadParams:
    """External wrench on the rotor in the stator frame (a brake on a +z spin has torque_z < 0)."""

    torque_z_Nm: float = param(0.0, -1.0, 1.0, source="no load")
    bias_torque_x_Nm: float = param(0.0, -1.0, 1.0, source="imperfection: constant bias torque (Table 6.1 cases 3, 4)")
    bias_torque_y_Nm: float = param(0.0, -1.0, 1.0, source="imperfection: constant bias torque (Table 6.1 cases 3, 4)")
    force_x_N: float = param(0.0, -100.0, 100.0, source="external force")
    force_y_N: float = param(0.0, -100.0, 100.0, source="external force")


@dataclass
class ImperfectionParams:
    """Assembly imperfections (chapter 6): each is zero for the perfect motor."""

    initial_tilt_x_rad: float = param(0.0, -0.01, 0.01, source="chapter 6: initial tilt 1e-5 rad in the thesis cases")
    initial_tilt_y_rad: float = param(0.0, -0.01, 0.01, source="chapter 6: initial tilt 1e-5 rad in the thesis cases")
    radial_misalignment_m: float = param(0.0, -1e-3, 1e-3, source="spring anchor offset along x: rotor axis off the stator axis")
    axial_clearance_m: float = param(0.0, 0.0, 1e-4, source="free play of the axial spring (the preload still acts)")


@dataclass
class SolverParams:
    """Numerics of the resolved integrator."""

    steps_per_period: int = param(36, 8, 4096, source="assumed: RK4 steps per drive period; step-refinement tests show < 1 % change at 2×")
    output_decimation: int = param(4, 1, 100000, source="integration steps per output sample: 36/4 = 9 samples per period (1.09 MHz)")
    initial_spin_rad_s: float = param(0.0, -1e4, 1e4, source="rotor spin at t = 0")
    prescribed_spin_rad_s: float = param(math.nan, None, None, source="NaN = free rotor; a number holds the spin at that speed (speed–torque points)", nan_means="free rotor")
    steady_window_fraction: float = param(0.5, 0.05, 1.0, source="share of the run at its end used for steady-state means")


@dataclass
class AveragedParams:
    """Numerics of the averaged (real-time) integrator."""

    time_step_s: float = param(200e-6, 1e-7, 1e-3, source="measured: the largest step of the step-size control while the rotor moves laterally, axially or in tilt (where the motion is smooth; the tilted cases run at 20–40 µs under the tolerance); per period a 1 kHz mode (the lateral ripple) keeps 96.5 % of its amplitude at 0.2 ms, 99.5 % at 0.1 ms; the agreement tests pass")
    quiet_time_step_s: float = param(1e-3, 1e-7, 1e-2, source="measured: the largest step while the rotor's lateral offset and tilt are still (their step error below 1e-4 of the tolerance: a perfect motor, by symmetry); the default motor's steady spin and axial position at 1 ms steps agree with 0.2 ms to 1e-6; the sim node's control period, so nothing is gained beyond it there")
    tolerance: float = param(1e-2, 1e-8, 1.0, source="measured: local error per step (of the embedded first-order solution) as a fraction of each state's natural scale (averaged_kernel._error_scales); case 1's 3.3 kHz tilt whirl peaks 12 % below the resolved model's at 1e-2 and 1e-3, 40 % at 1e-1")
    nodes_per_tooth: int = param(1, 1, 4000, source="measured: the period averages of 1 and 8 circumferential nodes per tooth agree to 1e-5 (the wave-phase quadrature samples what the fine grid samples); radial nodes as contact.nodes_radial")
    arc_points: int = param(6, 2, 64, source="measured: 6 and 16 Gauss points over each contact arc agree to 0.1 % in torque")
    output_rate_Hz: float = param(500e3, 1e3, 1e7, source="assumed: output samples per second; > 2× the drive frequency keeps the rebuilt drive line")


@dataclass
class ModelParams:
    """All parameters of one motor and one run."""

    name: str = "unnamed"
    stator: StatorParams = field(default_factory=StatorParams)
    teeth: TeethParams = field(default_factory=TeethParams)
    rotor: RotorParams = field(default_factory=RotorParams)
    spring: SpringParams = field(default_factory=SpringParams)
    contact: ContactParams = field(default_factory=ContactParams)
    drive: DriveParams = field(default_factory=DriveParams)
    load: LoadParams = field(default_factory=LoadParams)
    imperfection: ImperfectionParams = field(default_factory=ImperfectionParams)
    solver: SolverParams = field(default_factory=SolverParams)
    averaged: AveragedParams = field(default_factory=AveragedParams)


_SECTION_TYPES = {name: cls for name, cls in (
    ("stator", StatorParams), ("teeth", TeethParams), ("rotor", RotorParams),
    ("spring", SpringParams), ("contact", ContactParams), ("drive", DriveParams),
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
    if t.height_errors_m and len(t.height_errors_m) != t.count:
        raise ParameterError(f"teeth.height_errors_m has {len(t.height_errors_m)} entries; teeth.count = {t.count}")
    if s.modal_frequency_Hz > 0 and (s.modal_mass_kg <= 0 or s.capacitance_F <= 0 or s.coupling_N_V == 0):
        raise ParameterError("stator.modal_frequency_Hz > 0 needs stator.modal_mass_kg > 0, stator.coupling_N_V != 0 "
                             "and stator.capacitance_F > 0")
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
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise ParameterError(f"{path}: malformed YAML: {exc}") from None
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read: {exc.strerror}") from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: top level must be a mapping of sections")
    return params_from_dict(apply_overrides(data, overrides or []))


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
    """Parameter file text with every value and, as a comment, where it comes from."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    lines.append(f"name: {params.name}")
    for name, cls in _SECTION_TYPES.items():
        lines.append(f"{name}:")
        section = getattr(params, name)
        for f in dataclasses.fields(cls):
            source = spec_of(f).source
            comment = f"  # {source}" if source else ""
            lines.append(f"  {f.name}: {_yaml_scalar(getattr(section, f.name))}{comment}")
    return "\n".join(lines) + "\n"
