"""Sampled output of an integration: every quantity the logs and analyses use.

All arrays share the leading sample axis ``n``; SI units throughout. Frames follow
REP-103: ``trum_stator`` is the fixed stator frame (z up along the motor axis, origin on
the axis in the plane of the undeformed tooth tips); the rotor body frame has its origin at
the rotor's centre of mass and its x axis along the actuator arm.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass
class Trajectory:
    """Output samples of one run.

    Attributes
    ----------
    t_s : (n,) sample times.
    modal_m : (n, 2) modal coordinates (xi_A, xi_B): stator deflection at the outer radius.
    modal_velocity_m_s : (n, 2) their time derivatives.
    position_m : (n, 3) rotor centre of mass in ``trum_stator`` (x, y, z); z = 0 when the
        rotor face just touches the undeformed tooth tips.
    velocity_m_s : (n, 3) its velocity.
    quaternion_xyzw : (n, 4) rotor orientation in ``trum_stator``.
    tilt_rad : (n, 2) tilt angles (about x, about y) of the Rx·Ry·Rz parametrisation.
    theta_z_rad : (n,) rotor angle about z (unwrapped).
    angular_velocity_rad_s : (n, 3) rotor angular velocity in ``trum_stator``.
    arm_tip_position_m : (n, 3) arm-tip point in ``trum_stator``.
    arm_tip_vibration_m : (n, 3) the vibration of the tip about its quasi-static deviation
        (``arm_tip_quasi_static_m``), in ``trum_arm_tip`` axes: x across tracks, y along
        the arm, z axial.
    arm_tip_quasi_static_m : (n, 3) the quasi-static part of the tip's displacement from
        an ideal rigid arm at the same theta_z, same axes: the deviation through a 16 Hz
        low-pass (:func:`trum_ros.model.outputs.split_quasi_static`); z is the lift
        (≈ 0.64 µm while driven; the sink into the contact layer at rest). The two add up to
        the displacement.
    voltage_V : (n, 2) phase voltages (A, B).
    current_A : (n, 2) phase currents from the sensor equation (5.48).
    input_power_W : (n,) instantaneous electrical input v·i (5.149).
    output_power_W : (n,) mechanical power delivered against the applied load,
        -(F_load·v + M_load·ω).
    contact_fraction : (n,) share of contact nodes that are in contact.
    motor_torque_Nm : (n,) contact torque on the rotor about z.
    contact_force_N : (n, 3) contact force on the rotor in ``trum_stator``.
    contact_moment_Nm : (n, 3) contact moment on the rotor about its centre of mass.
    drive_frequency_Hz : (n,) drive frequency in force at each sample.
    """

    t_s: np.ndarray
    modal_m: np.ndarray
    modal_velocity_m_s: np.ndarray
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    quaternion_xyzw: np.ndarray
    tilt_rad: np.ndarray
    theta_z_rad: np.ndarray
    angular_velocity_rad_s: np.ndarray
    arm_tip_position_m: np.ndarray
    arm_tip_vibration_m: np.ndarray
    arm_tip_quasi_static_m: np.ndarray
    voltage_V: np.ndarray
    current_A: np.ndarray
    input_power_W: np.ndarray
    output_power_W: np.ndarray
    contact_fraction: np.ndarray
    motor_torque_Nm: np.ndarray
    contact_force_N: np.ndarray
    contact_moment_Nm: np.ndarray
    drive_frequency_Hz: np.ndarray

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def window(self, start_s: float, stop_s: float | None = None) -> "Trajectory":
        """Return the samples with ``start_s <= t < stop_s`` as a new trajectory."""
        stop = np.inf if stop_s is None else stop_s
        keep = (self.t_s >= start_s) & (self.t_s < stop)
        return Trajectory(**{f.name: getattr(self, f.name)[keep] for f in fields(self)})

    @classmethod
    def concatenate(cls, parts: "list[Trajectory]") -> "Trajectory":
        """The samples of consecutive trajectories as one."""
        return cls(**{f.name: np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)})

    @property
    def sample_rate_Hz(self) -> float:
        """Mean output sample rate."""
        if len(self) < 2:
            return float("nan")
        return float((len(self) - 1) / (self.t_s[-1] - self.t_s[0]))
