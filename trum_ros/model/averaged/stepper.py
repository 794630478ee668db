"""The averaged model's stepper: the resolved model's physics averaged over one wave period.

Same parameters, same outputs (a :class:`Trajectory` with the same fields) and the same
streaming methods as :class:`trum_ros.model.resolved.ResolvedStepper`. The equations are in
:mod:`trum_ros.model.averaged.contact`, the integrator in
:mod:`trum_ros.model.averaged.rosenbrock`. Output samples are rebuilt at
``averaged.output_rate_Hz`` by :func:`~trum_ros.model.averaged.samples.rebuild_samples`:
the slow state is interpolated between steps by cubic Hermite polynomials (from the states
and their rates, which each step evaluates anyway), the period averages linearly, the
stator coordinates are Re(X·e^{iψ}), and the rotor's drive-frequency motion is the
response of the rotor on its spring to the first harmonic of the contact force and moment
(at ~120 kHz the rotor is mass-dominated: the contact layer's stiffness, ~10⁷ N/m, is
negligible beside m·ω² ≈ 10⁹ N/m), so the arm-tip vibration keeps its drive line.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from trum_ros.model import layout as L
from trum_ros.model.api import DivergenceError, DriveCommand, LoadCommand
from trum_ros.model.averaged.contact import reapply_inputs, rhs_averaged
from trum_ros.model.averaged.linearisation import N_STIFF
from trum_ros.model.averaged.quadrature import choose_arc_points, gauss_rule
from trum_ros.model.averaged.rosenbrock import STEP_FLOOR_S, integrate_averaged
from trum_ros.model.averaged.samples import rebuild_samples
from trum_ros.model.divergence import divergence_message, underflow_message
from trum_ros.model.params import ModelParams
from trum_ros.model.system import MotorSystem
from trum_ros.model.trajectory import Trajectory


#: step rows allocated at first: a chunk of 1 ms takes 1–40 steps (more at start-up)
_STEP_ROWS = 256


def averaged_system(params: ModelParams) -> MotorSystem:
    """The motor with the averaged model's (coarser) contact-node grid."""
    a = params.averaged
    coarse = dataclasses.replace(params, contact=dataclasses.replace(params.contact, nodes_per_tooth=a.nodes_per_tooth))
    return MotorSystem.from_params(coarse)


class AveragedStepper:
    """The averaged model, advanced chunk by chunk from a persistent state.

    Parameters
    ----------
    params : the motor; its drive and load are the initial commands.
    """

    model = "averaged"

    def __init__(self, params: ModelParams) -> None:
        self.params = params
        self.system = averaged_system(params)
        self._limits = self.system.limits
        #: Gauss points per panel of each contact arc: the parameter's, or the model's choice
        self.arc_points = params.averaged.arc_points or choose_arc_points(self.system)
        self.gauss_x, self.gauss_w = gauss_rule(self.arc_points)
        self.reset()

    def reset(self) -> None:
        """Back to the initial state at t = 0 (commands keep their current values)."""
        self.state = self.system.initial_state()
        self.t_s = 0.0
        self.system.reset_outputs()
        self._next_dt = self.params.averaged.time_step_s / 100.0  # the controller grows it in a few steps
        self._quiet = False  # whether the next step may be a quiet one (integrate_averaged)
        self._resolve = False  # whether the next step resolves the rotor's lateral and tilt modes
        # the full evaluation at the current state, carried from chunk to chunk: the next
        # step's first stage and the left end of the output interpolation
        self._f0, self._aux0, self._stiff0 = np.empty(L.N_STATE), np.empty(L.N_AUX_AVERAGED), np.empty(N_STIFF)
        self._fresh = False
        # the accepted steps of one chunk (time, state, rates, averages), kept from chunk to
        # chunk: allocating and joining them cost as much as the steps of a quiet chunk
        self._steps = (np.empty(_STEP_ROWS), np.empty((_STEP_ROWS, L.N_STATE)), np.empty((_STEP_ROWS, L.N_STATE)),
                       np.empty((_STEP_ROWS, L.N_AUX_AVERAGED)))

    def set_drive(self, drive: DriveCommand) -> None:
        """The drive from the next chunk on.

        The envelopes are referred to the drive phase ψ, which stays continuous, so a
        frequency or phase change is a smooth transient of X, as in the resolved model."""
        omega = self.system.packed[L.P_OMEGA]
        self.system.set_drive(drive)
        self._inputs_changed(self.system.packed[L.P_OMEGA] == omega)

    def set_load(self, load: LoadCommand) -> None:
        """The external wrench on the rotor in the stator frame from the next chunk on."""
        self.system.set_load(load)
        self._inputs_changed(True)

    def _inputs_changed(self, same_frequency: bool) -> None:
        """The carried evaluation under the new commands: the drive's amplitudes and phase
        and the load do not enter the contact, so its sums stay (:func:`reapply_inputs`,
        the same bits as a new evaluation at a fraction of its cost); a new frequency
        changes the stator's velocities and needs the whole evaluation."""
        if self._fresh and same_frequency:
            reapply_inputs(self.state, self.system.packed, self._f0, self._aux0)
        else:
            self._fresh = False

    @property
    def time_step_s(self) -> float:
        """``averaged.time_step_s``, the largest step while the rotor moves: the
        Rosenbrock-W step takes the fast linear rates (the rotor's axial and tilt modes on
        the contact layer, ≈ 25 kHz with the drive off; the envelopes' detuning)
        implicitly, so no stability cap applies. While it is still the step may grow to
        ``averaged.quiet_time_step_s``."""
        return self.params.averaged.time_step_s

    @property
    def sample_period_s(self) -> float:
        return 1.0 / self.params.averaged.output_rate_Hz

    def _step_to(self, t_end: float, first_row: int) -> int:
        """Integrate to ``t_end``, writing the accepted steps into the step rows from
        ``first_row`` on (growing them as needed); returns the rows filled and advances the
        state."""
        a = self.params.averaged
        y = self.state.copy()
        row, t = first_row, self.t_s
        while t < t_end:
            if row == self._steps[0].shape[0]:
                self._steps = tuple(np.concatenate([rows, np.empty_like(rows)]) for rows in self._steps)
            times, states, rates, aux = (rows[row:] for rows in self._steps)
            written, self._next_dt, sound, self._quiet, self._resolve = integrate_averaged(
                y, self.system.packed, self.system.nodes.table, self.gauss_x, self.gauss_w, t, t_end,
                self._next_dt, a.time_step_s, a.quiet_time_step_s, self._quiet, self._resolve,
                float(a.rotor_steps_per_period), a.tolerance,
                self._f0, self._aux0, self._stiff0, self._fresh,
                times, states, rates, aux, self._limits[1], self._limits[2])
            self._fresh = sound
            if not sound:
                if self._next_dt < STEP_FLOOR_S:
                    raise DivergenceError(underflow_message(float(times[written]), self._next_dt, STEP_FLOOR_S,
                                                            rates[written]))
                raise DivergenceError(divergence_message("averaged", float(times[written]), states[written],
                                                         self.system.packed[L.P_H_COM], self._limits))
            row += written
            t = float(times[written - 1]) if written else t
        self.state = y
        self.t_s = t_end
        return row

    def integrate(self, duration_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
        """Accepted steps up to ``t_s + duration_s``: (times, states, their rates of change,
        period averages, wall seconds); advances the state."""
        start = time.perf_counter()
        rows = self._step_to(self.t_s + duration_s, 0)
        wall = time.perf_counter() - start
        return (*(part[:rows].copy() for part in self._steps), wall)

    def advance(self, duration_s: float) -> Trajectory:
        """Integrate ``duration_s`` and return output samples at ``averaged.output_rate_Hz``."""
        if not self._fresh:
            # the left end under the commands now in force; also the first step's first stage
            rhs_averaged(self.state, self.system.packed, self.system.nodes.table, self.gauss_x, self.gauss_w,
                         self._f0, self._aux0, self._stiff0)
            self._fresh = True
        t0 = self.t_s
        times, states, rates, aux = self._steps
        times[0], states[0], rates[0], aux[0] = t0, self.state, self._f0, self._aux0
        start = time.perf_counter()
        rows = self._step_to(t0 + duration_s, 1)
        self.last_wall_s = time.perf_counter() - start
        times, states, rates, aux = (part[:rows] for part in self._steps)
        rate = self.params.averaged.output_rate_Hz
        first = math.floor(t0 * rate + 1e-9) + 1
        last = math.floor(times[-1] * rate + 1e-9)
        t_out = np.arange(first, last + 1) / rate
        if t_out.size == 0:
            t_out = times[-1:].copy()
        samples = rebuild_samples(t_out, times, states, rates, aux, self.system.packed, *self.system.output_constants)
        return self.system.trajectory_from_columns(t_out, *samples)

    def now(self) -> Trajectory:
        """The output sample at the current time, without a step: what a caller that moved
        the state by other means (the compiled servo loop, :mod:`trum_ros.servo.inloop`)
        publishes."""
        if not self._fresh:
            rhs_averaged(self.state, self.system.packed, self.system.nodes.table, self.gauss_x, self.gauss_w,
                         self._f0, self._aux0, self._stiff0)
            self._fresh = True
        # the rebuild interpolates between two steps: at the left one's time it is that step
        t_out = np.array([self.t_s])
        times = np.array([self.t_s, self.t_s + 1.0])
        states, rates, aux = (np.vstack([row, row]) for row in (self.state, self._f0, self._aux0))
        samples = rebuild_samples(t_out, times, states, rates, aux, self.system.packed, *self.system.output_constants)
        return self.system.trajectory_from_columns(t_out, *samples)


def simulate_averaged(params: ModelParams, duration_s: float, chunk_s: float = 5e-3, progress=None) -> tuple[Trajectory, float]:
    """Run the averaged model from rest for ``duration_s``; returns (trajectory, wall seconds
    of the integration alone)."""
    stepper = AveragedStepper(params)
    parts, wall = [], 0.0
    while stepper.t_s < duration_s - 1e-12:
        parts.append(stepper.advance(min(chunk_s, duration_s - stepper.t_s)))
        wall += stepper.last_wall_s
        if progress is not None:
            progress(stepper.t_s, duration_s)
    return Trajectory.concatenate(parts), wall
