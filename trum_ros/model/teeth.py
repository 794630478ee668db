"""Teeth and their contact nodes (surface function 5.50, node discretisation of Fig 5.15).

Each tooth is an annular sector at angle θ_k = 2πk/N with span ``span_fraction·2π/N`` and
radial extent [r_in, r_out]. Its tip carries ``nodes_radial × nodes_per_tooth`` contact
nodes at the midpoints of equal cells, each with its area weight r·dr·dθ. A tooth's height
error e_k raises its tip by e_k and lengthens its lever arm Z_S by the same amount (5.51).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trum_ros.model.params import ContactParams, TeethParams
from trum_ros.model.stator import StatorModel, tooth_tip_offset_m

#: Rows of the node table, in order; each row is contiguous for the kernel's loops.
#: ``lever_r`` = −Z_S·R'(r) and ``lever_t`` = −Z_S·n·R(r)/r map the modal coordinates to the
#: tip's radial and tangential displacement (5.51): u_r = lever_r·(ξ_A sin nθ + ξ_B cos nθ),
#: u_θ = lever_t·(ξ_A cos nθ − ξ_B sin nθ).
NODE_ROWS = ("r", "cos_theta", "sin_theta", "sin_n_theta", "cos_n_theta", "R", "lever_r", "lever_t", "area", "rise")
N_ROWS = len(NODE_ROWS)


@dataclass(frozen=True)
class ContactNodes:
    """Node table of shape (len(NODE_ROWS), n_nodes) and per-tooth data."""

    table: np.ndarray
    tooth_of_node: np.ndarray
    height_errors_m: np.ndarray

    @property
    def count(self) -> int:
        return int(self.table.shape[1])

    def row(self, name: str) -> np.ndarray:
        return self.table[NODE_ROWS.index(name)]


def tooth_height_errors(teeth: TeethParams) -> np.ndarray:
    """Per-tooth height errors: the explicit list, or a zero-mean seeded scatter of the given RMS."""
    if teeth.height_errors_m:
        return np.asarray(teeth.height_errors_m, dtype=float)
    if teeth.height_error_rms_m == 0.0:
        return np.zeros(teeth.count)
    draw = np.random.default_rng(teeth.height_error_seed).standard_normal(teeth.count)
    draw -= draw.mean()
    return teeth.height_error_rms_m * draw / np.sqrt(np.mean(draw ** 2))


def build_nodes(stator: StatorModel, teeth: TeethParams, contact: ContactParams) -> ContactNodes:
    """Lay the contact nodes on the tooth tips and precompute their modal kinematics."""
    n_r, n_t = contact.nodes_radial, contact.nodes_per_tooth
    dr = (teeth.outer_radius_m - teeth.inner_radius_m) / n_r
    r_1d = teeth.inner_radius_m + (np.arange(n_r) + 0.5) * dr
    span = teeth.span_fraction * 2 * math.pi / teeth.count
    dtheta = span / n_t
    offsets = (np.arange(n_t) + 0.5) * dtheta - span / 2
    centres = 2 * math.pi * np.arange(teeth.count) / teeth.count
    theta = (centres[:, None, None] + offsets[None, None, :]).repeat(n_r, axis=1)
    r = np.broadcast_to(r_1d[None, :, None], theta.shape)
    tooth = np.broadcast_to(np.arange(teeth.count)[:, None, None], theta.shape)
    errors = tooth_height_errors(teeth)
    rise = errors[tooth]
    R, dR = stator.shape(r.ravel())
    n = stator.n
    th = theta.ravel()
    lever = tooth_tip_offset_m(stator, teeth) + rise.ravel()
    table = np.vstack([
        r.ravel(), np.cos(th), np.sin(th), np.sin(n * th), np.cos(n * th), R,
        -lever * dR, -lever * n * R / r.ravel(), (r * dr * dtheta).ravel(), rise.ravel(),
    ])
    return ContactNodes(np.ascontiguousarray(table), tooth.ravel().copy(), errors)


def node_block_length(table: np.ndarray, n: int) -> int:
    """Length of the node blocks the kernel may skip whole (0: the table has none).

    A block is a run of consecutive nodes with the same radius, shape value, levers and
    rise (one radial row of one tooth), angle increasing, spanning less than a quarter
    period of the wave and of a tilt (``n·Δθ < π/2``, ``Δθ < π/2``): then the kernel bounds
    the height of every node in it from its two end nodes. :func:`build_nodes` lays the
    nodes out so (tooth, radial row, angle); this checks it.
    """
    count = table.shape[1]
    rows = np.vstack([table[NODE_ROWS.index(k)] for k in ("r", "R", "lever_r", "lever_t", "rise")])
    theta = np.arctan2(table[NODE_ROWS.index("sin_theta")], table[NODE_ROWS.index("cos_theta")])
    changes = np.nonzero(np.any(rows[:, 1:] != rows[:, :-1], axis=0))[0]
    length = int(changes[0]) + 1 if changes.size else count
    if length < 2 or count % length:
        return 0
    blocks = rows.reshape(rows.shape[0], -1, length)
    if not np.all(blocks == blocks[:, :, :1]):
        return 0
    angles = np.unwrap(theta.reshape(-1, length), axis=1)
    span = angles[:, -1] - angles[:, 0]
    if np.all(np.diff(angles, axis=1) > 0) and np.all(span * max(n, 1) < math.pi / 2) and np.all(span < math.pi / 2):
        return length
    return 0


def rotational_symmetry(table: np.ndarray, n: int, teeth: int) -> int:
    """m of the contact's m-fold rotational symmetry about the axis (m ≥ 3; 1: none).

    Turned by 2π/m, with m a common divisor of the tooth count and of the nodal diameters
    ``n``, the teeth and the (0, n) mode shapes map onto themselves: the table's nodes
    ``k·count/m + j`` are node j's turned by 2πk/m, every other row the same (within
    rounding; height errors or unequal teeth break it). A rotor centred on the axis and
    untilted then meets the same contact on each of the m sectors, turned: one sector's
    nodes give the whole contact (:func:`~trum_ros.model.averaged.contact.rhs_averaged`).
    m = 2 turns lateral tensors into themselves and is left out.
    """
    m = math.gcd(teeth, n)
    count = table.shape[1]
    if m < 3 or count % m:
        return 1
    sector = count // m
    first = table[:, :sector]
    cos_row, sin_row = NODE_ROWS.index("cos_theta"), NODE_ROWS.index("sin_theta")
    for k in range(1, m):
        turn = 2 * math.pi * k / m
        expected = first.copy()
        expected[cos_row] = math.cos(turn) * first[cos_row] - math.sin(turn) * first[sin_row]
        expected[sin_row] = math.sin(turn) * first[cos_row] + math.cos(turn) * first[sin_row]
        part = table[:, k * sector:(k + 1) * sector]
        # each row to 1e-12 of its largest value (the angles' sines and cosines of sums
        # differ by rounding; a height error of any size breaks it)
        tolerance = 1e-12 * np.abs(first).max(axis=1, keepdims=True)
        if not np.all(np.abs(part - expected) <= tolerance):
            return 1
    return m
