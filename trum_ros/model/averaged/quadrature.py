"""The averaged model's Gauss points per contact-arc panel, chosen by an error estimate.

The contact means are integrals over each node's contact arc, cut into panels at the
integrand's kinks and sharp turns (:func:`~trum_ros.model.averaged.arcs.arc_panels`). How
many Gauss points a panel needs depends on the motor (how sharply the friction turns within
the other slip component and the regularisation, how much of the period a node touches),
so the model picks it at states of the running motor: the rotor held at several speeds
from stall towards the wave's crest speed in the direction the wave drives it (and one
against it), each with its loaded steady wave and at the height where the contact carries
the preload (:func:`probe_states`). It doubles the points until the torque and the axial
force of ``n`` and ``2n`` points agree within :data:`ESTIMATE_TOLERANCE` of their scale,
and takes that ``n``; a motor is probed once per process.
"""

from __future__ import annotations

from functools import lru_cache
import math

import numpy as np

from trum_ros.model import layout as L
from trum_ros.model.averaged.contact import rhs_averaged
from trum_ros.model.params import DriveParams
from trum_ros.model.system import MotorSystem

#: the agreement of n and 2n points that the choice asks for, relative to the largest
#: probed torque and the preload: a tenth of the ≈ 1 % to which torque must follow speed
#: smoothly (at these states the estimate is the error of n points to within 10 %)
ESTIMATE_TOLERANCE = 1e-3
#: the point counts tried, in order
CANDIDATES = (2, 3, 4, 6, 8, 12, 16, 24, 32)
#: the probe speeds as fractions of the free wave's crest speed, positive in the direction
#: the wave drives the rotor: from stall to about the no-load speed (0.63 of it on the
#: default motor), and braking
_SPEED_FRACTIONS = (0.0, 0.2, 0.4, 0.6, -0.2)
#: Gauss points per panel while the probe states settle
_SETTLE_POINTS = 4
#: the settled wave: relative change of the envelopes per iteration, and the most iterations
_WAVE_TOLERANCE, _MAX_ITERATIONS = 1e-4, 40
#: the height that carries the preload: its force to this fraction of the preload, in at
#: most so many steps
_FORCE_TOLERANCE, _HEIGHT_ITERATIONS = 1e-6, 60


@lru_cache(maxsize=None)
def gauss_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n``-point Gauss–Legendre points and weights on [−1, 1], computed once per
    process (NumPy's takes ≈ 10 ms at 64 points); shared: not to be written to."""
    x, w = np.polynomial.legendre.leggauss(n)
    return np.ascontiguousarray(x), np.ascontiguousarray(w)


def _means(P: np.ndarray, nodes: np.ndarray, y: np.ndarray, rule: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The period averages at ``y`` with the Gauss ``rule``."""
    dy, aux = np.empty(L.N_STATE), np.empty(L.N_AUX_AVERAGED)
    rhs_averaged(y, P, nodes, rule[0], rule[1], dy, aux, np.empty(0))
    return aux


def _probed_drive(system: MotorSystem) -> np.ndarray:
    """The packed parameters with the system's drive, or the default config's amplitudes
    where the drive is off (a motor started idle is driven later)."""
    P = system.packed.copy()
    if P[L.P_VA] == 0.0 and P[L.P_VB] == 0.0:
        default = DriveParams()
        P[L.P_VA], P[L.P_VB] = default.amplitude_A_V, default.amplitude_B_V
    return P


def _envelopes(y: np.ndarray) -> tuple[complex, complex]:
    return complex(y[L.S_XI], y[L.S_XID]), complex(y[L.S_XI + 1], y[L.S_XID + 1])


def _set_envelopes(y: np.ndarray, XA: complex, XB: complex) -> None:
    y[L.S_XI], y[L.S_XID], y[L.S_XI + 1], y[L.S_XID + 1] = XA.real, XA.imag, XB.real, XB.imag


def _drive(P: np.ndarray) -> tuple[complex, complex, complex]:
    """The modal drive forces Y·V_A, Y·V_B and the modes' dynamic stiffness D = k − m·ω² +
    i·c·ω at the drive frequency: the free steady wave is (Y·V)/D."""
    omega = P[L.P_OMEGA]
    dynamic = complex(P[L.P_MODAL_K] - P[L.P_MODAL_M] * omega ** 2, P[L.P_MODAL_C] * omega)
    FA = P[L.P_COUPLING] * P[L.P_VA]
    FB = P[L.P_COUPLING] * P[L.P_VB] * complex(math.cos(P[L.P_PHI]), math.sin(P[L.P_PHI]))
    return FA, FB, dynamic


def _carry_preload(P: np.ndarray, nodes: np.ndarray, y: np.ndarray, rule: tuple[np.ndarray, np.ndarray],
                   low_m: float, high_m: float) -> np.ndarray:
    """``y`` at the height in [``low_m``, ``high_m``] where the axial contact force carries
    the preload (the force falls as the rotor rises): regula falsi, Illinois variant, to
    :data:`_FORCE_TOLERANCE` of the preload, bisecting where the force is flat (the rotor
    off the face); returns the averages there."""
    preload = P[L.P_PRELOAD]

    def excess(z: float) -> tuple[float, np.ndarray]:
        y[L.S_POS + 2] = z
        aux = _means(P, nodes, y, rule)
        return aux[L.AA_FORCE + 2] - preload, aux

    f_low, aux = excess(low_m)
    f_high, aux = excess(high_m)
    side = 0
    for _ in range(_HEIGHT_ITERATIONS):
        flat = f_low == f_high
        z = 0.5 * (low_m + high_m) if flat else (low_m * f_high - high_m * f_low) / (f_high - f_low)
        f, aux = excess(z)
        if abs(f) <= _FORCE_TOLERANCE * preload:
            break
        if (f > 0.0) == (f_low > 0.0):
            low_m, f_low = z, f
            f_high = 0.5 * f_high if side == -1 and not flat else f_high
            side = -1
        else:
            high_m, f_high = z, f
            f_low = 0.5 * f_low if side == 1 and not flat else f_low
            side = 1
    return aux


def _settle(P: np.ndarray, nodes: np.ndarray, y: np.ndarray, rule: tuple[np.ndarray, np.ndarray],
            rise_m: float) -> np.ndarray:
    """``y`` with its spin held: the steady wave under the contact, X = (Y·V + Q)/D (fixed
    point, relaxed by ½), each iterate at the height where the contact carries the preload
    (within ``rise_m`` of the last). Returns the averages there."""
    FA, FB, dynamic = _drive(P)
    for _ in range(_MAX_ITERATIONS):
        z = y[L.S_POS + 2]
        aux = _carry_preload(P, nodes, y, rule, z - rise_m, z + rise_m)
        XA, XB = _envelopes(y)
        QA = complex(aux[L.AA_QMODAL], aux[L.AA_QMODAL + 2])
        QB = complex(aux[L.AA_QMODAL + 1], aux[L.AA_QMODAL + 3])
        newA, newB = (FA + QA) / dynamic, (FB + QB) / dynamic
        _set_envelopes(y, 0.5 * (XA + newA), 0.5 * (XB + newB))
        if max(abs(newA - XA), abs(newB - XB)) <= _WAVE_TOLERANCE * (max(abs(XA), abs(XB)) + 1e-30):
            break
    return _carry_preload(P, nodes, y, rule, y[L.S_POS + 2] - rise_m, y[L.S_POS + 2] + rise_m)


def probe_states(system: MotorSystem) -> list[np.ndarray]:
    """States of the running motor to estimate the quadrature error at: the rotor held at
    :data:`_SPEED_FRACTIONS` of the free wave's crest speed in the direction the wave
    drives it, each with its loaded steady wave at the height where the contact carries the
    preload (:func:`_settle`), under the system's drive (:func:`_probed_drive`)."""
    P, nodes = _probed_drive(system), system.nodes.table
    y = system.initial_state()
    FA, FB, dynamic = _drive(P)
    _set_envelopes(y, FA / dynamic, FB / dynamic)
    amplitude = max(abs(FA), abs(FB)) / abs(dynamic)
    rise = np.abs(system.nodes.row("R")).max() * amplitude
    crest = P[L.P_OMEGA] * amplitude * np.abs(system.nodes.row("lever_t")).max() / system.nodes.row("r").mean()
    rule = gauss_rule(_SETTLE_POINTS)
    # from the free wave's height (between the rotor sunk as at rest and lifted clear of the
    # crests) to the loaded stall
    y[L.S_OMB + 2] = 0.0
    _carry_preload(P, nodes, y, rule, y[L.S_POS + 2], P[L.P_H_COM] + 2.0 * rise + 1e-12)
    direction = math.copysign(1.0, _settle(P, nodes, y, rule, rise)[L.AA_MOMENT + 2])
    states = []
    for fraction in _SPEED_FRACTIONS:
        y[L.S_OMB + 2] = direction * fraction * crest
        _settle(P, nodes, y, rule, rise)
        states.append(y.copy())
    return states


_CHOICES: dict[bytes, int] = {}


def choose_arc_points(system: MotorSystem) -> int:
    """Gauss points per panel: the first of :data:`CANDIDATES` whose torque and axial force
    agree with twice as many points within :data:`ESTIMATE_TOLERANCE` at every probe state
    (:func:`probe_states`); the last candidate if none does. Once per motor and process."""
    key = system.packed.tobytes() + system.nodes.table.tobytes()
    if key not in _CHOICES:
        _CHOICES[key] = _choose(system)
    return _CHOICES[key]


def _choose(system: MotorSystem) -> int:
    states = probe_states(system)
    P, nodes = _probed_drive(system), system.nodes.table
    fine = [_means(P, nodes, y, gauss_rule(64)) for y in states]
    torque_scale = max(abs(aux[L.AA_MOMENT + 2]) for aux in fine) + 1e-30
    force_scale = max(P[L.P_PRELOAD], max(abs(aux[L.AA_FORCE + 2]) for aux in fine)) + 1e-30
    for n in CANDIDATES:
        rule, doubled = gauss_rule(n), gauss_rule(2 * n)
        error = 0.0
        for y in states:
            a, b = _means(P, nodes, y, rule), _means(P, nodes, y, doubled)
            error = max(error, abs(a[L.AA_MOMENT + 2] - b[L.AA_MOMENT + 2]) / torque_scale,
                        abs(a[L.AA_FORCE + 2] - b[L.AA_FORCE + 2]) / force_scale)
        if error <= ESTIMATE_TOLERANCE:
            return n
    return CANDIDATES[-1]
