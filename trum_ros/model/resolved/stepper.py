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
        # the time asked for but not integrated (negative: integrated ahead): a chunk ends on
        # an output sample, and what it leaves of one is carried to the next chunk
        self._behind_s = 0.0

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
        """Integrate ``duration_s`` and return the samples of that chunk.

        A chunk is whole output samples, at least one: those nearest to the time asked for
        by every chunk since the reset, so that the model's clock stays within half a
        sample of its caller's: ending each chunk on the sample below, a servo's chunks
        (18.9 µs holds split at a 10 µs delay) would lose 1.8 % of their time at 144 steps
        per period and 7.9 % at 36, and its 10-track seek would overshoot 13–24 % more.

        Raises
        ------
        trum_ros.model.api.DivergenceError
            The state left its bounds; the stepper keeps the last good state.
        """
        backup = self.state.copy()
        sample_s = self.sample_period_s
        asked_s = duration_s + self._behind_s
        # a streaming chunk takes at least one sample (the caller reads t_s after it)
        chunk_s = max(1, round(asked_s / sample_s)) * sample_s
        try:
            result = simulate_resolved(self.system, chunk_s, state=self.state, t0_s=self.t_s,
                                       chunk_s=max(chunk_s, 1e-3))
        except Exception:
            self.state = backup
            raise
        self._behind_s = asked_s - chunk_s
        self.t_s = float(result.trajectory.t_s[-1])
        self.last_wall_s = result.wall_s  # of the integration alone, as AveragedStepper's
        return result.trajectory
