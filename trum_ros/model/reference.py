"""Plain NumPy reference of the resolved model's right-hand side.

The same equations as :mod:`trum_ros.model.resolved.rhs`, written independently with array
operations over all nodes, so tests can check the numba kernel against it and the SciPy
baseline of the benchmark can integrate it with ``solve_ivp``.
"""

from __future__ import annotations

import numpy as np

from trum_ros.model import layout as L
from trum_ros.model.contact_layer import NEWTON_ITERATIONS


def rotation_matrix(a, b, c) -> np.ndarray:
    """R = Rx(a)·Ry(b)·Rz(c); with array angles, a stack of shape (..., 3, 3)."""
    a, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c)))
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    one, zero = np.ones_like(a), np.zeros_like(a)
    Rx = np.stack([np.stack([one, zero, zero], -1), np.stack([zero, ca, -sa], -1), np.stack([zero, sa, ca], -1)], -2)
    Ry = np.stack([np.stack([cb, zero, sb], -1), np.stack([zero, one, zero], -1), np.stack([-sb, zero, cb], -1)], -2)
    Rz = np.stack([np.stack([cc, -sc, zero], -1), np.stack([sc, cc, zero], -1), np.stack([zero, zero, one], -1)], -2)
    return Rx @ Ry @ Rz


def angle_rate_matrix(a: float, b: float) -> np.ndarray:
    """E with ω = E·(ȧ, ḃ, ċ) for R = Rx(a)·Ry(b)·Rz(c)."""
    ca, sa, cb, sb = np.cos(a), np.sin(a), np.cos(b), np.sin(b)
    return np.array([[1.0, 0.0, sb], [0.0, ca, -sa * cb], [0.0, sa, ca * cb]])


def _node_kinematics(y: np.ndarray, P: np.ndarray, nodes: np.ndarray):
    """Stator node positions, velocities and modal virtual displacements (5.51–5.52)."""
    r, ct, st, sn, cn, Rr, lever_r, lever_t, dA, rise = nodes
    xi, xid = y[L.S_XI:L.S_XI + 2], y[L.S_XID:L.S_XID + 2]
    # virtual displacements of each mode (rows A, B) in the radial, tangential, axial directions
    phi_r = lever_r * np.stack([sn, cn])
    phi_t = lever_t * np.stack([cn, -sn])
    phi_z = Rr * np.stack([sn, cn])
    u_r, u_t, u_z = xi @ phi_r, xi @ phi_t, xi @ phi_z
    v_r, v_t, v_z = xid @ phi_r, xid @ phi_t, xid @ phi_z
    pos = np.stack([(r + u_r) * ct - u_t * st, (r + u_r) * st + u_t * ct, rise + u_z])
    vel = np.stack([v_r * ct - v_t * st, v_r * st + v_t * ct, v_z])
    return pos, vel, (phi_r, phi_t, phi_z), dA


def _profile(rho: np.ndarray, P: np.ndarray):
    """Rotor face z(ρ) in the body frame and its slope."""
    s = rho - P[L.P_RHO_REF]
    return -P[L.P_H_COM] + P[L.P_CONE] * s + P[L.P_CURV] * s * s, P[L.P_CONE] + 2 * P[L.P_CURV] * s


def contact(y: np.ndarray, P: np.ndarray, nodes: np.ndarray):
    """Contact resultants: rotor force and moment, modal forces, dissipation rates, counts."""
    pos, vel_s, (phi_r, phi_t, phi_z), dA = _node_kinematics(y, P, nodes)
    X, V = y[L.S_POS:L.S_POS + 3], y[L.S_VEL:L.S_VEL + 3]
    R = rotation_matrix(*y[L.S_ANG:L.S_ANG + 3])
    omega = R @ y[L.S_OMB:L.S_OMB + 3]
    q = R.T @ (pos - X[:, None])
    rho = np.hypot(q[0], q[1])
    f_vert, _ = _profile(rho, P)
    rs = rho.copy()
    for _ in range(NEWTON_ITERATIONS if (P[L.P_CONE] != 0 or P[L.P_CURV] != 0) else 0):
        f, fp = _profile(rs, P)
        rs = rs - ((rs - rho) + (f - q[2]) * fp) / (1 + fp ** 2 + (f - q[2]) * 2 * P[L.P_CURV])
    fs, fp = _profile(rs, P)
    with np.errstate(invalid="ignore", divide="ignore"):
        er = np.where(rho > 0, q[:2] / rho, np.array([[1.0], [0.0]]))
    inv = 1 / np.sqrt(1 + fp ** 2)
    xs = np.stack([rs * er[0], rs * er[1], fs])
    nb = np.stack([fp * er[0] * inv, fp * er[1] * inv, -inv])
    delta = -np.sum((q - xs) * nb, axis=0)
    touching = (q[2] > f_vert) & (delta > 0)
    delta = np.where(touching, delta, 0.0)
    normal, lever = R @ nb, R @ xs
    v_rel = V[:, None] + np.cross(omega, lever, axis=0) - vel_s
    ddot = np.sum(v_rel * normal, axis=0)
    kc, cv = P[L.P_K_CONTACT], P[L.P_C_CONTACT]
    p = np.where(touching, np.maximum(kc * delta + cv * ddot, 0.0), 0.0)
    slip = v_rel - ddot * normal
    slip2 = np.sum(slip ** 2, axis=0)
    fn = p * dA
    ff = P[L.P_MU] * fn / np.sqrt(slip2 + P[L.P_SLIP_REG] ** 2)
    f_stator = fn * normal + ff * slip
    force = -f_stator.sum(axis=1)
    moment = -np.cross(lever, f_stator, axis=0).sum(axis=1)
    ct, st = nodes[1], nodes[2]
    f_r = f_stator[0] * ct + f_stator[1] * st
    f_t = -f_stator[0] * st + f_stator[1] * ct
    modal = phi_r @ f_r + phi_t @ f_t + phi_z @ f_stator[2]
    d_visc = np.sum(np.where(touching, (p - kc * delta) * ddot * dA, 0.0))
    return dict(force=force, moment=moment, modal=modal, contacts=float(touching.sum()),
                elastic=float(np.sum(0.5 * kc * delta ** 2 * dA)), d_friction=float(np.sum(ff * slip2)),
                d_contact=float(d_visc), omega=omega, R=R)


def rhs_reference(y: np.ndarray, P: np.ndarray, nodes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """dy/dt and the auxiliary outputs, as :func:`trum_ros.model.resolved.rhs.rhs` computes them."""
    c = contact(y, P, nodes)
    dy = np.zeros(L.N_STATE)
    aux = np.zeros(L.N_AUX)
    xi, xid = y[L.S_XI:L.S_XI + 2], y[L.S_XID:L.S_XID + 2]
    psi = y[L.S_PHASE]
    v = np.array([P[L.P_VA] * np.cos(psi), P[L.P_VB] * np.cos(psi + P[L.P_PHI])])
    Y, m, k, cm = P[L.P_COUPLING], P[L.P_MODAL_M], P[L.P_MODAL_K], P[L.P_MODAL_C]
    dy[L.S_XI:L.S_XI + 2] = xid
    dy[L.S_XID:L.S_XID + 2] = (Y * v + c["modal"] - k * xi - cm * xid) / m
    dy[L.S_PHASE] = P[L.P_OMEGA]
    dy[L.S_E_DRIVE] = Y * v @ xid
    dy[L.S_D_MODAL] = cm * xid @ xid
    dy[L.S_D_FRICTION] = c["d_friction"]
    dy[L.S_D_CONTACT] = c["d_contact"]

    X, V = y[L.S_POS:L.S_POS + 3], y[L.S_VEL:L.S_VEL + 3]
    a, b, _ = y[L.S_ANG:L.S_ANG + 3]
    dz = X[2] - P[L.P_H_COM]
    play = 0.5 * P[L.P_CLEARANCE]
    dz_eff = np.sign(dz) * max(abs(dz) - play, 0.0)
    spring = np.array([-P[L.P_KR] * (X[0] - P[L.P_MISALIGN]) - P[L.P_CR] * V[0],
                       -P[L.P_KR] * X[1] - P[L.P_CR] * V[1],
                       -P[L.P_PRELOAD] - P[L.P_KZ] * dz_eff - P[L.P_CZ] * V[2]])
    external = np.array([P[L.P_FORCE_X], P[L.P_FORCE_Y], 0.0])
    dy[L.S_POS:L.S_POS + 3] = V
    dy[L.S_VEL:L.S_VEL + 3] = (c["force"] + spring + external) / P[L.P_MASS]

    E = angle_rate_matrix(a, b)
    omega = c["omega"]
    qdot = np.linalg.solve(E, omega)
    dy[L.S_ANG:L.S_ANG + 3] = qdot
    c_angle = y[L.S_ANG + 2]
    depth = max(abs(c_angle) - P[L.P_STOP_HALF], 0.0) if P[L.P_STOP_HALF] > 0 else 0.0
    side = np.sign(c_angle) if depth > 0 else 0.0
    stop = -side * max(P[L.P_STOP_K] * depth + P[L.P_STOP_C] * side * qdot[2], 0.0)  # pushes, never pulls
    stop_loss = -stop * qdot[2] - side * P[L.P_STOP_K] * depth * qdot[2]  # work done less the elastic energy stored
    Q = np.array([-P[L.P_KA] * a - P[L.P_CA] * qdot[0], -P[L.P_KA] * b - P[L.P_CA] * qdot[1], stop])
    moment_ext = np.array([P[L.P_BIAS_X], P[L.P_BIAS_Y], P[L.P_LOAD_TZ]])
    moment = c["moment"] + np.linalg.solve(E.T, Q) + moment_ext
    wb = y[L.S_OMB:L.S_OMB + 3]
    J = np.array([P[L.P_I_TILT], P[L.P_I_TILT], P[L.P_I_AXIAL]])
    Mb = c["R"].T @ moment
    wdot = (Mb - np.cross(wb, J * wb)) / J
    hold = 0.0
    if P[L.P_HOLD_SPIN] != 0:
        hold = -(Mb[2] - np.cross(wb, J * wb)[2])
        wdot[2] = 0.0
    dy[L.S_OMB:L.S_OMB + 3] = wdot
    dy[L.S_D_SPRING] = (P[L.P_CR] * (V[0] ** 2 + V[1] ** 2) + P[L.P_CZ] * V[2] ** 2
                        + P[L.P_CA] * (qdot[0] ** 2 + qdot[1] ** 2) + stop_loss)
    dy[L.S_W_LOAD] = external @ V + moment_ext @ omega + hold * wb[2]

    aux[L.A_FORCE:L.A_FORCE + 3] = c["force"]
    aux[L.A_MOMENT:L.A_MOMENT + 3] = c["moment"]
    aux[L.A_QMODAL:L.A_QMODAL + 2] = c["modal"]
    aux[L.A_CONTACTS] = c["contacts"]
    aux[L.A_ELASTIC] = c["elastic"]
    aux[L.A_HOLD_TORQUE] = hold
    return dy, aux
