"""The averaged model's right-hand side: the resolved model's physics averaged over one wave period.

The stator's modal coordinates are slowly varying complex envelopes, ξ = Re(X·e^{iψ}) with
ψ̇ = ω, governed by the first-order averaged actuator equation

    (2iωm + c)·Ẋ = Y·V + Q̂ − (k − mω² + icω)·X,

where Q̂ is the first harmonic of the modal contact forces. Over one period the rotor is
frozen; every contact node then moves on a known ellipse and touches the face on an arc
(:mod:`trum_ros.model.averaged.arcs`), over which the contact physics of
:func:`trum_ros.model.contact_layer.node_contact` is integrated by Gauss–Legendre
quadrature: period means of the force and moment on the rotor (which drive the 6-DOF rotor
exactly as in the resolved model), of the dissipation and the contact share, and first
harmonics of the modal forces and of the rotor force and moment (from which the
drive-frequency motion of the rotor is rebuilt). A flat face takes the node-parallel sums
of :mod:`trum_ros.model.averaged.flat_face`, any other face the point-by-point sums here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.averaged.arcs import (
    MAX_PANELS, NO_CONTACT, WHOLE_PERIOD, arc_panels, fill_panels, fill_period, half_arc, node_ellipse,
)
from trum_ros.model.averaged.flat_face import flat_face_means, flat_motion
from trum_ros.model.averaged.linearisation import linearise_node, turn_linearisation
from trum_ros.model.contact_layer import node_contact
from trum_ros.model.layout import (
    AA_CONTACTS, AA_ELASTIC, AA_FORCE, AA_FORCE_H1, AA_HOLD_TORQUE, AA_MOMENT, AA_MOMENT_H1,
    AA_QMODAL, P_C_CONTACT, P_CONE, P_COUPLING, P_CURV, P_H_COM, P_K_CONTACT, P_MODAL_C, P_MODAL_K,
    P_MODAL_M, P_OMEGA, P_PHI, P_SLIP_REG, P_SYMMETRY, P_VA, P_VB, S_ANG, S_D_CONTACT, S_D_FRICTION,
    S_D_MODAL, S_E_DRIVE, S_OMB, S_PHASE, S_POS, S_VEL, S_XI, S_XID,
)
from trum_ros.model.rotor_dynamics import rotor_pose, rotor_rates


@njit(nogil=True, error_model="numpy", inline="always")
def _general_arc(quad, col, count, q0x, q0y, q0z, Qx, Qy, amplitude, Ur, Ui, dA, Rm, V, w, P, curved, linearise):
    """One node's sums over its arc, point by point with :func:`node_contact` (any face).

    ``quad[0..2, g, col]`` (g < ``count``) hold the cosines, sines and weights of the
    quadrature points (θ from the top of the ellipse); the node in the rotor frame is q0 + Re(Q'·e^{iθ}) (Q'z = the
    amplitude), its stator velocity −ω·Im(C'·e^{iθ}) = Ur·sin θ + Ui·cos θ. Returns
    ``(force, moment, force_h1, moment_h1, energies, moments, normal, lever)``: the force
    and moment of the layer on the node (period means), their first harmonics Σ 2·w·e^{−iθ}
    (re, im; the moment's only if ``linearise``), (contacts, elastic, d_visc, d_fric), the
    moments Σ w·k·(1, cos θ, sin θ, cos², cos·sin, sin²) and Σ w·c_slip of the
    linearisation, and the normal and lever at the last touching point.
    """
    F0 = F1 = F2 = M0 = M1 = M2 = 0.0
    hFr0 = hFi0 = hFr1 = hFi1 = hFr2 = hFi2 = 0.0
    hMr0 = hMi0 = hMr1 = hMi1 = hMr2 = hMi2 = 0.0
    contacts = elastic = d_visc = d_fric = 0.0
    s0 = sc = ss = scc = scs = sss = slip = 0.0
    gn0 = gn1 = gn2 = gl0 = gl1 = gl2 = 0.0
    for g in range(count):
        co, so, weight = quad[0, g, col], quad[1, g, col], quad[2, g, col]
        if weight == 0.0:
            continue  # a point of an empty panel
        qx = q0x + (Qx.real * co - Qx.imag * so)
        qy = q0y + (Qy.real * co - Qy.imag * so)
        qz = q0z + amplitude * co
        touch, fx, fy, fz, l0, l1, l2, en, dv, dfr, n0, n1, n2, kn, cs = node_contact(
            qx, qy, qz, Ur[0] * so + Ui[0] * co, Ur[1] * so + Ui[1] * co, Ur[2] * so + Ui[2] * co,
            dA, Rm, V[0], V[1], V[2], w[0], w[1], w[2], P, curved)
        if touch == 0.0:
            continue
        contacts += weight
        elastic += weight * en
        d_visc += weight * dv
        d_fric += weight * dfr
        mx, my, mz = l1 * fz - l2 * fy, l2 * fx - l0 * fz, l0 * fy - l1 * fx
        F0 += weight * fx
        F1 += weight * fy
        F2 += weight * fz
        M0 += weight * mx
        M1 += weight * my
        M2 += weight * mz
        hr, hi = 2.0 * weight * co, -2.0 * weight * so
        hFr0 += hr * fx
        hFi0 += hi * fx
        hFr1 += hr * fy
        hFi1 += hi * fy
        hFr2 += hr * fz
        hFi2 += hi * fz
        if linearise:
            hMr0 += hr * mx
            hMi0 += hi * mx
            hMr1 += hr * my
            hMi1 += hi * my
            hMr2 += hr * mz
            hMi2 += hi * mz
            k_w = weight * kn
            s0 += k_w
            sc += k_w * co
            ss += k_w * so
            scc += k_w * co * co
            scs += k_w * co * so
            sss += k_w * so * so
            slip += weight * cs
            gn0, gn1, gn2, gl0, gl1, gl2 = n0, n1, n2, l0, l1, l2
    return ((F0, F1, F2), (M0, M1, M2), ((hFr0, hFr1, hFr2), (hFi0, hFi1, hFi2)),
            ((hMr0, hMr1, hMr2), (hMi0, hMi1, hMi2)), (contacts, elastic, d_visc, d_fric),
            (s0, sc, ss, scc, scs, sss, slip), (gn0, gn1, gn2), (gl0, gl1, gl2))


@njit(nogil=True, error_model="numpy", inline="always")
def _contact_means(y, P, nodes, count, gauss_x, gauss_w, curved, stiff):
    """Period means and first harmonics of the contact of the first ``count`` nodes, by quadrature over its
    contact arc, point by point (:func:`_general_arc`; :func:`flat_face_means` is the flat
    face's by moments). ``curved`` is a constant at each call site. A non-empty ``stiff`` asks for everything: the contact's
    linearisation into it (see :data:`~trum_ros.model.averaged.linearisation.N_STIFF`) and the first harmonics of the rotor force
    and moment; without it (an inner stage of the step) they are left at 0."""
    xar, xai = y[S_XI], y[S_XID]           # X_A = xar + i·xai
    xbr, xbi = y[S_XI + 1], y[S_XID + 1]
    omega = P[P_OMEGA]
    X0, X1, X2 = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    V = (y[S_VEL], y[S_VEL + 1], y[S_VEL + 2])
    Rm, w0, w1, w2 = rotor_pose(y)
    w = (w0, w1, w2)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    h, kc, cv = P[P_H_COM], P[P_K_CONTACT], P[P_C_CONTACT]
    n_nodes, n_gauss = count, gauss_x.shape[0]
    n_full = 2 * n_gauss
    # first every node's arc and the whole period's points (in the last column); each arc's
    # points on its panels with the node, below
    half_arcs = np.empty(n_nodes)
    n_arc = MAX_PANELS * n_gauss
    quad = np.empty((3, max(n_arc, n_full), n_nodes + 1))
    whole = False
    for j in range(n_nodes):
        q0x, q0y, q0z, C, Qzr, Qzi, face = node_ellipse(nodes, j, xar, xai, xbr, xbi, X0, X1, X2, Rm, P, curved)
        half_arcs[j] = half_arc(q0z, math.sqrt(Qzr * Qzr + Qzi * Qzi), face)
        whole = whole or half_arcs[j] == WHOLE_PERIOD
    if whole:
        fill_period(quad, n_nodes, n_full)

    F0 = F1 = F2 = 0.0
    M0 = M1 = M2 = 0.0
    QA = QB = 0j
    FH0 = FH1 = FH2 = 0j
    MH0 = MH1 = MH2 = 0j
    contacts = elastic = d_fric = d_visc = 0.0
    linearise = stiff.shape[0] > 0
    if linearise:
        stiff[:] = 0.0
    for j in range(n_nodes):
        if half_arcs[j] == NO_CONTACT:
            continue  # never reaches the face during the period
        q0x, q0y, q0z, C, Qzr, Qzi, face = node_ellipse(nodes, j, xar, xai, xbr, xbi, X0, X1, X2, Rm, P, curved)
        Cxr, Cxi, Cyr, Cyi, Czr, Czi = C
        amplitude = math.sqrt(Qzr * Qzr + Qzi * Qzi)
        # e^{iψ} at the highest point of the ellipse: θ counts from there on the arc and over
        # the whole period alike
        top = complex(Qzr / amplitude, -Qzi / amplitude) if amplitude > 0.0 else complex(1.0, 0.0)
        dA = nodes[8, j]
        # On the arc, e^{iψ} = top·e^{iθ}: each coordinate is q0 + Re(Q'·e^{iθ}) with Q' = Q·top
        # (for the height, Q'z = |Qz|), each stator velocity −ω·Im(C'·e^{iθ}) with C' = C·top.
        Qx = complex(R00 * Cxr + R10 * Cyr + R20 * Czr, R00 * Cxi + R10 * Cyi + R20 * Czi) * top
        Qy = complex(R01 * Cxr + R11 * Cyr + R21 * Czr, R01 * Cxi + R11 * Cyi + R21 * Czi) * top
        Ux, Uy, Uz = complex(Cxr, Cxi) * top, complex(Cyr, Cyi) * top, complex(Czr, Czi) * top
        Ur = (-omega * Ux.real, -omega * Uy.real, -omega * Uz.real)
        Ui = (-omega * Ux.imag, -omega * Uy.imag, -omega * Uz.imag)
        if half_arcs[j] == WHOLE_PERIOD:
            col, count = n_nodes, n_full
        else:
            # the arc's panels as the flat face's (on a curved face the kinks lie near them)
            _, _, _, d0, dc, ds, t0, tc, ts = flat_motion(q0x, q0y, Qx.real, Qx.imag, Qy.real, Qy.imag, Ur, Ui, Rm,
                                                          V, w, h)
            panels = arc_panels(half_arcs[j], nodes[1, j], nodes[2, j], (t0[0], tc[0], ts[0]), (t0[1], tc[1], ts[1]),
                                (kc * (q0z - face) + cv * d0, kc * amplitude + cv * dc, cv * ds), P[P_SLIP_REG])
            fill_panels(quad, j, panels, gauss_x, gauss_w)
            col, count = j, n_arc
        sums = _general_arc(quad, col, count, q0x, q0y, q0z, Qx, Qy, amplitude, Ur, Ui, dA, Rm, V, w, P, curved, linearise)
        force, moment, force_h1, moment_h1, energies, moments, normal, lever = sums
        ct, st, sn, cn = nodes[1, j], nodes[2, j], nodes[3, j], nodes[4, j]
        Rr, lr, lt = nodes[5, j], nodes[6, j], nodes[7, j]
        # the rotor gets the opposite of the force on the stator node
        F0 -= force[0]
        F1 -= force[1]
        F2 -= force[2]
        M0 -= moment[0]
        M1 -= moment[1]
        M2 -= moment[2]
        contacts += energies[0]
        elastic += energies[1]
        d_visc += energies[2]
        d_fric += energies[3]
        # the modal forces' weights of the node force (virtual work)
        aAx = ct * lr * sn - st * lt * cn
        aAy = st * lr * sn + ct * lt * cn
        aAz = Rr * sn
        aBx = ct * lr * cn + st * lt * sn
        aBy = st * lr * cn - ct * lt * sn
        aBz = Rr * cn
        (hFr0, hFr1, hFr2), (hFi0, hFi1, hFi2) = force_h1
        # back to the wave phase: e^{−iψ} = conj(top)·e^{−iθ}
        back = top.conjugate()
        QA += back * complex(hFr0 * aAx + hFr1 * aAy + hFr2 * aAz, hFi0 * aAx + hFi1 * aAy + hFi2 * aAz)
        QB += back * complex(hFr0 * aBx + hFr1 * aBy + hFr2 * aBz, hFi0 * aBx + hFi1 * aBy + hFi2 * aBz)
        if linearise:
            (hMr0, hMr1, hMr2), (hMi0, hMi1, hMi2) = moment_h1
            FH0 -= back * complex(hFr0, hFi0)
            FH1 -= back * complex(hFr1, hFi1)
            FH2 -= back * complex(hFr2, hFi2)
            MH0 -= back * complex(hMr0, hMi0)
            MH1 -= back * complex(hMr1, hMi1)
            MH2 -= back * complex(hMr2, hMi2)
            s0, sc, ss, scc, scs, sss, slip = moments
            if s0 > 0.0:
                linearise_node(stiff, top, s0, sc, ss, scc, scs, sss, slip, normal[0], normal[1], normal[2],
                                lever[0], lever[1], lever[2], aAx, aAy, aAz, aBx, aBy, aBz)
    return (F0, F1, F2, M0, M1, M2, QA, QB, FH0, FH1, FH2, MH0, MH1, MH2, contacts, elastic, d_fric, d_visc)


@njit(nogil=True, inline="always")
def symmetric_sectors(y, P):
    """m when the contact is m-fold symmetric (``P_SYMMETRY``) and the rotor centred,
    untilted and laterally still (then one sector's nodes give the whole contact); else 1.
    The rotor stays so by symmetry: its lateral and tilt rates are then exactly 0."""
    m = int(P[P_SYMMETRY])
    if m > 1:
        for i in (S_POS, S_POS + 1, S_VEL, S_VEL + 1, S_ANG, S_ANG + 1, S_OMB, S_OMB + 1):
            if y[i] != 0.0:
                return 1
    return m


# fastmath "contract" only: a·b + c may fuse into one FMA (one rounding fewer); no reordering
# of sums, so the perfect motor's symmetric cancellations stay at rounding level (~1e-14 N).
@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def rhs_averaged(y, P, nodes, gauss_x, gauss_w, dy, aux, stiff):
    """Evaluate the averaged model's dy/dt into ``dy`` and its period averages into ``aux``;
    if ``stiff`` is not empty, also the contact's linearisation into it and the first
    harmonics of the rotor force and moment into ``aux`` (else those are 0)."""
    m = symmetric_sectors(y, P)
    count = nodes.shape[1] // m
    if P[P_CONE] != 0.0 or P[P_CURV] != 0.0:
        sums = _contact_means(y, P, nodes, count, gauss_x, gauss_w, True, stiff)
    else:
        sums = flat_face_means(y, P, nodes, count, gauss_x, gauss_w, stiff)
    F0, F1, F2, M0, M1, M2, QA, QB, FH0, FH1, FH2, MH0, MH1, MH2, contacts, elastic, d_fric, d_visc = sums
    if m > 1:
        # one sector of m: its sums turned through the m sectors (lateral vectors cancel)
        F0 = F1 = M0 = M1 = 0.0
        FH0 = FH1 = MH0 = MH1 = 0j
        F2, M2, QA, QB, FH2, MH2 = m * F2, m * M2, m * QA, m * QB, m * FH2, m * MH2
        contacts, elastic, d_fric, d_visc = m * contacts, m * elastic, m * d_fric, m * d_visc
        if stiff.shape[0] > 0:
            turn_linearisation(stiff, m)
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
    for i, v in enumerate((FH0, FH1, FH2)):
        aux[AA_FORCE_H1 + i] = v.real
        aux[AA_FORCE_H1 + 3 + i] = v.imag
    for i, v in enumerate((MH0, MH1, MH2)):
        aux[AA_MOMENT_H1 + i] = v.real
        aux[AA_MOMENT_H1 + 3 + i] = v.imag
    dy[S_D_FRICTION] = d_fric
    dy[S_D_CONTACT] = d_visc
    reapply_inputs(y, P, dy, aux)


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def reapply_inputs(y, P, dy, aux):
    """The rates from the contact's sums (in ``aux`` and ``dy``), the drive and the load:
    the averaged actuator equation and the rotor's. On ``dy`` and ``aux`` of a full
    evaluation at ``y`` (:func:`rhs_averaged`) it brings them to the drive amplitudes and
    phase and the load now in ``P``, bit for bit as a new evaluation: these enter only the
    envelope equation's excitation and the rotor's equations, not the contact. The drive
    frequency and the state must be the evaluation's."""
    QA = complex(aux[AA_QMODAL], aux[AA_QMODAL + 2])
    QB = complex(aux[AA_QMODAL + 1], aux[AA_QMODAL + 3])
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
    aux[AA_HOLD_TORQUE] = rotor_rates(y, P, aux[AA_FORCE], aux[AA_FORCE + 1], aux[AA_FORCE + 2],
                                      aux[AA_MOMENT], aux[AA_MOMENT + 1], aux[AA_MOMENT + 2], dy)
