"""numba kernels of the rotor on its spring, shared by both integrators.

Its pose (rotation R = Rx(a)·Ry(b)·Rz(c) and the stator-frame angular velocity) and its
rates: Newton (5.103–5.106) and Euler's equations in the body frame with their gyroscopic
terms (5.114–5.116), the spring as in (5.128–5.133) (with a bearing in parallel, see
:func:`trum_ros.model.spring.with_bearing`), the arm's crash stops, from the contact's force
and moment.
"""

from __future__ import annotations

import math

from numba import njit

from trum_ros.model.layout import (
    P_BIAS_X, P_BIAS_Y, P_CA, P_CLEARANCE, P_CR, P_CZ, P_FORCE_X, P_FORCE_Y, P_HOLD_SPIN,
    P_H_COM, P_I_AXIAL, P_I_TILT, P_KA, P_KR, P_KZ, P_LOAD_TZ, P_MASS, P_MISALIGN, P_PRELOAD, P_STOP_C, P_STOP_HALF, P_STOP_K,
    S_ANG, S_D_SPRING, S_OMB, S_POS, S_VEL, S_W_LOAD,
)


@njit(cache=True, nogil=True)
def rotor_pose(y):
    """Rotation R = Rx(a)·Ry(b)·Rz(c) (row-major 9-tuple) and the stator-frame angular velocity."""
    a, b, c = y[S_ANG], y[S_ANG + 1], y[S_ANG + 2]
    return rotor_pose_of(y, math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c))


@njit(nogil=True, inline="always")
def rotor_pose_of(y, ca, sa, cb, sb, cc, sc):
    """:func:`rotor_pose` from the cosines and sines of the angles a, b, c (for callers
    that need them too)."""
    R00, R01, R02 = cb * cc, -cb * sc, sb
    R10, R11, R12 = ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb
    R20, R21, R22 = sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb
    wb0, wb1, wb2 = y[S_OMB], y[S_OMB + 1], y[S_OMB + 2]
    w0 = R00 * wb0 + R01 * wb1 + R02 * wb2
    w1 = R10 * wb0 + R11 * wb1 + R12 * wb2
    w2 = R20 * wb0 + R21 * wb1 + R22 * wb2
    return (R00, R01, R02, R10, R11, R12, R20, R21, R22), w0, w1, w2


@njit(nogil=True, inline="always")
def stop_contact(c, P):
    """The crash stop the spin angle ``c`` presses into: (+1 upper, −1 lower, 0 none) and
    the penetration. The stops sit at ±``P[P_STOP_HALF]``; 0 means free rotation."""
    half = P[P_STOP_HALF]
    if half <= 0.0:
        return 0.0, 0.0
    if c > half:
        return 1.0, c - half
    if c < -half:
        return -1.0, -half - c
    return 0.0, 0.0


@njit(nogil=True, inline="always")
def crash_stop(c, cdot, P):
    """Generalised torque of the crash stops on the spin angle and the power they dissipate.

    A stiff, damped stop (Kelvin–Voigt, like the contact layer) that pushes but never pulls:
    torque −side·max(k·δ + c·side·ċ, 0) at penetration δ.
    """
    side, depth = stop_contact(c, P)
    if side == 0.0:
        return 0.0, 0.0
    elastic = P[P_STOP_K] * depth
    push = max(elastic + P[P_STOP_C] * side * cdot, 0.0)
    return -side * push, side * (push - elastic) * cdot


@njit(cache=True, nogil=True, error_model="numpy")
def rotor_rates(y, P, F0, F1, F2, M0, M1, M2, dy):
    """Rotor and spring: Newton (5.103–5.106), Euler (5.114–5.116), spring (5.131–5.133).

    Takes the contact force and moment on the rotor (stator frame, about the centre of
    mass), writes the rotor's state rates, spring dissipation and load power into ``dy``
    and returns the body-z torque that holds a prescribed spin (0 for a free rotor).
    """
    Rm, w0, w1, w2 = rotor_pose(y)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    X0, X1, X2 = y[S_POS], y[S_POS + 1], y[S_POS + 2]
    V0, V1, V2 = y[S_VEL], y[S_VEL + 1], y[S_VEL + 2]
    a, b = y[S_ANG], y[S_ANG + 1]
    ca, sa = math.cos(a), math.sin(a)
    cb, sb = math.cos(b), math.sin(b)
    wb0, wb1, wb2 = y[S_OMB], y[S_OMB + 1], y[S_OMB + 2]
    h = P[P_H_COM]
    # spring: preload, axial free play, radial and tilt stiffness
    dz = X2 - h
    half_play = 0.5 * P[P_CLEARANCE]
    dz_eff = dz - half_play if dz > half_play else (dz + half_play if dz < -half_play else 0.0)
    mass = P[P_MASS]
    Fx = F0 - P[P_KR] * (X0 - P[P_MISALIGN]) - P[P_CR] * V0 + P[P_FORCE_X]
    Fy = F1 - P[P_KR] * X1 - P[P_CR] * V1 + P[P_FORCE_Y]
    Fz = F2 - P[P_PRELOAD] - P[P_KZ] * dz_eff - P[P_CZ] * V2
    dy[S_POS] = V0
    dy[S_POS + 1] = V1
    dy[S_POS + 2] = V2
    dy[S_VEL] = Fx / mass
    dy[S_VEL + 1] = Fy / mass
    dy[S_VEL + 2] = Fz / mass

    # angle rates from ω = E(a, b)·(ȧ, ḃ, ċ)
    bdot = ca * w1 + sa * w2
    cdot = (-sa * w1 + ca * w2) / cb
    adot = w0 - sb * cdot
    dy[S_ANG] = adot
    dy[S_ANG + 1] = bdot
    dy[S_ANG + 2] = cdot
    # tilt spring and crash stops as generalised forces on (a, b, c), mapped to a moment: M = E^-T Q
    Qa = -P[P_KA] * a - P[P_CA] * adot
    Qb = -P[P_KA] * b - P[P_CA] * bdot
    Qc, stop_loss = crash_stop(y[S_ANG + 2], cdot, P)
    twist = (Qc - sb * Qa) / cb
    Ms0 = Qa
    Ms1 = ca * Qb - sa * twist
    Ms2 = sa * Qb + ca * twist
    Me0, Me1, Me2 = P[P_BIAS_X], P[P_BIAS_Y], P[P_LOAD_TZ]
    Mt0 = M0 + Ms0 + Me0
    Mt1 = M1 + Ms1 + Me1
    Mt2 = M2 + Ms2 + Me2
    Mb0 = R00 * Mt0 + R10 * Mt1 + R20 * Mt2
    Mb1 = R01 * Mt0 + R11 * Mt1 + R21 * Mt2
    Mb2 = R02 * Mt0 + R12 * Mt1 + R22 * Mt2
    It, Ia = P[P_I_TILT], P[P_I_AXIAL]
    # Euler's equations (5.114–5.116)
    dy[S_OMB] = (Mb0 + (It - Ia) * wb1 * wb2) / It
    dy[S_OMB + 1] = (Mb1 + (Ia - It) * wb2 * wb0) / It
    hold = 0.0
    if P[P_HOLD_SPIN] != 0.0:
        hold = -Mb2
        dy[S_OMB + 2] = 0.0
    else:
        dy[S_OMB + 2] = Mb2 / Ia
    dy[S_D_SPRING] = (P[P_CR] * (V0 * V0 + V1 * V1) + P[P_CZ] * V2 * V2
                      + P[P_CA] * (adot * adot + bdot * bdot) + stop_loss)
    dy[S_W_LOAD] = (P[P_FORCE_X] * V0 + P[P_FORCE_Y] * V1 + Me0 * w0 + Me1 * w1 + Me2 * w2
                    + hold * wb2)

    return hold
