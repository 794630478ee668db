"""numba kernel of the resolved model: right-hand side and fixed-step RK4 integrator.

One right-hand-side evaluation walks every contact node (thesis 5.5.3): tooth-tip
kinematics (5.51–5.52), the node in the rotor body frame (5.62), a cheap vertical
pre-check, then the closest point on the rotor's surface of revolution by Newton's method
(the converged form of the line search 5.94–5.100), the normal gap (5.86), pressure
k_R·δ + c_V·δ̇ clipped at zero (5.63), regularised Coulomb friction along the tangential
slip (5.101; its direction gives the friction angle of 5.75–5.77), the modal forces as the
virtual work of the node forces (5.80–5.82) and the force and moment on the rotor
(5.120–5.125), action equal to reaction. The rotor follows Newton (5.103–5.106) and Euler's
equations in the body frame with their gyroscopic terms (5.114–5.116); the spring acts as
in (5.128–5.133). ``trum_ros.model.reference`` holds the same equations in plain NumPy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.layout import (
    A_CONTACTS, A_ELASTIC, A_FORCE, A_HOLD_TORQUE, A_MOMENT, A_QMODAL, N_AUX, N_STATE,
    P_BIAS_X, P_BIAS_Y, P_C_CONTACT, P_CA, P_CLEARANCE, P_CONE, P_COUPLING, P_CR, P_CURV, P_CZ,
    P_FACE_FLOOR, P_NODE_BLOCK,
    P_FORCE_X, P_FORCE_Y, P_H_COM, P_HOLD_SPIN, P_I_AXIAL, P_I_TILT, P_K_CONTACT, P_KA, P_KR, P_KZ,
    P_LOAD_TZ, P_MASS, P_MISALIGN, P_MODAL_C, P_MODAL_K, P_MODAL_M, P_MU, P_OMEGA, P_PHI,
    P_PRELOAD, P_RHO_REF, P_SLIP_REG, P_VA, P_VB,
    S_ANG, S_D_CONTACT, S_D_FRICTION, S_D_MODAL, S_D_SPRING, S_E_DRIVE, S_OMB, S_PHASE, S_POS, S_VEL,
    S_W_LOAD, S_XI, S_XID,
)

_NEWTON_ITERATIONS = 4


@njit(cache=True, nogil=True)
def rotor_pose(y):
    """Rotation R = Rx(a)·Ry(b)·Rz(c) (row-major 9-tuple) and the stator-frame angular velocity."""
    a, b, c = y[S_ANG], y[S_ANG + 1], y[S_ANG + 2]
    return rotor_pose_of(y, math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c))


@njit(nogil=True, inline="always")
def rotor_pose_of(y, ca, sa, cb, sb, cc, sc):
    """:func:`rotor_pose` from the cosines and sines of the angles a, b, c (for callers
    that need them too)."""
    R00, R01, R02 = cb * cc, -cb * sc, sb
    R10, R11, R12 = ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb
    R20, R21, R22 = sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb
    wb0, wb1, wb2 = y[S_OMB], y[S_OMB + 1], y[S_OMB + 2]
    w0 = R00 * wb0 + R01 * wb1 + R02 * wb2
    w1 = R10 * wb0 + R11 * wb1 + R12 * wb2
    w2 = R20 * wb0 + R21 * wb1 + R22 * wb2
    return (R00, R01, R02, R10, R11, R12, R20, R21, R22), w0, w1, w2


@njit(cache=True, nogil=True, error_model="numpy")
def rotor_rates(y, P, F0, F1, F2, M0, M1, M2, dy):
    """Rotor and spring: Newton (5.103–5.106), Euler (5.114–5.116), spring (5.131–5.133).

    Takes the contact force and moment on the rotor (stator frame, about the centre of
    mass), writes the rotor's state rates, spring dissipation and load power into ``dy``
    and returns the body-z torque that holds a prescribed spin (0 for a free rotor).
    """
    Rm, w0, w1, w2 = rotor_pose(y)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    X0, X1, X2 = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    V0, V1, V2 = y[S_VEL], y[S_VEL + 1], y[S_VEL + 2]
    a, b = y[S_ANG], y[S_ANG + 1]
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    wb0, wb1, wb2 = y[S_OMB], y[S_OMB + 1], y[S_OMB + 2]
    h = P[P_H_COM]
    # spring: preload, axial free play, radial and tilt stiffness
    dz = X2 - h
    half_play = 0.5 * P[P_CLEARANCE]
    dz_eff = dz - half_play if dz > half_play else (dz + half_play if dz < -half_play else 0.0)
    mass = P[P_MASS]
    Fx = F0 - P[P_KR] * (X0 - P[P_MISALIGN]) - P[P_CR] * V0 + P[P_FORCE_X]
    Fy = F1 - P[P_KR] * X1 - P[P_CR] * V1 + P[P_FORCE_Y]
    Fz = F2 - P[P_PRELOAD] - P[P_KZ] * dz_eff - P[P_CZ] * V2
    dy[S_POS] = V0
    dy[S_POS + 1] = V1
    dy[S_POS + 2] = V2
    dy[S_VEL] = Fx / mass
    dy[S_VEL + 1] = Fy / mass
    dy[S_VEL + 2] = Fz / mass

    # angle rates from ω = E(a, b)·(ȧ, ḃ, ċ)
    bdot = ca * w1 + sa * w2
    cdot = (-sa * w1 + ca * w2) / cb
    adot = w0 - sb * cdot
    dy[S_ANG] = adot
    dy[S_ANG + 1] = bdot
    dy[S_ANG + 2] = cdot
    # tilt spring as generalised forces on (a, b), mapped to a moment: M = E^-T Q
    Qa = -P[P_KA] * a - P[P_CA] * adot
    Qb = -P[P_KA] * b - P[P_CA] * bdot
    Ms0 = Qa
    Ms1 = ca * Qb + sa * sb * Qa / cb
    Ms2 = sa * Qb - ca * sb * Qa / cb
    Me0, Me1, Me2 = P[P_BIAS_X], P[P_BIAS_Y], P[P_LOAD_TZ]
    Mt0 = M0 + Ms0 + Me0
    Mt1 = M1 + Ms1 + Me1
    Mt2 = M2 + Ms2 + Me2
    Mb0 = R00 * Mt0 + R10 * Mt1 + R20 * Mt2
    Mb1 = R01 * Mt0 + R11 * Mt1 + R21 * Mt2
    Mb2 = R02 * Mt0 + R12 * Mt1 + R22 * Mt2
    It, Ia = P[P_I_TILT], P[P_I_AXIAL]
    # Euler's equations (5.114–5.116)
    dy[S_OMB] = (Mb0 + (It - Ia) * wb1 * wb2) / It
    dy[S_OMB + 1] = (Mb1 + (Ia - It) * wb2 * wb0) / It
    hold = 0.0
    if P[P_HOLD_SPIN] != 0.0:
        hold = -Mb2
        dy[S_OMB + 2] = 0.0
    else:
        dy[S_OMB + 2] = Mb2 / Ia
    dy[S_D_SPRING] = (P[P_CR] * (V0 * V0 + V1 * V1) + P[P_CZ] * V2 * V2
                      + P[P_CA] * (adot * adot + bdot * bdot))
    dy[S_W_LOAD] = (P[P_FORCE_X] * V0 + P[P_FORCE_Y] * V1 + Me0 * w0 + Me1 * w1 + Me2 * w2
                    + hold * wb2)

    return hold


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
        for _ in range(_NEWTON_ITERATIONS):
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


# fastmath "contract" only: a·b + c may fuse into one FMA (one rounding fewer); no reordering
# of sums, so the perfect motor's symmetric cancellations stay at rounding level.
@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def rhs(y, P, nodes, dy, aux):
    """Evaluate dy/dt into ``dy`` and the contact resultants into ``aux``."""
    xa, xb = y[S_XI], y[S_XI + 1]
    xad, xbd = y[S_XID], y[S_XID + 1]
    X0, X1, X2 = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    V0, V1, V2 = y[S_VEL], y[S_VEL + 1], y[S_VEL + 2]
    psi = y[S_PHASE]
    Rm, w0, w1, w2 = rotor_pose(y)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm

    curved = P[P_CONE] != 0.0 or P[P_CURV] != 0.0

    F0 = F1 = F2 = 0.0
    M0 = M1 = M2 = 0.0
    QA = QB = 0.0
    d_fric = d_visc = elastic = 0.0
    contacts = 0.0
    radius, cos_t, sin_t = nodes[0], nodes[1], nodes[2]
    sin_n, cos_n, shape, lever_r, lever_t, area, rise = (nodes[3], nodes[4], nodes[5], nodes[6], nodes[7],
                                                         nodes[8], nodes[9])
    count = nodes.shape[1]
    lowest_face = P[P_FACE_FLOOR]
    # Blocks of nodes with one radius, rise and levers (a radial row of a tooth): a block
    # whose highest possible node stays below the face floor is skipped whole. The bound is
    # exact for the wave and the tilt (sinusoids in the angle, extremes from the end nodes)
    # plus a rounding margin, so a skipped node is one the vertical pre-check would skip.
    block = int(P[P_NODE_BLOCK])
    bounded = block >= 2 and count % block == 0
    if not bounded:
        block = max(count, 1)
    amp = math.sqrt(xa * xa + xb * xb) * (1.0 + 1e-12)       # |W| ≤ |ξ|
    tilt = math.sqrt(R02 * R02 + R12 * R12) * (1.0 + 1e-12)  # |R02 cos θ + R12 sin θ| ≤ tilt
    shift = R02 * X0 + R12 * X1 + R22 * X2
    scale = abs(shift) + abs(X0) + abs(X1) + abs(X2)   # rounding of a height is ~1e-16 of this and r
    height, body_x, body_y = np.empty(block), np.empty(block), np.empty(block)
    for first in range(0, count, block):
        last = first + block - 1
        if bounded:
            r0, Rr0, lr0, lt0, rise0 = radius[first], shape[first], lever_r[first], lever_t[first], rise[first]
            # wave W = xa sin nθ + xb cos nθ over the block; W' ∝ xa cos nθ − xb sin nθ
            Wa = xa * sin_n[first] + xb * cos_n[first]
            Wb = xa * sin_n[last] + xb * cos_n[last]
            Da = xa * cos_n[first] - xb * sin_n[first]
            Db = xa * cos_n[last] - xb * sin_n[last]
            W_hi = amp if (Da >= 0.0 and Db <= 0.0) else max(Wa, Wb)
            W_lo = -amp if (Da <= 0.0 and Db >= 0.0) else min(Wa, Wb)
            # tilt g = R02 cos θ + R12 sin θ over the block; g' = R12 cos θ − R02 sin θ
            ga = R02 * cos_t[first] + R12 * sin_t[first]
            gb = R02 * cos_t[last] + R12 * sin_t[last]
            Ea = R12 * cos_t[first] - R02 * sin_t[first]
            Eb = R12 * cos_t[last] - R02 * sin_t[last]
            g_hi = tilt if (Ea >= 0.0 and Eb <= 0.0) else max(ga, gb)
            g_lo = -tilt if (Ea <= 0.0 and Eb >= 0.0) else min(ga, gb)
            # height = rad·g + ut·(R12 cos θ − R02 sin θ) + R22·(rise + R·W) − shift
            rad_lo, rad_hi = r0 - abs(lr0) * amp, r0 + abs(lr0) * amp
            top = (max(rad_lo * g_lo, rad_lo * g_hi, rad_hi * g_lo, rad_hi * g_hi)
                   + abs(lt0) * amp * tilt
                   + R22 * rise0 + max(R22 * Rr0 * W_lo, R22 * Rr0 * W_hi) - shift)
            if top + 1e-10 * (scale + abs(r0) + abs(rise0) + abs(Rr0) * amp) <= lowest_face:
                continue
        # Pass 1, branch-free so it vectorises: the block's nodes in the rotor body frame.
        for i in range(block):
            j = first + i
            W = xa * sin_n[j] + xb * cos_n[j]
            rad = radius[j] + lever_r[j] * W
            ut = lever_t[j] * (xa * cos_n[j] - xb * sin_n[j])
            px = rad * cos_t[j] - ut * sin_t[j] - X0
            py = rad * sin_t[j] + ut * cos_t[j] - X1
            pz = rise[j] + shape[j] * W - X2
            height[i] = R02 * px + R12 * py + R22 * pz
            body_x[i] = R00 * px + R10 * py + R20 * pz
            body_y[i] = R01 * px + R11 * py + R21 * pz
        # Pass 2: nodes that may touch (the vertical pre-check), then the normal gap and forces.
        for i in range(block):
            qz = height[i]
            if qz <= lowest_face:
                continue
            j = first + i
            ct, st = cos_t[j], sin_t[j]
            sn, cn = sin_n[j], cos_n[j]
            Rr, lr, lt = shape[j], lever_r[j], lever_t[j]
            qx, qy = body_x[i], body_y[i]
            Wd = xad * sn + xbd * cn
            vr = lr * Wd
            vt = lt * (xad * cn - xbd * sn)
            touch, fx, fy, fz, l0, l1, l2, e, dv, dfr, _, _, _, _, _ = node_contact(
                qx, qy, qz, vr * ct - vt * st, vr * st + vt * ct, Rr * Wd, area[j], Rm, V0, V1, V2, w0, w1, w2, P,
                curved)
            if touch == 0.0:
                continue
            contacts += 1.0
            elastic += e
            d_visc += dv
            d_fric += dfr
            # the rotor gets the opposite of the force on the stator node
            F0 -= fx
            F1 -= fy
            F2 -= fz
            M0 -= l1 * fz - l2 * fy
            M1 -= l2 * fx - l0 * fz
            M2 -= l0 * fy - l1 * fx
            f_r = fx * ct + fy * st
            f_t = -fx * st + fy * ct
            QA += f_r * lr * sn + f_t * lt * cn + fz * Rr * sn
            QB += f_r * lr * cn - f_t * lt * sn + fz * Rr * cn

    # stator modes (5.83) driven by v_A = V_A cos ψ, v_B = V_B cos(ψ + φ)
    vA = P[P_VA] * math.cos(psi)
    vB = P[P_VB] * math.cos(psi + P[P_PHI])
    m, k, cm, Y = P[P_MODAL_M], P[P_MODAL_K], P[P_MODAL_C], P[P_COUPLING]
    dy[S_XI] = xad
    dy[S_XI + 1] = xbd
    dy[S_XID] = (Y * vA + QA - k * xa - cm * xad) / m
    dy[S_XID + 1] = (Y * vB + QB - k * xb - cm * xbd) / m
    dy[S_PHASE] = P[P_OMEGA]
    dy[S_E_DRIVE] = Y * (vA * xad + vB * xbd)
    dy[S_D_MODAL] = cm * (xad * xad + xbd * xbd)
    dy[S_D_FRICTION] = d_fric
    dy[S_D_CONTACT] = d_visc

    hold = rotor_rates(y, P, F0, F1, F2, M0, M1, M2, dy)

    aux[A_FORCE] = F0
    aux[A_FORCE + 1] = F1
    aux[A_FORCE + 2] = F2
    aux[A_MOMENT] = M0
    aux[A_MOMENT + 1] = M1
    aux[A_MOMENT + 2] = M2
    aux[A_QMODAL] = QA
    aux[A_QMODAL + 1] = QB
    aux[A_CONTACTS] = contacts
    aux[A_ELASTIC] = elastic
    aux[A_HOLD_TORQUE] = hold


@njit(cache=True, nogil=True)
def _state_ok(y, P, limit_xi_m, limit_offset_m, limit_tilt_rad):
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            return False
    if abs(y[S_XI]) > limit_xi_m or abs(y[S_XI + 1]) > limit_xi_m:
        return False
    if abs(y[S_POS]) > limit_offset_m or abs(y[S_POS + 1]) > limit_offset_m:
        return False
    if abs(y[S_POS + 2] - P[P_H_COM]) > limit_offset_m:
        return False
    return abs(y[S_ANG]) <= limit_tilt_rad and abs(y[S_ANG + 1]) <= limit_tilt_rad


@njit(cache=True, nogil=True)
def integrate_rk4(y, P, nodes, dt, decimation, out_y, out_aux, limits):
    """Advance ``y`` in place by ``out_y.shape[0] * decimation`` RK4 steps of ``dt``.

    After every ``decimation`` steps the state is written to the next row of ``out_y`` and
    the contact resultants, averaged over those steps by the trapezoidal rule, to
    ``out_aux`` (the contact-layer energy is the value at the sample). Averaging, not
    point sampling, keeps the tooth-passing harmonics of the contact forces (order
    N/gcd(N, n) of the drive) from aliasing onto the drive line. Returns the number of
    rows written; fewer than ``out_y.shape[0]`` means the state left ``limits`` (|ξ|,
    lateral/axial offset, tilt) or became non-finite, and the last row written holds the
    offending state.
    """
    n_state = y.shape[0]
    k1 = np.empty(n_state)
    k2 = np.empty(n_state)
    k3 = np.empty(n_state)
    k4 = np.empty(n_state)
    tmp = np.empty(n_state)
    aux = np.empty(N_AUX)
    scratch = np.empty(N_AUX)
    mean = np.empty(N_AUX)
    half = 0.5 * dt
    for row in range(out_y.shape[0]):
        mean[:] = 0.0
        for step in range(decimation):
            rhs(y, P, nodes, k1, aux)
            weight = 0.5 if step == 0 else 1.0
            for i in range(N_AUX):
                mean[i] += weight * aux[i]
            for i in range(n_state):
                tmp[i] = y[i] + half * k1[i]
            rhs(tmp, P, nodes, k2, scratch)
            for i in range(n_state):
                tmp[i] = y[i] + half * k2[i]
            rhs(tmp, P, nodes, k3, scratch)
            for i in range(n_state):
                tmp[i] = y[i] + dt * k3[i]
            rhs(tmp, P, nodes, k4, scratch)
            for i in range(n_state):
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        rhs(y, P, nodes, k1, aux)
        for i in range(N_AUX):
            out_aux[row, i] = (mean[i] + 0.5 * aux[i]) / decimation
        out_aux[row, A_ELASTIC] = aux[A_ELASTIC]
        out_y[row, :] = y
        if not _state_ok(y, P, limits[0], limits[1], limits[2]):
            return row
    return out_y.shape[0]


def empty_outputs(rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Output buffers for :func:`integrate_rk4`."""
    return np.empty((rows, N_STATE)), np.empty((rows, N_AUX))
