"""Rayleigh–Ritz model of the piezo stator (thesis 5.3–5.48).

The stator is an annular Kirchhoff plate (5.13): a metal substrate with a PZT ring bonded
underneath, clamped at the hub (r = r_i) and free at the rim. The two degenerate modes
Φ_A = R(r) sin nθ and Φ_B = R(r) cos nθ (3.2) share one radial shape R(r), found as the
lowest Rayleigh–Ritz eigenvector of a clamped-free polynomial basis. From it follow the
modal mass M (5.27), stiffness K (5.36), electromechanical coupling Y (5.35) and the
capacitance C_p (5.41) of each electrode phase. Phase A's electrode covers θ ∈ [0, π) with
polarisation sign(sin nθ), phase B covers θ ∈ [π, 2π) with sign(cos nθ): each phase drives
only its own mode.

The teeth (:class:`TeethParams`) are machined from the substrate and ride on its top face.
They add no stiffness (slotted, they bend with the plate but carry no hoop stress) but
their kinetic energy enters the mass matrix: every point of a tooth at height z above the
neutral plane follows the plate's Kirchhoff kinematics through the tooth's height,
u_z = w, u_r = −z·∂w/∂r, u_θ = −z·∂w/∂θ/r, i.e. each tooth moves as a rigid body that
translates with the plate's surface and turns with its slope. Integrated over the tooth's
height h_t from the top face z_top, the in-plane part weighs h_t·(z_c² + h_t²/12) with the
centroid z_c = z_top + h_t/2: the centroid's tangential and radial motion and the tooth's
rotary inertia. Over the N teeth the angular integral of sin² nθ (and cos² nθ) is the
span fraction times π exactly unless N divides 2n, so both modes stay degenerate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from trum_ros.model.materials import piezo_e_form
from trum_ros.model.params import StatorParams, TeethParams

_QUADRATURE_POINTS = 400


@dataclass(frozen=True)
class StatorModel:
    """Modal data of one stator (identical for the A and B modes).

    Attributes
    ----------
    n : nodal diameters of the travelling mode.
    modal_mass_kg, modal_stiffness_N_m, modal_damping_N_s_m : M, K, C per mode.
    coupling_N_V : Y, modal force per volt (5.35).
    capacitance_F : C_p per phase (5.41).
    frequency_Hz : sqrt(K/M)/2π.
    neutral_to_top_m : distance from the plate's neutral plane up to the substrate's top face.
    radial_coefficients : Ritz coefficients of R(r), normalised to R(r_o) = 1.
    teeth_modal_mass_kg : the teeth's share of ``modal_mass_kg`` (0: massless teeth).
    """

    n: int
    modal_mass_kg: float
    modal_stiffness_N_m: float
    modal_damping_N_s_m: float
    coupling_N_V: float
    capacitance_F: float
    neutral_to_top_m: float
    radial_coefficients: np.ndarray
    inner_radius_m: float
    outer_radius_m: float
    rim_slope_per_m: float = math.nan
    teeth_modal_mass_kg: float = 0.0

    @property
    def frequency_Hz(self) -> float:
        return math.sqrt(self.modal_stiffness_N_m / self.modal_mass_kg) / (2 * math.pi)

    def shape(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Radial shape R(r) and its slope R'(r), normalised to R(r_o) = 1."""
        r = np.asarray(r, dtype=float)
        if self.radial_coefficients.size == 0:
            # Modal data given directly: linear rim shape with the given slope.
            slope = self.rim_slope_per_m
            return 1.0 + slope * (r - self.outer_radius_m), np.full_like(r, slope)
        phi, dphi, _ = _basis(r, self.inner_radius_m, self.outer_radius_m, self.radial_coefficients.size)
        return phi @ self.radial_coefficients, dphi @ self.radial_coefficients


def _basis(r: np.ndarray, ri: float, ro: float, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clamped-at-hub basis s²·P_j(2s − 1), s = (r − r_i)/(r_o − r_i), with r-derivatives.

    The factor s² makes every function and its slope vanish at the hub; the shifted
    Legendre polynomials keep the Ritz matrices well conditioned for large bases.
    """
    L = ro - ri
    s = (r - ri) / L
    x = 2 * s - 1
    leg = np.polynomial.legendre
    eye = np.eye(size)
    P = np.stack([leg.legval(x, eye[j]) for j in range(size)], axis=1)
    dP = np.stack([leg.legval(x, leg.legder(eye[j])) for j in range(size)], axis=1) * 2
    d2P = np.stack([leg.legval(x, leg.legder(eye[j], 2)) for j in range(size)], axis=1) * 4
    s = s[:, None]
    phi = s ** 2 * P
    dphi = (2 * s * P + s ** 2 * dP) / L
    d2phi = (2 * P + 4 * s * dP + s ** 2 * d2P) / L ** 2
    return phi, dphi, d2phi


def _layup(p: StatorParams):
    """Plane-stress stiffnesses and the neutral plane of the two-layer plate."""
    pz = piezo_e_form(p.piezo_c11_Pa, p.piezo_c12_Pa, p.piezo_c13_Pa, p.piezo_c33_Pa, p.piezo_c44_Pa,
                      p.piezo_d31_C_N, p.piezo_d33_C_N, p.piezo_d15_C_N,
                      p.piezo_eps11_rel, p.piezo_eps33_rel)
    E, nu = p.substrate_youngs_modulus_Pa, p.substrate_poisson_ratio
    qs11, qs12 = E / (1 - nu ** 2), nu * E / (1 - nu ** 2)
    hp, hs = p.piezo_thickness_m, p.substrate_thickness_m
    # z from the bottom of the PZT: PZT in [0, hp], substrate in [hp, hp + hs].
    z_n = (pz.q11_Pa * hp ** 2 / 2 + qs11 * ((hp + hs) ** 2 - hp ** 2) / 2) / (pz.q11_Pa * hp + qs11 * hs)

    def moment2(a: float, b: float) -> float:
        return ((b - z_n) ** 3 - (a - z_n) ** 3) / 3

    D11 = pz.q11_Pa * moment2(0, hp) + qs11 * moment2(hp, hp + hs)
    D12 = pz.q12_Pa * moment2(0, hp) + qs12 * moment2(hp, hp + hs)
    rho_h = p.piezo_density_kg_m3 * hp + p.substrate_density_kg_m3 * hs
    piezo_mid_offset = hp / 2 - z_n
    top_offset = hp + hs - z_n
    return pz, D11, D12, rho_h, piezo_mid_offset, top_offset


def _teeth_mass_matrix(teeth: TeethParams, density_kg_m3: float, top_offset_m: float, n: int, ri: float,
                       ro: float, size: int) -> np.ndarray:
    """Ritz mass matrix of the teeth riding on the top face (module docstring): vertical
    translation plus the in-plane motion and rotary inertia of each tooth."""
    x, w = np.polynomial.legendre.leggauss(_QUADRATURE_POINTS)
    r = teeth.inner_radius_m + (x + 1) * (teeth.outer_radius_m - teeth.inner_radius_m) / 2
    w = w * (teeth.outer_radius_m - teeth.inner_radius_m) / 2
    phi, dphi, _ = _basis(r, ri, ro, size)
    h = teeth.height_m
    centroid = top_offset_m + h / 2
    in_plane = h * (centroid ** 2 + h ** 2 / 12)          # ∫ z² dz over the tooth's height
    wr = (w * r * math.pi * teeth.span_fraction)[:, None]  # ∫ sin² nθ over the teeth
    tangential = n * phi / r[:, None]                      # ∂Φ/∂θ/r, up to cos nθ
    return density_kg_m3 * (h * phi.T @ (wr * phi) + in_plane * (dphi.T @ (wr * dphi)
                                                                 + tangential.T @ (wr * tangential)))


def build_stator(p: StatorParams, teeth: TeethParams | None = None) -> StatorModel:
    """Compute the modal model of the stator from geometry and materials (or take it as given).

    ``teeth`` adds the teeth's inertia to the mass matrix (substrate density); None leaves
    them massless, as the thesis assumes (section 5.3).
    """
    n = p.nodal_diameters
    damping = lambda m, k: math.sqrt(k * m) / p.quality_factor  # c = 2ζ√(km), ζ = 1/(2Q)
    pz, D11, D12, rho_h, piezo_mid, top = _layup(p)
    if p.modal_frequency_Hz > 0:
        m = p.modal_mass_kg
        k = m * (2 * math.pi * p.modal_frequency_Hz) ** 2
        return StatorModel(n, m, k, damping(m, k), p.coupling_N_V, p.capacitance_F, top,
                           np.zeros(0), p.inner_radius_m, p.outer_radius_m, p.rim_slope_per_m)
    ri, ro = p.inner_radius_m, p.outer_radius_m
    D66 = 0.5 * (D11 - D12)
    x, w = np.polynomial.legendre.leggauss(_QUADRATURE_POINTS)
    r = ri + (x + 1) * (ro - ri) / 2
    w = w * (ro - ri) / 2
    phi, dphi, d2phi = _basis(r, ri, ro, p.radial_basis_size)
    kr = d2phi                                        # −κ_r
    kt = dphi / r[:, None] - n ** 2 * phi / r[:, None] ** 2   # −κ_θ
    tw = n * (dphi / r[:, None] - phi / r[:, None] ** 2)      # twist ∂(w_θ/r)/∂r
    wr = (w * r * math.pi)[:, None]                   # ∫ sin² nθ dθ = π
    K = (D11 * (kr.T @ (wr * kr) + kt.T @ (wr * kt)) + D12 * (kr.T @ (wr * kt) + kt.T @ (wr * kr))
         + 4 * D66 * tw.T @ (wr * tw))
    M_plate = rho_h * phi.T @ (wr * phi)
    M_teeth = (np.zeros_like(M_plate) if teeth is None else
               _teeth_mass_matrix(teeth, p.substrate_density_kg_m3, top, n, ri, ro, p.radial_basis_size))
    M = M_plate + M_teeth
    eigvals, eigvecs = eigh(K, M)
    a = eigvecs[:, 0]
    a = a / (_basis(np.array([ro]), ri, ro, p.radial_basis_size)[0][0] @ a)   # R(r_o) = 1
    m = float(a @ M @ a)
    k = float(a @ K @ a)
    # Coupling (5.35): Y = e31_eff · z̄_p · ∫_electrode p(θ) ∇²Φ dA; ∫_0^π sign(sin nθ) sin nθ dθ = 2.
    laplacian_R = (d2phi + dphi / r[:, None] - n ** 2 * phi / r[:, None] ** 2) @ a
    Y = pz.e31_eff_C_m2 * piezo_mid * 2.0 * float(np.sum(w * r * laplacian_R))
    Cp = pz.eps33_eff_F_m * (math.pi * (ro ** 2 - ri ** 2) / 2) / p.piezo_thickness_m
    return StatorModel(n, m, k, damping(m, k), Y, Cp, top, a, ri, ro, teeth_modal_mass_kg=float(a @ M_teeth @ a))


def tooth_tip_offset_m(stator: StatorModel, teeth: TeethParams) -> float:
    """Distance Z_S from the neutral plane to the tooth tips (the lever arm of (5.51))."""
    return stator.neutral_to_top_m + teeth.height_m


def crest_speed_m_s(stator: StatorModel, teeth: TeethParams, amplitude_m: float, radius_m: float,
                    frequency_Hz: float) -> float:
    """Peak tangential speed of a tooth tip in a pure travelling wave (3.6): ω·n·Z·R(r)·ŵ/r."""
    R, _ = stator.shape(np.array([radius_m]))
    return 2 * math.pi * frequency_Hz * stator.n * tooth_tip_offset_m(stator, teeth) * abs(R[0]) * amplitude_m / radius_m
