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
from trum_ros.model.parameter import ParameterError

#: the default motor's bounds (|ξ|, lateral and axial offset, tilt) and the stator radius
#: they belong to; another motor's offsets scale with its stator (:func:`divergence_limits`)
DEFAULT_LIMITS = (1e-4, 1e-3, 0.05)
DEFAULT_STATOR_RADIUS_M = 6.5e-3


def divergence_limits(stator_outer_radius_m: float) -> np.ndarray:
    """The bounds a run stops at, for a stator of this radius: |ξ| and the rotor's lateral
    and axial offsets scale with the motor's size (the default motor's 0.1 mm and 1 mm at
    its 6.5 mm); the tilt bound, 0.05 rad, is the same for every motor."""
    scale = stator_outer_radius_m / DEFAULT_STATOR_RADIUS_M
    return np.array([DEFAULT_LIMITS[0] * scale, DEFAULT_LIMITS[1] * scale, DEFAULT_LIMITS[2]])


def check_static_deflections(params, radial_stiffness_N_m: float, contact_area_m2: float,
                             limits: np.ndarray) -> None:
    """Refuse loads whose static deflection already lies beyond the bounds: such a run
    would stop as soon as the rotor settles, and that is a large deflection, not a
    divergence.

    Raises
    ------
    ParameterError
        One line naming the parameter, the deflection it causes and the bound.
    """
    p = params
    sink = p.spring.preload_N / (p.contact.stiffness_N_m3 * contact_area_m2)
    if sink > 0.5 * limits[1]:
        raise ParameterError(
            f"contact.stiffness_N_m3 = {p.contact.stiffness_N_m3:g} sinks the rotor {sink:.3g} m into the friction "
            f"layer under spring.preload_N = {p.spring.preload_N:g} (contact area {contact_area_m2:.3g} m²), beyond "
            f"half the axial bound ±{limits[1]:.3g} m: raise the stiffness or lower the preload")
    lateral = max(abs(p.load.force_x_N), abs(p.load.force_y_N))
    shift = abs(p.imperfection.radial_misalignment_m) + (lateral / radial_stiffness_N_m if lateral else 0.0)
    if shift > 0.5 * limits[1]:
        raise ParameterError(
            f"imperfection.radial_misalignment_m = {p.imperfection.radial_misalignment_m:g} with "
            f"load.force_x_N, force_y_N = {p.load.force_x_N:g}, {p.load.force_y_N:g} N on a radial stiffness of "
            f"{radial_stiffness_N_m:g} N/m puts the rotor {shift:.3g} m off the axis, beyond half the lateral bound "
            f"±{limits[1]:.3g} m (a large deflection, not one the model follows)")
    # a tilting torque beyond what the preload can hold on the teeth lifts the rotor off one
    # side: it tips over
    tipping = p.spring.preload_N * p.teeth.outer_radius_m
    bias = math.hypot(p.load.bias_torque_x_Nm, p.load.bias_torque_y_Nm)
    if bias > tipping:
        raise ParameterError(
            f"load.bias_torque_x_Nm, bias_torque_y_Nm = {p.load.bias_torque_x_Nm:g}, {p.load.bias_torque_y_Nm:g} N·m "
            f"exceed what the preload holds on the teeth (spring.preload_N × teeth.outer_radius_m = {tipping:.3g} N·m): "
            f"the rotor would tip over")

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
