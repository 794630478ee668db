"""The uncertainty study of `trum sweep uncertainty`: bands over the unmeasured parameters.

Every parameter without a thesis or datasheet value carries a plausible range
(:func:`trum_ros.model.params.uncertain_parameters`). The study draws samples of all of them
at once (a Latin hypercube or a scrambled Sobol design on the unit cube, mapped uniformly or,
for ranges spanning a decade or more, log-uniformly), applies each sample to each thesis
case (Table 6.1: its spring and imperfections), and runs every (sample, case) twice:

* *warm*: from ``warm_spin_rad_s`` (near the running speed), drive on for ``on_s``, then
  the drive switched off for ``off_s``;
* *cold*: from rest, the same.

Each run gives the arm tip's ripple (largest line of the across-track tip x in
100–3000 Hz) and its frequency, the drive line at the tip, the largest tilt after
``settle_s`` (:func:`run_metrics`) and, after the switch-off, the largest tilt and its
growth rate. The statistics are the median and the 5–95 % band per (case, start), beside the run
with every parameter at the case's own value (``nominal``); the
sensitivities are Spearman rank correlations of each output with each parameter, pooled
over the cases with the output ranked within its case (so the cases' different levels do
not count as an effect). The draws depend only on the seed, the design and the sample
count, and each task is a pure function of its arguments, so in process and on a cluster
give the same numbers.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.stats import qmc, rankdata

from trum_ros.analysis.studies import ProgressFactory, Runner, rank_correlations, trajectory_vibration, with_values
from trum_ros.model.api import DivergenceError, DriveCommand
from trum_ros.model.params import ModelParams, uncertain_parameters
from trum_ros.model.parameter import Plausible
from trum_ros.model.runs import stepper_class

DESIGNS = ("lhs", "sobol")
STARTS = ("warm", "cold")

#: What each run reports (the statistics and the tornado charts use these).
OUTPUTS: dict[str, str] = {
    "ripple_line_Hz": "ripple frequency (Hz), tip x 100-3000 Hz",
    "ripple_radial_nm": "ripple amplitude (nm), tip x 100-3000 Hz",
    "tilt_peak_urad": "largest tilt, drive on (µrad)",
    "ultrasonic_axial_nm": "drive line at the tip, axial (nm)",
    "ultrasonic_radial_nm": "drive line at the tip, across-track (nm)",
    "off_tilt_peak_urad": "largest tilt after switch-off (µrad)",
    "off_tilt_rate_1_s": "tilt growth rate after switch-off (1/s)",
}

#: The thesis beside each output: (label, low, high); its model (chapter 6, Tables
#: 6.2–6.7) and its experiments. Pull-spring cases are 1 and 3, cylinder 2 and 4.
THESIS_REFERENCES: dict[str, tuple[tuple[str, float, float], ...]] = {
    "ripple_line_Hz": (("thesis model, pull spring (Table 6.2)", 1165.5, 1165.5),
                            ("thesis model, cylinder spring (Table 6.3)", 383.85, 383.85),
                            ("thesis experiments", 400.0, 1000.0)),
    "ripple_radial_nm": (("thesis model, pull spring, rotor x (Tables 6.2, 6.4)", 54.72, 79.7),
                         ("thesis model, cylinder spring, rotor x (Tables 6.3, 6.5)", 220.0, 341.49),
                         ("thesis experiments (microns)", 1000.0, 10000.0)),
    "tilt_peak_urad": (("thesis model, 30.93 kHz θy line (119-489 nm at 20 mm)", 5.95, 24.4),),
    "ultrasonic_axial_nm": (("thesis model, 119 kHz z line (Tables 6.2-6.5)", 6.58, 6.8),
                            ("thesis experiments (1-4x the simulated 6.7 nm)", 6.7, 26.8)),
    "ultrasonic_radial_nm": (("thesis model, cases 3-4 rotor x (Tables 6.4-6.5)", 1.184, 1.79),
                             ("thesis experiments (Table 6.6)", 2.5, 3.2)),
}


#: Combinations of sampled parameters ranked beside them: name -> (numerator, denominator).
#: The contact's damping time c_V/k_R sets the damping of its modes (ζ = ω·c_V/(2·k_R)),
#: which neither parameter does alone while both are drawn.
DERIVED_INPUTS: dict[str, tuple[str, str]] = {
    "contact.damping_time_s": ("contact.damping_Pa_s_m", "contact.stiffness_N_m3"),
}


def unit_design(design: str, samples: int, dimensions: int, seed: int) -> np.ndarray:
    """``samples`` points of the unit cube [0, 1)^dimensions: a Latin hypercube (``lhs``)
    or a scrambled Sobol sequence (``sobol``; balanced when ``samples`` is a power of 2).

    Raises
    ------
    ValueError
        Unknown design.
    """
    if design == "lhs":
        return qmc.LatinHypercube(dimensions, rng=np.random.default_rng(seed)).random(samples)
    if design == "sobol":
        return qmc.Sobol(dimensions, scramble=True, rng=np.random.default_rng(seed)).random(samples)
    raise ValueError(f"design = {design!r} is not one of {', '.join(DESIGNS)}")


def draw_uncertain(ranges: Mapping[str, Plausible], samples: int, seed: int,
                   design: str = "lhs") -> list[dict[str, float | int]]:
    """Parameter values of each sample, each within its plausible range; with the tooth
    scatter, each sample also gets its own tooth-height seed.

    The draws depend only on ``ranges`` (in order), ``samples``, ``seed`` and ``design``.
    """
    keys = list(ranges)
    unit = unit_design(design, samples, len(keys), seed)
    tooth_seeds = np.random.default_rng([seed, 1]).integers(0, 2 ** 31 - 1, samples)
    draws = []
    for i in range(samples):
        values: dict[str, float | int] = {key: ranges[key].from_unit(float(unit[i, k])) for k, key in enumerate(keys)}
        if "teeth.height_error_rms_m" in values:
            values["teeth.height_error_seed"] = int(tooth_seeds[i])
        draws.append(values)
    return draws


def _tilt_urad(tilt_rad: np.ndarray) -> np.ndarray:
    return 1e6 * np.hypot(tilt_rad[:, 0], tilt_rad[:, 1])


def run_metrics(params: ModelParams, start: str, *, model: str, warm_spin_rad_s: float, on_s: float,
                settle_s: float, off_s: float) -> dict:
    """One run of the study: ``params`` from ``start`` (warm or cold), drive on for
    ``on_s``, then off for ``off_s``.

    Returns
    -------
    dict with the :func:`~trum_ros.analysis.studies.trajectory_vibration` metrics of the
    drive-on window after ``settle_s``, ``ripple_line_Hz`` (their ``ripple_frequency_Hz``,
    NaN where the band's largest value sits at its edge: no line), ``tilt_peak_urad`` (the
    largest tilt there), ``off_tilt_peak_urad`` and ``off_tilt_rate_1_s`` (the largest tilt after the
    switch-off, and ln(largest tilt in the off window's last third / in its first third)
    over the two thirds between them: > 0 grows, < 0 decays), ``off_omega_z_rad_s`` (the
    spin at the end) and ``error`` ("" or why the run stopped; it then holds only the
    :data:`OUTPUTS`, NaN, and the study fills in the other keys as NaN).
    """
    spin = warm_spin_rad_s if start == "warm" else 0.0
    params = with_values(params, {"solver.initial_spin_rad_s": spin})
    try:
        stepper = stepper_class(model)(params)
        on = stepper.advance(on_s).window(settle_s)
        stepper.set_drive(DriveCommand.off(params.drive.frequency_Hz, params.drive.phase_rad))
        off = stepper.advance(off_s)
    except DivergenceError as exc:
        return {**{name: math.nan for name in OUTPUTS}, "off_omega_z_rad_s": math.nan, "error": str(exc)[:200]}
    tilt_off = _tilt_urad(off.tilt_rad)
    third = max(1, tilt_off.size // 3)
    first, last = tilt_off[:third].max(), tilt_off[-third:].max()
    span_s = off.t_s[-1] - off.t_s[0]
    rate = math.log(last / first) / (2.0 / 3.0 * span_s) if first > 0 and last > 0 and span_s > 0 else math.nan
    vibration = trajectory_vibration(on)
    line_Hz = math.nan if vibration["ripple_radial_at_edge"] else vibration["ripple_frequency_Hz"]
    return {**vibration, "ripple_line_Hz": line_Hz, "tilt_peak_urad": float(_tilt_urad(on.tilt_rad).max()),
            "off_tilt_peak_urad": float(tilt_off.max()), "off_tilt_rate_1_s": float(rate),
            "off_omega_z_rad_s": float(off.angular_velocity_rad_s[-1, 2]), "error": ""}


def band(values: np.ndarray) -> dict[str, float]:
    """Median, 5th and 95th percentile of the finite values, and how many there are."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return {"median": math.nan, "p05": math.nan, "p95": math.nan, "n": 0}
    return {"median": float(np.median(finite)), "p05": float(np.percentile(finite, 5)),
            "p95": float(np.percentile(finite, 95)), "n": int(finite.size)}


def pooled_rank_correlations(rows: Sequence[Mapping], keys: Sequence[str], output: str) -> dict[str, float]:
    """Spearman ρ of ``output`` with each parameter, pooled over the cases: the output is
    ranked within each case first, so that only its variation with the parameters counts."""
    ranked = np.full(len(rows), math.nan)
    for case in {row["case"] for row in rows}:
        index = np.array([k for k, row in enumerate(rows) if row["case"] == case and math.isfinite(row[output])],
                         dtype=int)
        if index.size:
            ranked[index] = rankdata([rows[k][output] for k in index]) / index.size
    inputs = {key: np.array([row[key] for row in rows], dtype=float) for key in keys}
    return rank_correlations(inputs, ranked)


def uncertainty_study(case_params: Mapping[str, ModelParams], runner: Runner, *, samples: int, seed: int,
                      design: str = "lhs", model: str = "averaged", warm_spin_rad_s: float = -65.0,
                      on_s: float = 0.02, settle_s: float = 0.005, off_s: float = 0.01,
                      ranges: Mapping[str, Plausible] | None = None,
                      progress: ProgressFactory = lambda label: None) -> dict:
    """The uncertain parameters sampled over the thesis cases, each run warm and cold.

    Parameters
    ----------
    case_params : case name -> its parameters (the sample's values replace theirs).
    runner : where to run.
    samples, seed, design : the draws (:func:`draw_uncertain`).
    model : integrator.
    warm_spin_rad_s : the warm start's spin.
    on_s, settle_s, off_s : drive-on run, the settling skipped before measuring, and the
        drive-off run after it.
    ranges : the sampled parameters (default: every one with a plausible range).
    progress : progress-callback factory.

    Returns
    -------
    dict with ``parameters`` (key -> default, range, log or not, why), ``rows`` (one per
    sample, case and start: the drawn values and :func:`run_metrics`), ``nominal`` (the
    same for each case's own values, undrawn), ``statistics`` (start -> case -> output ->
    :func:`band` of the samples plus ``default``, the nominal run's value), ``ranking``
    (start -> output -> {key: ρ}), ``failed`` (runs that stopped) and the study's settings.
    The rows and the ranking also hold the :data:`DERIVED_INPUTS` whose parameters are drawn.
    """
    ranges = dict(uncertain_parameters() if ranges is None else ranges)
    draws = draw_uncertain(ranges, samples, seed, design)
    grid = [(i, case, start) for i in range(samples) for case in case_params for start in STARTS]
    measure = functools.partial(run_metrics, model=model, warm_spin_rad_s=warm_spin_rad_s, on_s=on_s,
                                settle_s=settle_s, off_s=off_s)
    nominal_grid = [(case, start) for case in case_params for start in STARTS]
    tasks = [(with_values(case_params[case], draws[i]), start) for i, case, start in grid]
    results = runner.map(measure, tasks + [(case_params[case], start) for case, start in nominal_grid],
                         progress("uncertainty runs"))
    derived = {name: keys for name, keys in DERIVED_INPUTS.items() if set(keys) <= set(ranges)}
    combined = [{name: d[a] / d[b] for name, (a, b) in derived.items()} for d in draws]
    keys = list(dict.fromkeys(key for r in results for key in r))  # a stopped run lacks some
    results = [{key: r.get(key, math.nan) for key in keys} for r in results]
    rows = [{"sample": i, "case": case, "start": start, **draws[i], **combined[i], **r}
            for (i, case, start), r in zip(grid, results)]
    nominal = [{"case": case, "start": start, **{key: _value(case_params[case], key) for key in ranges}, **r}
               for (case, start), r in zip(nominal_grid, results[len(grid):])]
    statistics = {start: {case: {name: band(np.array([r[name] for r in rows if r["start"] == start
                                                      and r["case"] == case])) for name in OUTPUTS}
                          for case in case_params} for start in STARTS}
    for row in nominal:
        for name in OUTPUTS:
            statistics[row["start"]][row["case"]][name]["default"] = row[name]
    inputs = [*ranges, *derived]
    ranking = {start: {name: pooled_rank_correlations([r for r in rows if r["start"] == start], inputs, name)
                       for name in OUTPUTS} for start in STARTS}
    defaults = ModelParams()
    parameters = {key: {"default": _value(defaults, key), "lo": p.lo, "hi": p.hi, "log_uniform": p.log_uniform,
                        "why": p.why} for key, p in ranges.items()}
    return {"model": model, "design": design, "seed": seed, "samples": samples, "cases": list(case_params),
            "warm_spin_rad_s": warm_spin_rad_s, "on_s": on_s, "settle_s": settle_s, "off_s": off_s,
            "parameters": parameters, "rows": rows, "nominal": nominal, "statistics": statistics,
            "ranking": ranking, "failed": sum(1 for r in rows + nominal if r["error"])}


def _value(params: ModelParams, key: str) -> float:
    section, name = key.split(".")
    return getattr(getattr(params, section), name)
