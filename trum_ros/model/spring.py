"""Preload spring: presets from thesis Table 4.5 and the resonances of Table 4.6.

The radial and angular columns of Table 4.6 follow from Table 4.5 with the HDD actuator's
3 g and 600 g·mm² (section 4.4) as f = √(k/m)/2π. The axial column does not: √(k_z/m)/2π
gives 230 Hz (cylinder) and 186 Hz (pull) where the table lists 162 Hz and 33 Hz, so the
table's axial values must come from another (unstated) mass or stiffness. This model uses
the Table 4.5 stiffness and does not fit the axial column.

An optional bearing pair on the rotor's axis (:class:`SupportParams`) acts in parallel with
the spring: :func:`with_bearing` adds its radial and tilt stiffness and damping to the
spring's, so every integrator and the NumPy reference carry it. The bearing sits on the
rotor's axis (the spring's anchor, offset by a radial misalignment) at the centre of mass.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from trum_ros.model.parameter import ParameterError
from trum_ros.model.params import RotorParams, SpringParams, SupportParams

#: Table 4.5: axial N/m, radial N/m, angular N·m/rad.
SPRING_PRESETS: dict[str, tuple[float, float, float]] = {
    "cylinder": (6.241e3, 12.71e3, 0.17739),
    "pull": (4.1e3, 126e3, 0.02725),
}


@dataclass(frozen=True)
class SpringModel:
    """Resolved spring stiffness and damping coefficients."""

    axial_stiffness_N_m: float
    radial_stiffness_N_m: float
    angular_stiffness_Nm_rad: float
    axial_damping_N_s_m: float
    radial_damping_N_s_m: float
    angular_damping_Nm_s_rad: float
    preload_N: float


def resonance_Hz(stiffness: float, inertia: float) -> float:
    """Undamped natural frequency √(k/m)/2π of one spring mode."""
    return math.sqrt(stiffness / inertia) / (2 * math.pi)


def build_spring(spring: SpringParams, rotor: RotorParams) -> SpringModel:
    """Stiffness from the preset (overridden by explicit values ≥ 0) and modal damping."""
    preset = SPRING_PRESETS.get(spring.preset, (math.nan, math.nan, math.nan))
    values = [explicit if explicit >= 0 else default for explicit, default in zip(
        (spring.axial_stiffness_N_m, spring.radial_stiffness_N_m, spring.angular_stiffness_Nm_rad), preset)]
    if any(math.isnan(v) for v in values):
        raise ParameterError("spring.preset = custom needs spring.axial_stiffness_N_m, spring.radial_stiffness_N_m "
                             "and spring.angular_stiffness_Nm_rad given (>= 0)")
    kz, kr, ka = values
    zeta = spring.damping_ratio
    return SpringModel(kz, kr, ka,
                       2 * zeta * math.sqrt(kz * rotor.mass_kg),
                       2 * zeta * math.sqrt(kr * rotor.mass_kg),
                       2 * zeta * math.sqrt(ka * rotor.inertia_tilt_kg_m2),
                       spring.preload_N)


def with_bearing(spring: SpringModel, support: SupportParams, rotor: RotorParams) -> SpringModel:
    """The spring and the bearing pair in parallel: stiffness and damping add (radial and tilt)."""
    kr, ka, zeta = support.bearing_radial_stiffness_N_m, support.bearing_tilt_stiffness_Nm_rad, support.bearing_damping_ratio
    return dataclasses.replace(
        spring,
        radial_stiffness_N_m=spring.radial_stiffness_N_m + kr,
        angular_stiffness_Nm_rad=spring.angular_stiffness_Nm_rad + ka,
        radial_damping_N_s_m=spring.radial_damping_N_s_m + 2 * zeta * math.sqrt(kr * rotor.mass_kg),
        angular_damping_Nm_s_rad=spring.angular_damping_Nm_s_rad + 2 * zeta * math.sqrt(ka * rotor.inertia_tilt_kg_m2))
