"""The sensed loop compiled: an LTI controller and the plant in one numba loop.

:func:`~trum_ros.servo.sensed_loop.run_sensed` calls the controller, a Python object, once
per servo sample, and the TRUM's stepper twice per output value: at 26.4 kHz that Python is
most of the cost. When the controller is an LTI system (it has :meth:`lti_matrices`, as
:class:`~trum_ros.servo.plugins.LtiController`) the kernels here run the whole loop with no
Python per sample, the law of :class:`~trum_ros.servo.sensed_loop.SensedLoop` sample for
sample: read the head, add the runout and flutter (the PES) and the noise (the sensed PES,
optionally quantised), step the controller (and its output filter at Ts/2 twice), hold each
output value with the computation delay and the force disturbance. The plant is either the
VCM's sampled state space (:func:`run_vcm`) or the TRUM's averaged model (:func:`run_trum`),
whose integrator (:func:`~trum_ros.model.averaged.rosenbrock.integrate_averaged`) and
output rebuild (:func:`~trum_ros.model.averaged.samples.rebuild_samples`) the loop calls
as :class:`~trum_ros.model.averaged.AveragedStepper` calls them. The disturbances come
ahead, one array per source (:class:`~trum_ros.servo.disturbances.Disturbances`).

``open_loop`` replays given outputs u instead of running the controller: the plant's own
cost, for ``trum bench servo``'s split.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit

from trum_ros.model.averaged.contact import reapply_inputs, rhs_averaged
from trum_ros.model.averaged.rosenbrock import STEP_FLOOR_S, integrate_averaged
from trum_ros.model.averaged.samples import rebuild_samples
from trum_ros.model.layout import P_LOAD_TZ, P_OMEGA, P_PHI, P_VA, P_VB, S_ANG

#: status of :func:`run_trum`: every sample done; the step control gave up; the state left its bounds
DONE, STEP_TOO_SMALL, DIVERGED = 0, 1, 2


@dataclass
class LtiMatrices:
    """A discrete LTI controller as arrays: u = C(z)·(−PES) at Ts (``a``, ``b``, ``c``,
    ``d``, state ``x``), and optionally a filter at Ts/2 on its held output (``filter_*``;
    ``filter_x`` empty and ``has_filter`` false without one). The states are the
    controller's own arrays: the kernels advance them in place."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: float
    x: np.ndarray
    has_filter: bool
    filter_a: np.ndarray
    filter_b: np.ndarray
    filter_c: np.ndarray
    filter_d: float
    filter_x: np.ndarray

    @cached_property
    def _args(self) -> tuple:
        return (*sparse_rows(self.a), self.b, self.c, self.d, self.x, self.has_filter,
                *filter_over_sample(self.filter_a, self.filter_b, self.filter_c, self.filter_d), self.filter_x)

    def args(self) -> tuple:
        """The kernels' controller arguments: each A as :func:`sparse_rows` (the notch
        filters' state space is block triangular, 24 of 64 entries) and the filter over a
        whole sample (:func:`filter_over_sample`). Made once (≈ 40 µs; the sim node's loop
        asks every control period); the states are the controller's own arrays."""
        return self._args


def filter_over_sample(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: float, holds: int = 2) -> tuple:
    """A filter at Ts/``holds`` stepped ``holds`` times on one held value v, as one step:
    out_j = C_j·x + D_j·v (C_j = C·Aʲ, D_j = D + Σᵢ₍ᵢ<ⱼ₎ C_i·B), x⁺ = Aᴴ·x + (Σⱼ G[j])·v
    (:func:`over_holds`). Returns (Aᴴ as :func:`sparse_rows`, Σⱼ G[j], the C_j as rows, the
    D_j); Aᴴ stays block triangular (40 of 64 entries for the notches). The outputs depend
    on x only, not on each other, so a sample's chain of products is one long, not ``holds``."""
    a_h, g = over_holds(a, b, holds)
    rows = [c]
    for _ in range(holds - 1):
        rows.append(rows[-1] @ a)
    values = np.array([d + sum(row @ b for row in rows[:j]) for j in range(holds)])
    return (*sparse_rows(a_h), np.ascontiguousarray(g.sum(axis=0)), np.ascontiguousarray(np.reshape(rows, (holds, -1))),
            values)


def over_holds(a: np.ndarray, b: np.ndarray, holds: int) -> tuple[np.ndarray, np.ndarray]:
    """The state space x⁺ = A·x + B·v over ``holds`` steps, the value vⱼ in the j-th: (Aᴴ,
    G) with x⁺ = Aᴴ·x + Σⱼ G[j]·vⱼ, G[j] = Aᴴ⁻¹⁻ʲ·B. A's structural zeros stay exact zeros
    in Aᴴ (each product in them has a zero factor)."""
    powers = [np.eye(a.shape[0])]
    for _ in range(holds):
        powers.append(a @ powers[-1])
    return powers[holds], np.array([powers[holds - 1 - j] @ b for j in range(holds)]).reshape(holds, -1)


def sparse_rows(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``matrix``'s nonzero entries row by row: (row starts, their columns, their values).
    A product over them skips only exact zeros: it is the dense product's sum."""
    rows, columns = np.nonzero(matrix)
    starts = np.searchsorted(rows, np.arange(matrix.shape[0] + 1))
    return starts.astype(np.int64), columns.astype(np.int64), np.ascontiguousarray(matrix[rows, columns], dtype=float)


@njit(nogil=True, inline="always")
def _lti_step(a_rows, a_columns, a_values, b, c, d, x, scratch, value):
    """One sample of x⁺ = A·x + B·v, out = C·x + D·v (A as :func:`sparse_rows`); returns
    out, advances ``x``."""
    n = x.shape[0]
    out = 0.0
    for i in range(n):
        out += c[i] * x[i]
    out += d * value
    _advance(a_rows, a_columns, a_values, b, x, scratch, value)
    return out


@njit(nogil=True, inline="always")
def _advance(a_rows, a_columns, a_values, b, x, scratch, value):
    """x⁺ = A·x + B·v in place (A as :func:`sparse_rows`; ``scratch`` as long as x)."""
    for i in range(x.shape[0]):
        s = 0.0
        for m in range(a_rows[i], a_rows[i + 1]):
            s += a_values[m] * x[a_columns[m]]
        scratch[i] = s + b[i] * value
    for i in range(x.shape[0]):
        x[i] = scratch[i]


@njit(nogil=True, inline="always")
def _control(pes, ar, ac, av, b, c, d, x, has_filter, far, fac, fav, fg, fc, fd, fx, scratch, fscratch, u):
    """The controller's outputs for one sample into ``u`` (one value per output, the filter
    over the sample as :func:`filter_over_sample` gives it; without the filter the one
    value is held over every output)."""
    value = _lti_step(ar, ac, av, b, c, d, x, scratch, -pes)
    if has_filter:
        for j in range(u.shape[0]):
            out = fd[j] * value
            for i in range(fx.shape[0]):
                out += fc[j, i] * fx[i]
            u[j] = out
        _advance(far, fac, fav, fg, fx, fscratch, value)
    else:
        for j in range(u.shape[0]):
            u[j] = value


@njit(nogil=True, inline="always")
def _sense(position_m, target_track, runout_m, flutter_m, noise_m, pitch_m, quantum_track):
    """(sensed PES, true error) in tracks, as :meth:`SensedLoop.sample` makes them."""
    error_m = position_m - target_track * pitch_m + runout_m + flutter_m
    sensed = (error_m + noise_m) / pitch_m
    if quantum_track > 0.0:
        sensed = quantum_track * np.rint(sensed / quantum_track)
    return sensed, error_m / pitch_m


@njit(cache=True, nogil=True)
def run_vcm(a_rows, a_columns, a_values, plant_g, plant_c, plant_x, ar, ac, av, b, c, d, x, has_filter, far, fac,
            fav, fg, fc, fd, fx, targets, runout_m, flutter_m, noise_m, force_A, pitch_m, quantum_track, open_loop,
            pes_out, error_out, u_out):
    """The loop on the VCM's sampled plant over every target, a whole sample at a time:
    x⁺ = Aᴴ·x + Σⱼ Gⱼ·(uⱼ + fⱼ) over the sample's H holds (:func:`over_holds`:
    Aᴴ as compressed rows, :func:`sparse_rows`; state ``plant_x``, advanced in place);
    writes the sensed PES, the true error and u (given, if ``open_loop``). The head is read
    only at the sample instants, so one product per sample does what one per hold did. The
    plant's modes are 2×2 blocks, and so are Aᴴ's: a dense Aᴴ would be five times the work."""
    n_plant = plant_x.shape[0]
    scratch, fscratch = np.empty(x.shape[0]), np.empty(fx.shape[0])
    plant_next = np.empty(n_plant)
    for k in range(targets.shape[0]):
        position = 0.0
        for i in range(n_plant):
            position += plant_c[i] * plant_x[i]
        pes_out[k], error_out[k] = _sense(position, targets[k], runout_m[k], flutter_m[k], noise_m[k], pitch_m,
                                          quantum_track)
        if not open_loop:
            _control(pes_out[k], ar, ac, av, b, c, d, x, has_filter, far, fac, fav, fg, fc, fd, fx, scratch, fscratch,
                     u_out[k])
        for i in range(n_plant):
            s = 0.0
            for m in range(a_rows[i], a_rows[i + 1]):
                s += a_values[m] * plant_x[a_columns[m]]
            for j in range(plant_g.shape[0]):
                s += plant_g[j, i] * (u_out[k, j] + force_A[k, j])
            plant_next[i] = s
        for i in range(n_plant):
            plant_x[i] = plant_next[i]


@njit(nogil=True, inline="always")
def _drive(effort, drive_params, speed_table):
    """:class:`~trum_ros.servo.controller.DriveMap` compiled: (V_A, V_B, φ, ω) of an
    effort. ``drive_params`` [phase mode?, max V, min sin φ, drive Hz]; ``speed_table``
    rows: the speed map's speeds, amplitudes, frequencies, log speeds, log amplitudes."""
    phase_mode, max_v, min_sin, base_hz = drive_params[0], drive_params[1], drive_params[2], drive_params[3]
    magnitude = min(1.0, abs(effort))
    if magnitude == 0.0:
        return 0.0, 0.0, -math.pi / 2, 2 * math.pi * base_hz
    direction = -math.copysign(1.0, effort)
    if phase_mode != 0.0:
        sin_phi = min_sin + (1.0 - min_sin) * magnitude
        return max_v, max_v, direction * math.asin(sin_phi), 2 * math.pi * base_hz
    speeds, amplitudes, frequencies = speed_table[0], speed_table[1], speed_table[2]
    log_speeds, log_amplitudes = speed_table[3], speed_table[4]
    top = speeds[-1]
    speed = abs(magnitude * top)
    if speed < speeds[0]:
        volts, hz = amplitudes[0] * math.sqrt(speed / speeds[0]), frequencies[0]
    elif speed >= top:
        volts, hz = amplitudes[-1], frequencies[-1]
    else:
        x = math.log(speed)
        volts = math.exp(np.interp(x, log_speeds, log_amplitudes))
        hz = np.interp(x, log_speeds, frequencies)
    volts = min(volts, max_v)
    return volts, volts, direction * math.pi / 2, 2 * math.pi * hz


@njit(nogil=True)
def _grow(rows):
    """``rows`` twice as long, the first half kept."""
    shape = (2 * rows.shape[0],) + rows.shape[1:]
    bigger = np.empty(shape)
    bigger[:rows.shape[0]] = rows
    return bigger


@njit(cache=True, nogil=True)
def run_trum(y, P, nodes, gauss_x, gauss_w, stepper_state, f0, aux0, stiff0, settings, drive_params, speed_table,
             base_torque_Nm, torque_Nm, ar, ac, av, b, c, d, x, has_filter, far, fac, fav, fg, fc, fd, fx, targets,
             runout_m, flutter_m, noise_m, pitch_m, quantum_track, open_loop, pes_out, error_out, u_out):
    """The loop on the TRUM's averaged model over every target, each output value's hold
    as :class:`~trum_ros.servo.sensed_loop.TrumActuator` advances it.

    ``y``, ``P``, ``f0``, ``aux0``, ``stiff0`` are the stepper's state, packed parameters
    and carried evaluation; ``stepper_state`` [t, next step, quiet, fresh, head angle,
    torque in force] its other state (all advanced in place). ``settings`` [delay, hold −
    delay, time_step_s, quiet_time_step_s, tolerance, offset limit, tilt limit, output
    rate, the model's arm length and node count (its output constants), origin angle, the
    head's arm length, rotor steps per period]; ``drive_params``, ``speed_table`` the
    drive map (:func:`drive_tables`); ``torque_Nm`` (samples, outputs) the force
    disturbance's torque. Returns (status, samples done); at a failure ``stepper_state[0]``
    and ``y`` are the failing step's time and state.
    """
    delay, rest, max_dt, quiet_dt, tolerance = settings[0], settings[1], settings[2], settings[3], settings[4]
    limit_offset, limit_tilt, rate, arm, node_count, origin = (settings[5], settings[6], settings[7], settings[8],
                                                               settings[9], settings[10])
    head_arm, rotor_steps = settings[11], settings[12]
    scratch, fscratch = np.empty(x.shape[0]), np.empty(fx.shape[0])
    times, states = np.empty(64), np.empty((64, y.shape[0]))
    rates, aux = np.empty((64, y.shape[0])), np.empty((64, aux0.shape[0]))
    t_read = np.empty(1)
    t, next_dt, quiet, fresh = stepper_state[0], stepper_state[1], stepper_state[2] != 0.0, stepper_state[3] != 0.0
    angle, torque_now, resolve = stepper_state[4], stepper_state[5], stepper_state[6] != 0.0
    status, done = DONE, 0
    for k in range(targets.shape[0]):
        pes_out[k], error_out[k] = _sense((angle - origin) * head_arm, targets[k], runout_m[k], flutter_m[k],
                                          noise_m[k], pitch_m, quantum_track)
        if not open_loop:
            _control(pes_out[k], ar, ac, av, b, c, d, x, has_filter, far, fac, fav, fg, fc, fd, fx, scratch, fscratch,
                     u_out[k])
        for j in range(u_out.shape[1]):
            if torque_Nm[k, j] != torque_now:  # a new load (AveragedStepper.set_load)
                torque_now = torque_Nm[k, j]
                P[P_LOAD_TZ] = base_torque_Nm + torque_now
                if fresh:
                    reapply_inputs(y, P, f0, aux0)
            for part in range(2):
                if part == 0:
                    duration = delay
                    if duration <= 0.0:
                        continue
                else:  # the new drive (AveragedStepper.set_drive)
                    omega = P[P_OMEGA]
                    P[P_VA], P[P_VB], P[P_PHI], P[P_OMEGA] = _drive(u_out[k, j], drive_params, speed_table)
                    if fresh and P[P_OMEGA] == omega:
                        reapply_inputs(y, P, f0, aux0)
                    else:
                        fresh = False
                    duration = rest
                # AveragedStepper.advance: the left end, then steps to the end
                if not fresh:
                    rhs_averaged(y, P, nodes, gauss_x, gauss_w, f0, aux0, stiff0)
                    fresh = True
                t0 = t
                t_end = t0 + duration
                times[0], states[0], rates[0], aux[0] = t0, y, f0, aux0
                row = 1
                while t < t_end:
                    if row == times.shape[0]:
                        times, states, rates, aux = _grow(times), _grow(states), _grow(rates), _grow(aux)
                    written, next_dt, sound, quiet, resolve = integrate_averaged(
                        y, P, nodes, gauss_x, gauss_w, t, t_end, next_dt, max_dt, quiet_dt, quiet, resolve,
                        rotor_steps, tolerance,
                        f0, aux0, stiff0, fresh, times[row:], states[row:], rates[row:], aux[row:],
                        limit_offset, limit_tilt)
                    fresh = sound
                    if not sound:
                        y[:] = states[row + written]
                        stepper_state[0] = times[row + written]
                        stepper_state[1] = next_dt
                        return (STEP_TOO_SMALL if next_dt < STEP_FLOOR_S else DIVERGED), done
                    row += written
                    if written:
                        t = times[row - 1]
                t = t_end
                if part == 1 and j == u_out.shape[1] - 1:
                    # the head at the last output sample of the hold (AveragedStepper.advance)
                    first = math.floor(t0 * rate + 1e-9) + 1
                    last = math.floor(times[row - 1] * rate + 1e-9)
                    t_read[0] = last / rate if last >= first else times[row - 1]
                    out, _, columns = rebuild_samples(t_read, times[:row], states[:row], rates[:row], aux[:row], P,
                                                      arm, node_count)
                    theta, tip = out[0, S_ANG + 2], columns[2]
                    offset = math.atan2(tip[0, 1], tip[0, 0]) - theta
                    angle = theta + (offset - 2.0 * math.pi * np.rint(offset / (2.0 * math.pi)))
        done = k + 1
    stepper_state[0], stepper_state[1] = t, next_dt
    stepper_state[2], stepper_state[3] = (1.0 if quiet else 0.0), (1.0 if fresh else 0.0)
    stepper_state[4], stepper_state[5], stepper_state[6] = angle, torque_now, (1.0 if resolve else 0.0)
    return status, done


def drive_tables(drive_map) -> tuple[np.ndarray, np.ndarray]:
    """The :class:`~trum_ros.servo.controller.DriveMap` as :func:`_drive` reads it."""
    p, speed_map = drive_map.params, drive_map.speed_map
    params = np.array([float(speed_map is None), p.max_voltage_V, p.min_sin_phase, drive_map.drive_frequency_Hz])
    if speed_map is None:
        return params, np.ones((5, 2))
    log_speed, log_amplitude = speed_map._log_table
    return params, np.array([speed_map.speed_track_s, speed_map.amplitude_V, speed_map.frequency_Hz,
                             log_speed, log_amplitude])


@njit(cache=True, nogil=True)
def run_controller(pes, ar, ac, av, b, c, d, x, has_filter, far, fac, fav, fg, fc, fd, fx, u_out):
    """The controller alone over given sensed PES samples (its cost, for ``trum bench servo``)."""
    scratch, fscratch = np.empty(x.shape[0]), np.empty(fx.shape[0])
    for k in range(pes.shape[0]):
        _control(pes[k], ar, ac, av, b, c, d, x, has_filter, far, fac, fav, fg, fc, fd, fx, scratch, fscratch,
                 u_out[k])
