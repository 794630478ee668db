"""Stator Rayleigh–Ritz model, PZT conversion and the spring resonances of Table 4.6."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import params
from trum_ros.model.materials import piezo_e_form, stiffness_matrix_Pa
from trum_ros.model.spring import SPRING_PRESETS, build_spring, resonance_Hz
from trum_ros.model.stator import build_stator


def test_travelling_mode_lands_on_the_fitted_121_kHz():
    p = params()
    stator = build_stator(p.stator, p.teeth)
    # stator.substrate_thickness_m is fitted to put it 1 % below Table 4.3's 122.5 kHz FEM (133 kHz measured).
    assert stator.frequency_Hz == pytest.approx(121.4e3, rel=2e-3)
    assert stator.n == 4


def test_teeth_mass_lowers_the_mode_by_the_modal_mass_ratio():
    """Same stiffness, more mass: ω²·M stays, so f_teeth/f_massless = √(M_plate/(M_plate + M_teeth))
    with the modal masses of the shape (to second order in the shape's change)."""
    p = params()
    massless = build_stator(p.stator)
    toothed = build_stator(p.stator, p.teeth)
    plate = toothed.modal_mass_kg - toothed.teeth_modal_mass_kg
    assert massless.teeth_modal_mass_kg == 0.0
    assert 0.2 < toothed.teeth_modal_mass_kg / plate < 0.6
    assert toothed.frequency_Hz / massless.frequency_Hz == pytest.approx(
        math.sqrt(plate / toothed.modal_mass_kg), rel=3e-3)
    # the shape hardly changes: the plate's stiffness and modal mass stay within a few per cent
    assert toothed.modal_stiffness_N_m == pytest.approx(massless.modal_stiffness_N_m, rel=0.05)
    assert plate == pytest.approx(massless.modal_mass_kg, rel=0.05)


def test_teeth_modal_mass_is_the_rigid_teeth_kinetic_energy():
    """Each tooth point at height z over the neutral plane moves (−z·∂w/∂r, −z·∂w/∂θ/r, w):
    M_teeth = ρ·span·π·∫ [h_t·R² + ∫z²dz·(R'² + n²R²/r²)] r dr, the in-plane part a large share."""
    p = params()
    teeth = p.teeth
    stator = build_stator(p.stator, teeth)
    r = np.linspace(teeth.inner_radius_m, teeth.outer_radius_m, 20001)
    R, dR = stator.shape(r)
    top = stator.neutral_to_top_m
    z2 = ((top + teeth.height_m) ** 3 - top ** 3) / 3
    weight = p.stator.substrate_density_kg_m3 * teeth.span_fraction * math.pi
    translation = weight * teeth.height_m * np.trapezoid(R ** 2 * r, r)
    in_plane = weight * z2 * np.trapezoid((dR ** 2 + (stator.n * R / r) ** 2) * r, r)
    assert stator.teeth_modal_mass_kg == pytest.approx(translation + in_plane, rel=1e-6)
    assert 0.3 < in_plane / (translation + in_plane) < 0.5


@pytest.mark.parametrize("with_teeth", [False, True])
def test_ritz_basis_converges(with_teeth):
    p = params()
    teeth = p.teeth if with_teeth else None
    coarse = build_stator(dataclasses.replace(p.stator, radial_basis_size=6), teeth).frequency_Hz
    fine = build_stator(dataclasses.replace(p.stator, radial_basis_size=12), teeth).frequency_Hz
    assert coarse >= fine  # Rayleigh–Ritz bounds from above
    assert coarse == pytest.approx(fine, rel=5e-4)  # measured 5e-5; the issue asks < 0.5 %


def test_modal_mass_is_the_kinetic_energy_integral():
    p = params().stator
    stator = build_stator(p)
    r = np.linspace(p.inner_radius_m, p.outer_radius_m, 20001)
    R, _ = stator.shape(r)
    rho_h = p.substrate_density_kg_m3 * p.substrate_thickness_m + p.piezo_density_kg_m3 * p.piezo_thickness_m
    assert stator.shape(np.array([p.outer_radius_m]))[0][0] == pytest.approx(1.0)
    assert stator.modal_mass_kg == pytest.approx(np.trapezoid(rho_h * R ** 2 * r, r) * math.pi, rel=1e-6)


def test_pic181_plane_stress_coupling_equals_d31_over_compliance():
    p = params().stator
    pz = piezo_e_form(p.piezo_c11_Pa, p.piezo_c12_Pa, p.piezo_c13_Pa, p.piezo_c33_Pa, p.piezo_c44_Pa,
                      p.piezo_d31_C_N, p.piezo_d33_C_N, p.piezo_d15_C_N, p.piezo_eps11_rel, p.piezo_eps33_rel)
    s = np.linalg.inv(stiffness_matrix_Pa(p.piezo_c11_Pa, p.piezo_c12_Pa, p.piezo_c13_Pa, p.piezo_c33_Pa,
                                          p.piezo_c44_Pa))
    # thin free layer: T1 = T2 driven, T3 = 0  =>  e31_eff = d31 / (s11 + s12)
    assert pz.e31_eff_C_m2 == pytest.approx(p.piezo_d31_C_N / (s[0, 0] + s[0, 1]), rel=1e-9)
    assert pz.q11_Pa == pytest.approx(s[0, 0] / (s[0, 0] ** 2 - s[0, 1] ** 2), rel=1e-9)
    # clamped permittivity is below the free one, and positive
    assert 0 < pz.eps_S_F_m[2, 2] < p.piezo_eps33_rel * 8.854e-12


def test_drive_amplitude_at_resonance_is_microns():
    p = params()
    stator = build_stator(p.stator, p.teeth)
    static = abs(stator.coupling_N_V) * p.drive.amplitude_A_V / stator.modal_stiffness_N_m
    resonant = static * p.stator.quality_factor
    # Y·V·Q/k of the default stator with the teeth's inertia: 1.76 µm (the thesis's 100 V
    # drive makes microns)
    assert resonant == pytest.approx(1.76e-6, rel=0.02)


@pytest.mark.parametrize("preset, radial_Hz, angular_Hz", [("cylinder", 330.0, 87.0), ("pull", 1031.0, 34.0)])
def test_table_4_6_radial_and_angular_columns(preset, radial_Hz, angular_Hz):
    axial, radial, angular = SPRING_PRESETS[preset]
    # 3 g and 600 g·mm² (section 4.4)
    assert resonance_Hz(radial, 3e-3) == pytest.approx(radial_Hz, rel=0.02)
    assert resonance_Hz(angular, 600e-9) == pytest.approx(angular_Hz, rel=0.02)


@pytest.mark.parametrize("preset, table_axial_Hz", [("cylinder", 162.0), ("pull", 33.0)])
def test_table_4_6_axial_column_does_not_follow_from_table_4_5(preset, table_axial_Hz):
    """Documented, not fitted: √(k_z/3 g)/2π is 230 Hz and 186 Hz, not 162 Hz and 33 Hz."""
    axial = SPRING_PRESETS[preset][0]
    assert abs(resonance_Hz(axial, 3e-3) / table_axial_Hz - 1) > 0.25


def test_spring_explicit_values_override_preset():
    p = params("hdd_pull_spring", "spring.radial_stiffness_N_m=5000")
    spring = build_spring(p.spring, p.rotor)
    assert spring.radial_stiffness_N_m == 5000 and spring.axial_stiffness_N_m == SPRING_PRESETS["pull"][0]
    assert spring.radial_damping_N_s_m == pytest.approx(2 * p.spring.damping_ratio * math.sqrt(5000 * 3e-3))


def test_modal_data_can_be_given_directly():
    p = params("hdd_pull_spring", "stator.modal_frequency_Hz=60000", "stator.modal_mass_kg=0.002",
               "stator.coupling_N_V=0.05", "stator.capacitance_F=2e-9", "stator.rim_slope_per_m=100").stator
    stator = build_stator(p)
    assert stator.frequency_Hz == pytest.approx(60000.0)
    assert stator.coupling_N_V == 0.05 and stator.capacitance_F == 2e-9
    R, dR = stator.shape(np.array([p.outer_radius_m, p.outer_radius_m - 1e-3]))
    np.testing.assert_allclose(R, [1.0, 0.9])
    np.testing.assert_allclose(dR, 100.0)
