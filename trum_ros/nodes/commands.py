"""Validation of the ``sim`` node's commands (plain Python, no rclpy).

A command that fails a check raises :class:`CommandRejected` with a short ``reason`` key
(counted in the node's diagnostics) and a message for the log; the node keeps the last valid
command in force.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from trum_ros.model.stepper import DriveCommand

#: Rejection reason keys, in the order the diagnostics list them.
REASONS = ("malformed", "length", "non_finite", "voltage", "phase", "frequency", "torque", "force")


class CommandRejected(ValueError):
    """A command failed validation.

    Parameters
    ----------
    reason : str
        One of :data:`REASONS`.
    message : str
        What was wrong, with the offending value and the limit.
    """

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason


@dataclass(frozen=True)
class CommandLimits:
    """Bounds a command must respect (node parameters ``limits.*``)."""

    max_voltage_V: float = 200.0
    min_frequency_Hz: float = 100e3
    max_frequency_Hz: float = 150e3
    max_torque_Nm: float = 0.01
    max_force_N: float = 10.0


@dataclass(frozen=True)
class LoadCommand:
    """External wrench on the rotor in the stator frame."""

    torque_z_Nm: float = 0.0
    bias_x_Nm: float = 0.0
    bias_y_Nm: float = 0.0
    force_x_N: float = 0.0
    force_y_N: float = 0.0


def check_drive(values: Sequence[float], limits: CommandLimits) -> DriveCommand:
    """Validate a ``cmd/drive`` array [V_A, V_B, phase_rad, frequency_Hz].

    Raises
    ------
    CommandRejected
        Wrong length, a non-finite value, an amplitude outside [0, max_voltage_V], a phase
        outside [-2π, 2π] or a frequency outside [min_frequency_Hz, max_frequency_Hz].
    """
    if len(values) != 4:
        raise CommandRejected("length", f"cmd/drive needs 4 values [V_A, V_B, phase_rad, frequency_Hz], "
                                        f"got {len(values)}")
    values = [float(v) for v in values]
    if not all(math.isfinite(v) for v in values):
        raise CommandRejected("non_finite", f"cmd/drive has a non-finite value: {values}")
    amplitude_a, amplitude_b, phase, frequency = values
    for name, amplitude in (("V_A", amplitude_a), ("V_B", amplitude_b)):
        if not 0.0 <= amplitude <= limits.max_voltage_V:
            raise CommandRejected("voltage", f"cmd/drive {name} = {amplitude} V is outside "
                                             f"[0, {limits.max_voltage_V}] V (limits.max_voltage_V)")
    if abs(phase) > 2.0 * math.pi:
        raise CommandRejected("phase", f"cmd/drive phase = {phase} rad is outside [-2π, 2π]")
    if not limits.min_frequency_Hz <= frequency <= limits.max_frequency_Hz:
        raise CommandRejected("frequency", f"cmd/drive frequency = {frequency} Hz is outside the band "
                                           f"[{limits.min_frequency_Hz}, {limits.max_frequency_Hz}] Hz "
                                           f"(limits.min_frequency_Hz, limits.max_frequency_Hz)")
    return DriveCommand(amplitude_a, amplitude_b, phase, frequency)


def check_load(force_N: Sequence[float], torque_Nm: Sequence[float], limits: CommandLimits) -> LoadCommand:
    """Validate a ``cmd/load`` wrench (force x, y, z; torque x, y, z).

    Raises
    ------
    CommandRejected
        A non-finite value, a torque beyond max_torque_Nm, a lateral force beyond
        max_force_N, or a non-zero force.z (the axial force is the spring preload, a
        parameter: ``spring.preload_N``).
    """
    force = [float(v) for v in force_N]
    torque = [float(v) for v in torque_Nm]
    if not all(math.isfinite(v) for v in force + torque):
        raise CommandRejected("non_finite", f"cmd/load has a non-finite value: force {force}, torque {torque}")
    for axis, value in zip("xyz", torque):
        if abs(value) > limits.max_torque_Nm:
            raise CommandRejected("torque", f"cmd/load torque.{axis} = {value} N·m is beyond "
                                            f"±{limits.max_torque_Nm} N·m (limits.max_torque_Nm)")
    for axis, value in zip("xy", force):
        if abs(value) > limits.max_force_N:
            raise CommandRejected("force", f"cmd/load force.{axis} = {value} N is beyond "
                                           f"±{limits.max_force_N} N (limits.max_force_N)")
    if force[2] != 0.0:
        raise CommandRejected("force", f"cmd/load force.z = {force[2]} N is not supported: the axial "
                                       "force is the spring preload (parameter spring.preload_N)")
    return LoadCommand(torque[2], torque[0], torque[1], force[0], force[1])
