"""Run many independent model evaluations in process or on dask.distributed.

A study is a list of tasks, each a pure function of its arguments (parameters fully
drawn beforehand, seeds included), so the results do not depend on where or in which
order the tasks run: in process (``workers=0``), on a :class:`distributed.LocalCluster`
(the default) or on a real cluster through its scheduler address. Results come back in
task order. Either integrator can evaluate a task: ``resolved`` always, ``averaged``
once :mod:`trum_ros.model.averaged` exists.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from trum_ros.model.params import ModelParams
from trum_ros.model.stepper import ResolvedStepper
from trum_ros.model.trajectory import Trajectory

#: Name of the stepper class the averaged model's module provides (same methods as
#: :class:`~trum_ros.model.stepper.ResolvedStepper`).
AVERAGED_STEPPER = "AveragedStepper"

Progress = Callable[[float, float], None]


def available_models() -> tuple[str, ...]:
    """Integrators this installation can run."""
    try:
        module = importlib.import_module("trum_ros.model.averaged")
    except ImportError:
        return ("resolved",)
    return ("resolved", "averaged") if hasattr(module, AVERAGED_STEPPER) else ("resolved",)


def stepper_class(model: str) -> type:
    """The stepper class of ``model`` ("resolved" or "averaged").

    Raises
    ------
    ValueError
        Unknown model, or the averaged model is not available in this installation.
    """
    if model == "resolved":
        return ResolvedStepper
    if model == "averaged" and "averaged" in available_models():
        return getattr(importlib.import_module("trum_ros.model.averaged"), AVERAGED_STEPPER)
    raise ValueError(f"model {model!r} is not available (available: {', '.join(available_models())})")


def simulate(params: ModelParams, duration_s: float, model: str = "resolved") -> Trajectory:
    """Run ``model`` on ``params`` from its initial state for ``duration_s``."""
    return stepper_class(model)(params).advance(duration_s)


def held_spin_point(params: ModelParams, omega_rad_s: float, model: str = "resolved",
                    settle_s: float = 1.5e-3, average_s: float = 1.0e-3) -> dict:
    """Mean contact torque and input power with the rotor's spin held at ``omega_rad_s``.

    The same point as :func:`trum_ros.analysis.speed_torque.torque_at_speed` for any model;
    adds ``output_power_W`` = τ·ω and ``efficiency`` = τ·ω / P_in.
    """
    held = dataclasses.replace(params, solver=dataclasses.replace(params.solver, prescribed_spin_rad_s=omega_rad_s))
    traj = simulate(held, settle_s + average_s, model).window(settle_s)
    torque = float(traj.motor_torque_Nm.mean())
    p_in = float(traj.input_power_W.mean())
    return {"omega_rad_s": float(omega_rad_s), "torque_Nm": torque, "input_power_W": p_in,
            "output_power_W": torque * omega_rad_s, "efficiency": torque * omega_rad_s / p_in if p_in > 0 else float("nan"),
            "stator_amplitude_m": float(np.hypot(traj.modal_m[:, 0], traj.modal_m[:, 1]).mean())}


class InProcessRunner:
    """Evaluates tasks one after the other in this process."""

    description = "in process"

    def map(self, fn: Callable[..., Any], tasks: Sequence[tuple], progress: Progress | None = None) -> list:
        """``[fn(*task) for task in tasks]``, reporting ``progress(done, total)`` after each."""
        results = []
        for k, task in enumerate(tasks):
            results.append(fn(*task))
            if progress is not None:
                progress(k + 1, len(tasks))
        return results


class DaskRunner:
    """Evaluates tasks on a dask.distributed cluster through ``client``."""

    def __init__(self, client: Any) -> None:
        self.client = client
        workers = client.scheduler_info().get("workers", {})
        self.description = f"dask scheduler {client.scheduler.address} ({len(workers)} workers)"

    def map(self, fn: Callable[..., Any], tasks: Sequence[tuple], progress: Progress | None = None) -> list:
        """Submit every task, report progress as they finish, return results in task order.

        Raises
        ------
        Exception
            The first task's exception, re-raised here.
        """
        from distributed import as_completed

        futures = [self.client.submit(fn, *task, pure=False) for task in tasks]
        done = 0
        for future in as_completed(futures):
            future.result()
            done += 1
            if progress is not None:
                progress(done, len(tasks))
        return [future.result() for future in futures]


@contextlib.contextmanager
def make_runner(workers: int | None = None, scheduler: str | None = None) -> Iterator[InProcessRunner | DaskRunner]:
    """Open a runner: in process, a LocalCluster, or a client of a running scheduler.

    Parameters
    ----------
    workers : 0 for in process; otherwise the LocalCluster's worker processes (default:
        the CPU count), one thread each. Ignored with ``scheduler``.
    scheduler : address of a running dask scheduler, e.g. ``tcp://10.0.0.5:8786``.
    """
    if scheduler is None and workers == 0:
        yield InProcessRunner()
        return
    from distributed import Client, LocalCluster

    if scheduler is not None:
        with Client(scheduler) as client:
            yield DaskRunner(client)
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    # One thread per worker and one numba thread each: the kernels are single-threaded,
    # the parallelism is across tasks.
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                      env={"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}) as cluster, Client(cluster) as client:
        yield DaskRunner(client)
