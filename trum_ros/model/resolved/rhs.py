"""numba right-hand side of the resolved model.

One evaluation walks every contact node (thesis 5.5.3): tooth-tip kinematics (5.51–5.52),
the node in the rotor body frame (5.62), a cheap vertical pre-check, then the node's
contact (:func:`trum_ros.model.contact_layer.node_contact`), the modal forces as the
virtual work of the node forces (5.80–5.82) and the force and moment on the rotor
(5.120–5.125), action equal to reaction; the rotor follows
:func:`trum_ros.model.rotor_dynamics.rotor_rates`. :mod:`trum_ros.model.reference` holds
the same equations in plain NumPy.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.contact_layer import node_contact
from trum_ros.model.layout import (
    A_CONTACTS, A_ELASTIC, A_FORCE, A_HOLD_TORQUE, A_MOMENT, A_QMODAL, P_CONE, P_COUPLING,
    P_CURV, P_FACE_FLOOR, P_MODAL_C, P_MODAL_K, P_MODAL_M, P_NODE_BLOCK, P_OMEGA, P_PHI, P_VA,
    P_VB, S_D_CONTACT, S_D_FRICTION, S_D_MODAL, S_E_DRIVE, S_PHASE, S_POS, S_VEL, S_XI, S_XID,
)
from trum_ros.model.rotor_dynamics import rotor_pose, rotor_rates


# fastmath "contract" only: a·b + c may fuse into one FMA (one rounding fewer); no reordering
# of sums, so the perfect motor's symmetric cancellations stay at rounding level.
@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def rhs(y, P, nodes, dy, aux):
    """Evaluate dy/dt into ``dy`` and the contact resultants into ``aux``."""
    xa, xb = y[S_XI], y[S_XI + 1]
    xad, xbd = y[S_XID], y[S_XID + 1]
    X0, X1, X2 = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    V0, V1, V2 = y[S_VEL], y[S_VEL + 1], y[S_VEL + 2]
    psi = y[S_PHASE]
    Rm, w0, w1, w2 = rotor_pose(y)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm

    curved = P[P_CONE] != 0.0 or P[P_CURV] != 0.0

    F0 = F1 = F2 = 0.0
    M0 = M1 = M2 = 0.0
    QA = QB = 0.0
    d_fric = d_visc = elastic = 0.0
    contacts = 0.0
    radius, cos_t, sin_t = nodes[0], nodes[1], nodes[2]
    sin_n, cos_n, shape, lever_r, lever_t, area, rise = (nodes[3], nodes[4], nodes[5], nodes[6], nodes[7],
                                                         nodes[8], nodes[9])
    count = nodes.shape[1]
    lowest_face = P[P_FACE_FLOOR]
    # Blocks of nodes with one radius, rise and levers (a radial row of a tooth): a block
    # whose highest possible node stays below the face floor is skipped whole. The bound is
    # exact for the wave and the tilt (sinusoids in the angle, extremes from the end nodes)
    # plus a rounding margin, so a skipped node is one the vertical pre-check would skip.
    block = int(P[P_NODE_BLOCK])
    bounded = block >= 2 and count % block == 0
    if not bounded:
        block = max(count, 1)
    amp = math.sqrt(xa * xa + xb * xb) * (1.0 + 1e-12)       # |W| ≤ |ξ|
    tilt = math.sqrt(R02 * R02 + R12 * R12) * (1.0 + 1e-12)  # |R02 cos θ + R12 sin θ| ≤ tilt
    shift = R02 * X0 + R12 * X1 + R22 * X2
    scale = abs(shift) + abs(X0) + abs(X1) + abs(X2)   # rounding of a height is ~1e-16 of this and r
    height, body_x, body_y = np.empty(block), np.empty(block), np.empty(block)
    for first in range(0, count, block):
        last = first + block - 1
        if bounded:
            r0, Rr0, lr0, lt0, rise0 = radius[first], shape[first], lever_r[first], lever_t[first], rise[first]
            # wave W = xa sin nθ + xb cos nθ over the block; W' ∝ xa cos nθ − xb sin nθ
            Wa = xa * sin_n[first] + xb * cos_n[first]
            Wb = xa * sin_n[last] + xb * cos_n[last]
            Da = xa * cos_n[first] - xb * sin_n[first]
            Db = xa * cos_n[last] - xb * sin_n[last]
            W_hi = amp if (Da >= 0.0 and Db <= 0.0) else max(Wa, Wb)
            W_lo = -amp if (Da <= 0.0 and Db >= 0.0) else min(Wa, Wb)
            # tilt g = R02 cos θ + R12 sin θ over the block; g' = R12 cos θ − R02 sin θ
            ga = R02 * cos_t[first] + R12 * sin_t[first]
            gb = R02 * cos_t[last] + R12 * sin_t[last]
            Ea = R12 * cos_t[first] - R02 * sin_t[first]
            Eb = R12 * cos_t[last] - R02 * sin_t[last]
            g_hi = tilt if (Ea >= 0.0 and Eb <= 0.0) else max(ga, gb)
            g_lo = -tilt if (Ea <= 0.0 and Eb >= 0.0) else min(ga, gb)
            # height = rad·g + ut·(R12 cos θ − R02 sin θ) + R22·(rise + R·W) − shift
            rad_lo, rad_hi = r0 - abs(lr0) * amp, r0 + abs(lr0) * amp
            top = (max(rad_lo * g_lo, rad_lo * g_hi, rad_hi * g_lo, rad_hi * g_hi)
                   + abs(lt0) * amp * tilt
                   + R22 * rise0 + max(R22 * Rr0 * W_lo, R22 * Rr0 * W_hi) - shift)
            if top + 1e-10 * (scale + abs(r0) + abs(rise0) + abs(Rr0) * amp) <= lowest_face:
                continue
        # Pass 1, branch-free so it vectorises: the block's nodes in the rotor body frame.
        for i in range(block):
            j = first + i
            W = xa * sin_n[j] + xb * cos_n[j]
            rad = radius[j] + lever_r[j] * W
            ut = lever_t[j] * (xa * cos_n[j] - xb * sin_n[j])
            px = rad * cos_t[j] - ut * sin_t[j] - X0
            py = rad * sin_t[j] + ut * cos_t[j] - X1
            pz = rise[j] + shape[j] * W - X2
            height[i] = R02 * px + R12 * py + R22 * pz
            body_x[i] = R00 * px + R10 * py + R20 * pz
            body_y[i] = R01 * px + R11 * py + R21 * pz
        # Pass 2: nodes that may touch (the vertical pre-check), then the normal gap and forces.
        for i in range(block):
            qz = height[i]
            if qz <= lowest_face:
                continue
            j = first + i
            ct, st = cos_t[j], sin_t[j]
            sn, cn = sin_n[j], cos_n[j]
            Rr, lr, lt = shape[j], lever_r[j], lever_t[j]
            qx, qy = body_x[i], body_y[i]
            Wd = xad * sn + xbd * cn
            vr = lr * Wd
            vt = lt * (xad * cn - xbd * sn)
            touch, fx, fy, fz, l0, l1, l2, e, dv, dfr, _, _, _, _, _ = node_contact(
                qx, qy, qz, vr * ct - vt * st, vr * st + vt * ct, Rr * Wd, area[j], Rm, V0, V1, V2, w0, w1, w2, P,
                curved)
            if touch == 0.0:
                continue
            contacts += 1.0
            elastic += e
            d_visc += dv
            d_fric += dfr
            # the rotor gets the opposite of the force on the stator node
            F0 -= fx
            F1 -= fy
            F2 -= fz
            M0 -= l1 * fz - l2 * fy
            M1 -= l2 * fx - l0 * fz
            M2 -= l0 * fy - l1 * fx
            f_r = fx * ct + fy * st
            f_t = -fx * st + fy * ct
            QA += f_r * lr * sn + f_t * lt * cn + fz * Rr * sn
            QB += f_r * lr * cn - f_t * lt * sn + fz * Rr * cn

    # stator modes (5.83) driven by v_A = V_A cos ψ, v_B = V_B cos(ψ + φ)
    vA = P[P_VA] * math.cos(psi)
    vB = P[P_VB] * math.cos(psi + P[P_PHI])
    m, k, cm, Y = P[P_MODAL_M], P[P_MODAL_K], P[P_MODAL_C], P[P_COUPLING]
    dy[S_XI] = xad
    dy[S_XI + 1] = xbd
    dy[S_XID] = (Y * vA + QA - k * xa - cm * xad) / m
    dy[S_XID + 1] = (Y * vB + QB - k * xb - cm * xbd) / m
    dy[S_PHASE] = P[P_OMEGA]
    dy[S_E_DRIVE] = Y * (vA * xad + vB * xbd)
    dy[S_D_MODAL] = cm * (xad * xad + xbd * xbd)
    dy[S_D_FRICTION] = d_fric
    dy[S_D_CONTACT] = d_visc

    hold = rotor_rates(y, P, F0, F1, F2, M0, M1, M2, dy)

    aux[A_FORCE] = F0
    aux[A_FORCE + 1] = F1
    aux[A_FORCE + 2] = F2
    aux[A_MOMENT] = M0
    aux[A_MOMENT + 1] = M1
    aux[A_MOMENT + 2] = M2
    aux[A_QMODAL] = QA
    aux[A_QMODAL + 1] = QB
    aux[A_CONTACTS] = contacts
    aux[A_ELASTIC] = elastic
    aux[A_HOLD_TORQUE] = hold
