"""Period means of the contact on a flat rotor face, by moments and node-parallel.

On a flat face the normal is the same at every point, and the lever, the relative velocity
and the slip are affine in (cos θ, sin θ): a node's force, moment and their first harmonics
follow from a few weighted point sums over its arc. The sums run over all nodes at once, in
the rows of one work array (:data:`_N_WORK`) in blocks of :data:`_LANES` nodes, so that
the loops vectorise. :func:`trum_ros.model.averaged.contact.rhs_averaged` takes this path
when the face has neither cone nor curvature.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.averaged.arcs import (
    MAX_PANELS, NO_CONTACT, WHOLE_PERIOD, arc_panels, branch_free_acos, cos_sin, node_ellipse_from_columns,
)
from trum_ros.model.averaged.linearisation import N_COORDS, STIFF_SLIP_LATERAL
from trum_ros.model.layout import (
    P_C_CONTACT, P_H_COM, P_K_CONTACT, P_MU, P_OMEGA, P_SLIP_REG, S_POS, S_VEL, S_XI, S_XID,
)
from trum_ros.model.rotor_dynamics import rotor_pose


@njit(nogil=True, inline="always")
def _cross(a, b):
    """a × b of two 3-tuples."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(nogil=True, inline="always")
def _add(a, b, c):
    """a + b + c of three 3-tuples."""
    return (a[0] + b[0] + c[0], a[1] + b[1] + c[1], a[2] + b[2] + c[2])


@njit(nogil=True, inline="always")
def _scaled(s, a):
    """s·a of a 3-tuple."""
    return (s * a[0], s * a[1], s * a[2])


@njit(nogil=True, inline="always")
def _normal_split(v, n):
    """(v·n, v − (v·n)·n): the normal and tangential parts of v for a unit normal n."""
    d = v[0] * n[0] + v[1] * n[1] + v[2] * n[2]
    return d, (v[0] - d * n[0], v[1] - d * n[1], v[2] - d * n[2])


@njit(nogil=True, inline="always")
def _weighted_force(n, t0, tc, ts, N, T, Tc, Ts):
    """Σ w·φ·f over the arc for one weight function φ, with f = fn·n + ff·(t0 + tc·cos θ +
    ts·sin θ): N = Σ w·φ·fn and T, Tc, Ts = Σ w·φ·ff·(1, cos θ, sin θ)."""
    return (N * n[0] + T * t0[0] + Tc * tc[0] + Ts * ts[0],
            N * n[1] + T * t0[1] + Tc * tc[1] + Ts * ts[1],
            N * n[2] + T * t0[2] + Tc * tc[2] + Ts * ts[2])


@njit(nogil=True, inline="always")
def flat_motion(q0x, q0y, Qxr, Qxi, Qyr, Qyi, Ur, Ui, Rm, V, w, h):
    """A node's lever and relative motion on the flat face, affine in (c, s) = (cos θ, sin θ)
    over the period: the lever l = L0 + Lc·c + Ls·s, the normal approach v·n = d0 + dc·c +
    ds·s and the tangential slip t0 + tc·c + ts·s of the relative velocity v = V + ω × l −
    vs (stator frame; the node in the rotor frame q0 + Re(Q·e^{iθ}), its stator velocity
    Ur·sin θ + Ui·cos θ). Returns (L0, Lc, Ls, d0, dc, ds, t0, tc, ts)."""
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    n = (-R02, -R12, -R22)
    # lever l = R·(qx, qy, −h) = L0 + Lc·c + Ls·s
    L0 = (R00 * q0x + R01 * q0y - h * R02, R10 * q0x + R11 * q0y - h * R12, R20 * q0x + R21 * q0y - h * R22)
    Lc = (R00 * Qxr + R01 * Qyr, R10 * Qxr + R11 * Qyr, R20 * Qxr + R21 * Qyr)
    Ls = (-(R00 * Qxi + R01 * Qyi), -(R10 * Qxi + R11 * Qyi), -(R20 * Qxi + R21 * Qyi))
    # relative velocity v = V + ω × l − vs, split into normal approach and tangential slip
    wL = _cross(w, L0)
    d0, t0 = _normal_split((V[0] + wL[0], V[1] + wL[1], V[2] + wL[2]), n)
    wL = _cross(w, Lc)
    dc, tc = _normal_split((wL[0] - Ui[0], wL[1] - Ui[1], wL[2] - Ui[2]), n)
    wL = _cross(w, Ls)
    ds, ts = _normal_split((wL[0] - Ur[0], wL[1] - Ur[1], wL[2] - Ur[2]), n)
    return L0, Lc, Ls, d0, dc, ds, t0, tc, ts


#: rows of the flat face's per-node work array (:func:`flat_face_means`): a structure of arrays,
#: one row per quantity and one column per node, so that the loops over the nodes vectorise.
#: Set-up (affine in c = cos θ, s = sin θ): the height q0z + amplitude·c, the normal approach
#: v·n = d0 + dc·c + ds·s, the tangential slip t = t0 + tc·c + ts·s, the lever
#: l = L0 + Lc·c + Ls·s, e^{iψ} at the top of the ellipse and the half-arc.
_W_Q0Z, _W_AMP, _W_D, _W_T0, _W_TC, _W_TS, _W_L0, _W_LC, _W_LS, _W_TOP, _W_HALF = (
    0, 1, 2, 5, 8, 11, 14, 17, 20, 23, 25)
#: the point sums over the arc: Σ w·fn·(1, c, s, c², cs, s²), Σ w·ff·(1, c, s, c², cs, s²,
#: c³, c²s, cs², s³), Σ w·k_touch·(1, c, s, c², cs, s²), (contacts, elastic, d_visc,
#: d_fric), and (c, s) at the last touching point
_W_N, _W_T, _W_K, _W_E, _W_LAST = 26, 32, 42, 48, 52
_W_SUMS, _N_SUMS = 26, 28
#: the node's results: force and moment of the layer on it, energies, its modal forces'
#: first harmonics Q_A, Q_B (re, im), the first harmonics of force and moment referred to
#: the wave phase (re, im per axis)
_W_FORCE, _W_MOMENT, _W_ENERGY, _W_QA, _W_QB, _W_FH, _W_MH = 54, 57, 60, 64, 66, 68, 74
#: the node table's 10 rows (see :func:`node_ellipse_from_columns`; the area in row 8)
_W_NODE = 80
#: the node's terms of the linearisation (:func:`_linearise_terms`)
_W_STIFF, _N_TERMS = 90, 60
#: the arc's panels (:func:`~trum_ros.model.averaged.arcs.arc_panels`): centre and half-width of each
_W_PANEL = 150
_N_WORK = _W_PANEL + 2 * MAX_PANELS
#: nodes per block of the work array (``work[b, row, l]`` holds node ``_LANES·b + l``): the
#: rows of a block lie at fixed distances, so the vectoriser needs no runtime alias checks
#: between them; the last block is padded with copies of the last node
_LANES = 8


@njit(nogil=True, inline="always")
def _add_linear(work, b, row, l, weight, c, s):
    """Add ``weight`` times (1, cos θ, sin θ) to node ``l``'s sums from ``row`` on."""
    work[b, row, l] += weight
    work[b, row + 1, l] += weight * c
    work[b, row + 2, l] += weight * s


@njit(nogil=True, inline="always")
def _add_quadratic(work, b, row, l, weight, cc, cs, ss):
    """Add ``weight`` times (cos²θ, cos θ sin θ, sin²θ) to node ``l``'s sums from ``row`` on."""
    work[b, row, l] += weight * cc
    work[b, row + 1, l] += weight * cs
    work[b, row + 2, l] += weight * ss


@njit(nogil=True, error_model="numpy", inline="always")
def _flat_point(work, b, l, c, s, weight, h, kc, cv, mu, reg2, linearise):
    """Add one quadrature point (cos θ = c, sin θ = s, ``weight``) to node ``j``'s sums on
    the flat face (see :func:`flat_face_means`). Per point only the penetration, the pressure
    (clipped at 0), |t| and the normal and friction force magnitudes fn, ff are evaluated:
    the same equations as :func:`~trum_ros.model.contact_layer.node_contact`."""
    delta = (work[b, _W_Q0Z, l] + work[b, _W_AMP, l] * c) + h
    ddot = work[b, _W_D, l] + work[b, _W_D + 1, l] * c + work[b, _W_D + 2, l] * s
    p = kc * delta + cv * ddot
    touch = delta > 0.0 and weight > 0.0  # weight 0: a point of another kind of node
    pushes = touch and p > 0.0
    # selects rather than branches: below the face and where the layer does not push,
    # the weights vanish
    w_touch = weight if touch else 0.0
    p_push = p if pushes else 0.0
    w_fn = weight * p_push
    w_k = weight if pushes else 0.0
    tx = work[b, _W_T0, l] + work[b, _W_TC, l] * c + work[b, _W_TS, l] * s
    ty = work[b, _W_T0 + 1, l] + work[b, _W_TC + 1, l] * c + work[b, _W_TS + 1, l] * s
    tz = work[b, _W_T0 + 2, l] + work[b, _W_TC + 2, l] * c + work[b, _W_TS + 2, l] * s
    slip2 = tx * tx + ty * ty + tz * tz
    w_ff = mu * w_fn / math.sqrt(slip2 + reg2)
    cc, cs, ss = c * c, c * s, s * s
    work[b, _W_E, l] += w_touch
    work[b, _W_E + 1, l] += w_touch * delta * delta
    work[b, _W_E + 2, l] += w_touch * (p_push - kc * delta) * ddot
    work[b, _W_E + 3, l] += w_ff * slip2
    _add_linear(work, b, _W_N, l, w_fn, c, s)
    _add_linear(work, b, _W_T, l, w_ff, c, s)
    _add_quadratic(work, b, _W_T + 3, l, w_ff, cc, cs, ss)
    if linearise:
        _add_quadratic(work, b, _W_N + 3, l, w_fn, cc, cs, ss)
        work[b, _W_T + 6, l] += w_ff * cc * c
        work[b, _W_T + 7, l] += w_ff * cc * s
        work[b, _W_T + 8, l] += w_ff * ss * c
        work[b, _W_T + 9, l] += w_ff * ss * s
        _add_linear(work, b, _W_K, l, w_k, c, s)
        _add_quadratic(work, b, _W_K + 3, l, w_k, cc, cs, ss)
        work[b, _W_LAST, l] = c if touch else work[b, _W_LAST, l]
        work[b, _W_LAST + 1, l] = s if touch else work[b, _W_LAST + 1, l]


@njit(nogil=True, error_model="numpy", inline="always")
def _linearise_terms(work, b, l, use, top_r, top_i, s0, sc, ss, scc, scs, sss, slip, n0, n1, n2, l0, l1, l2, aA, aB):
    """:func:`~trum_ros.model.averaged.linearisation.linearise_node`'s terms of node (b, l) into its rows from :data:`_W_STIFF`:
    the upper triangle of the 10×10 stiffness row by row (entry (i, j), j ≥ i, in row
    ``i·10 − i(i−1)/2 + j − i``), then the five slip dampings; 0 unless ``use``. Written
    out (no loops, no tuple indexing) so that the loop over the nodes vectorises."""
    tr, ti = top_r, top_i
    c1, s1 = tr * sc - ti * ss, ti * sc + tr * ss            # Σ k·cos ψ, Σ k·sin ψ
    cc = tr * tr * scc - 2.0 * tr * ti * scs + ti * ti * sss  # Σ k·cos² ψ
    cs = tr * ti * scc + (tr * tr - ti * ti) * scs - tr * ti * sss
    s2 = ti * ti * scc + 2.0 * tr * ti * scs + tr * tr * sss
    gA = n0 * aA[0] + n1 * aA[1] + n2 * aA[2]
    gB = n0 * aB[0] + n1 * aB[1] + n2 * aB[2]
    g3, g4, g5 = l1 * n2 - l2 * n1, l2 * n0 - l0 * n2, l0 * n1 - l1 * n0
    # the envelope gradient is (−gA cos ψ, gA sin ψ, −gB cos ψ, gB sin ψ)
    mode_g0, mode_g1, mode_g2, mode_g3 = -gA, gA, -gB, gB
    work[b, _W_STIFF + 0, l] = (s0 * n0 * n0) if use else 0.0
    work[b, _W_STIFF + 1, l] = (s0 * n0 * n1) if use else 0.0
    work[b, _W_STIFF + 2, l] = (s0 * n0 * n2) if use else 0.0
    work[b, _W_STIFF + 3, l] = (s0 * n0 * g3) if use else 0.0
    work[b, _W_STIFF + 4, l] = (s0 * n0 * g4) if use else 0.0
    work[b, _W_STIFF + 5, l] = (s0 * n0 * g5) if use else 0.0
    work[b, _W_STIFF + 6, l] = (n0 * mode_g0 * c1) if use else 0.0
    work[b, _W_STIFF + 7, l] = (n0 * mode_g1 * s1) if use else 0.0
    work[b, _W_STIFF + 8, l] = (n0 * mode_g2 * c1) if use else 0.0
    work[b, _W_STIFF + 9, l] = (n0 * mode_g3 * s1) if use else 0.0
    work[b, _W_STIFF + 10, l] = (s0 * n1 * n1) if use else 0.0
    work[b, _W_STIFF + 11, l] = (s0 * n1 * n2) if use else 0.0
    work[b, _W_STIFF + 12, l] = (s0 * n1 * g3) if use else 0.0
    work[b, _W_STIFF + 13, l] = (s0 * n1 * g4) if use else 0.0
    work[b, _W_STIFF + 14, l] = (s0 * n1 * g5) if use else 0.0
    work[b, _W_STIFF + 15, l] = (n1 * mode_g0 * c1) if use else 0.0
    work[b, _W_STIFF + 16, l] = (n1 * mode_g1 * s1) if use else 0.0
    work[b, _W_STIFF + 17, l] = (n1 * mode_g2 * c1) if use else 0.0
    work[b, _W_STIFF + 18, l] = (n1 * mode_g3 * s1) if use else 0.0
    work[b, _W_STIFF + 19, l] = (s0 * n2 * n2) if use else 0.0
    work[b, _W_STIFF + 20, l] = (s0 * n2 * g3) if use else 0.0
    work[b, _W_STIFF + 21, l] = (s0 * n2 * g4) if use else 0.0
    work[b, _W_STIFF + 22, l] = (s0 * n2 * g5) if use else 0.0
    work[b, _W_STIFF + 23, l] = (n2 * mode_g0 * c1) if use else 0.0
    work[b, _W_STIFF + 24, l] = (n2 * mode_g1 * s1) if use else 0.0
    work[b, _W_STIFF + 25, l] = (n2 * mode_g2 * c1) if use else 0.0
    work[b, _W_STIFF + 26, l] = (n2 * mode_g3 * s1) if use else 0.0
    work[b, _W_STIFF + 27, l] = (s0 * g3 * g3) if use else 0.0
    work[b, _W_STIFF + 28, l] = (s0 * g3 * g4) if use else 0.0
    work[b, _W_STIFF + 29, l] = (s0 * g3 * g5) if use else 0.0
    work[b, _W_STIFF + 30, l] = (g3 * mode_g0 * c1) if use else 0.0
    work[b, _W_STIFF + 31, l] = (g3 * mode_g1 * s1) if use else 0.0
    work[b, _W_STIFF + 32, l] = (g3 * mode_g2 * c1) if use else 0.0
    work[b, _W_STIFF + 33, l] = (g3 * mode_g3 * s1) if use else 0.0
    work[b, _W_STIFF + 34, l] = (s0 * g4 * g4) if use else 0.0
    work[b, _W_STIFF + 35, l] = (s0 * g4 * g5) if use else 0.0
    work[b, _W_STIFF + 36, l] = (g4 * mode_g0 * c1) if use else 0.0
    work[b, _W_STIFF + 37, l] = (g4 * mode_g1 * s1) if use else 0.0
    work[b, _W_STIFF + 38, l] = (g4 * mode_g2 * c1) if use else 0.0
    work[b, _W_STIFF + 39, l] = (g4 * mode_g3 * s1) if use else 0.0
    work[b, _W_STIFF + 40, l] = (s0 * g5 * g5) if use else 0.0
    work[b, _W_STIFF + 41, l] = (g5 * mode_g0 * c1) if use else 0.0
    work[b, _W_STIFF + 42, l] = (g5 * mode_g1 * s1) if use else 0.0
    work[b, _W_STIFF + 43, l] = (g5 * mode_g2 * c1) if use else 0.0
    work[b, _W_STIFF + 44, l] = (g5 * mode_g3 * s1) if use else 0.0
    work[b, _W_STIFF + 45, l] = (mode_g0 * mode_g0 * cc) if use else 0.0
    work[b, _W_STIFF + 46, l] = (mode_g0 * mode_g1 * cs) if use else 0.0
    work[b, _W_STIFF + 47, l] = (mode_g0 * mode_g2 * cc) if use else 0.0
    work[b, _W_STIFF + 48, l] = (mode_g0 * mode_g3 * cs) if use else 0.0
    work[b, _W_STIFF + 49, l] = (mode_g1 * mode_g1 * s2) if use else 0.0
    work[b, _W_STIFF + 50, l] = (mode_g1 * mode_g2 * cs) if use else 0.0
    work[b, _W_STIFF + 51, l] = (mode_g1 * mode_g3 * s2) if use else 0.0
    work[b, _W_STIFF + 52, l] = (mode_g2 * mode_g2 * cc) if use else 0.0
    work[b, _W_STIFF + 53, l] = (mode_g2 * mode_g3 * cs) if use else 0.0
    work[b, _W_STIFF + 54, l] = (mode_g3 * mode_g3 * s2) if use else 0.0
    work[b, _W_STIFF + 55, l] = (slip) if use else 0.0
    work[b, _W_STIFF + 56, l] = (slip * (l0 * l0 + l1 * l1)) if use else 0.0
    # tangential parts of the modal displacements: a·b − (a·n)(b·n)
    work[b, _W_STIFF + 57, l] = (slip * (aA[0] * aA[0] + aA[1] * aA[1] + aA[2] * aA[2] - gA * gA)) if use else 0.0
    work[b, _W_STIFF + 58, l] = (slip * (aA[0] * aB[0] + aA[1] * aB[1] + aA[2] * aB[2] - gA * gB)) if use else 0.0
    work[b, _W_STIFF + 59, l] = (slip * (aB[0] * aB[0] + aB[1] * aB[1] + aB[2] * aB[2] - gB * gB)) if use else 0.0


@njit(nogil=True, inline="always")
def _move_node(work, b, l, to_b, to_l):
    """Copy node (b, l)'s table rows, height, amplitude and half-arc to (to_b, to_l)."""
    for k in range(10):
        work[to_b, _W_NODE + k, to_l] = work[b, _W_NODE + k, l]
    work[to_b, _W_Q0Z, to_l] = work[b, _W_Q0Z, l]
    work[to_b, _W_AMP, to_l] = work[b, _W_AMP, l]
    work[to_b, _W_HALF, to_l] = work[b, _W_HALF, l]


@njit(nogil=True, inline="always")
def _row3(work, row, b, l):
    """Rows ``row … row + 2`` of column ``j`` as a 3-tuple."""
    return work[b, row, l], work[b, row + 1, l], work[b, row + 2, l]


@njit(nogil=True, error_model="numpy", inline="always")
def flat_face_means(y, P, nodes, count, gauss_x, gauss_w, stiff):
    """The contact means of :func:`~trum_ros.model.averaged.contact.rhs_averaged` on the flat
    face, over the table's first ``count`` nodes.

    The normal n = R·(0, 0, −1) is the same at every point, and the lever l, the relative
    velocity v, the normal approach v·n and the tangential slip t = v − (v·n)·n are affine
    in (cos θ, sin θ) with per-node coefficients. The sums Σ w·fn·(1, c, s, c², cs, s²) and
    Σ w·ff·(1, c, s, …, s³) (c = cos θ, s = sin θ) over a node's arc then give its force,
    moment and their first harmonics exactly as the point-by-point sums would (same
    equations as :func:`~trum_ros.model.contact_layer.node_contact`, summed in another order).

    Each stage runs over the nodes at once, in blocks of :data:`_LANES` in the rows of one
    work array (see :data:`_N_WORK`), so that its loop vectorises: every node's arc (its
    height amplitude and half-arc, with :func:`branch_free_acos`); then, for the nodes that touch the
    face only (moved forward, in node order), the set-up, the quadrature points (node by
    node within each point, each node's sums in point order) and the per-node results
    including the linearisation's terms. The totals then add up node by node in node
    order, as the point-by-point path does (the perfect motor's symmetric sums cancel to
    rounding). The results agree with the former node-by-node evaluation to rounding
    (≈ 1e-16 relative).
    """
    xar, xai = y[S_XI], y[S_XID]           # X_A = xar + i·xai
    xbr, xbi = y[S_XI + 1], y[S_XID + 1]
    omega = P[P_OMEGA]
    X0, X1, X2 = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    V0, V1, V2 = y[S_VEL], y[S_VEL + 1], y[S_VEL + 2]
    Rm, w0, w1, w2 = rotor_pose(y)
    w = (w0, w1, w2)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    h, kc, cv, mu = P[P_H_COM], P[P_K_CONTACT], P[P_C_CONTACT], P[P_MU]
    reg2 = P[P_SLIP_REG] ** 2
    n = (-R02, -R12, -R22)
    face = -h
    n_nodes, n_gauss = count, gauss_x.shape[0]
    n_full = 2 * n_gauss
    linearise = stiff.shape[0] > 0
    n_blocks = (n_nodes + _LANES - 1) // _LANES
    work = np.empty((n_blocks, _N_WORK, _LANES))
    # the node table into the blocks (the loops below then touch no other array), the
    # last block padded with the last node
    full = n_nodes // _LANES
    for k in range(10):
        for b in range(full):
            for l in range(_LANES):
                work[b, _W_NODE + k, l] = nodes[k, _LANES * b + l]
        for j in range(_LANES * full, _LANES * n_blocks):
            work[full, _W_NODE + k, j - _LANES * full] = nodes[k, min(j, n_nodes - 1)]
    # every node's arc (as half_arc, with a vectorising acos)
    for b in range(n_blocks):
        for l in range(_LANES):
            q0x, q0y, q0z, C, Qzr, Qzi = node_ellipse_from_columns(
                work[b, _W_NODE, l], work[b, _W_NODE + 1, l], work[b, _W_NODE + 2, l], work[b, _W_NODE + 3, l],
                work[b, _W_NODE + 4, l], work[b, _W_NODE + 5, l], work[b, _W_NODE + 6, l], work[b, _W_NODE + 7, l],
                work[b, _W_NODE + 9, l], xar, xai, xbr, xbi, X0, X1, X2, Rm)
            amplitude = math.sqrt(Qzr * Qzr + Qzi * Qzi)
            arc = branch_free_acos(min(max((face - q0z) / amplitude, -1.0), 1.0))
            above = q0z - amplitude > face
            work[b, _W_HALF, l] = NO_CONTACT if q0z + amplitude <= face else (WHOLE_PERIOD if above else arc)
            work[b, _W_Q0Z, l], work[b, _W_AMP, l] = q0z, amplitude
    # from here on only the nodes that touch the face, in node order (moved forward in
    # place), the last block padded with the last of them
    m = 0
    for j in range(n_nodes):
        b, l = j // _LANES, j % _LANES
        if work[b, _W_HALF, l] != NO_CONTACT:
            if m != j:
                _move_node(work, b, l, m // _LANES, m % _LANES)
            m += 1
    m_blocks = (m + _LANES - 1) // _LANES
    for j in range(m, _LANES * m_blocks):
        _move_node(work, (m - 1) // _LANES, (m - 1) % _LANES, j // _LANES, j % _LANES)
    n_blocks = m_blocks
    used = 0  # the panels that any node's arc has
    for b in range(n_blocks):
      for l in range(_LANES):
        q0x, q0y, q0z, C, Qzr, Qzi = node_ellipse_from_columns(
            work[b, _W_NODE, l], work[b, _W_NODE + 1, l], work[b, _W_NODE + 2, l], work[b, _W_NODE + 3, l],
            work[b, _W_NODE + 4, l], work[b, _W_NODE + 5, l], work[b, _W_NODE + 6, l], work[b, _W_NODE + 7, l],
            work[b, _W_NODE + 9, l], xar, xai, xbr, xbi, X0, X1, X2, Rm)
        Cxr, Cxi, Cyr, Cyi, Czr, Czi = C
        amplitude = work[b, _W_AMP, l]
        # e^{iψ} at the highest point of the ellipse: θ counts from there on the arc and over
        # the whole period alike
        positive = amplitude > 0.0
        tr = Qzr / amplitude if positive else 1.0
        ti = -Qzi / amplitude if positive else 0.0
        # On the arc, e^{iψ} = top·e^{iθ}: each coordinate is q0 + Re(Q'·e^{iθ}) with Q' = Q·top
        # (for the height, Q'z = |Qz|), each stator velocity −ω·Im(C'·e^{iθ}) with C' = C·top
        # (the products as numba's complex ones)
        ar, ai = R00 * Cxr + R10 * Cyr + R20 * Czr, R00 * Cxi + R10 * Cyi + R20 * Czi
        Qxr, Qxi = ar * tr - ai * ti, ar * ti + ai * tr
        ar, ai = R01 * Cxr + R11 * Cyr + R21 * Czr, R01 * Cxi + R11 * Cyi + R21 * Czi
        Qyr, Qyi = ar * tr - ai * ti, ar * ti + ai * tr
        Ur = (-omega * (Cxr * tr - Cxi * ti), -omega * (Cyr * tr - Cyi * ti), -omega * (Czr * tr - Czi * ti))
        Ui = (-omega * (Cxr * ti + Cxi * tr), -omega * (Cyr * ti + Cyi * tr), -omega * (Czr * ti + Czi * tr))
        L0, Lc, Ls, d0, dc, ds, t0, tc, ts = flat_motion(q0x, q0y, Qxr, Qxi, Qyr, Qyi, Ur, Ui, Rm, (V0, V1, V2), w, h)
        work[b, _W_D, l], work[b, _W_D + 1, l], work[b, _W_D + 2, l] = d0, dc, ds
        work[b, _W_TOP, l], work[b, _W_TOP + 1, l] = tr, ti
        for k in range(3):
            work[b, _W_T0 + k, l], work[b, _W_TC + k, l], work[b, _W_TS + k, l] = t0[k], tc[k], ts[k]
            work[b, _W_L0 + k, l], work[b, _W_LC + k, l], work[b, _W_LS + k, l] = L0[k], Lc[k], Ls[k]
    # the panels of every arc, in a loop of their own (inside the set-up's, that loop no
    # longer vectorised): cut where the slip turns (circumferentially, radially) and the
    # pressure ends
    reg = P[P_SLIP_REG]
    for b in range(n_blocks):
        for l in range(_LANES):
            panels = arc_panels(work[b, _W_HALF, l], work[b, _W_NODE + 1, l], work[b, _W_NODE + 2, l],
                                (work[b, _W_T0, l], work[b, _W_TC, l], work[b, _W_TS, l]),
                                (work[b, _W_T0 + 1, l], work[b, _W_TC + 1, l], work[b, _W_TS + 1, l]),
                                (kc * (work[b, _W_Q0Z, l] + h) + cv * work[b, _W_D, l],
                                 kc * work[b, _W_AMP, l] + cv * work[b, _W_D + 1, l], cv * work[b, _W_D + 2, l]), reg)
            for k in range(MAX_PANELS):
                work[b, _W_PANEL + 2 * k, l], work[b, _W_PANEL + 2 * k + 1, l] = panels[k]
    whole = False
    for j in range(m):
        whole = whole or work[j // _LANES, _W_HALF, j % _LANES] == WHOLE_PERIOD
        # counted here, not in the loop above: a reduction there keeps it from vectorising
        for k in range(MAX_PANELS):
            used = used if work[j // _LANES, _W_PANEL + 2 * k + 1, j % _LANES] == 0.0 else max(used, k + 1)
    for b in range(n_blocks):
        for k in range(_N_SUMS):
            for l in range(_LANES):
                work[b, _W_SUMS + k, l] = 0.0
        for l in range(_LANES):
            work[b, _W_LAST, l] = 1.0
    # the Gauss points on every panel of every arc, each point's cos/sin computed in place
    # (as fill_panels does); the nodes that touch over the whole period have no panels
    for k in range(used):
        for g in range(n_gauss):
            x, weight = gauss_x[g], gauss_w[g] / (2.0 * math.pi)
            for b in range(n_blocks):
                for l in range(_LANES):
                    width = work[b, _W_PANEL + 2 * k + 1, l]
                    c, s = cos_sin(work[b, _W_PANEL + 2 * k, l] + width * x)
                    _flat_point(work, b, l, c, s, width * weight, h, kc, cv, mu, reg2, linearise)
    if whole:
        # the nodes that touch over the whole period: equally spaced points, the others
        # weight 0 (a rotor at rest on the teeth has every node here: one pass over all)
        for g in range(n_full):
            offset = 2.0 * math.pi * g / n_full
            c, s = math.cos(offset), math.sin(offset)
            for b in range(n_blocks):
                for l in range(_LANES):
                    period_weight = 1.0 / n_full if work[b, _W_HALF, l] == WHOLE_PERIOD else 0.0
                    _flat_point(work, b, l, c, s, period_weight, h, kc, cv, mu, reg2, linearise)
    for b in range(n_blocks):
      for l in range(_LANES):
        dA = work[b, _W_NODE + 8, l]
        t0, tc, ts = _row3(work, _W_T0, b, l), _row3(work, _W_TC, b, l), _row3(work, _W_TS, b, l)
        L0, Lc, Ls = _row3(work, _W_L0, b, l), _row3(work, _W_LC, b, l), _row3(work, _W_LS, b, l)
        N0, Nc, Ns, Ncc, Ncs, Nss = (work[b, _W_N, l], work[b, _W_N + 1, l], work[b, _W_N + 2, l],
                                     work[b, _W_N + 3, l], work[b, _W_N + 4, l], work[b, _W_N + 5, l])
        T0, Tc, Ts, Tcc, Tcs, Tss = (work[b, _W_T, l], work[b, _W_T + 1, l], work[b, _W_T + 2, l],
                                     work[b, _W_T + 3, l], work[b, _W_T + 4, l], work[b, _W_T + 5, l])
        G0 = _weighted_force(n, t0, tc, ts, N0, T0, Tc, Ts)
        Gc = _weighted_force(n, t0, tc, ts, Nc, Tc, Tcc, Tcs)
        Gs = _weighted_force(n, t0, tc, ts, Ns, Ts, Tcs, Tss)
        force = _scaled(dA, G0)
        moment = _scaled(dA, _add(_cross(L0, G0), _cross(Lc, Gc), _cross(Ls, Gs)))
        hFr, hFi = _scaled(2.0 * dA, Gc), _scaled(-2.0 * dA, Gs)
        for k in range(3):
            work[b, _W_FORCE + k, l], work[b, _W_MOMENT + k, l] = force[k], moment[k]
        work[b, _W_ENERGY, l] = work[b, _W_E, l]
        work[b, _W_ENERGY + 1, l] = 0.5 * kc * dA * work[b, _W_E + 1, l]
        work[b, _W_ENERGY + 2, l] = dA * work[b, _W_E + 2, l]
        work[b, _W_ENERGY + 3, l] = dA * work[b, _W_E + 3, l]
        # the modal forces' weights of the node force (virtual work)
        ct, st, sn, cn = work[b, _W_NODE + 1, l], work[b, _W_NODE + 2, l], work[b, _W_NODE + 3, l], work[b, _W_NODE + 4, l]
        Rr, lr, lt = work[b, _W_NODE + 5, l], work[b, _W_NODE + 6, l], work[b, _W_NODE + 7, l]
        aA = (ct * lr * sn - st * lt * cn, st * lr * sn + ct * lt * cn, Rr * sn)
        aB = (ct * lr * cn + st * lt * sn, st * lr * cn - ct * lt * sn, Rr * cn)
        # back to the wave phase: e^{−iψ} = conj(top)·e^{−iθ}
        br, bi = work[b, _W_TOP, l], -work[b, _W_TOP + 1, l]
        re = hFr[0] * aA[0] + hFr[1] * aA[1] + hFr[2] * aA[2]
        im = hFi[0] * aA[0] + hFi[1] * aA[1] + hFi[2] * aA[2]
        work[b, _W_QA, l], work[b, _W_QA + 1, l] = br * re - bi * im, br * im + bi * re
        re = hFr[0] * aB[0] + hFr[1] * aB[1] + hFr[2] * aB[2]
        im = hFi[0] * aB[0] + hFi[1] * aB[1] + hFi[2] * aB[2]
        work[b, _W_QB, l], work[b, _W_QB + 1, l] = br * re - bi * im, br * im + bi * re
        if linearise:
            Tccc, Tccs, Tcss, Tsss = work[b, _W_T + 6, l], work[b, _W_T + 7, l], work[b, _W_T + 8, l], work[b, _W_T + 9, l]
            # Σ w·e^{−iθ}·l × f with l = L0 + Lc·c + Ls·s
            Gcc = _weighted_force(n, t0, tc, ts, Ncc, Tcc, Tccc, Tccs)
            Gcs = _weighted_force(n, t0, tc, ts, Ncs, Tcs, Tccs, Tcss)
            Gss = _weighted_force(n, t0, tc, ts, Nss, Tss, Tcss, Tsss)
            hMr = _scaled(2.0 * dA, _add(_cross(L0, Gc), _cross(Lc, Gcc), _cross(Ls, Gcs)))
            hMi = _scaled(-2.0 * dA, _add(_cross(L0, Gs), _cross(Lc, Gcs), _cross(Ls, Gss)))
            last_c, last_s = work[b, _W_LAST, l], work[b, _W_LAST + 1, l]
            lever = _add(L0, _scaled(last_c, Lc), _scaled(last_s, Ls))
            for k in range(3):
                work[b, _W_FH + 2 * k, l] = br * hFr[k] - bi * hFi[k]
                work[b, _W_FH + 2 * k + 1, l] = br * hFi[k] + bi * hFr[k]
                work[b, _W_MH + 2 * k, l] = br * hMr[k] - bi * hMi[k]
                work[b, _W_MH + 2 * k + 1, l] = br * hMi[k] + bi * hMr[k]
            # the linearisation's moments Σ w·k·dA·(1, c, s, c², cs, s²) and Σ w·c_slip
            k_dA = kc * dA
            s0 = k_dA * work[b, _W_K, l]
            # the nodes that add to it: pushed (s0 > 0), not padding
            use = (s0 > 0.0) & (_LANES * b + l < m)
            _linearise_terms(work, b, l, use, work[b, _W_TOP, l], work[b, _W_TOP + 1, l], s0,
                             k_dA * work[b, _W_K + 1, l], k_dA * work[b, _W_K + 2, l], k_dA * work[b, _W_K + 3, l],
                             k_dA * work[b, _W_K + 4, l], k_dA * work[b, _W_K + 5, l], dA * T0,
                             n[0], n[1], n[2], lever[0], lever[1], lever[2], aA, aB)

    F0 = F1 = F2 = 0.0
    M0 = M1 = M2 = 0.0
    QA = QB = 0j
    FH0 = FH1 = FH2 = 0j
    MH0 = MH1 = MH2 = 0j
    contacts = elastic = d_fric = d_visc = 0.0
    if linearise:
        stiff[:] = 0.0
    for j in range(m):
        b, l = j // _LANES, j % _LANES
        # the rotor gets the opposite of the force on the stator node
        F0 -= work[b, _W_FORCE, l]
        F1 -= work[b, _W_FORCE + 1, l]
        F2 -= work[b, _W_FORCE + 2, l]
        M0 -= work[b, _W_MOMENT, l]
        M1 -= work[b, _W_MOMENT + 1, l]
        M2 -= work[b, _W_MOMENT + 2, l]
        contacts += work[b, _W_ENERGY, l]
        elastic += work[b, _W_ENERGY + 1, l]
        d_visc += work[b, _W_ENERGY + 2, l]
        d_fric += work[b, _W_ENERGY + 3, l]
        QA += complex(work[b, _W_QA, l], work[b, _W_QA + 1, l])
        QB += complex(work[b, _W_QB, l], work[b, _W_QB + 1, l])
        if linearise:
            FH0 -= complex(work[b, _W_FH, l], work[b, _W_FH + 1, l])
            FH1 -= complex(work[b, _W_FH + 2, l], work[b, _W_FH + 3, l])
            FH2 -= complex(work[b, _W_FH + 4, l], work[b, _W_FH + 5, l])
            MH0 -= complex(work[b, _W_MH, l], work[b, _W_MH + 1, l])
            MH1 -= complex(work[b, _W_MH + 2, l], work[b, _W_MH + 3, l])
            MH2 -= complex(work[b, _W_MH + 4, l], work[b, _W_MH + 5, l])
    if linearise:
        # the linearisation as linearise_node's sums, node by node in node order per entry
        # (the nodes that do not add hold 0), eight nodes of a block at a time
        terms = np.zeros(_N_TERMS)
        for b in range(n_blocks):
            for e in range(_N_TERMS):
                s = terms[e]
                for l in range(_LANES):
                    s += work[b, _W_STIFF + e, l]
                terms[e] = s
        e = 0
        for a in range(N_COORDS):
            for col in range(a, N_COORDS):
                stiff[a * N_COORDS + col] = terms[e]
                e += 1
        for k in range(5):
            stiff[STIFF_SLIP_LATERAL + k] = terms[e + k]
    return (F0, F1, F2, M0, M1, M2, QA, QB, FH0, FH1, FH2, MH0, MH1, MH2, contacts, elastic, d_fric, d_visc)
