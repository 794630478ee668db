"""What a stopped integration says: the variable that left its bounds, its value and the limit.

Both integrators stop a run when the state becomes non-finite or leaves the bounds of
:data:`trum_ros.model.system.DIVERGENCE_LIMITS`; the averaged one also when its step-size
control needs a step below its floor. One function words all of these for both models, so
that every :class:`~trum_ros.model.api.DivergenceError` names what happened.
"""

from __future__ import annotations

import math

import numpy as np

from trum_ros.model import layout as L

#: names of the first 17 states (the rest are energy accumulators)
STATE_NAMES = ("xi_A", "xi_B", "dxi_A", "dxi_B", "x", "y", "z", "vx", "vy", "vz", "tilt_x", "tilt_y",
               "theta_z", "omega_bx", "omega_by", "omega_bz", "phase")


def state_name(index: int) -> str:
    """The name of state ``index``."""
    return STATE_NAMES[index] if index < len(STATE_NAMES) else f"energy accumulator {index}"


def out_of_bounds(y: np.ndarray, h_com_m: float, limits: np.ndarray) -> list[str]:
    """Each state of ``y`` that is non-finite or beyond ``limits`` (|ξ|, lateral and axial
    offset, tilt), as ``name = value (limit ±L unit)``."""
    bad = [f"{state_name(i)} = {v!r}" for i, v in enumerate(y) if not math.isfinite(v)]
    bounded = ((L.S_XI, limits[0], "m"), (L.S_XI + 1, limits[0], "m"), (L.S_POS, limits[1], "m"),
               (L.S_POS + 1, limits[1], "m"), (L.S_ANG, limits[2], "rad"), (L.S_ANG + 1, limits[2], "rad"))
    for i, limit, unit in bounded:
        if abs(y[i]) > limit:
            bad.append(f"{state_name(i)} = {y[i]:.6g} {unit} (limit ±{limit:g} {unit})")
    dz = y[L.S_POS + 2] - h_com_m
    if abs(dz) > limits[1]:
        bad.append(f"axial offset z − z_touch = {dz:.6g} m (limit ±{limits[1]:g} m)")
    return bad


def divergence_message(model: str, t_s: float, y: np.ndarray, h_com_m: float, limits: np.ndarray) -> str:
    """One line: the ``model``'s integration left its bounds at ``t_s``, naming each
    offending state, its value and its limit."""
    bad = out_of_bounds(y, h_com_m, limits)
    return f"{model} integration diverged at t = {t_s:.9g} s: " + (", ".join(bad) or "state out of bounds")


def underflow_message(t_s: float, step_s: float, floor_s: float, error_ratios: np.ndarray) -> str:
    """One line: the averaged step-size control needed a step below its floor; names the
    state whose local error (as a multiple of its tolerance) drove the step down."""
    ratios = np.where(np.isfinite(error_ratios), error_ratios, np.inf)
    worst = int(np.argmax(ratios))
    return (f"averaged integration stopped at t = {t_s:.9g} s: the step fell to {step_s:.3g} s, below its "
            f"floor of {floor_s:g} s; its local error was largest in {state_name(worst)} "
            f"({error_ratios[worst]:.3g} × its tolerance) — the state is not diverging, the equations are "
            f"too stiff for the step-size control (lower contact.damping_Pa_s_m or raise averaged.tolerance)")
