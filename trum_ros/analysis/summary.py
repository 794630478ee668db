"""Steady-state means of a trajectory: what `trum simulate --json` reports."""

from __future__ import annotations

import math

import numpy as np

from trum_ros.model.trajectory import Trajectory


def steady_window(traj: Trajectory, fraction: float) -> Trajectory:
    """The last ``fraction`` of the run (the steady-state window)."""
    start = traj.t_s[0] + (1.0 - fraction) * (traj.t_s[-1] - traj.t_s[0])
    return traj.window(start)


def steady_summary(traj: Trajectory, fraction: float, touch_height_m: float) -> dict:
    """Means over the steady-state window.

    Parameters
    ----------
    traj : the run.
    fraction : share of the run, at its end, that forms the window.
    touch_height_m : centre-of-mass height at which the face touches the tooth tips; the
        reported axial position is relative to it (positive: the rotor floats on the wave).

    Returns
    -------
    dict with ``window_s`` (start, end), ``omega_z_rad_s``, ``speed_rpm``,
    ``axial_position_m``, ``tilt_rad`` (mean magnitude), ``input_power_W``,
    ``output_power_W``, ``efficiency``, ``arm_tip_rms_m`` {x, y, z} (about the mean),
    ``stator_amplitude_m``, ``contact_fraction``, ``motor_torque_Nm``.
    """
    w = steady_window(traj, fraction)
    omega = float(w.angular_velocity_rad_s[:, 2].mean())
    p_in = float(w.input_power_W.mean())
    p_out = float(w.output_power_W.mean())
    tip = w.arm_tip_vibration_m - w.arm_tip_vibration_m.mean(axis=0)
    rms = np.sqrt(np.mean(tip ** 2, axis=0))
    return {
        "window_s": [float(w.t_s[0]), float(w.t_s[-1])],
        "omega_z_rad_s": omega,
        "speed_rpm": omega * 60.0 / (2 * math.pi),
        "axial_position_m": float(w.position_m[:, 2].mean() - touch_height_m),
        "tilt_rad": float(np.hypot(w.tilt_rad[:, 0], w.tilt_rad[:, 1]).mean()),
        "input_power_W": p_in,
        "output_power_W": p_out,
        "efficiency": p_out / p_in if p_in > 0 else float("nan"),
        "arm_tip_rms_m": {"x": float(rms[0]), "y": float(rms[1]), "z": float(rms[2])},
        "stator_amplitude_m": float(np.hypot(w.modal_m[:, 0], w.modal_m[:, 1]).mean()),
        "contact_fraction": float(w.contact_fraction.mean()),
        "motor_torque_Nm": float(w.motor_torque_Nm.mean()),
    }
