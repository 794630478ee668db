"""The motor's commands, their limits and validation, and the stepper protocol.

Everything that drives a model goes through these types: the ``sim`` node's ``cmd/drive``
and ``cmd/load`` topics, the servo harness, the demo profile and the studies. A command
that fails a check raises :class:`CommandRejected` with a short ``reason`` key (the sim
node counts them in its diagnostics) and a message that names the value and the limit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from trum_ros.model.parameter import ParameterError, param, validate
from trum_ros.model.params import ModelParams
from trum_ros.model.trajectory import Trajectory

#: Rejection reason keys, in the order the diagnostics list them.
REASONS = ("malformed", "length", "non_finite", "voltage", "phase", "frequency", "torque", "force")


class DivergenceError(RuntimeError):
    """The integration left its physical bounds or became non-finite."""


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
class DriveCommand:
    """Phase voltages v_A = V_A cos ψ, v_B = V_B cos(ψ + φ), ψ̇ = 2π f.

    What :meth:`Stepper.set_drive` and the ``cmd/drive`` topic ([V_A, V_B, φ, f]) take.
    """

    amplitude_A_V: float
    amplitude_B_V: float
    phase_rad: float
    frequency_Hz: float

    def values(self) -> list[float]:
        """[V_A, V_B, phase, frequency], the ``cmd/drive`` layout."""
        return [self.amplitude_A_V, self.amplitude_B_V, self.phase_rad, self.frequency_Hz]

    @classmethod
    def off(cls, frequency_Hz: float, phase_rad: float = math.pi / 2) -> DriveCommand:
        """0 V on both phases at ``frequency_Hz`` (the drive switched off)."""
        return cls(0.0, 0.0, phase_rad, frequency_Hz)

    @classmethod
    def of_params(cls, params: ModelParams) -> DriveCommand:
        """The drive of a parameter set's ``drive`` section."""
        d = params.drive
        return cls(d.amplitude_A_V, d.amplitude_B_V, d.phase_rad, d.frequency_Hz)


@dataclass(frozen=True)
class LoadCommand:
    """External wrench on the rotor in the stator frame (a brake on a +z spin has
    ``torque_z_Nm`` < 0; the bias torques tilt the rotor)."""

    torque_z_Nm: float = 0.0
    bias_x_Nm: float = 0.0
    bias_y_Nm: float = 0.0
    force_x_N: float = 0.0
    force_y_N: float = 0.0

    @classmethod
    def of_params(cls, params: ModelParams) -> LoadCommand:
        """The load of a parameter set's ``load`` section."""
        p = params.load
        return cls(p.torque_z_Nm, p.bias_torque_x_Nm, p.bias_torque_y_Nm, p.force_x_N, p.force_y_N)


@dataclass(frozen=True)
class CommandLimits:
    """Bounds a command must respect (the sim node's parameters ``limits.<field>``).

    Raises
    ------
    ParameterError
        A bound outside its range, or a frequency band that is empty.
    """

    max_voltage_V: float = param(
        200.0, 0.0, 1000.0, description="largest accepted cmd/drive phase amplitude (V_A, V_B); "
                                        "a command above it is rejected",
        source="assumed: twice the thesis's 100 V drive amplitude")
    min_frequency_Hz: float = param(
        100e3, 1.0, 1e7, description="lower edge of the accepted cmd/drive frequency band",
        source="assumed: brackets the default motor's (0,4) resonance (121.4 kHz free; thesis Table 4.3: "
               "122.5 kHz FEM, 133 kHz measured)")
    max_frequency_Hz: float = param(
        150e3, 1.0, 1e7, description="upper edge of the accepted cmd/drive frequency band",
        source="assumed: brackets the default motor's (0,4) resonance (121.4 kHz free; thesis Table 4.3: "
               "122.5 kHz FEM, 133 kHz measured)")
    max_torque_Nm: float = param(
        0.01, 0.0, 1.0, description="largest accepted cmd/load torque magnitude, per axis",
        source="assumed: 10× the default motor's stall torque (μ·F·r ≈ 1.7 mN·m)")
    max_force_N: float = param(
        10.0, 0.0, 100.0, description="largest accepted cmd/load lateral force magnitude (force.x, force.y)",
        source="assumed: 10× the default 1 N spring preload")

    def __post_init__(self) -> None:
        validate(self, "limits.")
        if self.min_frequency_Hz >= self.max_frequency_Hz:
            raise ParameterError(f"limits.min_frequency_Hz = {self.min_frequency_Hz} must be below "
                                 f"limits.max_frequency_Hz = {self.max_frequency_Hz}")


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


@runtime_checkable
class Stepper(Protocol):
    """A model advanced chunk by chunk from a persistent state; the commands may change
    between chunks. Both integrators satisfy it (:func:`trum_ros.model.runs.stepper_class`).
    """

    model: str
    """The integrator's name (``resolved`` or ``averaged``)."""
    params: ModelParams
    t_s: float
    """Sim time of the current state."""

    def reset(self) -> None:
        """Back to the initial state at t = 0 (the commands keep their values)."""

    def set_drive(self, drive: DriveCommand) -> None:
        """The drive from the next chunk on."""

    def set_load(self, load: LoadCommand) -> None:
        """The external wrench from the next chunk on."""

    @property
    def sample_period_s(self) -> float:
        """Time between output samples."""

    def advance(self, duration_s: float) -> Trajectory:
        """Integrate ``duration_s`` and return that chunk's samples.

        Raises
        ------
        DivergenceError
            The state left its bounds; the stepper keeps the last good state.
        """
