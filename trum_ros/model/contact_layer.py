"""numba kernel of one contact node against the rotor face, shared by both integrators.

The closest point on the rotor's surface of revolution by Newton's method (the converged
form of the line search 5.94–5.100), the normal gap (5.86), the layer's pressure
k_R·δ + c_V·δ̇ clipped at zero (5.63) and regularised Coulomb friction along the tangential
slip (5.101; its direction gives the friction angle of 5.75–5.77).
"""

from __future__ import annotations

import math

from numba import njit

from trum_ros.model.layout import (
    P_CONE, P_CURV, P_C_CONTACT, P_H_COM, P_K_CONTACT, P_MU, P_RHO_REF, P_SLIP_REG,
)

#: Newton steps to the closest point on a curved face (the NumPy reference takes as many)
NEWTON_ITERATIONS = 4


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def node_contact(qx, qy, qz, vs0, vs1, vs2, dA, Rm, V0, V1, V2, w0, w1, w2, P, curved):
    """Contact of one stator node with the rotor face.

    Parameters are the node in the rotor body frame (q), its velocity in the stator frame
    (vs), its area weight, the rotor's rotation matrix ``Rm`` (row-major 9-tuple),
    centre-of-mass velocity and angular velocity (stator frame). Returns ``(touching,
    fx, fy, fz, l0, l1, l2, elastic, d_visc, d_fric, n0, n1, n2, k_normal, c_slip)``: the
    force on the stator node, the lever arm from the rotor's centre of mass to the contact
    point, the elastic energy of the layer there, the viscous and friction dissipation
    rates, the contact normal (stator frame), the normal stiffness k_R·dA where the layer
    pushes (0 elsewhere) and the friction force per unit slip speed (the linearisation the
    averaged model's implicit step uses; the resolved kernel ignores them).
    """
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    h = P[P_H_COM]
    if curved:
        cone, rho_ref, curv = P[P_CONE], P[P_RHO_REF], P[P_CURV]
        rho = math.sqrt(qx * qx + qy * qy)
        s = rho - rho_ref
        if qz <= -h + cone * s + curv * s * s:
            return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0  # below the face
        # closest point on the meridian profile z = f(ρ): Newton on the distance
        rs = rho
        for _ in range(NEWTON_ITERATIONS):
            s = rs - rho_ref
            fs = -h + cone * s + curv * s * s
            fp = cone + 2.0 * curv * s
            rs -= ((rs - rho) + (fs - qz) * fp) / (1.0 + fp * fp + (fs - qz) * 2.0 * curv)
        s = rs - rho_ref
        fs = -h + cone * s + curv * s * s
        fp = cone + 2.0 * curv * s
        if rho > 0.0:
            erx, ery = qx / rho, qy / rho
        else:
            erx, ery = 1.0, 0.0
        inv = 1.0 / math.sqrt(1.0 + fp * fp)
        xs0, xs1, xs2 = rs * erx, rs * ery, fs
        nb0, nb1, nb2 = fp * erx * inv, fp * ery * inv, -inv
        delta = -((qx - xs0) * nb0 + (qy - xs1) * nb1 + (qz - xs2) * nb2)
    else:
        # flat face: the closest point lies straight above the node
        xs0, xs1, xs2 = qx, qy, -h
        nb0, nb1, nb2 = 0.0, 0.0, -1.0
        delta = qz + h
    if delta <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # to the stator frame: contact normal and lever arm from the centre of mass
    n0 = R00 * nb0 + R01 * nb1 + R02 * nb2
    n1 = R10 * nb0 + R11 * nb1 + R12 * nb2
    n2 = R20 * nb0 + R21 * nb1 + R22 * nb2
    l0 = R00 * xs0 + R01 * xs1 + R02 * xs2
    l1 = R10 * xs0 + R11 * xs1 + R12 * xs2
    l2 = R20 * xs0 + R21 * xs1 + R22 * xs2
    vx = V0 + w1 * l2 - w2 * l1 - vs0
    vy = V1 + w2 * l0 - w0 * l2 - vs1
    vz = V2 + w0 * l1 - w1 * l0 - vs2
    ddot = vx * n0 + vy * n1 + vz * n2
    kc = P[P_K_CONTACT]
    p = kc * delta + P[P_C_CONTACT] * ddot
    elastic = 0.5 * kc * delta * delta * dA
    if p <= 0.0:
        return 1.0, 0.0, 0.0, 0.0, l0, l1, l2, elastic, -kc * delta * ddot * dA, 0.0, n0, n1, n2, 0.0, 0.0
    tx, ty, tz = vx - ddot * n0, vy - ddot * n1, vz - ddot * n2
    slip2 = tx * tx + ty * ty + tz * tz
    fn = p * dA
    ff = P[P_MU] * fn / math.sqrt(slip2 + P[P_SLIP_REG] ** 2)
    return (1.0, fn * n0 + ff * tx, fn * n1 + ff * ty, fn * n2 + ff * tz, l0, l1, l2, elastic,
            (p - kc * delta) * ddot * dA, ff * slip2, n0, n1, n2, kc * dA, ff)
