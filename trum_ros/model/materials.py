"""Material data and the d-form to e-form conversion of the piezoceramic (thesis 5.10–5.11).

Table 4.2 gives PIC181 in the strain-charge (d) form; the Rayleigh–Ritz model uses the
stress-charge (e) form: ``e = d·c^E`` and ``eps^S = eps^T − d·c^E·dᵀ``. For a thin layer
with free faces (plane stress, T3 = 0) the effective in-plane coupling and permittivity
follow by eliminating S3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EPSILON_0_F_m = 8.8541878128e-12


@dataclass(frozen=True)
class PiezoEForm:
    """Plane-stress constants of a transversely isotropic piezo layer poled along z.

    Attributes
    ----------
    q11_Pa, q12_Pa : reduced in-plane stiffnesses c11 − c13²/c33 and c12 − c13²/c33.
    e31_eff_C_m2 : effective coupling e31 − c13·e33/c33.
    eps33_eff_F_m : effective permittivity eps33^S + e33²/c33.
    e_C_m2 : full 3×6 e matrix (Voigt).
    eps_S_F_m : full 3×3 clamped permittivity.
    """

    q11_Pa: float
    q12_Pa: float
    e31_eff_C_m2: float
    eps33_eff_F_m: float
    e_C_m2: np.ndarray
    eps_S_F_m: np.ndarray


def stiffness_matrix_Pa(c11: float, c12: float, c13: float, c33: float, c44: float) -> np.ndarray:
    """Voigt 6×6 stiffness of a transversely isotropic material (5.11), c66 = (c11 − c12)/2."""
    c = np.zeros((6, 6))
    c[0, 0] = c[1, 1] = c11
    c[0, 1] = c[1, 0] = c12
    c[0, 2] = c[2, 0] = c[1, 2] = c[2, 1] = c13
    c[2, 2] = c33
    c[3, 3] = c[4, 4] = c44
    c[5, 5] = 0.5 * (c11 - c12)
    return c


def piezo_e_form(c11: float, c12: float, c13: float, c33: float, c44: float,
                 d31: float, d33: float, d15: float,
                 eps11_rel: float, eps33_rel: float) -> PiezoEForm:
    """Convert d-form data (Table 4.2) to the e-form of (5.10) and plane-stress constants.

    Parameters
    ----------
    c11, c12, c13, c33, c44 : stiffness at constant field, Pa.
    d31, d33, d15 : strain coefficients, C/N.
    eps11_rel, eps33_rel : relative permittivity at constant stress.
    """
    c_E = stiffness_matrix_Pa(c11, c12, c13, c33, c44)
    d = np.zeros((3, 6))
    d[2, 0] = d[2, 1] = d31
    d[2, 2] = d33
    d[0, 4] = d[1, 3] = d15
    eps_T = np.diag([eps11_rel, eps11_rel, eps33_rel]) * EPSILON_0_F_m
    e = d @ c_E
    eps_S = eps_T - d @ c_E @ d.T
    e31, e33 = e[2, 0], e[2, 2]
    return PiezoEForm(
        q11_Pa=c11 - c13 ** 2 / c33,
        q12_Pa=c12 - c13 ** 2 / c33,
        e31_eff_C_m2=e31 - c13 * e33 / c33,
        eps33_eff_F_m=eps_S[2, 2] + e33 ** 2 / c33,
        e_C_m2=e,
        eps_S_F_m=eps_S,
    )
