"""The averaged model's Gauss points per contact-arc panel, chosen by an error estimate.

The contact means are integrals over each node's contact arc, cut into panels at the
integrand's kinks (:func:`~trum_ros.model.averaged.arcs.arc_panels`). How many Gauss points
a panel needs depends on the motor (how sharply the friction turns over within the slip
regularisation, how much of the period a node touches), so the model picks it: at a probe
state of the running motor — the stator's free steady wave, the rotor lifted until the
contact carries the preload, held at several speeds up to the wave's crest speed — it
doubles the points until the torque and the axial force of ``n`` and ``2n`` points agree
within :data:`ESTIMATE_TOLERANCE` of their scale, and takes that ``n``.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from trum_ros.model import layout as L
from trum_ros.model.averaged.contact import rhs_averaged
from trum_ros.model.system import MotorSystem

#: the agreement of n and 2n points that the choice asks for, relative to the largest
#: probed torque and the preload. The probe states are not the run's, and the error at a
#: running state was measured 5–10× the probe's (default motor at −100 rad/s: 4.5 % with
#: the 3 points that 1e-3 chose, 0.9 % with the 4 of 2e-4; thesis case 3's lateral ripple
#: 32 % above the resolved model's with 4): hence the margin
ESTIMATE_TOLERANCE = 1e-4
#: the point counts tried, in order
CANDIDATES = (2, 3, 4, 6, 8, 12, 16, 24, 32)
#: the probe speeds as fractions of the wave's crest speed (both directions)
_SPEED_FRACTIONS = (0.0, 0.3, 0.6, 0.9, -0.6)


@lru_cache(maxsize=None)
def gauss_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n``-point Gauss–Legendre points and weights on [−1, 1], computed once per
    process (NumPy's takes ≈ 10 ms at 64 points); shared: not to be written to."""
    x, w = np.polynomial.legendre.leggauss(n)
    return np.ascontiguousarray(x), np.ascontiguousarray(w)


def _means(system: MotorSystem, y: np.ndarray, rule: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The period averages at ``y`` with the Gauss ``rule``."""
    dy, aux = np.empty(L.N_STATE), np.empty(L.N_AUX_AVERAGED)
    rhs_averaged(y, system.packed, system.nodes.table, rule[0], rule[1], dy, aux, np.empty(0))
    return aux


def probe_states(system: MotorSystem) -> list[np.ndarray]:
    """States of the running motor to estimate the quadrature error at: the free steady
    wave (no contact), the rotor at the height where the contact carries the preload, spun
    at :data:`_SPEED_FRACTIONS` of the crest speed."""
    P = system.packed
    y = system.initial_state()
    omega = P[L.P_OMEGA]
    dynamic = complex(P[L.P_MODAL_K] - P[L.P_MODAL_M] * omega ** 2, P[L.P_MODAL_C] * omega)
    XA = P[L.P_COUPLING] * P[L.P_VA] / dynamic
    XB = P[L.P_COUPLING] * P[L.P_VB] * complex(np.cos(P[L.P_PHI]), np.sin(P[L.P_PHI])) / dynamic
    y[L.S_XI], y[L.S_XID], y[L.S_XI + 1], y[L.S_XID + 1] = XA.real, XA.imag, XB.real, XB.imag
    amplitude = max(abs(XA), abs(XB))
    rise = np.abs(system.nodes.row("R")).max() * amplitude
    crest = omega * amplitude * np.abs(system.nodes.row("lever_t")).max() / system.nodes.row("r").mean()
    fine = gauss_rule(16)
    # the height where the axial contact force carries the preload, by bisection between
    # the rotor sunk as at rest and lifted clear of the wave's crests
    low, high = y[L.S_POS + 2], P[L.P_H_COM] + 2.0 * rise + 1e-12
    for _ in range(40):
        y[L.S_POS + 2] = 0.5 * (low + high)
        if _means(system, y, fine)[L.AA_FORCE + 2] > P[L.P_PRELOAD]:
            low = y[L.S_POS + 2]
        else:
            high = y[L.S_POS + 2]
    states = []
    for fraction in _SPEED_FRACTIONS:
        state = y.copy()
        state[L.S_OMB + 2] = fraction * crest
        states.append(state)
    return states


def choose_arc_points(system: MotorSystem) -> int:
    """Gauss points per panel: the first of :data:`CANDIDATES` whose torque and axial force
    agree with twice as many points within :data:`ESTIMATE_TOLERANCE` at every probe state
    (:func:`probe_states`); the last candidate if none does."""
    states = probe_states(system)
    P = system.packed
    fine = [_means(system, y, gauss_rule(64)) for y in states]
    torque_scale = max(abs(aux[L.AA_MOMENT + 2]) for aux in fine) + 1e-30
    force_scale = max(P[L.P_PRELOAD], max(abs(aux[L.AA_FORCE + 2]) for aux in fine)) + 1e-30
    for n in CANDIDATES:
        rule, doubled = gauss_rule(n), gauss_rule(2 * n)
        error = 0.0
        for y in states:
            a, b = _means(system, y, rule), _means(system, y, doubled)
            error = max(error, abs(a[L.AA_MOMENT + 2] - b[L.AA_MOMENT + 2]) / torque_scale,
                        abs(a[L.AA_FORCE + 2] - b[L.AA_FORCE + 2]) / force_scale)
        if error <= ESTIMATE_TOLERANCE:
            return n
    return CANDIDATES[-1]
