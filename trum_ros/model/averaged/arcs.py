"""Where a contact node touches the face over one wave period, and the quadrature over it.

Over one period the rotor is frozen (its pose and velocities are slow), so every contact
node moves on a known ellipse: its height in the rotor frame is q0 + Re(C·e^{iψ}). The node
touches the face on the arc where that height exceeds the face, found in closed form. Here:
the ellipse, the arc's half-width (with a branch-free acos, so that loops over the nodes
vectorise), and the cosines, sines and weights of the Gauss points over every arc or of
equally spaced points over the whole period.
"""

from __future__ import annotations

import math

from numba import njit

from trum_ros.model.layout import P_CONE, P_CURV, P_H_COM, P_RHO_REF


#: Taylor coefficients of sin(t)/t and cos(t) in t², highest first: to degree 22, their
#: truncation error on |t| ≤ π/2 is below 1e-18
_SIN_SERIES = tuple((-1) ** k / math.factorial(2 * k + 1) for k in range(10, -1, -1))
_COS_SERIES = tuple((-1) ** k / math.factorial(2 * k) for k in range(11, -1, -1))


@njit(nogil=True, inline="always")
def cos_sin(x):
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


#: :func:`half_arc` of a node that never touches the face, and of one that touches over the
#: whole period (wider than any arc, |half-arc| ≤ π)
NO_CONTACT = -1.0
WHOLE_PERIOD = 4.0


@njit(nogil=True, error_model="numpy", inline="always")
def node_ellipse(nodes, j, xar, xai, xbr, xbi, X0, X1, X2, Rm, P, curved):
    """Node ``j`` over the period in the rotor frame, q0 + Re(C_rot·e^{iψ}).

    Returns (q0x, q0y, q0z, C, Qzr, Qzi, face): C = (Cx, Cy, Cz) (re, im) the stator-frame
    amplitudes of its displacement, Qz that of its height, ``face`` the face's height
    below it."""
    q0x, q0y, q0z, C, Qzr, Qzi = node_ellipse_from_columns(nodes[0, j], nodes[1, j], nodes[2, j], nodes[3, j], nodes[4, j],
                                          nodes[5, j], nodes[6, j], nodes[7, j], nodes[9, j],
                                          xar, xai, xbr, xbi, X0, X1, X2, Rm)
    face = -P[P_H_COM]
    if curved:
        s = math.sqrt(q0x * q0x + q0y * q0y) - P[P_RHO_REF]
        face = -P[P_H_COM] + P[P_CONE] * s + P[P_CURV] * s * s
    return q0x, q0y, q0z, C, Qzr, Qzi, face


@njit(nogil=True, error_model="numpy", inline="always")
def node_ellipse_from_columns(r, ct, st, sn, cn, Rr, lr, lt, rise, xar, xai, xbr, xbi, X0, X1, X2, Rm):
    """:func:`node_ellipse` from the node's columns of the node table (r, cos θ, sin θ of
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
def branch_free_acos(x):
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
def half_arc(q0z, amplitude, face):
    """Half-width of the arc of the period on which a node of height q0z + amplitude·cos θ
    is above the face, or :data:`NO_CONTACT` / :data:`WHOLE_PERIOD`."""
    if q0z + amplitude <= face:
        return NO_CONTACT
    if q0z - amplitude > face:
        return WHOLE_PERIOD
    return math.acos((face - q0z) / amplitude)


@njit(nogil=True, error_model="numpy", inline="always")
def fill_arcs(quad, half_arcs, gauss_x, gauss_w, mirrored):
    """Cosines, sines and weights (``quad[0..2, g, j]``) of the Gauss points over every
    node's arc, point by point over all nodes (the loop over the nodes vectorises; nodes
    without an arc get unused values); mirrored offsets share one cos/sin (cos(−a) = cos a,
    sin(−a) = −sin a exactly)."""
    n = gauss_x.shape[0]
    for g in range((n + 1) // 2 if mirrored else n):
        m = n - 1 - g
        for j in range(half_arcs.shape[0]):
            c, s = cos_sin(half_arcs[j] * gauss_x[g])
            if mirrored:
                quad[0, m, j], quad[1, m, j] = c, -s
                quad[2, m, j] = half_arcs[j] * gauss_w[m] / (2.0 * math.pi)
            quad[0, g, j], quad[1, g, j] = c, s
            quad[2, g, j] = half_arcs[j] * gauss_w[g] / (2.0 * math.pi)


@njit(nogil=True, error_model="numpy", inline="always")
def fill_period(quad, col, count):
    """Cosines, sines and weights (``quad[0..2, g, col]``, g < ``count``) of equally spaced
    points over the whole period."""
    for g in range(count):
        offset = 2.0 * math.pi * g / count
        quad[0, g, col], quad[1, g, col], quad[2, g, col] = math.cos(offset), math.sin(offset), 1.0 / count
