"""The resolved model's fixed-step classical Runge–Kutta loop (numba), with the contact
resultants averaged between output samples and the state checked against its bounds.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.layout import A_ELASTIC, N_AUX, N_STATE, P_H_COM, S_ANG, S_POS, S_XI
from trum_ros.model.resolved.rhs import rhs


@njit(cache=True, nogil=True)
def _state_ok(y, P, limit_xi_m, limit_offset_m, limit_tilt_rad):
    """Whether ``y`` is finite with |ξ|, the lateral and axial offset and the tilt within their limits."""
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            return False
    if abs(y[S_XI]) > limit_xi_m or abs(y[S_XI + 1]) > limit_xi_m:
        return False
    if abs(y[S_POS]) > limit_offset_m or abs(y[S_POS + 1]) > limit_offset_m:
        return False
    if abs(y[S_POS + 2] - P[P_H_COM]) > limit_offset_m:
        return False
    return abs(y[S_ANG]) <= limit_tilt_rad and abs(y[S_ANG + 1]) <= limit_tilt_rad


@njit(cache=True, nogil=True)
def integrate_rk4(y, P, nodes, dt, decimation, out_y, out_aux, limits):
    """Advance ``y`` in place by ``out_y.shape[0] * decimation`` RK4 steps of ``dt``.

    After every ``decimation`` steps the state is written to the next row of ``out_y`` and
    the contact resultants, averaged over those steps by the trapezoidal rule, to
    ``out_aux`` (the contact-layer energy is the value at the sample). Averaging, not
    point sampling, keeps the tooth-passing harmonics of the contact forces (order
    N/gcd(N, n) of the drive) from aliasing onto the drive line. Returns the number of
    rows written; fewer than ``out_y.shape[0]`` means the state left ``limits`` (|ξ|,
    lateral/axial offset, tilt) or became non-finite, and the last row written holds the
    offending state.
    """
    n_state = y.shape[0]
    k1 = np.empty(n_state)
    k2 = np.empty(n_state)
    k3 = np.empty(n_state)
    k4 = np.empty(n_state)
    tmp = np.empty(n_state)
    aux = np.empty(N_AUX)
    scratch = np.empty(N_AUX)
    mean = np.empty(N_AUX)
    half = 0.5 * dt
    for row in range(out_y.shape[0]):
        mean[:] = 0.0
        for step in range(decimation):
            rhs(y, P, nodes, k1, aux)
            weight = 0.5 if step == 0 else 1.0
            for i in range(N_AUX):
                mean[i] += weight * aux[i]
            for i in range(n_state):
                tmp[i] = y[i] + half * k1[i]
            rhs(tmp, P, nodes, k2, scratch)
            for i in range(n_state):
                tmp[i] = y[i] + half * k2[i]
            rhs(tmp, P, nodes, k3, scratch)
            for i in range(n_state):
                tmp[i] = y[i] + dt * k3[i]
            rhs(tmp, P, nodes, k4, scratch)
            for i in range(n_state):
                y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        rhs(y, P, nodes, k1, aux)
        for i in range(N_AUX):
            out_aux[row, i] = (mean[i] + 0.5 * aux[i]) / decimation
        out_aux[row, A_ELASTIC] = aux[A_ELASTIC]
        out_y[row, :] = y
        if not _state_ok(y, P, limits[0], limits[1], limits[2]):
            return row
    return out_y.shape[0]


def empty_outputs(rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Output buffers for :func:`integrate_rk4`."""
    return np.empty((rows, N_STATE)), np.empty((rows, N_AUX))
