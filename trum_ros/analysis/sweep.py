"""Run many independent model evaluations in process or on dask.distributed.

A study is a list of tasks, each a pure function of its arguments (parameters fully
drawn beforehand, seeds included), so the results do not depend on where or in which
order the tasks run: in process (``workers=0``), on a :class:`distributed.LocalCluster`
(the default) or on a real cluster through its scheduler address. Results come back in
task order. Either integrator evaluates a task (:func:`trum_ros.model.runs.run_model`).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from trum_ros.analysis.speed_torque import AVERAGE_S, SETTLE_S, torque_at_speed
from trum_ros.model.params import ModelParams

Progress = Callable[[float, float], None]


def held_spin_point(params: ModelParams, omega_rad_s: float, model: str = "resolved", *,
                    settle_s: float = SETTLE_S, average_s: float = AVERAGE_S) -> dict:
    """:func:`~trum_ros.analysis.speed_torque.torque_at_speed` plus ``output_power_W`` = τ·ω
    and ``efficiency`` = τ·ω / P_in (NaN without input power)."""
    point = torque_at_speed(params, omega_rad_s, settle_s=settle_s, average_s=average_s, model=model)
    torque, p_in = point["torque_Nm"], point["input_power_W"]
    return {**point, "omega_rad_s": float(omega_rad_s), "output_power_W": torque * omega_rad_s,
            "efficiency": torque * omega_rad_s / p_in if p_in > 0 else float("nan")}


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
