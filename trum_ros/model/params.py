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


class ParameterError(ValueError):
    """A parameter file or override is malformed, unknown or out of range."""


def _p(default: Any, lo: float | None = None, hi: float | None = None, source: str = "",
       choices: tuple[str, ...] | None = None) -> Any:
    """Declare a parameter with its range, choices and source."""
    meta = {"range": (lo, hi), "source": source, "choices": choices}
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass
class StatorParams:
    """Annular stator: metal substrate with a PZT ring bonded underneath, clamped at the hub."""

    inner_radius_m: float = _p(1.5e-3, 1e-4, 0.1, "assumed: hub clamp radius (Fig 4.4 fixes the stator at its centre)")
    outer_radius_m: float = _p(6.5e-3, 1e-3, 0.2, "assumed: 13 mm over 2.0 mm (plate 1.15 mm + teeth 0.85 mm): diameter/thickness = 6.5 (design brief)")
    substrate_thickness_m: float = _p(0.9e-3, 1e-5, 0.02, "assumed: chosen so the (0,4) mode computes near 120 kHz (Table 4.3: 122.5 kHz FEM)")
    piezo_thickness_m: float = _p(0.25e-3, 1e-5, 0.01, "assumed: typical TRUM PZT ring thickness")
    substrate_density_kg_m3: float = _p(8000.0, 100.0, 30000.0, "Table 4.1, stainless steel 304 (stator washer material; assumed for the stator)")
    substrate_youngs_modulus_Pa: float = _p(193e9, 1e8, 1e12, "Table 4.1, stainless steel 304")
    substrate_poisson_ratio: float = _p(0.29, 0.0, 0.49, "Table 4.1, stainless steel 304")
    piezo_density_kg_m3: float = _p(7800.0, 100.0, 30000.0, "Table 4.2, PIC181")
    piezo_c11_Pa: float = _p(15.2e10, 1e9, 1e12, "Table 4.2, PIC181 c^E")
    piezo_c12_Pa: float = _p(8.91e10, 0.0, 1e12, "Table 4.2, PIC181 c^E")
    piezo_c13_Pa: float = _p(8.54e10, 0.0, 1e12, "Table 4.2, PIC181 c^E")
    piezo_c33_Pa: float = _p(13.1e10, 1e9, 1e12, "Table 4.2, PIC181 c^E")
    piezo_c44_Pa: float = _p(2.83e10, 1e8, 1e12, "Table 4.2, PIC181 c^E")
    piezo_d31_C_N: float = _p(-1.2e-10, -1e-8, 1e-8, "Table 4.2, PIC181 d")
    piezo_d33_C_N: float = _p(2.65e-10, -1e-8, 1e-8, "Table 4.2, PIC181 d")
    piezo_d15_C_N: float = _p(4.75e-10, -1e-8, 1e-8, "Table 4.2, PIC181 d")
    piezo_eps11_rel: float = _p(1500.0, 1.0, 1e5, "Table 4.2, PIC181 eps^T")
    piezo_eps33_rel: float = _p(1200.0, 1.0, 1e5, "Table 4.2, PIC181 eps^T")
    nodal_diameters: int = _p(4, 1, 32, "Table 4.3 / Fig 4.11: the (0,4) travelling mode")
    radial_basis_size: int = _p(6, 1, 16, "assumed: polynomial Ritz terms; 6 converges the (0,4) frequency to < 0.1 %")
    quality_factor: float = _p(120.0, 2.0, 1e5, "assumed: loaded PZT stator Q; the thesis gives none. Sets ~1 µm wave amplitude at 100 Vpp")
    modal_frequency_Hz: float = _p(0.0, 0.0, 1e7, "0 = compute by Rayleigh–Ritz; > 0 gives the modal data directly (other motors)")
    modal_mass_kg: float = _p(0.0, 0.0, 10.0, "only with modal_frequency_Hz > 0")
    coupling_N_V: float = _p(0.0, -10.0, 10.0, "only with modal_frequency_Hz > 0: Y of (5.35) per phase")
    capacitance_F: float = _p(0.0, 0.0, 1e-3, "only with modal_frequency_Hz > 0: C_p of (5.41) per phase")
    rim_slope_per_m: float = _p(0.0, -1e6, 1e6, "only with modal_frequency_Hz > 0: dR/dr at the tooth radius, per metre")


@dataclass
class TeethParams:
    """Teeth on the top face of the substrate, tips shaped by the surface function (5.50)."""

    count: int = _p(36, 1, 1000, "assumed: the thesis gives no tooth count; 36 ≫ n + 1 keeps the perfect motor free of a drive line")
    height_m: float = _p(0.85e-3, 0.0, 0.02, "assumed: amplifies the tip's tangential stroke (section 7.3.2); makes the stator 2.0 mm thick")
    span_fraction: float = _p(0.7, 0.01, 1.0, "assumed: tooth angular span / tooth pitch (section 7.3.3 sweeps it)")
    inner_radius_m: float = _p(5.0e-3, 0.0, 0.2, "assumed: teeth on the outer rim of the stator")
    outer_radius_m: float = _p(6.5e-3, 1e-4, 0.2, "assumed: teeth reach the stator rim")
    height_error_rms_m: float = _p(0.0, 0.0, 1e-5, "imperfection: per-tooth height scatter (0 for the perfect motor)")
    height_error_seed: int = _p(0, 0, 2 ** 31 - 1, "seed of the per-tooth height scatter")
    height_errors_m: list = _p([], None, None, "imperfection: explicit per-tooth height errors (overrides the scatter when not empty)")


@dataclass
class RotorParams:
    """Rigid rotor plus actuator arm, 6 DOF (section 5.6)."""

    mass_kg: float = _p(3.0e-3, 1e-6, 10.0, "section 4.4: HDD actuator mass 3 g")
    inertia_axial_kg_m2: float = _p(600e-9, 1e-12, 1.0, "section 4.4: 600 g·mm²")
    inertia_tilt_kg_m2: float = _p(300e-9, 1e-12, 1.0, "assumed: flat axisymmetric rotor+arm, perpendicular-axis theorem I_tilt = I_axial/2")
    com_height_m: float = _p(0.5e-3, -0.05, 0.05, "assumed: centre of mass 0.5 mm above the contact face")
    face_cone_angle_rad: float = _p(0.0, -0.7, 0.7, "assumed flat face; a conical face (rotor cone, Table 4.1) has its slope here")
    face_reference_radius_m: float = _p(5.75e-3, 0.0, 0.2, "radius where a conical face touches the undeformed tooth tips")
    face_curvature_1_m: float = _p(0.0, -1e4, 1e4, "quadratic profile term z = c·(r − r_ref)²: any surface of revolution to 2nd order")
    arm_length_m: float = _p(20e-3, 1e-4, 1.0, "chapter 6: nominal 20 mm moment arm to the tip")


@dataclass
class SpringParams:
    """Preload spring: axial, radial and angular stiffness and damping (5.128–5.133)."""

    preset: str = _p("pull", choices=("pull", "cylinder", "custom"), source="Table 4.5: 'pull' = new flat pull spring, 'cylinder' = cylinder spring")
    axial_stiffness_N_m: float = _p(-1.0, -1.0, 1e9, "Table 4.5 via preset (−1 = from preset)")
    radial_stiffness_N_m: float = _p(-1.0, -1.0, 1e9, "Table 4.5 via preset (−1 = from preset)")
    angular_stiffness_Nm_rad: float = _p(-1.0, -1.0, 1e4, "Table 4.5 via preset (−1 = from preset)")
    damping_ratio: float = _p(0.02, 0.0, 2.0, "assumed: light structural damping of each spring mode")
    preload_N: float = _p(1.0, 0.0, 100.0, "design brief: 1 N preload")


@dataclass
class ContactParams:
    """Stator–rotor contact through the rotor's viscoelastic friction layer (5.63, 5.101)."""

    stiffness_N_m3: float = _p(2.0e12, 1e6, 1e18, "assumed: k_R = E/t of a friction layer, E = 0.2 GPa, t = 0.1 mm")
    damping_Pa_s_m: float = _p(2.0e5, 0.0, 1e12, "assumed: c_V with a contact damping time c_V/k_R = 0.1 µs (≈ 1/80 wave period)")
    friction_coefficient: float = _p(0.3, 0.0, 2.0, "section 7.2: μ = 0.3")
    slip_regularization_m_s: float = _p(2.0e-3, 1e-6, 1.0, "assumed: Coulomb regularisation speed, < 1 % of the crest speed; step-refinement tests show it converged")
    nodes_radial: int = _p(3, 1, 400, "assumed: radial contact nodes per tooth (thesis: 40,000 nodes in all)")
    nodes_per_tooth: int = _p(8, 1, 4000, "assumed: circumferential contact nodes per tooth")


@dataclass
class DriveParams:
    """Two-phase drive v_A = V_A cos ωt, v_B = V_B cos(ωt + φ)."""

    amplitude_A_V: float = _p(50.0, 0.0, 1000.0, "design brief: 100 V peak-to-peak per phase")
    amplitude_B_V: float = _p(50.0, 0.0, 1000.0, "design brief: 100 V peak-to-peak per phase")
    phase_rad: float = _p(math.pi / 2, -2 * math.pi, 2 * math.pi, "90° apart: pure travelling wave (3.5)")
    frequency_Hz: float = _p(121.0e3, 1.0, 1e7, "assumed: just below the (0,4) resonance (121.4 kHz free, ≈122 kHz in contact), as the thesis drives at 119 kHz below its 122.5 kHz mode (Tables 4.3, 6.2)")


@dataclass
class LoadParams:
    """External wrench on the rotor in the stator frame (a brake on a +z spin has torque_z < 0)."""

    torque_z_Nm: float = _p(0.0, -1.0, 1.0, "no load")
    bias_torque_x_Nm: float = _p(0.0, -1.0, 1.0, "imperfection: constant bias torque (Table 6.1 cases 3, 4)")
    bias_torque_y_Nm: float = _p(0.0, -1.0, 1.0, "imperfection: constant bias torque (Table 6.1 cases 3, 4)")
    force_x_N: float = _p(0.0, -100.0, 100.0, "external force")
    force_y_N: float = _p(0.0, -100.0, 100.0, "external force")


@dataclass
class ImperfectionParams:
    """Assembly imperfections (chapter 6): each is zero for the perfect motor."""

    initial_tilt_x_rad: float = _p(0.0, -0.01, 0.01, "chapter 6: initial tilt 1e-5 rad in the thesis cases")
    initial_tilt_y_rad: float = _p(0.0, -0.01, 0.01, "chapter 6: initial tilt 1e-5 rad in the thesis cases")
    radial_misalignment_m: float = _p(0.0, -1e-3, 1e-3, "spring anchor offset along x: rotor axis off the stator axis")
    axial_clearance_m: float = _p(0.0, 0.0, 1e-4, "free play of the axial spring (the preload still acts)")


@dataclass
class SolverParams:
    """Numerics of the resolved integrator."""

    steps_per_period: int = _p(36, 8, 4096, "assumed: RK4 steps per drive period; step-refinement tests show < 1 % change at 2×")
    output_decimation: int = _p(4, 1, 100000, "integration steps per output sample: 36/4 = 9 samples per period (1.09 MHz)")
    initial_spin_rad_s: float = _p(0.0, -1e4, 1e4, "rotor spin at t = 0")
    prescribed_spin_rad_s: float = _p(math.nan, None, None, "NaN = free rotor; a number holds the spin at that speed (speed–torque points)")
    steady_window_fraction: float = _p(0.5, 0.05, 1.0, "share of the run at its end used for steady-state means")


@dataclass
class AveragedParams:
    """Numerics of the averaged (real-time) integrator."""

    time_step_s: float = _p(200e-6, 1e-7, 1e-3, "measured: the largest step of the step-size control while the rotor moves laterally, axially or in tilt (where the motion is smooth; the tilted cases run at 20–40 µs under the tolerance); per period a 1 kHz mode (the lateral ripple) keeps 96.5 % of its amplitude at 0.2 ms, 99.5 % at 0.1 ms; the agreement tests pass")
    quiet_time_step_s: float = _p(1e-3, 1e-7, 1e-2, "measured: the largest step while the rotor's lateral offset and tilt are still (their step error below 1e-4 of the tolerance: a perfect motor, by symmetry); the default motor's steady spin and axial position at 1 ms steps agree with 0.2 ms to 1e-6; the sim node's control period, so nothing is gained beyond it there")
    tolerance: float = _p(1e-2, 1e-8, 1.0, "measured: local error per step (of the embedded first-order solution) as a fraction of each state's natural scale (averaged_kernel._error_scales); case 1's 3.3 kHz tilt whirl peaks 12 % below the resolved model's at 1e-2 and 1e-3, 40 % at 1e-1")
    nodes_per_tooth: int = _p(1, 1, 4000, "measured: the period averages of 1 and 8 circumferential nodes per tooth agree to 1e-5 (the wave-phase quadrature samples what the fine grid samples); radial nodes as contact.nodes_radial")
    arc_points: int = _p(6, 2, 64, "measured: 6 and 16 Gauss points over each contact arc agree to 0.1 % in torque")
    output_rate_Hz: float = _p(500e3, 1e3, 1e7, "assumed: output samples per second; > 2× the drive frequency keeps the rebuilt drive line")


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


def _coerce(key: str, value: Any, default: Any) -> Any:
    """Convert ``value`` to the type of ``default`` or raise naming ``key``."""
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        raise ParameterError(f"{key} = {value!r} must be true or false")
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or float(value) != int(value):
            raise ParameterError(f"{key} = {value!r} must be an integer")
        return int(value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"{key} = {value!r} must be a number") from None
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ParameterError(f"{key} = {value!r} must be a string")
        return value
    if isinstance(default, list):
        if not isinstance(value, (list, tuple)):
            raise ParameterError(f"{key} = {value!r} must be a list of numbers")
        try:
            return [float(v) for v in value]
        except (TypeError, ValueError):
            raise ParameterError(f"{key} = {value!r} must be a list of numbers") from None
    return value


def _check(key: str, value: Any, meta: dict) -> None:
    """Check range and choices of one value."""
    choices = meta.get("choices")
    if choices and value not in choices:
        raise ParameterError(f"{key} = {value!r} is not one of {', '.join(choices)}")
    lo, hi = meta.get("range", (None, None))
    values = value if isinstance(value, list) else [value]
    for v in values:
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            if math.isnan(v) and key.endswith("prescribed_spin_rad_s"):
                continue
            if not math.isfinite(v) or (lo is not None and v < lo) or (hi is not None and v > hi):
                raise ParameterError(f"{key} = {v!r} is outside the allowed range [{lo}, {hi}]")


def _build_section(name: str, cls: type, data: Any) -> Any:
    """Build one parameter section from a mapping, rejecting unknown keys."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ParameterError(f"{name} must be a mapping of keys to values, got {data!r}")
    known = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ParameterError(f"unknown key {name}.{unknown[0]} (allowed: {', '.join(sorted(known))})")
    values = {}
    for fname, f in known.items():
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        value = _coerce(f"{name}.{fname}", data[fname], default) if fname in data else default
        _check(f"{name}.{fname}", value, f.metadata)
        values[fname] = value
    return cls(**values)


def params_from_dict(data: dict) -> ModelParams:
    """Build and validate :class:`ModelParams` from a nested mapping."""
    if not isinstance(data, dict):
        raise ParameterError(f"a parameter file must hold a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_SECTION_TYPES) - {"name"})
    if unknown:
        raise ParameterError(f"unknown key {unknown[0]} (allowed: name, {', '.join(_SECTION_TYPES)})")
    sections = {name: _build_section(name, cls, data.get(name)) for name, cls in _SECTION_TYPES.items()}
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
            out[f"{name}.{f.name}"] = f.metadata.get("source", "")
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
            source = f.metadata.get("source", "")
            comment = f"  # {source}" if source else ""
            lines.append(f"  {f.name}: {_yaml_scalar(getattr(section, f.name))}{comment}")
    return "\n".join(lines) + "\n"
