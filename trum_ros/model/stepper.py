"""Streaming interface: advance the motor by chunks, change the commands between chunks.

This is what a ROS node or a controller-in-the-loop drives. :class:`ResolvedStepper`
runs the resolved model; the averaged model provides the same methods.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trum_ros.model.params import ModelParams
from trum_ros.model.resolved import simulate_resolved
from trum_ros.model.system import MotorSystem
from trum_ros.model.trajectory import Trajectory


@dataclass(frozen=True)
class DriveCommand:
    """Phase voltages v_A = V_A cos ψ, v_B = V_B cos(ψ + φ), ψ̇ = 2π f: what ``set_drive``
    and the ``cmd/drive`` topic ([V_A, V_B, φ, f]) take."""

    amplitude_A_V: float
    amplitude_B_V: float
    phase_rad: float
    frequency_Hz: float

    def values(self) -> list[float]:
        """[V_A, V_B, phase, frequency], the ``cmd/drive`` layout."""
        return [self.amplitude_A_V, self.amplitude_B_V, self.phase_rad, self.frequency_Hz]


class ResolvedStepper:
    """The resolved model, advanced chunk by chunk from a persistent state.

    Parameters
    ----------
    params : the motor; its drive and load are the initial commands.
    """

    model = "resolved"

    def __init__(self, params: ModelParams) -> None:
        self.params = params
        self.system = MotorSystem.from_params(params)
        self.reset()

    def reset(self) -> None:
        """Back to the initial state at t = 0 (commands keep their current values)."""
        self.state = self.system.initial_state()
        self.t_s = 0.0

    def set_drive(self, amplitude_A_V: float, amplitude_B_V: float, phase_rad: float, frequency_Hz: float) -> None:
        """Phase voltages v_A = V_A cos ψ, v_B = V_B cos(ψ + φ), ψ̇ = 2π f; takes effect at the next chunk."""
        self.system.set_drive(amplitude_A_V, amplitude_B_V, phase_rad, frequency_Hz)

    def set_load(self, torque_z_Nm: float, bias_x_Nm: float = 0.0, bias_y_Nm: float = 0.0,
                 force_x_N: float = 0.0, force_y_N: float = 0.0) -> None:
        """External wrench on the rotor in the stator frame; takes effect at the next chunk."""
        self.system.set_load(torque_z_Nm, bias_x_Nm, bias_y_Nm, force_x_N, force_y_N)

    @property
    def sample_period_s(self) -> float:
        """Time between output samples at the current drive frequency."""
        return self.system.time_step_s * self.params.solver.output_decimation

    def advance(self, duration_s: float) -> Trajectory:
        """Integrate ``duration_s`` (rounded to whole output samples, at least one) and
        return the samples of that chunk.

        Raises
        ------
        trum_ros.model.resolved.DivergenceError
            The state left its bounds; the stepper keeps the last good state.
        """
        backup = self.state.copy()
        try:
            result = simulate_resolved(self.system, duration_s, state=self.state, t0_s=self.t_s,
                                       chunk_s=max(duration_s, 1e-3))
        except Exception:
            self.state = backup
            raise
        self.t_s = float(result.trajectory.t_s[-1])
        self.last_wall_s = result.wall_s  # of the integration alone, as AveragedStepper's
        return result.trajectory

    def snapshot(self) -> np.ndarray:
        """Copy of the full state vector (for tests and diagnostics)."""
        return self.state.copy()
