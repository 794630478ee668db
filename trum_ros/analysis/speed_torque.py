"""Speed–torque points of either model (section 7.3).

A point holds the rotor's spin at a given speed (``solver.prescribed_spin_rad_s``) and
averages the contact torque once the stator amplitude and the rotor's float have settled:
the torque the motor delivers at that speed. The stall torque is the point at zero speed;
the no-load speed is where the torque crosses zero.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from trum_ros.model.params import ModelParams
from trum_ros.model.runs import run_model

#: Settling before the average: the stator envelope's time constant Q/(π f) is ≈ 0.3 ms.
SETTLE_S = 1.5e-3
AVERAGE_S = 1.0e-3


def _with_spin(params: ModelParams, omega_rad_s: float) -> ModelParams:
    return dataclasses.replace(params, solver=dataclasses.replace(params.solver, prescribed_spin_rad_s=omega_rad_s))


def torque_at_speed(params: ModelParams, omega_rad_s: float, *, settle_s: float = SETTLE_S,
                    average_s: float = AVERAGE_S, model: str = "resolved") -> dict:
    """Mean contact torque (N·m), electrical input power (W), stator amplitude (m) and axial
    position of the rotor (m, centre of mass) at a held spin speed."""
    traj = run_model(model, _with_spin(params, omega_rad_s), settle_s + average_s)[0].window(settle_s)
    return {"omega_rad_s": omega_rad_s, "torque_Nm": float(traj.motor_torque_Nm.mean()),
            "input_power_W": float(traj.input_power_W.mean()),
            "stator_amplitude_m": float(np.hypot(traj.modal_m[:, 0], traj.modal_m[:, 1]).mean()),
            "axial_position_m": float(traj.position_m[:, 2].mean())}


def stall_torque_Nm(params: ModelParams, *, model: str = "resolved") -> float:
    """Contact torque with the rotor held still."""
    return torque_at_speed(params, 0.0, model=model)["torque_Nm"]


def no_load_speed_rad_s(params: ModelParams, guess_rad_s: float, *, tolerance_rad_s: float = 0.05,
                        max_points: int = 12, model: str = "resolved") -> float:
    """Speed at which the contact torque vanishes (:func:`steady_speed_rad_s` at no load)."""
    return steady_speed_rad_s(params, load_torque_Nm=0.0, guess_rad_s=guess_rad_s, tolerance_rad_s=tolerance_rad_s,
                              max_points=max_points, model=model)


def steady_speed_rad_s(params: ModelParams, *, load_torque_Nm: float, guess_rad_s: float,
                       tolerance_rad_s: float = 0.05, max_points: int = 12, model: str = "resolved") -> float:
    """Speed at which the contact torque balances a load torque about z.

    Below that speed the net torque pushes the rotor along the spin direction (the sign
    of ``guess_rad_s``, set by the drive's phase), above it the net torque brakes. The
    search steps the speed by 30 % from ``guess_rad_s`` until the net torque changes sign,
    then closes the bracket by the Illinois variant of regula falsi; each evaluation is a
    held-spin point of ``model`` (:func:`torque_at_speed`).

    Raises
    ------
    RuntimeError
        No sign change or no convergence within ``max_points`` torque evaluations.
    """
    sign = math.copysign(1.0, guess_rad_s)
    # > 0 below the steady speed
    drive = lambda w: sign * (torque_at_speed(params, w, model=model)["torque_Nm"] + load_torque_Nm)
    a, fa = guess_rad_s, drive(guess_rad_s)
    factor = 1.3 if fa > 0 else 1 / 1.3
    b, fb = a * factor, drive(a * factor)
    points = 2
    while fa * fb > 0:
        if points >= max_points:
            raise RuntimeError(f"no torque sign change between {guess_rad_s:.1f} and {b:.1f} rad/s")
        a, fa = b, fb
        b, fb = b * factor, drive(b * factor)
        points += 1
    last = 0
    while points < max_points:
        w = b - fb * (b - a) / (fb - fa)
        fw = drive(w)
        points += 1
        if min(abs(w - a), abs(w - b)) < tolerance_rad_s or fw == 0.0:
            return w
        if fw * fb > 0:
            b, fb = w, fw
            if last == 1:
                fa /= 2
            last = 1
        else:
            a, fa = w, fw
            if last == -1:
                fb /= 2
            last = -1
    raise RuntimeError("no-load speed search did not converge")
