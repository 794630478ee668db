"""The averaged model's integrator: the two-stage Rosenbrock-W method ROS2 under step-size
control, with the contact's linearisation as its approximate Jacobian.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from trum_ros.model.averaged.contact import rhs_averaged
from trum_ros.model.averaged.linearisation import N_COORDS, STIFF_MODAL_SLIP, STIFF_SLIP_LATERAL, STIFF_SLIP_SPIN, contact_stiffness
from trum_ros.model.layout import (
    N_AUX_AVERAGED, P_CA, P_CR, P_CZ, P_C_CONTACT, P_HOLD_SPIN, P_H_COM, P_I_AXIAL, P_I_TILT,
    P_KA, P_KR, P_KZ, P_K_CONTACT, P_MASS, P_MODAL_C, P_MODAL_K, P_MODAL_M, P_OMEGA, S_ANG,
    P_STOP_C, P_STOP_K, S_OMB, S_POS, S_VEL, S_XI, S_XID,
)
from trum_ros.model.rotor_dynamics import stop_contact


#: γ of the two-stage Rosenbrock-W method ROS2 (Verwer et al. 1999): order 2 for any
#: approximation of the Jacobian, L-stable with the exact one for γ = 1 ± 1/√2. The smaller
#: root damps the slow oscillations far less: per period of a 1 kHz mode at a 50 µs step it
#: keeps 99.9 % of the amplitude (γ = 1 + 1/√2: 60 %), of a 3.3 kHz one 98 %, while the
#: ≈ 25 kHz contact modes, which the step cannot resolve, are damped (54 % per step).
_GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
#: the spin rate's error scale is ``tolerance`` times its size plus this: a servo positions
#: the arm to 10⁻⁷ rad, and a rotor held by friction or crawling at a few mrad/s must not
#: wander by the 1 % of 100 rad/s a fixed scale allowed (measured: 0.2 track, 15 nm, of
#: chatter at rest with 40 µs chunks); at 0.01 rad/s the realtime phase-mode servo (2 ms
#: chunks) still hunted at ±0.2 track where the converged run settles in 36 ms
SPIN_RATE_FLOOR_RAD_S = 1e-3
#: each wave envelope's error scale is ``tolerance`` times its size plus this: on a fixed
#: micron a 3 V wave (≈ 5 nm, the servo's slow seeks) takes steps whose error is larger than
#: the wave, and a rotor braked by it travels 2 % too far in 2 ms (0.26 % on this scale)
ENVELOPE_FLOOR_M = 1e-9
#: a step longer than the ripple step (``averaged.time_step_s``) is taken only while the
#: rotor spins steadily (:func:`integrate_averaged`) and is laterally still: the error of
#: its lateral offset and tilt within this fraction
#: of their error scales (with the default tolerance 1 pm of offset, 0.01 nrad of tilt).
#: Below that the ROS2 step's damping of the lightly damped spring modes (the 1 kHz ripple,
#: the 3.3 kHz tilt whirl), which a long step does not resolve, changes nothing anybody
#: reads (a servo's PES floor is ≈ 20 pm); a perfect motor stays there by symmetry. The
#: axial motion is left to the tolerance: on the teeth its mode is the ≈ 25 kHz contact
#: mode that no step resolves, and it follows the spin rate quasi-statically
QUIET_FRACTION = 1e-4
#: the shortest step the control may take: below it the run stops as a step underflow
STEP_FLOOR_S = 1e-9
#: the state components of the rotor's lateral motion and tilt
_LATERAL_MOTION = (S_POS, S_POS + 1, S_VEL, S_VEL + 1, S_ANG, S_ANG + 1, S_OMB, S_OMB + 1)


@njit(nogil=True, inline="always")
def rotor_mode_step_s(P, stiff, steps_per_period):
    """The step that resolves the rotor's fastest lateral or tilt mode on its spring and the
    contact layer with ``steps_per_period`` steps per period.

    A step that does not resolve a lightly damped mode damps it (ROS2 is L-stable): it would
    suppress a tilt that grows (measured on a sliding rotor: the 10.4 kHz tilt mode that
    grows at 620 /s decays at 190 /s at 0.2 ms steps). The frequencies are the diagonal
    ones of the linearisation, √((k_spring + k_contact)/inertia), which the coupled modes
    match to 1 Hz (sliding: tilt 10.4 kHz, lateral 1.03 kHz; driven: tilt 3.3 kHz).
    """
    k_tilt = P[P_KA] + max(contact_stiffness(stiff, 3, 3, False), contact_stiffness(stiff, 4, 4, False))
    k_lateral = P[P_KR] + max(contact_stiffness(stiff, 0, 0, False), contact_stiffness(stiff, 1, 1, False))
    omega_sq = max(k_tilt / P[P_I_TILT], k_lateral / P[P_MASS], 1e-30)
    return 2.0 * math.pi / (steps_per_period * math.sqrt(omega_sq))


@njit(nogil=True, error_model="numpy", inline="always")
def _stop_k(y, P):
    """The crash stop's stiffness while the arm presses into one (0 otherwise)."""
    return P[P_STOP_K] if stop_contact(y[S_ANG + 2], P)[0] != 0.0 else 0.0


@njit(nogil=True, error_model="numpy", inline="always")
def _factor_w(P, stiff, gh, A, pivots, y):
    """LU factors (partial pivoting, in place in ``A``, row swaps in ``pivots``) of the
    matrix :func:`_solve_w` solves with, for the step's approximate Jacobian J.

    J holds the fast linear parts of the averaged model: the rotor as six rigid-body
    coordinates (small tilt) on its spring, the envelopes with their own decay and
    detuning, a crash stop the arm presses into (its stiffness and damping in the spin),
    the normal contact's stiffness coupling all ten (:data:`~trum_ros.model.averaged.linearisation.N_STIFF`) and its
    damping of the rotor (the layer's c_V/k_R), and the friction's slip damping (rotor
    laterally and in spin, modal coordinates). The rest (the friction's couplings,
    gyroscopic and geometric terms) stays explicit. With u = ru + γh·w, the unknowns (w, x)
    solve (the envelope rows multiplied by 2iωm + c, real 2×2 per mode; the contact's modal
    forces are −2·∂⟨U⟩/∂X)

        (M + γh·C + (γh)²·K_uu)·w + γh·K_ux·x = M·rw − γh·(K_uu + K_s)·ru
        (Den + γh·(Dyn + 2·K_xx + iω·C_m))·x + 2(γh)²·K_xu·w = Den·rx − 2γh·K_xu·ru
    """
    n = N_COORDS
    m_modal, k_modal, c_modal = P[P_MODAL_M], P[P_MODAL_K], P[P_MODAL_C]
    omega = P[P_OMEGA]
    hold = P[P_HOLD_SPIN] != 0.0
    mass = (P[P_MASS], P[P_MASS], P[P_MASS], P[P_I_TILT], P[P_I_TILT], P[P_I_AXIAL])
    stop_k = _stop_k(y, P)
    spring_k = (P[P_KR], P[P_KR], P[P_KZ], P[P_KA], P[P_KA], stop_k)
    lateral = stiff[STIFF_SLIP_LATERAL]
    spin = 0.0 if hold else stiff[STIFF_SLIP_SPIN] + (P[P_STOP_C] if stop_k > 0.0 else 0.0)
    spring_c = (P[P_CR] + lateral, P[P_CR] + lateral, P[P_CZ], P[P_CA], P[P_CA], spin)
    relax = P[P_C_CONTACT] / P[P_K_CONTACT]
    for i in range(n):
        for j in range(n):
            k = contact_stiffness(stiff, i, j, hold)
            if i < 6:
                A[i, j] = k * (gh * (relax + gh) if j < 6 else gh)
            else:
                A[i, j] = k * (2.0 * gh * gh if j < 6 else 2.0 * gh)
    for i in range(6):
        A[i, i] += mass[i] + gh * spring_c[i] + gh * gh * spring_k[i]
    den_r, den_i = c_modal, 2.0 * m_modal * omega
    dyn_r, dyn_i = k_modal - m_modal * omega * omega, c_modal * omega
    for mode in range(2):
        p = 6 + 2 * mode
        # Den + γh·Dyn as the real form [[re, −im], [im, re]] of one complex number
        A[p, p] += den_r + gh * dyn_r
        A[p + 1, p + 1] += den_r + gh * dyn_r
        A[p, p + 1] -= den_i + gh * dyn_i
        A[p + 1, p] += den_i + gh * dyn_i
        for other in range(2):
            q = 6 + 2 * other
            damping = gh * omega * stiff[STIFF_MODAL_SLIP + mode + other]  # iω·C_m
            A[p, q + 1] -= damping
            A[p + 1, q] += damping
    for col in range(n):
        pivot = col
        for i in range(col + 1, n):
            if abs(A[i, col]) > abs(A[pivot, col]):
                pivot = i
        pivots[col] = pivot
        if pivot != col:
            for j in range(n):
                A[col, j], A[pivot, j] = A[pivot, j], A[col, j]
        for i in range(col + 1, n):
            A[i, col] /= A[col, col]
            for j in range(col + 1, n):
                A[i, j] -= A[i, col] * A[col, j]


@njit(nogil=True, error_model="numpy", inline="always")
def _solve_w(r, out, y, P, stiff, gh, A, pivots, b):
    """out = (I − γh·J)⁻¹·r with the factors of :func:`_factor_w`; ``b`` (10) is scratch."""
    for i in range(r.shape[0]):
        out[i] = r[i]
    n = N_COORDS
    hold = P[P_HOLD_SPIN] != 0.0
    # rotor velocities in the stator frame: ω ≈ Rz(c)·ω_body for small tilt
    cc, sc = math.cos(y[S_ANG + 2]), math.sin(y[S_ANG + 2])
    ru = (r[S_POS], r[S_POS + 1], r[S_POS + 2], r[S_ANG], r[S_ANG + 1], r[S_ANG + 2])
    rw = (r[S_VEL], r[S_VEL + 1], r[S_VEL + 2],
          cc * r[S_OMB] - sc * r[S_OMB + 1], sc * r[S_OMB] + cc * r[S_OMB + 1], r[S_OMB + 2])
    mass = (P[P_MASS], P[P_MASS], P[P_MASS], P[P_I_TILT], P[P_I_TILT], P[P_I_AXIAL])
    spring_k = (P[P_KR], P[P_KR], P[P_KZ], P[P_KA], P[P_KA], _stop_k(y, P))
    for i in range(n):
        s = mass[i] * rw[i] - gh * spring_k[i] * ru[i] if i < 6 else 0.0
        weight = gh if i < 6 else 2.0 * gh
        for j in range(6):
            s -= weight * contact_stiffness(stiff, i, j, hold) * ru[j]
        b[i] = s
    den_r, den_i = P[P_MODAL_C], 2.0 * P[P_MODAL_M] * P[P_OMEGA]
    for mode in range(2):
        xr, xi = r[S_XI + mode], r[S_XID + mode]
        b[6 + 2 * mode] += den_r * xr - den_i * xi
        b[7 + 2 * mode] += den_i * xr + den_r * xi
    for col in range(n):
        if pivots[col] != col:
            b[col], b[pivots[col]] = b[pivots[col]], b[col]
    for i in range(n):
        for j in range(i):
            b[i] -= A[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]
    for i in range(3):
        out[S_VEL + i] = b[i]
        out[S_POS + i] = ru[i] + gh * b[i]
        out[S_ANG + i] = ru[3 + i] + gh * b[3 + i]
    out[S_OMB] = cc * b[3] + sc * b[4]
    out[S_OMB + 1] = -sc * b[3] + cc * b[4]
    out[S_OMB + 2] = b[5]
    for mode in range(2):
        out[S_XI + mode] = b[6 + 2 * mode]
        out[S_XID + mode] = b[7 + 2 * mode]


@njit(nogil=True, inline="always")
def _error_scales(P, tolerance, scale):
    """Absolute error allowed per step for each state component: ``tolerance`` times the
    component's natural scale (a µm of lateral offset, 0.1 µm of contact penetration,
    10 µrad of tilt, velocities as those scales at 10 kHz); the spin rate's and the wave
    envelopes' follow the state (:func:`_relative_scales`). The estimate is the first-order
    solution's error, far above the second-order one's on smooth motion: the control
    shortens the step where the contact changes character (start-up, lift-off,
    touch-down), the largest step keeps the accuracy. The drive phase is exact, the energy
    accumulators only ride along, and the spin angle is the integral of the controlled spin
    rate: the first-order solution's error in it, ½h²·dω/dt, says nothing about the
    second-order one's."""
    rate = 2.0 * math.pi * 1e4
    for i in range(scale.shape[0]):
        scale[i] = math.inf
    for i, size in enumerate((1e-6, 1e-6, 1e-7)):
        scale[S_POS + i] = tolerance * size
        scale[S_VEL + i] = tolerance * size * rate
    for i, size in enumerate((1e-5, 1e-5)):
        scale[S_ANG + i] = tolerance * size
        scale[S_OMB + i] = tolerance * size * rate


@njit(nogil=True, inline="always")
def _relative_scales(y, tolerance, scale):
    """The error scales that follow the state ``y``, set before each step: ``tolerance``
    times the spin rate plus :data:`SPIN_RATE_FLOOR_RAD_S`, and times each wave envelope's
    size plus :data:`ENVELOPE_FLOOR_M` (for both its components)."""
    scale[S_OMB + 2] = tolerance * (abs(y[S_OMB + 2]) + SPIN_RATE_FLOOR_RAD_S)
    for mode in range(2):
        size = math.hypot(y[S_XI + mode], y[S_XID + mode])
        scale[S_XI + mode] = scale[S_XID + mode] = tolerance * (size + ENVELOPE_FLOOR_M)


@njit(cache=True, nogil=True)
def integrate_averaged(y, P, nodes, gauss_x, gauss_w, t_s, t_end_s, dt, max_dt, quiet_dt, quiet, resolve,
                       rotor_steps, tolerance, f0, aux, stiff, fresh, out_t, out_y, out_f, out_aux, limit_offset_m,
                       limit_tilt_rad):
    """Advance ``y`` in place from ``t_s`` towards ``t_end_s`` by steps of the Rosenbrock-W
    method ROS2 (two evaluations a step, see :func:`_factor_w`) under step-size control,
    writing the time, state, its rate of change and the period averages after each
    accepted step.

    The local error is estimated against the embedded first-order solution y + h·k1 and
    kept within :func:`_error_scales`; ``dt`` is the first step tried, ``max_dt`` the
    largest allowed while the rotor moves, ``quiet_dt`` while it is still (laterally,
    :data:`QUIET_FRACTION`, and in a steady spin); ``quiet`` says whether the last step
    predicted that for the next. While the rotor moves laterally or in tilt (``resolve``,
    also predicted by the last step) the step resolves its fastest lateral or tilt mode
    with ``rotor_steps`` steps per period (:func:`rotor_mode_step_s`): a step that does not
    is retried at that length. ``f0``, ``aux`` and ``stiff`` hold the full evaluation at ``y`` (the next step's
    first stage) on return, and on entry too if ``fresh`` (the caller changed neither ``y``
    nor ``P`` since): consecutive chunks then evaluate once per step. Stops at
    ``t_end_s``, or when the output rows are full, or when the state becomes non-finite,
    leaves the offset/tilt limits or needs a step below :data:`STEP_FLOOR_S` (last row: that
    state; after a step underflow its rates' row holds each state's error ratio instead).
    Returns (rows written, the next step to try, whether the state is sound, ``quiet``,
    ``resolve``).
    """
    n_state = y.shape[0]
    f1 = np.empty(n_state)
    k1 = np.empty(n_state)
    k2 = np.empty(n_state)
    tmp = np.empty(n_state)
    scale = np.empty(n_state)
    inner_aux = np.empty(N_AUX_AVERAGED)
    no_stiff = np.empty(0)
    A = np.empty((N_COORDS, N_COORDS))
    pivots = np.empty(N_COORDS, dtype=np.int64)
    b = np.empty(N_COORDS)
    _error_scales(P, tolerance, scale)
    # the step-end evaluation (for the averages at the new state) is the next step's first stage
    if not fresh:
        rhs_averaged(y, P, nodes, gauss_x, gauss_w, f0, aux, stiff)
    row = 0
    quiet_dt = max(quiet_dt, max_dt)
    while row < out_y.shape[0] and t_s < t_end_s:
        rotor_dt = rotor_mode_step_s(P, stiff, rotor_steps)
        h = min(dt, quiet_dt if quiet else (min(max_dt, rotor_dt) if resolve else max_dt))
        long_step = h > max_dt
        last = t_s + h >= t_end_s - 1e-15
        if last:
            h = t_end_s - t_s
        _factor_w(P, stiff, _GAMMA * h, A, pivots, y)
        _solve_w(f0, k1, y, P, stiff, _GAMMA * h, A, pivots, b)
        for i in range(n_state):
            tmp[i] = y[i] + h * k1[i]
        rhs_averaged(tmp, P, nodes, gauss_x, gauss_w, f1, inner_aux, no_stiff)
        for i in range(n_state):
            f1[i] -= 2.0 * k1[i]
        _solve_w(f1, k2, y, P, stiff, _GAMMA * h, A, pivots, b)
        _relative_scales(y, tolerance, scale)
        error = 0.0
        for i in range(n_state):
            e = abs(0.5 * h * (k1[i] + k2[i])) / scale[i]
            if not e <= error:  # also catches NaN
                error = e
        if not math.isfinite(error):
            error = 1e30
        # a long step keeps the rotor laterally still and the spin angle within the
        # tolerance of the angle it travels (the spin rate's own estimate, ½h²·d²ω/dt²,
        # lets a steady acceleration through: measured 1.2·10⁻⁴ rad of drift after a 30 ms
        # start-up at 1 ms steps)
        travel = scale[S_OMB + 2] * h
        lateral = 0.0
        for i in _LATERAL_MOTION:
            lateral = max(lateral, abs(0.5 * h * (k1[i] + k2[i])) / (scale[i] * QUIET_FRACTION))
        # ... and is a steady spin's: it changes the spin rate by less than the rate's error
        # scale (a spin-up that only the angle's estimate watched drifted 3.2e-4 of its speed
        # in 30 ms at 0.4–0.65 ms steps)
        spin_change = abs(h * (1.5 * k1[S_OMB + 2] + 0.5 * k2[S_OMB + 2])) / scale[S_OMB + 2]
        motion = max(lateral, abs(0.5 * h * (k1[S_ANG + 2] + k2[S_ANG + 2])) / travel, spin_change)
        # proportional control for an order-1 estimate: h ∝ error^(−1/2)
        grow = 0.9 / math.sqrt(max(error, 1e-12))
        if error > 1.0:
            dt = h * max(grow, 0.2)
            if dt < STEP_FLOOR_S:
                # the last row: the state, and in place of its rates each state's error ratio
                out_t[row] = t_s
                out_y[row, :] = y
                for i in range(n_state):
                    out_f[row, i] = abs(0.5 * h * (k1[i] + k2[i])) / scale[i]
                out_aux[row, :] = aux
                return row, dt, False, quiet, resolve
            continue
        if long_step and not motion <= 1.0:
            # the rotor moves (laterally, or its spin is not steady): back to the ripple step
            quiet, dt = False, max_dt
            continue
        if h > rotor_dt * (1.0 + 1e-9) and not lateral <= 1.0:
            # the rotor moves laterally or in tilt: a step that does not resolve its modes
            # would damp them
            resolve, dt = True, rotor_dt
            continue
        if not last:
            dt = h * min(grow, 2.0)
        # the estimates grow as h² (the angle's ratio as h) while the step resolves the motion
        quiet = motion * (min(dt, quiet_dt) / h) ** 2 <= 1.0
        resolve = not lateral * (max(max_dt, h) / h) ** 2 <= 1.0
        for i in range(n_state):
            y[i] += h * (1.5 * k1[i] + 0.5 * k2[i])
        t_s = t_end_s if last else t_s + h
        rhs_averaged(y, P, nodes, gauss_x, gauss_w, f0, aux, stiff)
        out_t[row] = t_s
        out_y[row, :] = y
        out_f[row, :] = f0
        out_aux[row, :] = aux
        ok = True
        for i in range(n_state):
            if not math.isfinite(y[i]):
                ok = False
        if abs(y[S_POS]) > limit_offset_m or abs(y[S_POS + 1]) > limit_offset_m:
            ok = False
        if abs(y[S_POS + 2] - P[P_H_COM]) > limit_offset_m:
            ok = False
        if abs(y[S_ANG]) > limit_tilt_rad or abs(y[S_ANG + 1]) > limit_tilt_rad:
            ok = False
        if not ok:
            return row, dt, False, quiet, resolve
        row += 1
    return row, dt, True, quiet, resolve
