"""Stator Rayleigh–Ritz model, PZT conversion and the spring resonances of Table 4.6."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import params
from trum_ros.model.materials import piezo_e_form, stiffness_matrix_Pa
from trum_ros.model.spring import SPRING_PRESETS, build_spring, resonance_Hz
from trum_ros.model.stator import build_stator


def test_travelling_mode_computes_near_120_kHz():
    stator = build_stator(params().stator)
    # Table 4.3: (0,4) at 122.5 kHz (FEM) and 133 kHz (measured); the value is computed, not typed in.
    assert 110e3 < stator.frequency_Hz < 135e3
    assert stator.n == 4


def test_mode_order_and_spacing_match_table_4_3():
    p = params().stator
    f = {n: build_stator(dataclasses.replace(p, nodal_diameters=n)).frequency_Hz for n in (3, 4)}
    # Table 4.3: (0,3) 74 kHz / (0,4) 122.5 kHz FEM = 0.60; 81/133 measured = 0.61.
    assert f[3] < f[4]
    assert f[3] / f[4] == pytest.approx(0.60, rel=0.1)


def test_ritz_basis_converges():
    p = params().stator
    coarse = build_stator(dataclasses.replace(p, radial_basis_size=6)).frequency_Hz
    fine = build_stator(dataclasses.replace(p, radial_basis_size=12)).frequency_Hz
    assert coarse >= fine  # Rayleigh–Ritz bounds from above
    assert coarse == pytest.approx(fine, rel=1e-3)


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
    stator = build_stator(p.stator)
    static = abs(stator.coupling_N_V) * p.drive.amplitude_A_V / stator.modal_stiffness_N_m
    resonant = static * p.stator.quality_factor
    # Y·V·Q/k of the default stator: 2.72 µm (the thesis's 100 V drive makes microns)
    assert resonant == pytest.approx(2.72e-6, rel=0.02)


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
