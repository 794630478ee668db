"""numba kernels that turn raw samples into output quantities (what a :class:`Trajectory` holds).

One pass over the samples instead of dozens of small array operations: the sim node converts
every control period (1 ms, hundreds of samples) and NumPy's per-call overhead would cost
more than the model.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.rotor_dynamics import rotor_pose_of
from trum_ros.model.layout import (
    A_CONTACTS, A_HOLD_TORQUE, P_BIAS_X, P_BIAS_Y, P_CAP, P_COUPLING, P_FORCE_X, P_FORCE_Y,
    P_H_COM, P_LOAD_TZ, P_OMEGA, P_PHI, P_VA, P_VB, S_ANG, S_OMB, S_PHASE, S_POS, S_VEL, S_XID,
)


@njit(cache=True, nogil=True, inline="always")
def _quaternion(R00, R01, R02, R10, R11, R12, R20, R21, R22, q):
    """Unit quaternion (x, y, z, w) of one rotation matrix into ``q`` (small-tilt safe:
    near a half turn about z, w → 0, and the z-dominant branch takes over)."""
    w = 0.5 * math.sqrt(max(1.0 + R00 + R11 + R22, 0.0))
    if w >= 0.1:
        q[0], q[1], q[2], q[3] = (R21 - R12) / (4 * w), (R02 - R20) / (4 * w), (R10 - R01) / (4 * w), w
    else:
        z = 0.5 * math.sqrt(max(1.0 + R22 - R00 - R11, 1e-300))
        q[0], q[1], q[2], q[3] = (R02 + R20) / (4 * z), (R12 + R21) / (4 * z), z, (R10 - R01) / (4 * z)
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for k in range(4):
        q[k] /= norm


@njit(cache=True, nogil=True)
def quaternions_xyzw(rot):
    """Unit quaternions (x, y, z, w) of a stack (n, 3, 3) of rotation matrices."""
    q = np.empty((rot.shape[0], 4))
    for i in range(rot.shape[0]):
        R = rot[i]
        _quaternion(R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2], R[2, 0], R[2, 1], R[2, 2], q[i])
    return q


@njit(cache=True, nogil=True)
def output_columns(states, aux, P, arm_length_m, node_count):
    """Derived outputs of raw samples: (quaternion, stator-frame angular velocity, arm-tip
    position and vibration, voltages, currents, input and output power, contact share);
    see :class:`trum_ros.model.trajectory.Trajectory` for their meaning."""
    columns = output_arrays(states.shape[0])
    cos_phi, sin_phi = math.cos(P[P_PHI]), math.sin(P[P_PHI])
    for i in range(states.shape[0]):
        psi = states[i, S_PHASE]
        output_row(i, states[i], aux[i], P, arm_length_m, node_count, math.cos(psi), math.sin(psi), cos_phi, sin_phi,
                   columns)
    return columns


@njit(nogil=True, inline="always")
def output_arrays(n):
    """Empty columns for ``n`` samples of :func:`output_columns`."""
    return (np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 2)),
            np.empty((n, 2)), np.empty(n), np.empty(n), np.empty(n))


@njit(nogil=True, inline="always")
def output_row(i, y, aux, P, arm_length_m, node_count, cos_psi, sin_psi, cos_phi, sin_phi, columns):
    """Row ``i`` of :func:`output_columns` from one sample (state ``y``, auxiliaries ``aux``),
    the cosine and sine of its drive phase ψ and of the phase φ of B."""
    quaternion, omega, tip, vibration, voltage, current, input_power, output_power, contact_share = columns
    a, b, theta = y[S_ANG], y[S_ANG + 1], y[S_ANG + 2]
    ct, st = math.cos(theta), math.sin(theta)
    Rm, w0, w1, w2 = rotor_pose_of(y, math.cos(a), math.sin(a), math.cos(b), math.sin(b), ct, st)
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = Rm
    _quaternion(R00, R01, R02, R10, R11, R12, R20, R21, R22, quaternion[i])
    omega[i, 0], omega[i, 1], omega[i, 2] = w0, w1, w2
    cos_b, sin_b = cos_psi * cos_phi - sin_psi * sin_phi, sin_psi * cos_phi + cos_psi * sin_phi  # of ψ + φ
    w_drive = P[P_OMEGA]
    va, vb = P[P_VA] * cos_psi, P[P_VB] * cos_b
    dva, dvb = -w_drive * P[P_VA] * sin_psi, -w_drive * P[P_VB] * sin_b
    ia = P[P_COUPLING] * y[S_XID] + P[P_CAP] * dva
    ib = P[P_COUPLING] * y[S_XID + 1] + P[P_CAP] * dvb
    voltage[i, 0], voltage[i, 1] = va, vb
    current[i, 0], current[i, 1] = ia, ib
    input_power[i] = va * ia + vb * ib
    # the arm along the body x axis; vibration: the tip's offset from a rigid, untilted
    # arm at the same θz, in (across tracks, along the arm, axial)
    tx = y[S_POS] + R00 * arm_length_m
    ty = y[S_POS + 1] + R10 * arm_length_m
    tz = y[S_POS + 2] + R20 * arm_length_m
    tip[i, 0], tip[i, 1], tip[i, 2] = tx, ty, tz
    dx, dy, dz = tx - arm_length_m * ct, ty - arm_length_m * st, tz - P[P_H_COM]
    vibration[i, 0] = -st * dx + ct * dy
    vibration[i, 1] = ct * dx + st * dy
    vibration[i, 2] = dz
    output_power[i] = -(y[S_VEL] * P[P_FORCE_X] + y[S_VEL + 1] * P[P_FORCE_Y]
                        + w0 * P[P_BIAS_X] + w1 * P[P_BIAS_Y] + w2 * P[P_LOAD_TZ]
                        + aux[A_HOLD_TORQUE] * y[S_OMB + 2])
    contact_share[i] = aux[A_CONTACTS] / node_count


@njit(cache=True, nogil=True)
def period_summary(input_power, output_power, contact_share, modal, tip_vibration, tip_quasi_static):
    """Means of the input and output power and the contact share, the largest stator
    amplitude |ξ|, the arm-tip vibration's mean (3) and variance about that mean (3) and
    the mean of the tip's quasi-static deviation (3) over one chunk of samples (two passes:
    a mean square less the squared mean would lose a vibration far below its mean to
    rounding)."""
    n = input_power.shape[0]
    p_in = p_out = share = 0.0
    amplitude = 0.0
    tip_mean = np.zeros(3)
    static_mean = np.zeros(3)
    for i in range(n):
        p_in += input_power[i]
        p_out += output_power[i]
        share += contact_share[i]
        amplitude = max(amplitude, math.hypot(modal[i, 0], modal[i, 1]))
        for k in range(3):
            tip_mean[k] += tip_vibration[i, k]
            static_mean[k] += tip_quasi_static[i, k]
    tip_mean /= n
    tip_variance = np.zeros(3)
    for i in range(n):
        for k in range(3):
            tip_variance[k] += (tip_vibration[i, k] - tip_mean[k]) ** 2
    return p_in / n, p_out / n, share / n, amplitude, tip_mean, tip_variance / n, static_mean / n


#: time constant of the arm tip's quasi-static deviation (:func:`split_quasi_static`): a
#: one-pole low-pass at 16 Hz, a decade below the lowest rotor mode the vibration studies
#: read (the ripple band starts at 100 Hz; the cylinder spring's mode is at 330 Hz), which
#: keeps 98.8 % of a 100 Hz vibration and follows a change of speed or load within tens of ms
QUASI_STATIC_TIME_CONSTANT_S = 10e-3


@njit(cache=True, nogil=True)
def split_quasi_static(t_s, deviation, memory):
    """Split the arm tip's deviation from a rigid arm into its quasi-static part (returned,
    (n, 3): the lift ≈ 0.64 µm in z while driven, the sink into the contact layer at rest, a
    static tilt's offset) and the vibration about it (left in ``deviation``, in place).

    The quasi-static part is the deviation through a one-pole low-pass of time constant
    :data:`QUASI_STATIC_TIME_CONSTANT_S`, exact for a deviation linear between samples;
    ``memory`` (7) = [time, quasi-static part (3), deviation (3)] of the last sample of the
    previous chunk carries it from chunk to chunk (time NaN: none yet, the filter starts
    at the first sample's deviation).
    """
    n = t_s.shape[0]
    static = np.empty((n, 3))
    for i in range(n):
        if math.isnan(memory[0]):
            for k in range(3):
                memory[1 + k] = deviation[i, k]
        else:
            # the exact response of dy/dt = (u − y)/τ to u linear from the last sample
            ratio = (t_s[i] - memory[0]) / QUASI_STATIC_TIME_CONSTANT_S
            decay = math.exp(-ratio)
            gain = (1.0 - decay) / ratio if ratio > 0.0 else 1.0
            for k in range(3):
                previous = memory[4 + k]
                memory[1 + k] = (decay * memory[1 + k] + (1.0 - gain) * deviation[i, k]
                                 + (gain - decay) * previous)
        memory[0] = t_s[i]
        for k in range(3):
            memory[4 + k] = deviation[i, k]
            static[i, k] = memory[1 + k]
            deviation[i, k] -= memory[1 + k]
    return static
