"""Output samples of the averaged model, rebuilt from its steps in the resolved model's layouts."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.layout import (
    AA_CONTACTS, AA_ELASTIC, AA_FORCE, AA_FORCE_H1, AA_HOLD_TORQUE, AA_MOMENT, AA_MOMENT_H1,
    A_CONTACTS, A_ELASTIC, A_FORCE, A_HOLD_TORQUE, A_MOMENT, N_AUX, P_CA, P_CR, P_CZ, P_I_AXIAL,
    P_I_TILT, P_KA, P_KR, P_KZ, P_MASS, P_OMEGA, P_PHI, S_ANG, S_OMB, S_PHASE, S_POS, S_VEL,
    S_XI, S_XID,
)
from trum_ros.model.outputs import output_arrays, output_row


@njit(cache=True, nogil=True)
def rebuild_samples(t_out, t, states, rates, aux, P, arm_length_m, node_count):
    """Instantaneous states and contact outputs at ``t_out`` from the steps (``t``, slow
    ``states`` and their ``rates`` of change, period averages ``aux``; ``t`` ascending and
    spanning ``t_out``).

    The slow state is interpolated by cubic Hermite polynomials between steps (linear
    interpolation is off by h²/8·dω/dt in θz mid-step: 1.5·10⁻⁵ rad, 0.3 µm at the arm
    tip, for a 0.2 ms step in a start-up's 3000 rad/s²), the averages linearly; the stator
    coordinates are Re(X·e^{iψ}); the rotor's drive-frequency motion is its response on the
    spring to the first harmonics of the contact force and moment (at ~120 kHz the rotor is
    mass-dominated). Returns (states, aux) in the resolved model's layouts and their
    :func:`~trum_ros.model.outputs.output_columns`, in one pass.
    """
    n = t_out.shape[0]
    out = np.empty((n, states.shape[1]))
    out_aux = np.zeros((n, N_AUX))
    columns = output_arrays(n)
    cos_phi, sin_phi = math.cos(P[P_PHI]), math.sin(P[P_PHI])
    omega = P[P_OMEGA]
    m, It, Ia = P[P_MASS], P[P_I_TILT], P[P_I_AXIAL]
    # the rotor's dynamic compliance at the drive frequency, per axis
    compliance = (1.0 / complex(P[P_KR] - m * omega * omega, omega * P[P_CR]),
                  1.0 / complex(P[P_KR] - m * omega * omega, omega * P[P_CR]),
                  1.0 / complex(P[P_KZ] - m * omega * omega, omega * P[P_CZ]),
                  1.0 / complex(P[P_KA] - It * omega * omega, omega * P[P_CA]),
                  1.0 / complex(P[P_KA] - It * omega * omega, omega * P[P_CA]),
                  1.0 / complex(-Ia * omega * omega, 0.0))
    mean = np.empty(aux.shape[1])
    a = 0
    for i in range(n):
        while a < t.shape[0] - 2 and t[a + 1] < t_out[i]:
            a += 1
        h = t[a + 1] - t[a]
        w = (t_out[i] - t[a]) / h
        v = 1.0 - w
        left, right = (1.0 + 2.0 * w) * v * v, w * w * (3.0 - 2.0 * w)
        left_rate, right_rate = h * w * v * v, -h * w * w * v
        for k in range(states.shape[1]):
            out[i, k] = (left * states[a, k] + right * states[a + 1, k]
                         + left_rate * rates[a, k] + right_rate * rates[a + 1, k])
        for k in range(aux.shape[1]):
            mean[k] = aux[a, k] * (1.0 - w) + aux[a + 1, k] * w
        phase = complex(math.cos(out[i, S_PHASE]), math.sin(out[i, S_PHASE]))
        for mode in range(2):
            x = complex(out[i, S_XI + mode], out[i, S_XID + mode]) * phase
            out[i, S_XI + mode] = x.real
            out[i, S_XID + mode] = (1j * omega * x).real
        for k in range(3):
            force = complex(mean[AA_FORCE_H1 + k], mean[AA_FORCE_H1 + 3 + k]) * phase
            moment = complex(mean[AA_MOMENT_H1 + k], mean[AA_MOMENT_H1 + 3 + k]) * phase
            translation, rotation = force * compliance[k], moment * compliance[3 + k]
            out[i, S_POS + k] += translation.real
            out[i, S_VEL + k] += (1j * omega * translation).real
            out[i, S_ANG + k] += rotation.real
            out[i, S_OMB + k] += (1j * omega * rotation).real
            out_aux[i, A_FORCE + k] = mean[AA_FORCE + k] + force.real
            out_aux[i, A_MOMENT + k] = mean[AA_MOMENT + k] + moment.real
        out_aux[i, A_CONTACTS] = mean[AA_CONTACTS]
        out_aux[i, A_ELASTIC] = mean[AA_ELASTIC]
        out_aux[i, A_HOLD_TORQUE] = mean[AA_HOLD_TORQUE]
        output_row(i, out[i], out_aux[i], P, arm_length_m, node_count, phase.real, phase.imag, cos_phi, sin_phi, columns)
    return out, out_aux, columns
