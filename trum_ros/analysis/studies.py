"""The studies of `trum sweep`: speed–torque families, the thesis cases, Monte Carlo tolerances.

Each study builds its task list up front (every parameter, seed and random draw fixed in
the caller), hands it to a runner from :mod:`trum_ros.analysis.sweep` and assembles the
results, so a study gives the same numbers in process and on any cluster.

Amplitude definitions (all at the arm tip, frame ``trum_arm_tip``, after ``settle_s``):

* *ripple*: the largest line in the rippling band 100–3000 Hz (:func:`peak_in_band` of the
  linearly detrended record); *radial* is the across-track axis x (the off-track motion
  a servo sees), *axial* the z axis.
* *ultrasonic*: the line at the drive frequency (:func:`line_amplitude`), same axes.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.signal import detrend
from scipy.stats import spearmanr

from trum_ros.analysis.peaks import at_band_edge
from trum_ros.analysis.spectrum import RIPPLE_BAND_HZ, line_amplitude, peak_in_band
from trum_ros.analysis.speed_torque import no_load_speed_rad_s
from trum_ros.analysis.sweep import DaskRunner, InProcessRunner, Progress, held_spin_point
from trum_ros.model.params import ModelParams, ParameterError, params_from_dict, params_to_dict
from trum_ros.model.runs import run_model
from trum_ros.model.stator import build_stator
from trum_ros.model.trajectory import Trajectory

Runner = InProcessRunner | DaskRunner
ProgressFactory = Callable[[str], Progress | None]

#: Shortcuts of the speed–torque study: parameter key and default values (section 7.3).
SPEED_TORQUE_PARAMETERS: dict[str, tuple[str, tuple[float, ...]]] = {
    "preload": ("spring.preload_N", (0.5, 1.0, 1.5, 2.0, 2.5, 3.0)),
    "tooth-height": ("teeth.height_m", (0.4e-3, 0.5e-3, 0.635e-3, 0.85e-3, 1.1e-3)),
    "tooth-span": ("teeth.span_fraction", (0.3, 0.5, 0.7, 0.9)),
}

#: Thesis Table 6.1: case -> (config name, spring, imperfection).
THESIS_CASES: dict[str, tuple[str, str, str]] = {
    "case1": ("thesis_case1", "pull", "tilt"),
    "case2": ("thesis_case2", "cylinder", "tilt"),
    "case3": ("thesis_case3", "pull", "tilt + bias"),
    "case4": ("thesis_case4", "cylinder", "tilt + bias"),
}

#: Arm-tip amplitudes every vibration study reports (nm).
VIBRATION_OUTPUTS = ("ripple_radial_nm", "ripple_axial_nm", "ultrasonic_radial_nm", "ultrasonic_axial_nm")


def with_values(params: ModelParams, values: Mapping[str, float | int | str]) -> ModelParams:
    """``params`` with dotted keys replaced, validated like a parameter file.

    Raises
    ------
    ParameterError
        Unknown key or a value out of range.
    """
    data = params_to_dict(params)
    for key, value in values.items():
        section, _, name = key.partition(".")
        if section not in data or not isinstance(data[section], dict) or name not in data[section]:
            raise ParameterError(f"unknown parameter {key}")
        data[section][name] = value
    return params_from_dict(data)


# --- speed–torque families (Figs 7.8–7.14) -------------------------------------------------

#: Torque evaluations allowed per no-load search: a guess 10× off takes 9 steps of 30 %.
NO_LOAD_MAX_POINTS = 24


def _no_load_task(params: ModelParams, guess_rad_s: float, *, model: str, tolerance_rad_s: float) -> float:
    return no_load_speed_rad_s(params, guess_rad_s, tolerance_rad_s=tolerance_rad_s, max_points=NO_LOAD_MAX_POINTS,
                               model=model)


def mode_frequency_Hz(params: ModelParams) -> float:
    """The free stator's (0,4) frequency of ``params`` (teeth included)."""
    return build_stator(params.stator, params.teeth).frequency_Hz


def retuned(base: ModelParams, variant: ModelParams) -> ModelParams:
    """``variant`` driven at ``base``'s ratio of drive frequency to (0,4) frequency.

    Teeth of another height or span move the stator's mode (their mass enters the mass
    matrix); a motor designer drives each design the same distance from its own resonance,
    so this compares geometries rather than detunings.
    """
    ratio = base.drive.frequency_Hz / mode_frequency_Hz(base)
    return with_values(variant, {"drive.frequency_Hz": ratio * mode_frequency_Hz(variant)})


def speed_torque_study(params: ModelParams, key: str, values: Sequence[float], runner: Runner, *,
                       model: str = "resolved", speeds: int = 6, guess_rad_s: float | Sequence[float] = -100.0,
                       tolerance_rad_s: float = 0.05, retune: bool = False,
                       progress: ProgressFactory = lambda label: None) -> dict:
    """Speed–, efficiency– and power–torque curves for each value of one parameter.

    Phase 1 finds each value's no-load speed (a sequential root search per value, values
    in parallel); phase 2 evaluates held-spin points on ``speeds`` evenly spaced speeds
    from 0 (stall) to the no-load speed, all in parallel. ``guess_rad_s`` starts each
    no-load search (one value for all, or one per value); its sign is the spin direction;
    ``tolerance_rad_s`` ends it. With ``retune`` every value is driven at ``params``'s
    ratio of drive to (0,4) frequency (:func:`retuned`), else at its drive frequency.

    Returns
    -------
    dict with ``key``, ``model``, ``points`` (one dict per point: ``value``, ``omega_rad_s``,
    ``torque_Nm``, ``input_power_W``, ``output_power_W``, ``efficiency``,
    ``stator_amplitude_m``) and ``summary`` (one dict per value: ``no_load_speed_rad_s``,
    ``stall_torque_Nm``, ``max_output_power_W``, ``max_efficiency``,
    ``torque_at_max_efficiency_Nm``, ``stall_input_power_W``, ``mode_frequency_Hz``,
    ``drive_frequency_Hz``).
    """
    variants = [with_values(params, {key: v}) for v in values]
    if retune:
        variants = [retuned(params, v) for v in variants]
    guesses = [guess_rad_s] * len(values) if isinstance(guess_rad_s, (int, float)) else list(guess_rad_s)
    no_load = runner.map(functools.partial(_no_load_task, model=model, tolerance_rad_s=tolerance_rad_s),
                         list(zip(variants, guesses)), progress("no-load speeds"))
    grid = [(k, p, w0 * j / (speeds - 1)) for k, (p, w0) in enumerate(zip(variants, no_load)) for j in range(speeds)]
    results = runner.map(held_spin_point, [(p, w, model) for _, p, w in grid], progress("speed-torque points"))
    points = [dict(value=float(values[k]), **r) for (k, _, _), r in zip(grid, results)]
    summary = []
    for k, value in enumerate(values):
        curve = [p for p in points if p["value"] == float(value)]
        best = max(curve, key=lambda p: p["efficiency"] if math.isfinite(p["efficiency"]) else -1.0)
        summary.append({"value": float(value), "no_load_speed_rad_s": float(no_load[k]),
                        "stall_torque_Nm": curve[0]["torque_Nm"], "stall_input_power_W": curve[0]["input_power_W"],
                        "max_output_power_W": max(p["output_power_W"] for p in curve),
                        "max_efficiency": best["efficiency"], "torque_at_max_efficiency_Nm": best["torque_Nm"],
                        "mode_frequency_Hz": mode_frequency_Hz(variants[k]),
                        "drive_frequency_Hz": variants[k].drive.frequency_Hz})
    return {"key": key, "model": model, "retune": retune, "points": points, "summary": summary}


# --- vibration of one run (Tables 6.2–6.7) ----------------------------------------------

def vibration_metrics(params: ModelParams, model: str, *, duration_s: float, settle_s: float) -> dict:
    """Run ``params`` and measure the arm tip's ripple and ultrasonic amplitudes after
    ``settle_s`` (:func:`trajectory_vibration`)."""
    return trajectory_vibration(run_model(model, params, duration_s)[0].window(settle_s))


def trajectory_vibration(traj: Trajectory) -> dict:
    """The arm tip's ripple and ultrasonic amplitudes in a run's window ``traj``.

    Returns
    -------
    dict with the :data:`VIBRATION_OUTPUTS` (nm), ``ripple_frequency_Hz`` (of the radial
    ripple), ``ripple_radial_at_edge`` and ``ripple_axial_at_edge`` (the band maximum sits
    at the band's edge: no rippling line, see :func:`~trum_ros.analysis.peaks.at_band_edge`), ``ripple_along_nm`` and ``ultrasonic_along_nm`` (tip y), the rotor's lateral
    ripple ``rotor_ripple_x_nm``, ``rotor_ripple_y_nm`` and its tilt's drive line
    ``tilt_drive_urad``, and the mean speed ``omega_z_rad_s``.
    """
    fs = traj.sample_rate_Hz
    f_drive = float(np.median(traj.drive_frequency_Hz))
    tip = detrend(traj.arm_tip_vibration_m, axis=0)
    pos = detrend(traj.position_m, axis=0)
    # zero-padded: a ripple ringing over a few periods of the window, which the steady-sine
    # interpolation misplaces by up to a bin (the cylinder's 312 Hz read 249 or 321 Hz for
    # starts 1 % apart in a 7 ms window)
    ripple = [peak_in_band(tip[:, k], fs, RIPPLE_BAND_HZ, padding=16) for k in range(3)]
    drive = [line_amplitude(tip[:, k], fs, f_drive) for k in range(3)]
    tilt = np.hypot(*(line_amplitude(traj.tilt_rad[:, k], fs, f_drive) for k in range(2)))
    return {"ripple_radial_nm": 1e9 * ripple[0].amplitude, "ripple_axial_nm": 1e9 * ripple[2].amplitude,
            "ultrasonic_radial_nm": 1e9 * drive[0], "ultrasonic_axial_nm": 1e9 * drive[2],
            "ripple_frequency_Hz": ripple[0].frequency_Hz,
            "ripple_radial_at_edge": at_band_edge(ripple[0], fs, len(traj)),
            "ripple_axial_at_edge": at_band_edge(ripple[2], fs, len(traj)), "ripple_along_nm": 1e9 * ripple[1].amplitude,
            "ultrasonic_along_nm": 1e9 * drive[1],
            "rotor_ripple_x_nm": 1e9 * peak_in_band(pos[:, 0], fs, RIPPLE_BAND_HZ).amplitude,
            "rotor_ripple_y_nm": 1e9 * peak_in_band(pos[:, 1], fs, RIPPLE_BAND_HZ).amplitude,
            "tilt_drive_urad": 1e6 * float(tilt),
            "omega_z_rad_s": float(traj.angular_velocity_rad_s[:, 2].mean())}


def thesis_cases_study(case_params: Mapping[str, ModelParams], runner: Runner, *, model: str = "resolved",
                       duration_s: float = 0.03, settle_s: float = 0.005, scatter_rms_m: float = 0.0,
                       scatter_seed: int = 7, progress: ProgressFactory = lambda label: None) -> dict:
    """The Table 6.1 cases, perfect teeth and (``scatter_rms_m > 0``) with a seeded tooth-height scatter.

    Parameters
    ----------
    case_params : case name (keys of :data:`THESIS_CASES`) -> its parameters.
    runner : where to run.
    model : integrator.
    duration_s, settle_s : run length and the settling skipped before measuring.
    scatter_rms_m : RMS of the per-tooth height scatter of the second set (0: none).
    scatter_seed : its seed (the same teeth in every case).
    progress : progress-callback factory.

    Returns
    -------
    dict with ``rows``: one dict per (case, teeth) with ``case``, ``spring``,
    ``imperfection``, ``teeth`` ("perfect" or "scatter") and the :func:`vibration_metrics`.
    """
    variants = [(name, "perfect", p) for name, p in case_params.items()]
    if scatter_rms_m > 0:
        variants += [(name, "scatter", with_values(p, {"teeth.height_error_rms_m": scatter_rms_m,
                                                       "teeth.height_error_seed": scatter_seed}))
                     for name, p in case_params.items()]
    measure = functools.partial(vibration_metrics, model=model, duration_s=duration_s, settle_s=settle_s)
    results = runner.map(measure, [(p,) for _, _, p in variants], progress("thesis cases"))
    rows = []
    for (name, teeth, _), metrics in zip(variants, results):
        _, spring, imperfection = THESIS_CASES.get(name, (name, "?", "?"))
        rows.append({"case": name, "spring": spring, "imperfection": imperfection, "teeth": teeth, **metrics})
    return {"model": model, "duration_s": duration_s, "settle_s": settle_s, "scatter_rms_m": scatter_rms_m,
            "scatter_seed": scatter_seed, "rows": rows}


# --- Monte Carlo tolerance study -----------------------------------------------------------

@dataclass(frozen=True)
class Distribution:
    """A parameter drawn from ``normal`` (a = mean, b = standard deviation) or ``uniform`` (a = low, b = high)."""

    key: str
    kind: str
    a: float
    b: float

    @classmethod
    def parse(cls, text: str) -> "Distribution":
        """Parse ``KEY=normal:MEAN:SD`` or ``KEY=uniform:LOW:HIGH``.

        Raises
        ------
        ParameterError
            Malformed text, unknown kind, negative SD or LOW > HIGH.
        """
        key, sep, spec = text.partition("=")
        parts = spec.split(":")
        if not sep or len(parts) != 3 or parts[0] not in ("normal", "uniform"):
            raise ParameterError(f"distribution {text!r} must read KEY=normal:MEAN:SD or KEY=uniform:LOW:HIGH")
        try:
            a, b = float(parts[1]), float(parts[2])
        except ValueError:
            raise ParameterError(f"distribution {text!r}: {parts[1]!r}, {parts[2]!r} must be numbers") from None
        if not (math.isfinite(a) and math.isfinite(b)) or (parts[0] == "normal" and b < 0) or (
                parts[0] == "uniform" and a > b):
            raise ParameterError(f"distribution {text!r}: needs SD >= 0 (normal) or LOW <= HIGH (uniform)")
        return cls(key.strip(), parts[0], a, b)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` samples."""
        return rng.normal(self.a, self.b, n) if self.kind == "normal" else rng.uniform(self.a, self.b, n)

    def __str__(self) -> str:
        return f"{self.key}={self.kind}:{self.a:g}:{self.b:g}"


#: Default tolerances: a tilt of a few µrad, a bias torque of ~10 % of stall, a few µm of
#: rotor-axis misalignment, up to 10 nm of tooth-height scatter and up to 2 µm of axial
#: clearance. Assumed assembly tolerances, not thesis data (the thesis gives none).
DEFAULT_DISTRIBUTIONS: tuple[Distribution, ...] = (
    Distribution("imperfection.initial_tilt_y_rad", "normal", 0.0, 5e-6),
    Distribution("load.bias_torque_y_Nm", "normal", 0.0, 2e-4),
    Distribution("imperfection.radial_misalignment_m", "normal", 0.0, 2e-6),
    Distribution("teeth.height_error_rms_m", "uniform", 0.0, 10e-9),
    Distribution("imperfection.axial_clearance_m", "uniform", 0.0, 2e-6),
)


def draw_samples(distributions: Sequence[Distribution], samples: int, seed: int) -> list[dict[str, float | int]]:
    """Parameter values of each Monte Carlo sample; each also gets its own tooth-scatter seed.

    The draws depend only on ``seed``, the distributions (in order) and ``samples``.
    """
    rng = np.random.default_rng(seed)
    columns = {d.key: d.draw(rng, samples) for d in distributions}
    tooth_seeds = rng.integers(0, 2 ** 31 - 1, samples)
    return [{**{key: float(col[i]) for key, col in columns.items()}, "teeth.height_error_seed": int(tooth_seeds[i])}
            for i in range(samples)]


def rank_correlations(inputs: Mapping[str, np.ndarray], output: np.ndarray) -> dict[str, float]:
    """Spearman ρ of ``output`` with the magnitude of each input, ordered by |ρ| (largest
    first; NaN last).

    Magnitudes, not signed values: a tilt, bias torque or misalignment of either sign
    makes the same vibration amplitude, so against a zero-mean draw the signed ρ would
    be ≈ 0 however strong the effect.
    """
    rho = {}
    for key, values in inputs.items():
        x = np.abs(values)
        ok = np.isfinite(x) & np.isfinite(output)
        if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(output[ok]) == 0:
            rho[key] = float("nan")
        else:
            rho[key] = float(spearmanr(x[ok], output[ok]).statistic)
    return dict(sorted(rho.items(), key=lambda kv: -abs(kv[1]) if math.isfinite(kv[1]) else 1.0))


def monte_carlo_study(params: ModelParams, distributions: Sequence[Distribution], *, samples: int, seed: int,
                      runner: Runner, model: str = "resolved", duration_s: float = 0.02, settle_s: float = 0.005,
                      progress: ProgressFactory = lambda label: None) -> dict:
    """Arm-tip ripple and ultrasonic amplitudes over random assembly tolerances.

    Returns
    -------
    dict with ``rows`` (drawn values and :func:`vibration_metrics` per sample),
    ``ranking`` (output -> {input key: Spearman ρ with the input's magnitude}, largest
    |ρ| first) and
    ``statistics`` (output -> mean, median, 5th and 95th percentile, max; nm).

    Raises
    ------
    ParameterError
        A drawn value lies outside its parameter's range (choose a narrower distribution).
    """
    draws = draw_samples(distributions, samples, seed)
    variants = [with_values(params, d) for d in draws]
    measure = functools.partial(vibration_metrics, model=model, duration_s=duration_s, settle_s=settle_s)
    results = runner.map(measure, [(p,) for p in variants], progress("monte carlo samples"))
    rows = [{"sample": i, **d, **r} for i, (d, r) in enumerate(zip(draws, results))]
    inputs = {d.key: np.array([row[d.key] for row in rows]) for d in distributions}
    ranking, statistics = {}, {}
    for name in VIBRATION_OUTPUTS:
        y = np.array([row[name] for row in rows])
        ranking[name] = rank_correlations(inputs, y)
        statistics[name] = {"mean": float(np.mean(y)), "median": float(np.median(y)), "p05": float(np.percentile(y, 5)),
                            "p95": float(np.percentile(y, 95)), "max": float(np.max(y))}
    return {"model": model, "seed": seed, "samples": samples, "duration_s": duration_s, "settle_s": settle_s,
            "distributions": [str(d) for d in distributions], "rows": rows, "ranking": ranking,
            "statistics": statistics}

