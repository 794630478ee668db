"""Preload spring: presets from thesis Table 4.5 and the resonances of Table 4.6.

The radial and angular columns of Table 4.6 follow from Table 4.5 with the HDD actuator's
3 g and 600 g·mm² (section 4.4) as f = √(k/m)/2π. The axial column does not: √(k_z/m)/2π
gives 230 Hz (cylinder) and 186 Hz (pull) where the table lists 162 Hz and 33 Hz, so the
table's axial values must come from another (unstated) mass or stiffness. This model uses
the Table 4.5 stiffness and does not fit the axial column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trum_ros.model.params import RotorParams, SpringParams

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
        raise ValueError("spring.preset = custom needs axial_stiffness_N_m, radial_stiffness_N_m and "
                         "angular_stiffness_Nm_rad to be given (>= 0)")
    kz, kr, ka = values
    zeta = spring.damping_ratio
    return SpringModel(kz, kr, ka,
                       2 * zeta * math.sqrt(kz * rotor.mass_kg),
                       2 * zeta * math.sqrt(kr * rotor.mass_kg),
                       2 * zeta * math.sqrt(ka * rotor.inertia_tilt_kg_m2),
                       spring.preload_N)
