"""The resolved integrator: the thesis's method, the ~120 kHz wave resolved in time.

Fixed-step classical Runge–Kutta (:func:`~trum_ros.model.resolved.rk4.integrate_rk4`), ``solver.steps_per_period`` steps per
drive period. Contact switching is continuous in the forces (pressure rises from zero with
the penetration), so a fixed step stays accurate through it; the step-refinement tests
check this. The integration runs in chunks so long runs can report progress.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trum_ros.model import layout as L
from trum_ros.model.api import DivergenceError
from trum_ros.model.divergence import divergence_message
from trum_ros.model.parameter import ParameterError
from trum_ros.model.resolved.rk4 import empty_outputs, integrate_rk4
from trum_ros.model.system import MotorSystem
from trum_ros.model.trajectory import Trajectory

@dataclass
class ResolvedRun:
    """Result of :func:`simulate_resolved`: the trajectory plus raw end state and energies."""

    trajectory: Trajectory
    states: np.ndarray
    aux: np.ndarray
    wall_s: float


#: |λ|·dt of the fastest linear rate that a fixed RK4 step still takes stably (its
#: stability region reaches 2.8 along the imaginary axis and 2.78 along the real one)
RK4_STABLE_RATE_STEP = 2.5


def check_step_resolves(system: MotorSystem) -> None:
    """Refuse a resolved run whose fixed RK4 step cannot take the motor's fastest rates.

    The rates: the stator mode stiffened by the contact layer under every node, the rotor's
    axial mode on the layer, the layer's damping rates on the rotor and on the mode, and the
    rotor's modes on its spring.

    Raises
    ------
    ParameterError
        One line naming the rate, the step and the ``solver.steps_per_period`` that would do.
    """
    P, dt = system.packed, system.time_step_s
    area = float(system.nodes.row("area").sum())
    shape2 = float(np.max(system.nodes.row("R") ** 2)) if system.nodes.count else 0.0
    k_layer, c_layer = P[L.P_K_CONTACT] * area, P[L.P_C_CONTACT] * area
    rates = {
        "the stator mode in contact": math.sqrt((P[L.P_MODAL_K] + k_layer * shape2) / P[L.P_MODAL_M]),
        "the rotor's axial mode on the contact layer": math.sqrt(k_layer / P[L.P_MASS]),
        "the contact layer's damping of the rotor": c_layer / P[L.P_MASS],
        "the contact layer's damping of the stator mode": c_layer * shape2 / P[L.P_MODAL_M],
        "the rotor's axial or radial mode on the spring": math.sqrt(max(P[L.P_KZ], P[L.P_KR]) / P[L.P_MASS]),
        "the rotor's tilt mode on the spring": math.sqrt(P[L.P_KA] / P[L.P_I_TILT]),
    }
    name, rate = max(rates.items(), key=lambda item: item[1])
    if rate * dt > RK4_STABLE_RATE_STEP:
        needed = math.ceil(system.params.solver.steps_per_period * rate * dt / RK4_STABLE_RATE_STEP)
        raise ParameterError(
            f"the resolved model's step {dt:.3g} s (solver.steps_per_period = {system.params.solver.steps_per_period} "
            f"at drive.frequency_Hz = {P[L.P_OMEGA] / (2 * math.pi):g}) cannot take {name} ({rate:.3g} 1/s, "
            f"|rate|·step = {rate * dt:.3g} > {RK4_STABLE_RATE_STEP}): raise solver.steps_per_period to "
            f"{needed} or more, or use --model averaged")


def simulate_resolved(system: MotorSystem, duration_s: float, *, state: np.ndarray | None = None,
                      t0_s: float = 0.0, chunk_s: float = 1e-3,
                      progress: Callable[[float, float], None] | None = None) -> ResolvedRun:
    """Integrate ``system`` for ``duration_s`` and return the sampled trajectory.

    Parameters
    ----------
    system : the motor (its drive and load may be changed between calls).
    duration_s : simulated time; whole output samples up to it (at least one).
    state : start state (default :meth:`MotorSystem.initial_state`); advanced in place.
    t0_s : time of ``state``.
    chunk_s : simulated time per kernel call (progress granularity).
    progress : called as ``progress(done_s, total_s)`` after each chunk.

    Raises
    ------
    DivergenceError
        The state became non-finite or left the physical bounds; names time and state.
    ParameterError
        The step cannot take the motor's fastest rates (:func:`check_step_resolves`), or
        ``duration_s`` is shorter than one output sample.
    """
    import time

    solver = system.params.solver
    dt = system.time_step_s
    decimation = solver.output_decimation
    check_step_resolves(system)
    limits = system.limits
    # whole output samples, never past the duration asked for
    rows_total = int(math.floor(duration_s / (dt * decimation) + 1e-6))
    if rows_total == 0:
        raise ParameterError(f"a resolved run of {duration_s:g} s is shorter than one output sample "
                             f"(solver.output_decimation = {decimation} steps of {dt:.3g} s = {dt * decimation:.3g} s): "
                             f"lower solver.output_decimation")
    rows_per_chunk = max(1, int(round(chunk_s / (dt * decimation))))
    y = system.initial_state() if state is None else state
    states, aux = empty_outputs(rows_total)
    start = time.perf_counter()
    row = 0
    while row < rows_total:
        stop = min(rows_total, row + rows_per_chunk)
        written = integrate_rk4(y, system.packed, system.nodes.table, dt, decimation,
                                states[row:stop], aux[row:stop], limits)
        if written < stop - row:
            bad_row = row + written
            raise DivergenceError(divergence_message("resolved", t0_s + (bad_row + 1) * decimation * dt,
                                                     states[bad_row], system.packed[L.P_H_COM], limits))
        row = stop
        if progress is not None:
            progress(row * decimation * dt, rows_total * decimation * dt)
    wall = time.perf_counter() - start
    t = t0_s + (np.arange(rows_total) + 1) * decimation * dt
    return ResolvedRun(system.trajectory(t, states, aux), states, aux, wall)


def energy_balance(system: MotorSystem, y0: np.ndarray, elastic0_J: float, run: ResolvedRun) -> dict:
    """Electrical input against output work, dissipation and change of stored energy.

    Returns a dict of joules: ``input`` (∫v·i dt), ``output`` (work against the load),
    ``dissipated`` (modal damping + friction + contact viscosity + spring damping),
    ``stored_change`` and ``residual`` = input − output − dissipated − stored_change.
    """
    y1 = run.states[-1]
    capacitor = lambda y: 0.5 * system.packed[L.P_CAP] * (
        (system.packed[L.P_VA] * math.cos(y[L.S_PHASE])) ** 2
        + (system.packed[L.P_VB] * math.cos(y[L.S_PHASE] + system.packed[L.P_PHI])) ** 2)
    d = y1 - y0
    electrical_in = d[L.S_E_DRIVE] + capacitor(y1) - capacitor(y0)
    output = -d[L.S_W_LOAD]
    dissipated = d[L.S_D_MODAL] + d[L.S_D_FRICTION] + d[L.S_D_CONTACT] + d[L.S_D_SPRING]
    stored = system.stored_energy_J(y1, run.aux[-1, L.A_ELASTIC]) - system.stored_energy_J(y0, elastic0_J)
    return dict(input=electrical_in, output=output, dissipated=dissipated, stored_change=stored,
                residual=electrical_in - output - dissipated - stored,
                friction=d[L.S_D_FRICTION], modal_damping=d[L.S_D_MODAL], contact_viscous=d[L.S_D_CONTACT],
                spring_damping=d[L.S_D_SPRING])
