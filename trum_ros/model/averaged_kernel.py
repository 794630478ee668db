"""numba kernel of the averaged model: the resolved model's physics averaged over one wave period.

The stator's modal coordinates are slowly varying complex envelopes, ξ = Re(X·e^{iψ}) with
ψ̇ = ω, governed by the first-order averaged actuator equation

    (2iωm + c)·Ẋ = Y·V + Q̂ − (k − mω² + icω)·X,

where Q̂ is the first harmonic of the modal contact forces. Over one period the rotor is
frozen (its pose and velocities are slow); every contact node then moves on a known
ellipse, and its height in the rotor frame is q0 + Re(C·e^{iψ}). The node touches the face
on the arc where that height exceeds the face, found in closed form, and the contact
physics of :func:`trum_ros.model.kernel.node_contact` is integrated over that arc by
Gauss–Legendre quadrature: period means of the force and moment on the rotor (which drive
the 6-DOF rotor exactly as in the resolved model), of the dissipation and the contact
share, and first harmonics of the modal forces and of the rotor force and moment (from
which the drive-frequency motion of the rotor is rebuilt).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.kernel import node_contact, rotor_pose, rotor_rates
from trum_ros.model.layout import (
    AA_CONTACTS, AA_ELASTIC, AA_FORCE, AA_FORCE_H1, AA_HOLD_TORQUE, AA_MOMENT, AA_MOMENT_H1, AA_QMODAL,
    N_AUX_AVERAGED, P_CONE, P_COUPLING, P_CURV, P_H_COM, P_MODAL_C, P_MODAL_K, P_MODAL_M, P_OMEGA,
    P_PHI, P_RHO_REF, P_VA, P_VB, S_ANG, S_D_CONTACT, S_D_FRICTION, S_D_MODAL, S_E_DRIVE, S_PHASE, S_POS, S_VEL,
    S_XI, S_XID,
)


@njit(nogil=True, error_model="numpy", inline="always")
def _contact_means(y, P, nodes, gauss_x, gauss_w, curved):
    """Period means and first harmonics of the contact of every node, by quadrature over its
    contact arc. ``curved`` is a constant at each call site, so the flat face compiles
    without the curved-face branches."""
    xar, xai = y[S_XI], y[S_XID]           # X_A = xar + i·xai
    xbr, xbi = y[S_XI + 1], y[S_XID + 1]
    omega = P[P_OMEGA]
    X0, X1, X2 = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    V0, V1, V2 = y[S_VEL], y[S_VEL + 1], y[S_VEL + 2]
    Rm, w0, w1, w2 = rotor_pose(y)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    h = P[P_H_COM]
    cone, rho_ref, curv = P[P_CONE], P[P_RHO_REF], P[P_CURV]
    n_gauss = gauss_x.shape[0]
    n_full = 2 * n_gauss
    # e^{i·offset} of the quadrature points: the whole period (fixed, filled when first
    # needed) and each node's arc; mirrored Gauss offsets share one cos/sin (cos(−a) = cos a,
    # sin(−a) = −sin a exactly)
    full_cos, full_sin = np.empty(n_full), np.empty(n_full)
    full_ready = False
    arc_cos, arc_sin = np.empty(n_gauss), np.empty(n_gauss)
    mirrored = True
    for g in range(n_gauss):
        if gauss_x[n_gauss - 1 - g] != -gauss_x[g]:
            mirrored = False

    F0 = F1 = F2 = 0.0
    M0 = M1 = M2 = 0.0
    QA = QB = 0j
    FH0 = FH1 = FH2 = 0j
    MH0 = MH1 = MH2 = 0j
    contacts = elastic = d_fric = d_visc = 0.0
    for j in range(nodes.shape[1]):
        r, ct, st, sn, cn = nodes[0, j], nodes[1, j], nodes[2, j], nodes[3, j], nodes[4, j]
        Rr, lr, lt, dA, rise = nodes[5, j], nodes[6, j], nodes[7, j], nodes[8, j], nodes[9, j]
        # real arithmetic: numba multiplies a float by a complex as two complex numbers
        Zr, Zi = xar * sn + xbr * cn, xai * sn + xbi * cn        # W(ψ) = Re(Z e^{iψ})
        Ztr, Zti = xar * cn - xbr * sn, xai * cn - xbi * sn      # tangential shape: Wt(ψ) = Re(Zt e^{iψ})
        # height in the rotor frame: q0z + Re(Cz e^{iψ})
        p0x, p0y, p0z = r * ct - X0, r * st - X1, rise - X2
        Cxr, Cxi = lr * Zr * ct - lt * Ztr * st, lr * Zi * ct - lt * Zti * st
        Cyr, Cyi = lr * Zr * st + lt * Ztr * ct, lr * Zi * st + lt * Zti * ct
        Czr, Czi = Rr * Zr, Rr * Zi
        q0z = R02 * p0x + R12 * p0y + R22 * p0z
        Qzr = R02 * Cxr + R12 * Cyr + R22 * Czr
        Qzi = R02 * Cxi + R12 * Cyi + R22 * Czi
        face = -h
        if curved:
            q0x = R00 * p0x + R10 * p0y + R20 * p0z
            q0y = R01 * p0x + R11 * p0y + R21 * p0z
            s = math.sqrt(q0x * q0x + q0y * q0y) - rho_ref
            face = -h + cone * s + curv * s * s
        amplitude = math.sqrt(Qzr * Qzr + Qzi * Qzi)
        if q0z + amplitude <= face:
            continue  # never reaches the face during the period
        full = q0z - amplitude > face
        if full:
            points, top = n_full, complex(1.0, 0.0)
            if not full_ready:
                for g in range(n_full):
                    offset = 2.0 * math.pi * g / n_full
                    full_cos[g], full_sin[g] = math.cos(offset), math.sin(offset)
                full_ready = True
            cos_off, sin_off = full_cos, full_sin
        else:
            points, half_arc = n_gauss, math.acos((face - q0z) / amplitude)
            top = complex(Qzr / amplitude, -Qzi / amplitude)   # e^{iψ} at the highest point of the ellipse
            for g in range(n_gauss):
                if mirrored and n_gauss - 1 - g < g:
                    arc_cos[g], arc_sin[g] = arc_cos[n_gauss - 1 - g], -arc_sin[n_gauss - 1 - g]
                else:
                    offset = half_arc * gauss_x[g]
                    arc_cos[g], arc_sin[g] = math.cos(offset), math.sin(offset)
            cos_off, sin_off = arc_cos, arc_sin
        # On the arc, e^{iψ} = top·e^{iθ}: each coordinate is q0 + Re(Q'·e^{iθ}) with Q' = Q·top
        # (for the height, Q'z = |Qz|), each stator velocity −ω·Im(C'·e^{iθ}) with C' = C·top.
        if not curved:
            q0x = R00 * p0x + R10 * p0y + R20 * p0z
            q0y = R01 * p0x + R11 * p0y + R21 * p0z
        Qx = complex(R00 * Cxr + R10 * Cyr + R20 * Czr, R00 * Cxi + R10 * Cyi + R20 * Czi) * top
        Qy = complex(R01 * Cxr + R11 * Cyr + R21 * Czr, R01 * Cxi + R11 * Cyi + R21 * Czi) * top
        Ux, Uy, Uz = complex(Cxr, Cxi) * top, complex(Cyr, Cyi) * top, complex(Czr, Czi) * top
        Uxr, Uxi, Uyr, Uyi = -omega * Ux.real, -omega * Ux.imag, -omega * Uy.real, -omega * Uy.imag
        Uzr, Uzi = -omega * Uz.real, -omega * Uz.imag
        # the modal forces' weights of the node force (virtual work)
        aAx = ct * lr * sn - st * lt * cn
        aAy = st * lr * sn + ct * lt * cn
        aAz = Rr * sn
        aBx = ct * lr * cn + st * lt * sn
        aBy = st * lr * cn - ct * lt * sn
        aBz = Rr * cn
        # first harmonics of this node in the arc's frame: Σ 2·weight·e^{−iθ}·f (re, im)
        hAr = hAi = hBr = hBi = 0.0
        hFr0 = hFi0 = hFr1 = hFi1 = hFr2 = hFi2 = 0.0
        hMr0 = hMi0 = hMr1 = hMi1 = hMr2 = hMi2 = 0.0
        for g in range(points):
            if full:
                weight = 1.0 / n_full
            else:
                weight = half_arc * gauss_w[g] / (2.0 * math.pi)
            co, so = cos_off[g], sin_off[g]
            qx = q0x + (Qx.real * co - Qx.imag * so)
            qy = q0y + (Qy.real * co - Qy.imag * so)
            qz = q0z + amplitude * co
            vs0 = Uxr * so + Uxi * co
            vs1 = Uyr * so + Uyi * co
            vs2 = Uzr * so + Uzi * co
            touch, fx, fy, fz, l0, l1, l2, en, dv, dfr = node_contact(
                qx, qy, qz, vs0, vs1, vs2, dA, Rm, V0, V1, V2, w0, w1, w2, P, curved)
            if touch == 0.0:
                continue
            contacts += weight
            elastic += weight * en
            d_visc += weight * dv
            d_fric += weight * dfr
            mx, my, mz = l1 * fz - l2 * fy, l2 * fx - l0 * fz, l0 * fy - l1 * fx
            F0 -= weight * fx
            F1 -= weight * fy
            F2 -= weight * fz
            M0 -= weight * mx
            M1 -= weight * my
            M2 -= weight * mz
            hr, hi = 2.0 * weight * co, -2.0 * weight * so
            gA = fx * aAx + fy * aAy + fz * aAz
            gB = fx * aBx + fy * aBy + fz * aBz
            hAr += hr * gA
            hAi += hi * gA
            hBr += hr * gB
            hBi += hi * gB
            hFr0 += hr * fx
            hFi0 += hi * fx
            hFr1 += hr * fy
            hFi1 += hi * fy
            hFr2 += hr * fz
            hFi2 += hi * fz
            hMr0 += hr * mx
            hMi0 += hi * mx
            hMr1 += hr * my
            hMi1 += hi * my
            hMr2 += hr * mz
            hMi2 += hi * mz
        # back to the wave phase: e^{−iψ} = conj(top)·e^{−iθ}
        back = top.conjugate()
        QA += back * complex(hAr, hAi)
        QB += back * complex(hBr, hBi)
        FH0 -= back * complex(hFr0, hFi0)
        FH1 -= back * complex(hFr1, hFi1)
        FH2 -= back * complex(hFr2, hFi2)
        MH0 -= back * complex(hMr0, hMi0)
        MH1 -= back * complex(hMr1, hMi1)
        MH2 -= back * complex(hMr2, hMi2)
    return (F0, F1, F2, M0, M1, M2, QA, QB, FH0, FH1, FH2, MH0, MH1, MH2, contacts, elastic, d_fric, d_visc)


# fastmath "contract" only: a·b + c may fuse into one FMA (one rounding fewer); no reordering
# of sums, so the perfect motor's symmetric cancellations stay at rounding level (~1e-14 N).
@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def rhs_averaged(y, P, nodes, gauss_x, gauss_w, dy, aux):
    """Evaluate the averaged model's dy/dt into ``dy`` and its period averages into ``aux``."""
    if P[P_CONE] != 0.0 or P[P_CURV] != 0.0:
        sums = _contact_means(y, P, nodes, gauss_x, gauss_w, True)
    else:
        sums = _contact_means(y, P, nodes, gauss_x, gauss_w, False)
    F0, F1, F2, M0, M1, M2, QA, QB, FH0, FH1, FH2, MH0, MH1, MH2, contacts, elastic, d_fric, d_visc = sums
    XA = complex(y[S_XI], y[S_XID])
    XB = complex(y[S_XI + 1], y[S_XID + 1])
    omega = P[P_OMEGA]

    m, k, c, Y = P[P_MODAL_M], P[P_MODAL_K], P[P_MODAL_C], P[P_COUPLING]
    VA = complex(P[P_VA], 0.0)
    VB = P[P_VB] * complex(math.cos(P[P_PHI]), math.sin(P[P_PHI]))
    denominator = complex(c, 2.0 * m * omega)
    dynamic = complex(k - m * omega * omega, c * omega)
    dXA = (Y * VA + QA - dynamic * XA) / denominator
    dXB = (Y * VB + QB - dynamic * XB) / denominator
    dy[S_XI] = dXA.real
    dy[S_XI + 1] = dXB.real
    dy[S_XID] = dXA.imag
    dy[S_XID + 1] = dXB.imag
    dy[S_PHASE] = omega
    # period means: v·Y·ξ̇ = ½·Re(V̄·Y·iωX), c·ξ̇² = ½·c·ω²|X|²
    dy[S_E_DRIVE] = 0.5 * Y * omega * ((VA.conjugate() * 1j * XA).real + (VB.conjugate() * 1j * XB).real)
    dy[S_D_MODAL] = 0.5 * c * omega * omega * (abs(XA) ** 2 + abs(XB) ** 2)
    dy[S_D_FRICTION] = d_fric
    dy[S_D_CONTACT] = d_visc
    hold = rotor_rates(y, P, F0, F1, F2, M0, M1, M2, dy)

    aux[AA_FORCE] = F0
    aux[AA_FORCE + 1] = F1
    aux[AA_FORCE + 2] = F2
    aux[AA_MOMENT] = M0
    aux[AA_MOMENT + 1] = M1
    aux[AA_MOMENT + 2] = M2
    aux[AA_QMODAL] = QA.real
    aux[AA_QMODAL + 1] = QB.real
    aux[AA_QMODAL + 2] = QA.imag
    aux[AA_QMODAL + 3] = QB.imag
    aux[AA_CONTACTS] = contacts
    aux[AA_ELASTIC] = elastic
    aux[AA_HOLD_TORQUE] = hold
    for i, v in enumerate((FH0, FH1, FH2)):
        aux[AA_FORCE_H1 + i] = v.real
        aux[AA_FORCE_H1 + 3 + i] = v.imag
    for i, v in enumerate((MH0, MH1, MH2)):
        aux[AA_MOMENT_H1 + i] = v.real
        aux[AA_MOMENT_H1 + 3 + i] = v.imag


@njit(cache=True, nogil=True)
def integrate_averaged(y, P, nodes, gauss_x, gauss_w, dt, out_y, out_aux, limit_offset_m, limit_tilt_rad):
    """Advance ``y`` in place by ``out_y.shape[0]`` RK4 steps of ``dt``, writing the state
    and the period averages after each step. Returns the rows written; fewer than asked
    means the state became non-finite or left the offset/tilt limits (last row: that state)."""
    n_state = y.shape[0]
    k1 = np.empty(n_state)
    k2 = np.empty(n_state)
    k3 = np.empty(n_state)
    k4 = np.empty(n_state)
    tmp = np.empty(n_state)
    aux = np.empty(N_AUX_AVERAGED)
    half = 0.5 * dt
    # the step-end evaluation (for the averages at the new state) is the next step's first stage
    rhs_averaged(y, P, nodes, gauss_x, gauss_w, k1, aux)
    for row in range(out_y.shape[0]):
        for i in range(n_state):
            tmp[i] = y[i] + half * k1[i]
        rhs_averaged(tmp, P, nodes, gauss_x, gauss_w, k2, aux)
        for i in range(n_state):
            tmp[i] = y[i] + half * k2[i]
        rhs_averaged(tmp, P, nodes, gauss_x, gauss_w, k3, aux)
        for i in range(n_state):
            tmp[i] = y[i] + dt * k3[i]
        rhs_averaged(tmp, P, nodes, gauss_x, gauss_w, k4, aux)
        for i in range(n_state):
            y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        rhs_averaged(y, P, nodes, gauss_x, gauss_w, k1, aux)
        out_y[row, :] = y
        out_aux[row, :] = aux
        ok = True
        for i in range(n_state):
            if not math.isfinite(y[i]):
                ok = False
        if abs(y[S_POS]) > limit_offset_m or abs(y[S_POS + 1]) > limit_offset_m:
            ok = False
        if abs(y[S_POS + 2] - P[P_H_COM]) > limit_offset_m:
            ok = False
        if abs(y[S_ANG]) > limit_tilt_rad or abs(y[S_ANG + 1]) > limit_tilt_rad:
            ok = False
        if not ok:
            return row
    return out_y.shape[0]

