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
from trum_ros.model.outputs import output_arrays, output_row
from trum_ros.model.layout import (
    A_CONTACTS, A_ELASTIC, A_FORCE, A_HOLD_TORQUE, A_MOMENT, N_AUX, AA_CONTACTS, AA_ELASTIC, AA_FORCE, AA_FORCE_H1, AA_HOLD_TORQUE, AA_MOMENT, AA_MOMENT_H1, AA_QMODAL,
    N_AUX_AVERAGED, P_C_CONTACT, P_CA, P_CONE, P_COUPLING, P_CR, P_CURV, P_CZ, P_H_COM, P_HOLD_SPIN,
    P_I_AXIAL, P_I_TILT, P_K_CONTACT, P_KA, P_KR, P_KZ, P_MASS, P_MODAL_C, P_MODAL_K, P_MODAL_M, P_OMEGA,
    P_MU, P_PHI, P_RHO_REF, P_SLIP_REG, P_VA, P_VB, S_ANG, S_D_CONTACT, S_D_FRICTION, S_D_MODAL, S_E_DRIVE, S_OMB, S_PHASE,
    S_POS, S_VEL, S_XI, S_XID,
)


#: The contact's linearisation (``stiff``), which the implicit step uses: a 10×10 stiffness
#: (row-major, upper triangle filled) over the rotor's rigid-body displacement (x, y, z, θx,
#: θy, θz; stator frame, about the centre of mass) and the envelopes (Re X_A, Im X_A, Re X_B,
#: Im X_B), the period-mean ⟨k·g·gᵀ⟩ of the normal contact with g the gradient of the
#: penetration; then the friction's damping per unit slip speed (in stick, the regularised
#: friction is a stiff viscous damper): laterally, in spin, and of the modal coordinates
#: (AA, AB, BB; its part that does not rotate with the wave phase).
N_COORDS = 10
STIFF_SLIP_LATERAL = 100
STIFF_SLIP_SPIN = 101
STIFF_MODAL_SLIP = 102
N_STIFF = 105


@njit(nogil=True, error_model="numpy", inline="always")
def _linearise_node(stiff, top, s0, sc, ss, scc, scs, sss, slip, n0, n1, n2, l0, l1, l2,
                    aAx, aAy, aAz, aBx, aBy, aBz):
    """Add one node to the linearisation (see :data:`N_STIFF`).

    ``s0 … sss`` are the node's moments Σ w·k·dA·(1, cos θ, sin θ, cos², cos·sin, sin²) over
    its arc (θ from the top of the ellipse, e^{iψ} = top·e^{iθ}), ``slip`` is Σ w·c_slip, n
    and l the contact normal and lever (they change by µm over the period: one per node).
    The penetration changes by n·(dX + dθ × l) − (n·a_A)·dξ_A − (n·a_B)·dξ_B, with
    ξ = Re X·cos ψ − Im X·sin ψ.
    """
    tr, ti = top.real, top.imag
    c1, s1 = tr * sc - ti * ss, ti * sc + tr * ss            # Σ k·cos ψ, Σ k·sin ψ
    cc = tr * tr * scc - 2.0 * tr * ti * scs + ti * ti * sss  # Σ k·cos² ψ
    cs = tr * ti * scc + (tr * tr - ti * ti) * scs - tr * ti * sss
    s2 = ti * ti * scc + 2.0 * tr * ti * scs + tr * tr * sss
    gA = n0 * aAx + n1 * aAy + n2 * aAz
    gB = n0 * aBx + n1 * aBy + n2 * aBz
    g = (n0, n1, n2, l1 * n2 - l2 * n1, l2 * n0 - l0 * n2, l0 * n1 - l1 * n0)
    # the envelope gradient is (−gA cos ψ, gA sin ψ, −gB cos ψ, gB sin ψ)
    mode_g = (-gA, gA, -gB, gB)
    first = (c1, s1, c1, s1)
    for a in range(6):
        for b in range(a, 6):
            stiff[a * N_COORDS + b] += s0 * g[a] * g[b]
        for b in range(4):
            stiff[a * N_COORDS + 6 + b] += g[a] * mode_g[b] * first[b]
    second = ((cc, cs), (cs, s2))
    for a in range(4):
        for b in range(a, 4):
            stiff[(6 + a) * N_COORDS + 6 + b] += mode_g[a] * mode_g[b] * second[a % 2][b % 2]
    stiff[STIFF_SLIP_LATERAL] += slip
    stiff[STIFF_SLIP_SPIN] += slip * (l0 * l0 + l1 * l1)
    # tangential parts of the modal displacements: a·b − (a·n)(b·n)
    stiff[STIFF_MODAL_SLIP] += slip * (aAx * aAx + aAy * aAy + aAz * aAz - gA * gA)
    stiff[STIFF_MODAL_SLIP + 1] += slip * (aAx * aBx + aAy * aBy + aAz * aBz - gA * gB)
    stiff[STIFF_MODAL_SLIP + 2] += slip * (aBx * aBx + aBy * aBy + aBz * aBz - gB * gB)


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


#: Taylor coefficients of sin(t)/t and cos(t) in t², highest first: to degree 22, their
#: truncation error on |t| ≤ π/2 is below 1e-18
_SIN_SERIES = tuple((-1) ** k / math.factorial(2 * k + 1) for k in range(10, -1, -1))
_COS_SERIES = tuple((-1) ** k / math.factorial(2 * k) for k in range(11, -1, -1))


@njit(nogil=True, inline="always")
def _cos_sin(x):
    """cos x and sin x for |x| ≤ π, within 6e-16: the half angle's series and the
    double-angle formulas. Half the cost of two libm calls, and the three pairs of an arc
    evaluate side by side."""
    t = 0.5 * x
    u = t * t
    s = c = 0.0
    for a in _SIN_SERIES:
        s = s * u + a
    for a in _COS_SERIES:
        c = c * u + a
    s *= t
    return c * c - s * s, 2.0 * s * c


#: :func:`_half_arc` of a node that never touches the face, and of one that touches over the
#: whole period (wider than any arc, |half-arc| ≤ π)
_NO_CONTACT = -1.0
_WHOLE_PERIOD = 4.0


@njit(nogil=True, error_model="numpy", inline="always")
def _node_ellipse(nodes, j, xar, xai, xbr, xbi, X0, X1, X2, Rm, P, curved):
    """Node ``j`` over the period in the rotor frame, q0 + Re(C_rot·e^{iψ}).

    Returns (q0x, q0y, q0z, C, Qzr, Qzi, face): C = (Cx, Cy, Cz) (re, im) the stator-frame
    amplitudes of its displacement, Qz that of its height, ``face`` the face's height
    below it."""
    q0x, q0y, q0z, C, Qzr, Qzi = _ellipse(nodes[0, j], nodes[1, j], nodes[2, j], nodes[3, j], nodes[4, j],
                                          nodes[5, j], nodes[6, j], nodes[7, j], nodes[9, j],
                                          xar, xai, xbr, xbi, X0, X1, X2, Rm)
    face = -P[P_H_COM]
    if curved:
        s = math.sqrt(q0x * q0x + q0y * q0y) - P[P_RHO_REF]
        face = -P[P_H_COM] + P[P_CONE] * s + P[P_CURV] * s * s
    return q0x, q0y, q0z, C, Qzr, Qzi, face


@njit(nogil=True, error_model="numpy", inline="always")
def _ellipse(r, ct, st, sn, cn, Rr, lr, lt, rise, xar, xai, xbr, xbi, X0, X1, X2, Rm):
    """:func:`_node_ellipse` from the node's columns of the node table (r, cos θ, sin θ of
    its position, the mode shapes' sin nθ, cos nθ, its radial, circumferential and
    tangential lever factors and its rise), without the face."""
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    # real arithmetic: numba multiplies a float by a complex as two complex numbers
    Zr, Zi = xar * sn + xbr * cn, xai * sn + xbi * cn        # W(ψ) = Re(Z e^{iψ})
    Ztr, Zti = xar * cn - xbr * sn, xai * cn - xbi * sn      # tangential shape: Wt(ψ) = Re(Zt e^{iψ})
    p0x, p0y, p0z = r * ct - X0, r * st - X1, rise - X2
    Cxr, Cxi = lr * Zr * ct - lt * Ztr * st, lr * Zi * ct - lt * Zti * st
    Cyr, Cyi = lr * Zr * st + lt * Ztr * ct, lr * Zi * st + lt * Zti * ct
    Czr, Czi = Rr * Zr, Rr * Zi
    q0x = R00 * p0x + R10 * p0y + R20 * p0z
    q0y = R01 * p0x + R11 * p0y + R21 * p0z
    q0z = R02 * p0x + R12 * p0y + R22 * p0z
    Qzr = R02 * Cxr + R12 * Cyr + R22 * Czr
    Qzi = R02 * Cxi + R12 * Cyi + R22 * Czi
    return q0x, q0y, q0z, (Cxr, Cxi, Cyr, Cyi, Czr, Czi), Qzr, Qzi


#: fdlibm's rational approximation of asin: asin x = x + x·z·P(z)/Q(z), z = x², |x| ≤ ½
_ASIN_P = (3.47933107596021167570e-05, 7.91534994289814532176e-04, -4.00555345006794114027e-02,
           2.01212532134862925881e-01, -3.25565818622400915405e-01, 1.66666666666666657415e-01)
_ASIN_Q = (7.70381505559019352791e-02, -6.88283971605453293030e-01, 2.02094576023350569471e+00,
           -2.40339491173441421878e+00, 1.0)
_PIO2_HI, _PIO2_LO = 1.57079632679489655800e+00, 6.12323399573676603587e-17


@njit(nogil=True, error_model="numpy", inline="always")
def _acos(x):
    """acos x for |x| ≤ 1 within a few ulp (fdlibm's method without its branches): selects
    only, so that a loop over the nodes vectorises (math.acos does not)."""
    small = abs(x) < 0.5
    # |x| < ½: π/2 − asin x; else with z = (1 − |x|)/2: 2·asin √z (x > 0), π − 2·asin √z
    z = x * x if small else 0.5 * (1.0 - abs(x))
    p = 0.0
    for a in _ASIN_P:
        p = p * z + a
    q = 0.0
    for a in _ASIN_Q:
        q = q * z + a
    r = z * p / q
    s = math.sqrt(z)
    if small:
        return _PIO2_HI - (x - (_PIO2_LO - x * r))
    if x > 0.0:
        return 2.0 * (s + s * r)
    return 2.0 * _PIO2_HI - 2.0 * (s + (r * s - _PIO2_LO))


@njit(nogil=True, error_model="numpy", inline="always")
def _half_arc(q0z, amplitude, face):
    """Half-width of the arc of the period on which a node of height q0z + amplitude·cos θ
    is above the face, or :data:`_NO_CONTACT` / :data:`_WHOLE_PERIOD`."""
    if q0z + amplitude <= face:
        return _NO_CONTACT
    if q0z - amplitude > face:
        return _WHOLE_PERIOD
    return math.acos((face - q0z) / amplitude)


@njit(nogil=True, error_model="numpy", inline="always")
def _fill_arcs(quad, half_arcs, gauss_x, gauss_w, mirrored):
    """Cosines, sines and weights (``quad[0..2, g, j]``) of the Gauss points over every
    node's arc, point by point over all nodes (the loop over the nodes vectorises; nodes
    without an arc get unused values); mirrored offsets share one cos/sin (cos(−a) = cos a,
    sin(−a) = −sin a exactly)."""
    n = gauss_x.shape[0]
    for g in range((n + 1) // 2 if mirrored else n):
        m = n - 1 - g
        for j in range(half_arcs.shape[0]):
            c, s = _cos_sin(half_arcs[j] * gauss_x[g])
            if mirrored:
                quad[0, m, j], quad[1, m, j] = c, -s
                quad[2, m, j] = half_arcs[j] * gauss_w[m] / (2.0 * math.pi)
            quad[0, g, j], quad[1, g, j] = c, s
            quad[2, g, j] = half_arcs[j] * gauss_w[g] / (2.0 * math.pi)


@njit(nogil=True, error_model="numpy", inline="always")
def _fill_period(quad, col, count):
    """Cosines, sines and weights (``quad[0..2, g, col]``, g < ``count``) of equally spaced
    points over the whole period."""
    for g in range(count):
        offset = 2.0 * math.pi * g / count
        quad[0, g, col], quad[1, g, col], quad[2, g, col] = math.cos(offset), math.sin(offset), 1.0 / count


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


@njit(nogil=True, inline="always")
def _weighted_force(n, t0, tc, ts, N, T, Tc, Ts):
    """Σ w·φ·f over the arc for one weight function φ, with f = fn·n + ff·(t0 + tc·cos θ +
    ts·sin θ): N = Σ w·φ·fn and T, Tc, Ts = Σ w·φ·ff·(1, cos θ, sin θ)."""
    return (N * n[0] + T * t0[0] + Tc * tc[0] + Ts * ts[0],
            N * n[1] + T * t0[1] + Tc * tc[1] + Ts * ts[1],
            N * n[2] + T * t0[2] + Tc * tc[2] + Ts * ts[2])


#: rows of the flat face's per-node work array (:func:`_flat_means`): a structure of arrays,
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
#: the node table's 10 rows (see :func:`_ellipse`; the area in row 8)
_W_NODE = 80
#: the node's terms of the linearisation (:func:`_linearise_terms`)
_W_STIFF, _N_TERMS = 90, 60
_N_WORK = 150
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
    the flat face (see :func:`_flat_means`). Per point only the penetration, the pressure
    (clipped at 0), |t| and the normal and friction force magnitudes fn, ff are evaluated:
    the same equations as :func:`node_contact`."""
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
    """:func:`_linearise_node`'s terms of node (b, l) into its rows from :data:`_W_STIFF`:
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
def _flat_means(y, P, nodes, gauss_x, gauss_w, stiff):
    """:func:`_contact_means` for the flat face, by moments and node-parallel.

    The normal n = R·(0, 0, −1) is the same at every point, and the lever l, the relative
    velocity v, the normal approach v·n and the tangential slip t = v − (v·n)·n are affine
    in (cos θ, sin θ) with per-node coefficients. The sums Σ w·fn·(1, c, s, c², cs, s²) and
    Σ w·ff·(1, c, s, …, s³) (c = cos θ, s = sin θ) over a node's arc then give its force,
    moment and their first harmonics exactly as the point-by-point sums would (same
    equations as :func:`node_contact`, summed in another order).

    Each stage runs over the nodes at once, in blocks of :data:`_LANES` in the rows of one
    work array (see :data:`_N_WORK`), so that its loop vectorises: every node's arc (its
    height amplitude and half-arc, with :func:`_acos`); then, for the nodes that touch the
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
    n_nodes, n_gauss = nodes.shape[1], gauss_x.shape[0]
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
    # every node's arc (as _half_arc, with a vectorising acos)
    for b in range(n_blocks):
        for l in range(_LANES):
            q0x, q0y, q0z, C, Qzr, Qzi = _ellipse(
                work[b, _W_NODE, l], work[b, _W_NODE + 1, l], work[b, _W_NODE + 2, l], work[b, _W_NODE + 3, l],
                work[b, _W_NODE + 4, l], work[b, _W_NODE + 5, l], work[b, _W_NODE + 6, l], work[b, _W_NODE + 7, l],
                work[b, _W_NODE + 9, l], xar, xai, xbr, xbi, X0, X1, X2, Rm)
            amplitude = math.sqrt(Qzr * Qzr + Qzi * Qzi)
            arc = _acos(min(max((face - q0z) / amplitude, -1.0), 1.0))
            above = q0z - amplitude > face
            work[b, _W_HALF, l] = _NO_CONTACT if q0z + amplitude <= face else (_WHOLE_PERIOD if above else arc)
            work[b, _W_Q0Z, l], work[b, _W_AMP, l] = q0z, amplitude
    # from here on only the nodes that touch the face, in node order (moved forward in
    # place), the last block padded with the last of them
    m = 0
    for j in range(n_nodes):
        b, l = j // _LANES, j % _LANES
        if work[b, _W_HALF, l] != _NO_CONTACT:
            if m != j:
                _move_node(work, b, l, m // _LANES, m % _LANES)
            m += 1
    m_blocks = (m + _LANES - 1) // _LANES
    for j in range(m, _LANES * m_blocks):
        _move_node(work, (m - 1) // _LANES, (m - 1) % _LANES, j // _LANES, j % _LANES)
    n_blocks = m_blocks
    for b in range(n_blocks):
      for l in range(_LANES):
        q0x, q0y, q0z, C, Qzr, Qzi = _ellipse(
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
        # lever l = R·(qx, qy, −h) = L0 + Lc·c + Ls·s
        L0 = (R00 * q0x + R01 * q0y - h * R02, R10 * q0x + R11 * q0y - h * R12, R20 * q0x + R21 * q0y - h * R22)
        Lc = (R00 * Qxr + R01 * Qyr, R10 * Qxr + R11 * Qyr, R20 * Qxr + R21 * Qyr)
        Ls = (-(R00 * Qxi + R01 * Qyi), -(R10 * Qxi + R11 * Qyi), -(R20 * Qxi + R21 * Qyi))
        # relative velocity v = V + ω × l − vs, split into normal approach and tangential slip
        wL = _cross(w, L0)
        d0, t0 = _normal_split((V0 + wL[0], V1 + wL[1], V2 + wL[2]), n)
        wL = _cross(w, Lc)
        dc, tc = _normal_split((wL[0] - Ui[0], wL[1] - Ui[1], wL[2] - Ui[2]), n)
        wL = _cross(w, Ls)
        ds, ts = _normal_split((wL[0] - Ur[0], wL[1] - Ur[1], wL[2] - Ur[2]), n)
        work[b, _W_D, l], work[b, _W_D + 1, l], work[b, _W_D + 2, l] = d0, dc, ds
        work[b, _W_TOP, l], work[b, _W_TOP + 1, l] = tr, ti
        for k in range(3):
            work[b, _W_T0 + k, l], work[b, _W_TC + k, l], work[b, _W_TS + k, l] = t0[k], tc[k], ts[k]
            work[b, _W_L0 + k, l], work[b, _W_LC + k, l], work[b, _W_LS + k, l] = L0[k], Lc[k], Ls[k]
    whole = False
    for j in range(m):
        whole = whole or work[j // _LANES, _W_HALF, j % _LANES] == _WHOLE_PERIOD
    for b in range(n_blocks):
        for k in range(_N_SUMS):
            for l in range(_LANES):
                work[b, _W_SUMS + k, l] = 0.0
        for l in range(_LANES):
            work[b, _W_LAST, l] = 1.0
    # the Gauss points of every arc, each point's cos/sin computed in place (as _fill_arcs
    # does; the mirrored points' values agree exactly: the series is odd/even); the nodes
    # that touch over the whole period take weight 0 here
    for g in range(n_gauss):
        x, weight = gauss_x[g], gauss_w[g] / (2.0 * math.pi)
        for b in range(n_blocks):
            for l in range(_LANES):
                half = work[b, _W_HALF, l]
                c, s = _cos_sin(half * x)
                arc_weight = half * weight if half != _WHOLE_PERIOD else 0.0
                _flat_point(work, b, l, c, s, arc_weight, h, kc, cv, mu, reg2, linearise)
    if whole:
        # the nodes that touch over the whole period: equally spaced points, the others
        # weight 0 (a rotor at rest on the teeth has every node here: one pass over all)
        for g in range(n_full):
            offset = 2.0 * math.pi * g / n_full
            c, s = math.cos(offset), math.sin(offset)
            for b in range(n_blocks):
                for l in range(_LANES):
                    period_weight = 1.0 / n_full if work[b, _W_HALF, l] == _WHOLE_PERIOD else 0.0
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
        # the linearisation as _linearise_node's sums, node by node in node order per entry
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


@njit(nogil=True, error_model="numpy", inline="always")
def _contact_means(y, P, nodes, gauss_x, gauss_w, curved, stiff):
    """Period means and first harmonics of the contact of every node, by quadrature over its
    contact arc, point by point (:func:`_general_arc`; :func:`_flat_means` is the flat
    face's by moments). ``curved`` is a constant at each call site. A non-empty ``stiff`` asks for everything: the contact's
    linearisation into it (see :data:`N_STIFF`) and the first harmonics of the rotor force
    and moment; without it (an inner stage of the step) they are left at 0."""
    xar, xai = y[S_XI], y[S_XID]           # X_A = xar + i·xai
    xbr, xbi = y[S_XI + 1], y[S_XID + 1]
    omega = P[P_OMEGA]
    X0, X1, X2 = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    V = (y[S_VEL], y[S_VEL + 1], y[S_VEL + 2])
    Rm, w0, w1, w2 = rotor_pose(y)
    w = (w0, w1, w2)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    n_nodes, n_gauss = nodes.shape[1], gauss_x.shape[0]
    n_full = 2 * n_gauss
    # first every node's arc, then the quadrature points of all arcs at once (the costly
    # cos/sin vectorise over the nodes), the whole period's in the last column
    half_arcs = np.empty(n_nodes)
    quad = np.empty((3, n_full, n_nodes + 1))
    whole = False
    for j in range(n_nodes):
        q0x, q0y, q0z, C, Qzr, Qzi, face = _node_ellipse(nodes, j, xar, xai, xbr, xbi, X0, X1, X2, Rm, P, curved)
        half_arcs[j] = _half_arc(q0z, math.sqrt(Qzr * Qzr + Qzi * Qzi), face)
        whole = whole or half_arcs[j] == _WHOLE_PERIOD
    mirrored = True
    for g in range(n_gauss):
        if gauss_x[n_gauss - 1 - g] != -gauss_x[g]:
            mirrored = False
    _fill_arcs(quad, half_arcs, gauss_x, gauss_w, mirrored)
    if whole:
        _fill_period(quad, n_nodes, n_full)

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
        if half_arcs[j] == _NO_CONTACT:
            continue  # never reaches the face during the period
        q0x, q0y, q0z, C, Qzr, Qzi, face = _node_ellipse(nodes, j, xar, xai, xbr, xbi, X0, X1, X2, Rm, P, curved)
        Cxr, Cxi, Cyr, Cyi, Czr, Czi = C
        amplitude = math.sqrt(Qzr * Qzr + Qzi * Qzi)
        # e^{iψ} at the highest point of the ellipse: θ counts from there on the arc and over
        # the whole period alike
        top = complex(Qzr / amplitude, -Qzi / amplitude) if amplitude > 0.0 else complex(1.0, 0.0)
        col, count = (n_nodes, n_full) if half_arcs[j] == _WHOLE_PERIOD else (j, n_gauss)
        dA = nodes[8, j]
        # On the arc, e^{iψ} = top·e^{iθ}: each coordinate is q0 + Re(Q'·e^{iθ}) with Q' = Q·top
        # (for the height, Q'z = |Qz|), each stator velocity −ω·Im(C'·e^{iθ}) with C' = C·top.
        Qx = complex(R00 * Cxr + R10 * Cyr + R20 * Czr, R00 * Cxi + R10 * Cyi + R20 * Czi) * top
        Qy = complex(R01 * Cxr + R11 * Cyr + R21 * Czr, R01 * Cxi + R11 * Cyi + R21 * Czi) * top
        Ux, Uy, Uz = complex(Cxr, Cxi) * top, complex(Cyr, Cyi) * top, complex(Czr, Czi) * top
        Ur = (-omega * Ux.real, -omega * Uy.real, -omega * Uz.real)
        Ui = (-omega * Ux.imag, -omega * Uy.imag, -omega * Uz.imag)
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
                _linearise_node(stiff, top, s0, sc, ss, scc, scs, sss, slip, normal[0], normal[1], normal[2],
                                lever[0], lever[1], lever[2], aAx, aAy, aAz, aBx, aBy, aBz)
    return (F0, F1, F2, M0, M1, M2, QA, QB, FH0, FH1, FH2, MH0, MH1, MH2, contacts, elastic, d_fric, d_visc)


# fastmath "contract" only: a·b + c may fuse into one FMA (one rounding fewer); no reordering
# of sums, so the perfect motor's symmetric cancellations stay at rounding level (~1e-14 N).
@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def rhs_averaged(y, P, nodes, gauss_x, gauss_w, dy, aux, stiff):
    """Evaluate the averaged model's dy/dt into ``dy`` and its period averages into ``aux``;
    if ``stiff`` is not empty, also the contact's linearisation into it and the first
    harmonics of the rotor force and moment into ``aux`` (else those are 0)."""
    if P[P_CONE] != 0.0 or P[P_CURV] != 0.0:
        sums = _contact_means(y, P, nodes, gauss_x, gauss_w, True, stiff)
    else:
        sums = _flat_means(y, P, nodes, gauss_x, gauss_w, stiff)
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


#: γ of the two-stage Rosenbrock-W method ROS2 (Verwer et al. 1999): order 2 for any
#: approximation of the Jacobian, L-stable with the exact one for γ = 1 ± 1/√2. The smaller
#: root damps the slow oscillations far less: per period of a 1 kHz mode at a 50 µs step it
#: keeps 99.9 % of the amplitude (γ = 1 + 1/√2: 60 %), of a 3.3 kHz one 98 %, while the
#: ≈ 25 kHz contact modes, which the step cannot resolve, are damped (54 % per step).
_GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
#: the spin rate's error scale is ``tolerance`` times its size plus this: a servo positions
#: the arm to 10⁻⁷ rad, and a rotor held by friction or crawling at a few mrad/s must not
#: wander by the 1 % of 100 rad/s a fixed scale allowed (measured: 0.2 track, 15 nm, of
#: chatter at rest with 40 µs chunks)
SPIN_RATE_FLOOR_RAD_S = 1e-2
#: a step longer than the ripple step (``averaged.time_step_s``) is taken only while the
#: rotor spins steadily (:func:`integrate_averaged`) and is laterally still: the error of
#: its lateral offset and tilt within this fraction
#: of their error scales (with the default tolerance 1 pm of offset, 0.01 nrad of tilt).
#: Below that the ROS2 step's damping of the lightly damped spring modes (the 1 kHz ripple,
#: the 3.3 kHz tilt whirl), which a long step does not resolve, changes nothing anybody
#: reads (a servo's PES floor is ≈ 20 pm); a perfect motor stays there by symmetry. The
#: axial motion is left to the tolerance: on the teeth its mode is the ≈ 25 kHz contact
#: mode that no step resolves, and it follows the spin rate quasi-statically
QUIET_FRACTION = 1e-4
#: the state components of the rotor's lateral motion and tilt
_LATERAL_MOTION = (S_POS, S_POS + 1, S_VEL, S_VEL + 1, S_ANG, S_ANG + 1, S_OMB, S_OMB + 1)


@njit(nogil=True, inline="always")
def _contact_stiffness(stiff, i, j, hold):
    """Entry (i, j) of the symmetric contact stiffness; a held spin has no θz coordinate."""
    if hold and (i == 5 or j == 5):
        return 0.0
    return stiff[min(i, j) * N_COORDS + max(i, j)]


@njit(nogil=True, error_model="numpy", inline="always")
def _factor_w(P, stiff, gh, A, pivots):
    """LU factors (partial pivoting, in place in ``A``, row swaps in ``pivots``) of the
    matrix :func:`_solve_w` solves with, for the step's approximate Jacobian J.

    J holds the fast linear parts of the averaged model: the rotor as six rigid-body
    coordinates (small tilt) on its spring, the envelopes with their own decay and
    detuning, the normal contact's stiffness coupling all ten (:data:`N_STIFF`) and its
    damping of the rotor (the layer's c_V/k_R), and the friction's slip damping (rotor
    laterally and in spin, modal coordinates). The rest (the friction's couplings,
    gyroscopic and geometric terms) stays explicit. With u = ru + γh·w, the unknowns (w, x)
    solve (the envelope rows multiplied by 2iωm + c, real 2×2 per mode; the contact's modal
    forces are −2·∂⟨U⟩/∂X)

        (M + γh·C + (γh)²·K_uu)·w + γh·K_ux·x = M·rw − γh·(K_uu + K_s)·ru
        (Den + γh·(Dyn + 2·K_xx + iω·C_m))·x + 2(γh)²·K_xu·w = Den·rx − 2γh·K_xu·ru
    """
    n = N_COORDS
    m_modal, k_modal, c_modal = P[P_MODAL_M], P[P_MODAL_K], P[P_MODAL_C]
    omega = P[P_OMEGA]
    hold = P[P_HOLD_SPIN] != 0.0
    mass = (P[P_MASS], P[P_MASS], P[P_MASS], P[P_I_TILT], P[P_I_TILT], P[P_I_AXIAL])
    spring_k = (P[P_KR], P[P_KR], P[P_KZ], P[P_KA], P[P_KA], 0.0)
    lateral = stiff[STIFF_SLIP_LATERAL]
    spin = 0.0 if hold else stiff[STIFF_SLIP_SPIN]
    spring_c = (P[P_CR] + lateral, P[P_CR] + lateral, P[P_CZ], P[P_CA], P[P_CA], spin)
    relax = P[P_C_CONTACT] / P[P_K_CONTACT]
    for i in range(n):
        for j in range(n):
            k = _contact_stiffness(stiff, i, j, hold)
            if i < 6:
                A[i, j] = k * (gh * (relax + gh) if j < 6 else gh)
            else:
                A[i, j] = k * (2.0 * gh * gh if j < 6 else 2.0 * gh)
    for i in range(6):
        A[i, i] += mass[i] + gh * spring_c[i] + gh * gh * spring_k[i]
    den_r, den_i = c_modal, 2.0 * m_modal * omega
    dyn_r, dyn_i = k_modal - m_modal * omega * omega, c_modal * omega
    for mode in range(2):
        p = 6 + 2 * mode
        # Den + γh·Dyn as the real form [[re, −im], [im, re]] of one complex number
        A[p, p] += den_r + gh * dyn_r
        A[p + 1, p + 1] += den_r + gh * dyn_r
        A[p, p + 1] -= den_i + gh * dyn_i
        A[p + 1, p] += den_i + gh * dyn_i
        for other in range(2):
            q = 6 + 2 * other
            damping = gh * omega * stiff[STIFF_MODAL_SLIP + mode + other]  # iω·C_m
            A[p, q + 1] -= damping
            A[p + 1, q] += damping
    for col in range(n):
        pivot = col
        for i in range(col + 1, n):
            if abs(A[i, col]) > abs(A[pivot, col]):
                pivot = i
        pivots[col] = pivot
        if pivot != col:
            for j in range(n):
                A[col, j], A[pivot, j] = A[pivot, j], A[col, j]
        for i in range(col + 1, n):
            A[i, col] /= A[col, col]
            for j in range(col + 1, n):
                A[i, j] -= A[i, col] * A[col, j]


@njit(nogil=True, error_model="numpy", inline="always")
def _solve_w(r, out, y, P, stiff, gh, A, pivots, b):
    """out = (I − γh·J)⁻¹·r with the factors of :func:`_factor_w`; ``b`` (10) is scratch."""
    for i in range(r.shape[0]):
        out[i] = r[i]
    n = N_COORDS
    hold = P[P_HOLD_SPIN] != 0.0
    # rotor velocities in the stator frame: ω ≈ Rz(c)·ω_body for small tilt
    cc, sc = math.cos(y[S_ANG + 2]), math.sin(y[S_ANG + 2])
    ru = (r[S_POS], r[S_POS + 1], r[S_POS + 2], r[S_ANG], r[S_ANG + 1], r[S_ANG + 2])
    rw = (r[S_VEL], r[S_VEL + 1], r[S_VEL + 2],
          cc * r[S_OMB] - sc * r[S_OMB + 1], sc * r[S_OMB] + cc * r[S_OMB + 1], r[S_OMB + 2])
    mass = (P[P_MASS], P[P_MASS], P[P_MASS], P[P_I_TILT], P[P_I_TILT], P[P_I_AXIAL])
    spring_k = (P[P_KR], P[P_KR], P[P_KZ], P[P_KA], P[P_KA], 0.0)
    for i in range(n):
        s = mass[i] * rw[i] - gh * spring_k[i] * ru[i] if i < 6 else 0.0
        weight = gh if i < 6 else 2.0 * gh
        for j in range(6):
            s -= weight * _contact_stiffness(stiff, i, j, hold) * ru[j]
        b[i] = s
    den_r, den_i = P[P_MODAL_C], 2.0 * P[P_MODAL_M] * P[P_OMEGA]
    for mode in range(2):
        xr, xi = r[S_XI + mode], r[S_XID + mode]
        b[6 + 2 * mode] += den_r * xr - den_i * xi
        b[7 + 2 * mode] += den_i * xr + den_r * xi
    for col in range(n):
        if pivots[col] != col:
            b[col], b[pivots[col]] = b[pivots[col]], b[col]
    for i in range(n):
        for j in range(i):
            b[i] -= A[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]
    for i in range(3):
        out[S_VEL + i] = b[i]
        out[S_POS + i] = ru[i] + gh * b[i]
        out[S_ANG + i] = ru[3 + i] + gh * b[3 + i]
    out[S_OMB] = cc * b[3] + sc * b[4]
    out[S_OMB + 1] = -sc * b[3] + cc * b[4]
    out[S_OMB + 2] = b[5]
    for mode in range(2):
        out[S_XI + mode] = b[6 + 2 * mode]
        out[S_XID + mode] = b[7 + 2 * mode]


@njit(nogil=True, inline="always")
def _error_scales(P, tolerance, scale):
    """Absolute error allowed per step for each state component: ``tolerance`` times the
    component's natural scale (a µm of wave amplitude and of lateral offset, 0.1 µm of
    contact penetration, 10 µrad of tilt, velocities as those scales at 10 kHz, 100 rad/s
    of spin, which :func:`integrate_averaged` makes relative: ``tolerance`` times the spin
    rate plus :data:`SPIN_RATE_FLOOR_RAD_S`). The estimate is the first-order solution's error, far above the second-order
    one's on smooth motion: the control shortens the step where the contact changes
    character (start-up, lift-off, touch-down), the largest step keeps the accuracy. The drive phase is exact, the energy accumulators only ride along, and the spin
    angle is the integral of the controlled spin rate: the first-order solution's error in
    it, ½h²·dω/dt, says nothing about the second-order one's."""
    rate = 2.0 * math.pi * 1e4
    for i in range(scale.shape[0]):
        scale[i] = math.inf
    for mode in range(2):
        scale[S_XI + mode] = scale[S_XID + mode] = tolerance * 1e-6
    for i, size in enumerate((1e-6, 1e-6, 1e-7)):
        scale[S_POS + i] = tolerance * size
        scale[S_VEL + i] = tolerance * size * rate
    for i, size in enumerate((1e-5, 1e-5)):
        scale[S_ANG + i] = tolerance * size
        scale[S_OMB + i] = tolerance * size * rate


@njit(cache=True, nogil=True)
def integrate_averaged(y, P, nodes, gauss_x, gauss_w, t_s, t_end_s, dt, max_dt, quiet_dt, quiet, tolerance, f0, aux,
                       stiff, fresh, out_t, out_y, out_f, out_aux, limit_offset_m, limit_tilt_rad):
    """Advance ``y`` in place from ``t_s`` towards ``t_end_s`` by steps of the Rosenbrock-W
    method ROS2 (two evaluations a step, see :func:`_factor_w`) under step-size control,
    writing the time, state, its rate of change and the period averages after each
    accepted step.

    The local error is estimated against the embedded first-order solution y + h·k1 and
    kept within :func:`_error_scales`; ``dt`` is the first step tried, ``max_dt`` the
    largest allowed while the rotor moves, ``quiet_dt`` while it is still (laterally,
    :data:`QUIET_FRACTION`, and in a steady spin); ``quiet`` says whether the last step
    predicted that for the next. ``f0``, ``aux`` and ``stiff`` hold the full evaluation at ``y`` (the next step's
    first stage) on return, and on entry too if ``fresh`` (the caller changed neither ``y``
    nor ``P`` since): consecutive chunks then evaluate once per step. Stops at
    ``t_end_s``, or when the output rows are full, or when the state becomes non-finite,
    leaves the offset/tilt limits or needs a step below 1 ns (last row: that state).
    Returns (rows written, the next step to try, whether the state is sound, ``quiet``).
    """
    n_state = y.shape[0]
    f1 = np.empty(n_state)
    k1 = np.empty(n_state)
    k2 = np.empty(n_state)
    tmp = np.empty(n_state)
    scale = np.empty(n_state)
    inner_aux = np.empty(N_AUX_AVERAGED)
    no_stiff = np.empty(0)
    A = np.empty((N_COORDS, N_COORDS))
    pivots = np.empty(N_COORDS, dtype=np.int64)
    b = np.empty(N_COORDS)
    _error_scales(P, tolerance, scale)
    # the step-end evaluation (for the averages at the new state) is the next step's first stage
    if not fresh:
        rhs_averaged(y, P, nodes, gauss_x, gauss_w, f0, aux, stiff)
    row = 0
    quiet_dt = max(quiet_dt, max_dt)
    while row < out_y.shape[0] and t_s < t_end_s:
        h = min(dt, quiet_dt if quiet else max_dt)
        long_step = h > max_dt
        last = t_s + h >= t_end_s - 1e-15
        if last:
            h = t_end_s - t_s
        _factor_w(P, stiff, _GAMMA * h, A, pivots)
        _solve_w(f0, k1, y, P, stiff, _GAMMA * h, A, pivots, b)
        for i in range(n_state):
            tmp[i] = y[i] + h * k1[i]
        rhs_averaged(tmp, P, nodes, gauss_x, gauss_w, f1, inner_aux, no_stiff)
        for i in range(n_state):
            f1[i] -= 2.0 * k1[i]
        _solve_w(f1, k2, y, P, stiff, _GAMMA * h, A, pivots, b)
        scale[S_OMB + 2] = tolerance * (abs(y[S_OMB + 2]) + SPIN_RATE_FLOOR_RAD_S)
        error = 0.0
        for i in range(n_state):
            e = abs(0.5 * h * (k1[i] + k2[i])) / scale[i]
            if not e <= error:  # also catches NaN
                error = e
        if not math.isfinite(error):
            error = 1e30
        # a long step keeps the rotor laterally still and the spin angle within the
        # tolerance of the angle it travels (the spin rate's own estimate, ½h²·d²ω/dt²,
        # lets a steady acceleration through: measured 1.2·10⁻⁴ rad of drift after a 30 ms
        # start-up at 1 ms steps)
        travel = tolerance * (abs(y[S_OMB + 2]) + SPIN_RATE_FLOOR_RAD_S) * h
        motion = abs(0.5 * h * (k1[S_ANG + 2] + k2[S_ANG + 2])) / travel
        for i in _LATERAL_MOTION:
            motion = max(motion, abs(0.5 * h * (k1[i] + k2[i])) / (scale[i] * QUIET_FRACTION))
        # proportional control for an order-1 estimate: h ∝ error^(−1/2)
        grow = 0.9 / math.sqrt(max(error, 1e-12))
        if error > 1.0:
            dt = h * max(grow, 0.2)
            if dt < 1e-9:
                out_t[row] = t_s
                out_y[row, :] = y
                out_f[row, :] = f0
                out_aux[row, :] = aux
                return row, dt, False, quiet
            continue
        if long_step and not motion <= 1.0:
            # the rotor moves (laterally, or its spin is not steady): back to the ripple step
            quiet, dt = False, max_dt
            continue
        if not last:
            dt = h * min(grow, 2.0)
        # the estimates grow as h² (the angle's ratio as h) while the step resolves the motion
        quiet = motion * (min(dt, quiet_dt) / h) ** 2 <= 1.0
        for i in range(n_state):
            y[i] += h * (1.5 * k1[i] + 0.5 * k2[i])
        t_s = t_end_s if last else t_s + h
        rhs_averaged(y, P, nodes, gauss_x, gauss_w, f0, aux, stiff)
        out_t[row] = t_s
        out_y[row, :] = y
        out_f[row, :] = f0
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
            return row, dt, False, quiet
        row += 1
    return row, dt, True, quiet


@njit(cache=True, nogil=True)
def rebuild_samples(t_out, t, states, rates, aux, P, arm_length_m, node_count):
    """Instantaneous states and contact outputs at ``t_out`` from the steps (``t``, slow
    ``states`` and their ``rates`` of change, period averages ``aux``; ``t`` ascending and
    spanning ``t_out``).

    The slow state is interpolated by cubic Hermite polynomials between steps (linear
    interpolation is off by h²/8·dω/dt in θz mid-step: 1.5·10⁻⁵ rad, 0.3 µm at the arm
    tip, for a 0.2 ms step in a start-up's 3000 rad/s²), the averages linearly; the stator
    coordinates are Re(X·e^{iψ}); the rotor's drive-frequency motion is its response on the
    spring to the first harmonics of the contact force and moment (at ~120 kHz the rotor is
    mass-dominated). Returns (states, aux) in the resolved model's layouts and their
    :func:`~trum_ros.model.outputs.output_columns`, in one pass.
    """
    n = t_out.shape[0]
    out = np.empty((n, states.shape[1]))
    out_aux = np.zeros((n, N_AUX))
    columns = output_arrays(n)
    cos_phi, sin_phi = math.cos(P[P_PHI]), math.sin(P[P_PHI])
    omega = P[P_OMEGA]
    m, It, Ia = P[P_MASS], P[P_I_TILT], P[P_I_AXIAL]
    # the rotor's dynamic compliance at the drive frequency, per axis
    compliance = (1.0 / complex(P[P_KR] - m * omega * omega, omega * P[P_CR]),
                  1.0 / complex(P[P_KR] - m * omega * omega, omega * P[P_CR]),
                  1.0 / complex(P[P_KZ] - m * omega * omega, omega * P[P_CZ]),
                  1.0 / complex(P[P_KA] - It * omega * omega, omega * P[P_CA]),
                  1.0 / complex(P[P_KA] - It * omega * omega, omega * P[P_CA]),
                  1.0 / complex(-Ia * omega * omega, 0.0))
    mean = np.empty(aux.shape[1])
    a = 0
    for i in range(n):
        while a < t.shape[0] - 2 and t[a + 1] < t_out[i]:
            a += 1
        h = t[a + 1] - t[a]
        w = (t_out[i] - t[a]) / h
        v = 1.0 - w
        left, right = (1.0 + 2.0 * w) * v * v, w * w * (3.0 - 2.0 * w)
        left_rate, right_rate = h * w * v * v, -h * w * w * v
        for k in range(states.shape[1]):
            out[i, k] = (left * states[a, k] + right * states[a + 1, k]
                         + left_rate * rates[a, k] + right_rate * rates[a + 1, k])
        for k in range(aux.shape[1]):
            mean[k] = aux[a, k] * (1.0 - w) + aux[a + 1, k] * w
        phase = complex(math.cos(out[i, S_PHASE]), math.sin(out[i, S_PHASE]))
        for mode in range(2):
            x = complex(out[i, S_XI + mode], out[i, S_XID + mode]) * phase
            out[i, S_XI + mode] = x.real
            out[i, S_XID + mode] = (1j * omega * x).real
        for k in range(3):
            force = complex(mean[AA_FORCE_H1 + k], mean[AA_FORCE_H1 + 3 + k]) * phase
            moment = complex(mean[AA_MOMENT_H1 + k], mean[AA_MOMENT_H1 + 3 + k]) * phase
            translation, rotation = force * compliance[k], moment * compliance[3 + k]
            out[i, S_POS + k] += translation.real
            out[i, S_VEL + k] += (1j * omega * translation).real
            out[i, S_ANG + k] += rotation.real
            out[i, S_OMB + k] += (1j * omega * rotation).real
            out_aux[i, A_FORCE + k] = mean[AA_FORCE + k] + force.real
            out_aux[i, A_MOMENT + k] = mean[AA_MOMENT + k] + moment.real
        out_aux[i, A_CONTACTS] = mean[AA_CONTACTS]
        out_aux[i, A_ELASTIC] = mean[AA_ELASTIC]
        out_aux[i, A_HOLD_TORQUE] = mean[AA_HOLD_TORQUE]
        output_row(i, out[i], out_aux[i], P, arm_length_m, node_count, phase.real, phase.imag, cos_phi, sin_phi, columns)
    return out, out_aux, columns
