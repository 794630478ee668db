"""The resolved model's stepper: advance the motor by chunks, change the commands between chunks.

This is what a ROS node or a controller-in-the-loop drives; it satisfies
:class:`trum_ros.model.api.Stepper`, as :class:`trum_ros.model.averaged.AveragedStepper` does.
"""

from __future__ import annotations

from trum_ros.model.api import DriveCommand, LoadCommand
from trum_ros.model.params import ModelParams
from trum_ros.model.resolved.integrator import simulate_resolved
from trum_ros.model.system import MotorSystem
from trum_ros.model.trajectory import Trajectory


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
        self.system.reset_outputs()

    def set_drive(self, drive: DriveCommand) -> None:
        """The drive from the next chunk on."""
        self.system.set_drive(drive)

    def set_load(self, load: LoadCommand) -> None:
        """The external wrench on the rotor in the stator frame from the next chunk on."""
        self.system.set_load(load)

    @property
    def sample_period_s(self) -> float:
        """Time between output samples at the current drive frequency."""
        return self.system.time_step_s * self.params.solver.output_decimation

    def advance(self, duration_s: float) -> Trajectory:
        """Integrate ``duration_s`` (whole output samples up to it, at least one) and
        return the samples of that chunk.

        Raises
        ------
        trum_ros.model.api.DivergenceError
            The state left its bounds; the stepper keeps the last good state.
        """
        backup = self.state.copy()
        try:
            # a streaming chunk takes at least one sample (the caller reads t_s after it)
            duration_s = max(duration_s, self.sample_period_s)
            result = simulate_resolved(self.system, duration_s, state=self.state, t0_s=self.t_s,
                                       chunk_s=max(duration_s, 1e-3))
        except Exception:
            self.state = backup
            raise
        self.t_s = float(result.trajectory.t_s[-1])
        self.last_wall_s = result.wall_s  # of the integration alone, as AveragedStepper's
        return result.trajectory
