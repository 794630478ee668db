"""Where a contact node touches the face over one wave period, and the quadrature over it.

Over one period the rotor is frozen (its pose and velocities are slow), so every contact
node moves on a known ellipse: its height in the rotor frame is q0 + Re(C·e^{iψ}). The node
touches the face on the arc where that height exceeds the face, found in closed form. Here:
the ellipse, the arc's half-width (with a branch-free acos, so that loops over the nodes
vectorise), the arc's panels between the kinks and sharp turns of the contact physics (where
a slip component turns the friction sharply, where the pressure ends), and the cosines,
sines and weights of the Gauss points on every panel or of equally spaced points over the
whole period.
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


#: the most panels an arc is cut into (:func:`arc_panels`): at up to two zeros each of the
#: circumferential and the radial slip and of the layer's pressure
MAX_PANELS = 7


@njit(nogil=True, error_model="numpy", inline="always")
def _wrapped(x):
    """``x`` moved by whole turns into [−π, π]."""
    return x - 2.0 * math.pi * math.floor(x / (2.0 * math.pi) + 0.5)


@njit(nogil=True, error_model="numpy", inline="always")
def _zeros_on_arc(a, b, d, half):
    """Where a + b·cos θ + d·sin θ changes sign in (−half, half): at most two zeros, each
    as (θ, cos θ, sin θ) (θ = +inf: none), and |∂θ| there (the same at both).

    With r·cos(θ − φ) = −a, φ = atan2(d, b): θ = φ ∓ α, α = acos(−a/r); the angles by the
    branch-free acos, their cosines and sines by the angle-difference formulas."""
    r = math.sqrt(b * b + d * d)
    inverse = 1.0 / r if r > 0.0 else 0.0
    cp, sp = b * inverse, d * inverse
    u = min(max(-a * inverse, -1.0), 1.0)
    v = math.sqrt(1.0 - u * u)
    phi = math.copysign(branch_free_acos(min(max(cp, -1.0), 1.0)), d)
    alpha = branch_free_acos(u)
    first, second = _wrapped(phi - alpha), _wrapped(phi + alpha)
    crosses = r > abs(a)
    # & rather than and: no short-circuit branches in a loop that should vectorise
    first = first if crosses & (first > -half) & (first < half) else math.inf
    second = second if crosses & (second > -half) & (second < half) else math.inf
    return (first, cp * u + sp * v, sp * u - cp * v), (second, cp * u - sp * v, sp * u + cp * v), r * v


@njit(nogil=True, inline="always")
def _ordered(a, b):
    return (a, b) if a <= b else (b, a)


@njit(nogil=True, inline="always")
def _sorted6(e0, e1, e2, e3, e4, e5):
    """The six values in ascending order (a sorting network of twelve comparators)."""
    e0, e5 = _ordered(e0, e5)
    e1, e3 = _ordered(e1, e3)
    e2, e4 = _ordered(e2, e4)
    e0, e1 = _ordered(e0, e1)
    e2, e3 = _ordered(e2, e3)
    e4, e5 = _ordered(e4, e5)
    e0, e2 = _ordered(e0, e2)
    e1, e4 = _ordered(e1, e4)
    e3, e5 = _ordered(e3, e5)
    e1, e2 = _ordered(e1, e2)
    e3, e4 = _ordered(e3, e4)
    e2, e3 = _ordered(e2, e3)
    return e0, e1, e2, e3, e4, e5


#: a turn of the friction's direction narrower than this fraction of the half-arc is cut
#: (:func:`_sharp_turn`): on the default motor the radial slip's turns (0.13–0.18 of it)
#: are, the circumferential slip's (0.9–2) are not; on the USR60-class motor both (0.13, 0.38)
SHARP_TURN = 0.5


@njit(nogil=True, error_model="numpy", inline="always")
def _sharp_turn(zero, rate, other, reg, half):
    """The angle of ``zero`` = (θ, cos θ, sin θ), a sign change of one slip component whose
    rate there is ``rate``, if it turns the friction's direction within less than
    :data:`SHARP_TURN` of the half-arc ``half``, else +inf (no cut): the turn's width is
    |t|/rate with |t|² = ``other``² + ``reg``² at the zero. A smooth turn needs no cut,
    which would only cost points; a turn that sharpens past the threshold changes the sums
    by the uncut rule's error on it (≈ 1e-4 of the node's friction at the chosen points)."""
    theta, c, s = zero
    o = other[0] + other[1] * c + other[2] * s
    return theta if math.sqrt(o * o + reg * reg) < SHARP_TURN * half * rate else math.inf


@njit(nogil=True, error_model="numpy", inline="always")
def arc_panels(half, ct, st, slip_x, slip_y, press, reg):
    """The arc [−half, half] of the node at angle θ_node (``ct``, ``st`` = cos, sin) cut
    where the integrand has a kink or a sharp turn, as :data:`MAX_PANELS` panels (centre,
    half-width), in order of θ, empty ones (half-width 0) last.

    The cuts, each at a sign change of some a + b·cos θ + d·sin θ (a 3-tuple (a, b, d)):
    the zeros of the circumferential and of the radial slip (the node's components of the
    stator-frame slip ``slip_x``, ``slip_y``) where the friction's direction turns sharply
    (:func:`_sharp_turn`; within the other component and the slip regularisation ``reg``: a
    step in the limit), and the zeros of the pressure ``press``
    (the layer stops pushing before the node leaves the face: a kink). Gauss points on the
    panels between them integrate a smooth integrand: the sums follow the state smoothly
    instead of in steps as a kink crosses a fixed point. ``half`` of a whole-period node or
    of one off the face: all panels empty. Selects only, so that a loop over the nodes
    vectorises."""
    arc = half if (half > 0.0) & (half < WHOLE_PERIOD) else 0.0
    circumferential = (ct * slip_y[0] - st * slip_x[0], ct * slip_y[1] - st * slip_x[1],
                       ct * slip_y[2] - st * slip_x[2])
    radial = (ct * slip_x[0] + st * slip_y[0], ct * slip_x[1] + st * slip_y[1], ct * slip_x[2] + st * slip_y[2])
    c1, c2, c_rate = _zeros_on_arc(circumferential[0], circumferential[1], circumferential[2], arc)
    r1, r2, r_rate = _zeros_on_arc(radial[0], radial[1], radial[2], arc)
    p1, p2, _ = _zeros_on_arc(press[0], press[1], press[2], arc)
    # the absent ones (+inf) sort last and end at the arc's end: empty panels
    e = _sorted6(_sharp_turn(c1, c_rate, radial, reg, arc), _sharp_turn(c2, c_rate, radial, reg, arc),
                 _sharp_turn(r1, r_rate, circumferential, reg, arc), _sharp_turn(r2, r_rate, circumferential, reg, arc),
                 p1[0], p2[0])
    edges = (-arc, min(e[0], arc), min(e[1], arc), min(e[2], arc), min(e[3], arc), min(e[4], arc),
             min(e[5], arc), arc)
    return (
        (0.5 * (edges[0] + edges[1]), 0.5 * (edges[1] - edges[0])),
        (0.5 * (edges[1] + edges[2]), 0.5 * (edges[2] - edges[1])),
        (0.5 * (edges[2] + edges[3]), 0.5 * (edges[3] - edges[2])),
        (0.5 * (edges[3] + edges[4]), 0.5 * (edges[4] - edges[3])),
        (0.5 * (edges[4] + edges[5]), 0.5 * (edges[5] - edges[4])),
        (0.5 * (edges[5] + edges[6]), 0.5 * (edges[6] - edges[5])),
        (0.5 * (edges[6] + edges[7]), 0.5 * (edges[7] - edges[6])),
    )


@njit(nogil=True, error_model="numpy", inline="always")
def fill_panels(quad, col, panels, gauss_x, gauss_w):
    """Cosines, sines and weights (``quad[0..2, k·n + g, col]``) of the ``n`` Gauss points
    on each of the :func:`arc_panels` ``panels`` of one node's arc."""
    n = gauss_x.shape[0]
    for k in range(MAX_PANELS):
        mid, width = panels[k]
        for g in range(n):
            c, s = cos_sin(mid + width * gauss_x[g])
            quad[0, k * n + g, col], quad[1, k * n + g, col] = c, s
            quad[2, k * n + g, col] = width * gauss_w[g] / (2.0 * math.pi)


@njit(nogil=True, error_model="numpy", inline="always")
def fill_period(quad, col, count):
    """Cosines, sines and weights (``quad[0..2, g, col]``, g < ``count``) of equally spaced
    points over the whole period."""
    for g in range(count):
        offset = 2.0 * math.pi * g / count
        quad[0, g, col], quad[1, g, col], quad[2, g, col] = math.cos(offset), math.sin(offset), 1.0 / count
