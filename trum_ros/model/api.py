"""The motor's commands, their limits and validation, and the stepper protocol.

Everything that drives a model goes through these types: the ``sim`` node's ``cmd/drive``
and ``cmd/load`` topics, the servo harness, the demo profile and the studies. A command
that fails a check raises :class:`CommandRejected` with a short ``reason`` key (the sim
node counts them in its diagnostics) and a message that names the value and the limit. The
load limits are shares of what the motor's contact holds (:class:`LoadCapacity`), so they
scale with the motor.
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
REASONS = ("malformed", "length", "non_finite", "voltage", "phase", "frequency", "friction", "torque", "force")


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

    def wrench(self) -> tuple[list[float], list[float]]:
        """(force x, y, z; torque x, y, z), the ``cmd/load`` layout :func:`check_load` takes."""
        return [self.force_x_N, self.force_y_N, 0.0], [self.bias_x_Nm, self.bias_y_Nm, self.torque_z_Nm]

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
    max_friction_share: float = param(
        0.5, 0.0, 0.8, unit="1",
        description="largest accepted share of the contact's friction capacity that cmd/load's torque.z and "
                    "lateral force (force.x, force.y) take together: |torque.z|/(μ·F·r_in) + "
                    "|force.xy|/(μ·F) (μ contact.friction_coefficient, F spring.preload_N, r_in "
                    "teeth.inner_radius_m), so the limit scales with the motor",
        source="measured: a load above the friction capacity spins the free rotor up without bound, and "
               "the friction's tilt moment drives a wobble that grows with the torque carried and lifts "
               "the rotor off the teeth (default motor, 3 mN·m: drive on 1900 rad/s², wobbling from "
               "≈ 1100 rad/s; drive off 2100 rad/s², tilt past the 0.05 rad bound at 0.52 s). Below "
               "the capacity the wobble settles at a tilt that grows with the share (thesis_case1, "
               "1e-5 rad initial tilt, 4 s: 0.4 none; 0.5 0.011 rad drive off, 0.014 rad drive on "
               "against it; 0.8 0.029 and 0.035 rad; 1.0 0.048 rad, at the bound, hence the range); "
               "the resolved model wobbles alike. 0.5 keeps a margin and takes the demo's 0.5 mN·m brake")
    max_tilt_share: float = param(
        0.5, 0.0, 1.0, unit="1",
        description="largest accepted cmd/load bias torque (torque.x, torque.y) magnitude as a share of the "
                    "preload's righting moment F·r_in (F spring.preload_N, r_in teeth.inner_radius_m)",
        source="assumed: up to F·r_in/2 a linear pressure across the tooth ring stays positive, so the rotor "
               "stays seated on every tooth")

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
    for name, value in zip(("V_A", "V_B", "phase", "frequency"), values):
        if not math.isfinite(value):
            raise CommandRejected("non_finite", f"cmd/drive {name} = {value} is not finite")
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


@dataclass(frozen=True)
class LoadCapacity:
    """What a motor's contact holds, the scale of the ``cmd/load`` limits.

    ``torque_z_Nm`` = μ·F·r_in, the least torque the fully sliding contact carries (all
    of it on the inner tooth edge); ``lateral_N`` = μ·F; ``tilt_Nm`` = F·r_in, the
    preload's least righting moment about a tooth-ring diameter.
    """

    torque_z_Nm: float
    lateral_N: float
    tilt_Nm: float

    @classmethod
    def of_params(cls, params: ModelParams) -> LoadCapacity:
        """The capacity of a parameter set's motor."""
        preload, radius = params.spring.preload_N, params.teeth.inner_radius_m
        grip = params.contact.friction_coefficient * preload
        return cls(grip * radius, grip, preload * radius)


def _fields(values: Sequence[float]) -> str:
    return ", ".join(f"{axis} = {value}" for axis, value in zip("xyz", values))


def _share(value: float, capacity: float) -> float:
    """|value| as a share of ``capacity`` (a motor without friction or preload holds nothing)."""
    if value == 0.0:
        return 0.0
    return abs(value) / capacity if capacity > 0.0 else math.inf


def check_load(force_N: Sequence[float], torque_Nm: Sequence[float], limits: CommandLimits,
               capacity: LoadCapacity) -> LoadCommand:
    """Validate a ``cmd/load`` wrench (force x, y, z; torque x, y, z) against the motor's
    ``capacity``.

    Raises
    ------
    CommandRejected
        A non-finite value (``non_finite``); torque.z and lateral force taking more than
        ``max_friction_share`` of the friction capacity (``friction``); a bias torque
        beyond ``max_tilt_share`` of the righting moment (``torque``); a non-zero force.z
        (``force``: the axial force is the spring preload, a parameter: ``spring.preload_N``).
    """
    force = [float(v) for v in force_N]
    torque = [float(v) for v in torque_Nm]
    if not all(math.isfinite(v) for v in force + torque):
        raise CommandRejected("non_finite", f"cmd/load has a non-finite value: force {_fields(force)}; "
                                            f"torque {_fields(torque)}")
    lateral = math.hypot(force[0], force[1])
    share = _share(torque[2], capacity.torque_z_Nm) + _share(lateral, capacity.lateral_N)
    if share > limits.max_friction_share:
        raise CommandRejected("friction", f"cmd/load torque.z = {torque[2]} N·m and lateral force {lateral:.6g} N "
                                          f"take {share:.3g} of the friction capacity (μ·F·r_in = "
                                          f"{capacity.torque_z_Nm:.4g} N·m, μ·F = {capacity.lateral_N:.4g} N), "
                                          f"beyond limits.max_friction_share = {limits.max_friction_share}")
    bias = math.hypot(torque[0], torque[1])
    if _share(bias, capacity.tilt_Nm) > limits.max_tilt_share:
        raise CommandRejected("torque", f"cmd/load bias torque |torque.xy| = {bias:.6g} N·m is beyond "
                                        f"limits.max_tilt_share = {limits.max_tilt_share} of F·r_in = "
                                        f"{capacity.tilt_Nm:.4g} N·m")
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
