"""The contact's linearisation, which the averaged model's implicit step takes: its layout
in the ``stiff`` vector, one node's terms (point-by-point path) and the symmetric lookup.
"""

from __future__ import annotations

from numba import njit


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
def linearise_node(stiff, top, s0, sc, ss, scc, scs, sss, slip, n0, n1, n2, l0, l1, l2,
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


@njit(nogil=True, error_model="numpy", inline="always")
def turn_linearisation(stiff, m):
    """One sector's linearisation (see :data:`N_STIFF`) turned through the m ≥ 3 sectors of
    an m-fold symmetric contact and summed, in place: Σₖ Tₖ·K·Tₖᵀ with Tₖ turning the
    rotor's (x, y) and (θx, θy) by 2πk/m. The modal coordinates, z and θz do not turn
    (m divides the nodal diameters): their entries are m times the sector's; entries
    between one turning and one non-turning coordinate cancel; each 2×2 block between
    two turning pairs keeps m times its part that turning leaves alone, a·I + b·J
    (a = mean of the diagonal, b = half the difference of the off-diagonal entries, J = the
    quarter turn)."""
    for a in range(N_COORDS):
        for b in range(a, N_COORDS):
            if _turns(a) != _turns(b):
                stiff[a * N_COORDS + b] = 0.0
            elif not _turns(a):
                stiff[a * N_COORDS + b] *= m
    # the (x, y)–(x, y), (x, y)–(θx, θy) and (θx, θy)–(θx, θy) blocks (upper triangle)
    for p, q in ((0, 0), (0, 3), (3, 3)):
        mean = 0.5 * (stiff[p * N_COORDS + q] + stiff[(p + 1) * N_COORDS + q + 1])
        odd = 0.5 * (stiff[p * N_COORDS + q + 1] - stiff[min(p + 1, q) * N_COORDS + max(p + 1, q)])
        stiff[p * N_COORDS + q] = stiff[(p + 1) * N_COORDS + q + 1] = m * mean
        stiff[p * N_COORDS + q + 1] = m * odd
        if p != q:
            stiff[(p + 1) * N_COORDS + q] = -m * odd
    for i in range(STIFF_SLIP_LATERAL, N_STIFF):
        stiff[i] *= m


@njit(nogil=True, inline="always")
def _turns(coordinate):
    """Whether a rigid-body coordinate (x, y, z, θx, θy, θz, then the envelopes) turns with
    the rotor about the axis: x, y, θx, θy."""
    return coordinate < 2 or coordinate == 3 or coordinate == 4


@njit(nogil=True, inline="always")
def contact_stiffness(stiff, i, j, hold):
    """Entry (i, j) of the symmetric contact stiffness; a held spin has no θz coordinate."""
    if hold and (i == 5 or j == 5):
        return 0.0
    return stiff[min(i, j) * N_COORDS + max(i, j)]
