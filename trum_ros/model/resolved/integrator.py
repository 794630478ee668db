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
from trum_ros.model.resolved.rk4 import empty_outputs, integrate_rk4
from trum_ros.model.system import DIVERGENCE_LIMITS, MotorSystem
from trum_ros.model.trajectory import Trajectory

_STATE_NAMES = (["xi_A", "xi_B", "dxi_A", "dxi_B", "x", "y", "z", "vx", "vy", "vz", "tilt_x", "tilt_y",
                 "theta_z", "omega_bx", "omega_by", "omega_bz", "phase"]
                + ["energy accumulator"] * (L.N_STATE - 17))


@dataclass
class ResolvedRun:
    """Result of :func:`simulate_resolved`: the trajectory plus raw end state and energies."""

    trajectory: Trajectory
    states: np.ndarray
    aux: np.ndarray
    wall_s: float


def describe_divergence(system: MotorSystem, t_s: float, y: np.ndarray) -> str:
    """"integration diverged at t = …: " and the state components that left their bounds
    (:data:`~trum_ros.model.system.DIVERGENCE_LIMITS`) or are not finite."""
    limits = {"xi_A": DIVERGENCE_LIMITS[0], "xi_B": DIVERGENCE_LIMITS[0], "x": DIVERGENCE_LIMITS[1],
              "y": DIVERGENCE_LIMITS[1], "tilt_x": DIVERGENCE_LIMITS[2], "tilt_y": DIVERGENCE_LIMITS[2]}
    bad = [f"{name} = {value!r}" for name, value in zip(_STATE_NAMES, y) if not math.isfinite(value)]
    for i, name in enumerate(_STATE_NAMES[:16]):
        if name in limits and abs(y[i]) > limits[name]:
            bad.append(f"{name} = {y[i]:.6g} (limit ±{limits[name]:g})")
    dz = y[L.S_POS + 2] - system.packed[L.P_H_COM]
    if abs(dz) > DIVERGENCE_LIMITS[1]:
        bad.append(f"axial offset z − z_touch = {dz:.6g} m (limit ±{DIVERGENCE_LIMITS[1]:g})")
    return f"integration diverged at t = {t_s:.9g} s: " + (", ".join(bad) or "state out of bounds")


def simulate_resolved(system: MotorSystem, duration_s: float, *, state: np.ndarray | None = None,
                      t0_s: float = 0.0, chunk_s: float = 1e-3,
                      progress: Callable[[float, float], None] | None = None) -> ResolvedRun:
    """Integrate ``system`` for ``duration_s`` and return the sampled trajectory.

    Parameters
    ----------
    system : the motor (its drive and load may be changed between calls).
    duration_s : simulated time; rounded to whole output samples.
    state : start state (default :meth:`MotorSystem.initial_state`); advanced in place.
    t0_s : time of ``state``.
    chunk_s : simulated time per kernel call (progress granularity).
    progress : called as ``progress(done_s, total_s)`` after each chunk.

    Raises
    ------
    DivergenceError
        The state became non-finite or left the physical bounds; names time and state.
    """
    import time

    solver = system.params.solver
    dt = system.time_step_s
    decimation = solver.output_decimation
    rows_total = max(1, int(round(duration_s / (dt * decimation))))
    rows_per_chunk = max(1, int(round(chunk_s / (dt * decimation))))
    y = system.initial_state() if state is None else state
    states, aux = empty_outputs(rows_total)
    start = time.perf_counter()
    row = 0
    while row < rows_total:
        stop = min(rows_total, row + rows_per_chunk)
        written = integrate_rk4(y, system.packed, system.nodes.table, dt, decimation,
                                states[row:stop], aux[row:stop], DIVERGENCE_LIMITS)
        if written < stop - row:
            bad_row = row + written
            raise DivergenceError(describe_divergence(system, t0_s + (bad_row + 1) * decimation * dt,
                                                       states[bad_row]))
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
