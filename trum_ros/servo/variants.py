"""One controller across plant variants, as the NSS benchmark evaluates it: its figures over
each variant, their mean and their worst.

The VCM's variants are the benchmark's 10 resonance variants × 3 loop gains
(:data:`~trum_ros.servo.vcm_plant.VARIANTS`, :data:`~trum_ros.servo.vcm_plant.LOOP_GAINS`); the
TRUM's are Monte Carlo draws of its assembly imperfections
(:data:`~trum_ros.analysis.studies.DEFAULT_DISTRIBUTIONS`, drawn by
:func:`~trum_ros.analysis.studies.draw_samples`). Every variant is a
:class:`~trum_ros.servo.benchmark_run.BenchmarkSetup` run with the same disturbances (same
seed); the runs are independent tasks of an :mod:`~trum_ros.analysis.sweep` runner, so in
process and on a dask cluster they give the same numbers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from trum_ros.analysis.studies import DEFAULT_DISTRIBUTIONS, Distribution, draw_samples, with_values
from trum_ros.analysis.sweep import Progress
from trum_ros.model.params import ModelParams
from trum_ros.servo.benchmark_run import BenchmarkSetup, run_benchmark
from trum_ros.servo.vcm_plant import LOOP_GAINS, VARIANTS

#: the figures of each variant (``summary`` keys, % of track) whose mean and worst are reported
FIGURES = ("nrpe_3sigma_percent", "rpe_pp_percent", "pes_3sigma_percent")


def vcm_variants(base: BenchmarkSetup) -> list[tuple[dict, BenchmarkSetup]]:
    """The benchmark's 30 VCM plants (variant × loop gain) of ``base``: (label, setup) each."""
    return [({"variant": v, "loop_gain": g},
             dataclasses.replace(base, vcm=dataclasses.replace(base.vcm, variant=v, loop_gain=g)))
            for v in range(len(VARIANTS)) for g in LOOP_GAINS]


def trum_variants(base: BenchmarkSetup, samples: int, seed: int,
                  distributions: Sequence[Distribution] = DEFAULT_DISTRIBUTIONS) -> list[tuple[dict, BenchmarkSetup]]:
    """``samples`` TRUMs of ``base``'s motor with imperfections drawn with ``seed``.

    Raises
    ------
    ParameterError
        A drawn value outside its parameter's range.
    """
    motor = base.motor or ModelParams()
    return [({"sample": i, **draw}, dataclasses.replace(base, motor=with_values(motor, draw)))
            for i, draw in enumerate(draw_samples(distributions, samples, seed))]


def variant_figures(setup: BenchmarkSetup) -> dict:
    """One variant's :data:`FIGURES` and its seeks' write settling (a dask task: a pure function)."""
    out = run_benchmark(setup).summary
    figures = {name: out[name] for name in FIGURES}
    for seek in out["seeks"]:
        figures[f"settle_{seek['distance_track']:+g}_s"] = seek["settle_write_s"]
    return figures


def sweep_variants(variants: Sequence[tuple[dict, BenchmarkSetup]], runner,
                   progress: Progress | None = None) -> dict:
    """Run every variant on ``runner`` (:func:`~trum_ros.analysis.sweep.make_runner`).

    Returns
    -------
    dict with ``rows`` (label and figures per variant) and ``statistics`` (figure ->
    ``mean`` and ``worst``, the largest, over the variants).
    """
    results = runner.map(variant_figures, [(setup,) for _, setup in variants], progress)
    rows = [{**label, **figures} for (label, _), figures in zip(variants, results)]
    statistics = {}
    for name in FIGURES:
        values = np.array([row[name] for row in rows])
        statistics[name] = {"mean": float(np.mean(values)), "worst": float(np.max(values))}
    return {"rows": rows, "statistics": statistics}


def plot_variants(result: dict, title: str, path: Path) -> Path:
    """Each figure per variant, with its mean and worst, one panel per figure."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(FIGURES), 1, figsize=(8, 2.2 * len(FIGURES)), sharex=True)
    index = np.arange(len(result["rows"]))
    for ax, name in zip(axes, FIGURES):
        values = [row[name] for row in result["rows"]]
        stats = result["statistics"][name]
        ax.bar(index, values, color="tab:blue")
        ax.axhline(stats["mean"], color="k", ls="--", lw=1, label=f"mean {stats['mean']:.3g} %")
        ax.axhline(stats["worst"], color="tab:red", lw=1, label=f"worst {stats['worst']:.3g} %")
        ax.set_ylabel(name.replace("_percent", " (%)").replace("_", " "))
        ax.legend(loc="lower right", fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("plant (row of variants.csv)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
