"""Run either integrator from rest by name: the one switch studies and commands share."""

from __future__ import annotations

from trum_ros.model.params import ModelParams
from trum_ros.model.trajectory import Trajectory

MODELS = ("resolved", "averaged")


def stepper_class(model: str) -> type:
    """The streaming stepper of ``model`` (same methods for both integrators)."""
    if model == "resolved":
        from trum_ros.model.resolved import ResolvedStepper
        return ResolvedStepper
    if model == "averaged":
        from trum_ros.model.averaged import AveragedStepper
        return AveragedStepper
    raise ValueError(f"model = {model!r} is not one of {', '.join(MODELS)}")


def run_model(model: str, params: ModelParams, duration_s: float, progress=None) -> tuple[Trajectory, float]:
    """Integrate ``params`` from its initial state for ``duration_s`` with ``model``.

    Returns the trajectory and the wall seconds spent integrating (output building aside).

    Raises
    ------
    trum_ros.model.api.DivergenceError
        The state left its physical bounds.
    """
    if model == "resolved":
        from trum_ros.model.resolved import simulate_resolved
        from trum_ros.model.system import MotorSystem
        run = simulate_resolved(MotorSystem.from_params(params), duration_s, progress=progress)
        return run.trajectory, run.wall_s
    if model == "averaged":
        from trum_ros.model.averaged import simulate_averaged
        return simulate_averaged(params, duration_s, progress=progress)
    raise ValueError(f"model = {model!r} is not one of {', '.join(MODELS)}")
