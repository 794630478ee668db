"""`trum sweep`: parameter studies in parallel, with CSV, PNG and an HTML summary page."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import numpy as np

from trum_ros.analysis import studies
from trum_ros.analysis.studies import (DEFAULT_DISTRIBUTIONS, SPEED_TORQUE_PARAMETERS, THESIS_CASES,
                                       VIBRATION_OUTPUTS, Distribution)
from trum_ros.analysis.spectrum import RIPPLE_BAND_HZ
from trum_ros.analysis.sweep import make_runner
from trum_ros.analysis.uncertainty import (DESIGNS, OUTPUTS, STARTS, THESIS_REFERENCES, draw_uncertain,
                                           uncertainty_study)
from trum_ros.analysis.uncertainty_report import summary_markdown
from trum_ros.cli.arguments import UsageError, finite_float, nonnegative_float, nonnegative_int, positive_float
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.model.params import ModelParams, load_params, uncertain_parameters
from trum_ros.model.runs import MODELS
from trum_ros.progress import ProgressLine
from trum_ros.resources import config_path

HELP = ("parameter studies: speed-torque families, the thesis cases, Monte Carlo tolerances, bands over the "
        "uncertain parameters")
#: The test's quick motor (72 contact nodes) and short vibration runs.
_FEW_NODES = ("--set", "contact.nodes_per_tooth=2", "--set", "contact.nodes_radial=1")
_SHORT_RUNS = ("--duration", "0.003", "--settle", "0.001")
#: The address the test puts in place of a remote scheduler's: one it starts itself.
TEST_SCHEDULER = "{scheduler}"
EXAMPLES = (
    Example("trum sweep speed-torque --vary preload --out runs/preload",
            quick=("--workers", "0", "--values", "1.0", "--speeds", "2", *_FEW_NODES)),
    Example("trum sweep speed-torque --vary teeth.height_m --values 0.5e-3,0.85e-3,1.2e-3 --retune "
            "--workers 4 --out runs/height", replace={"--values": "0.85e-3", "--workers": "1"},
            quick=("--speeds", "2", *_FEW_NODES)),
    Example("trum sweep cases --scatter-rms 10e-9 --out runs/cases", quick=("--workers", "0", *_SHORT_RUNS, *_FEW_NODES)),
    Example("trum sweep monte-carlo --samples 64 --seed 1 --scheduler tcp://10.0.0.5:8786 --out runs/mc",
            replace={"--samples": "2", "--scheduler": TEST_SCHEDULER}, quick=(*_SHORT_RUNS, *_FEW_NODES)),
    Example("trum sweep monte-carlo --samples 8 --workers 0 --set contact.nodes_per_tooth=4 --out runs/mc_small",
            replace={"--samples": "2"}, quick=(*_SHORT_RUNS, "--set", "contact.nodes_radial=1")),
    Example("trum sweep uncertainty --samples 24 --seed 1 --workers 2 --out runs/uncertainty",
            replace={"--samples": "1", "--workers": "0"},
            quick=("--cases", "case1", *_SHORT_RUNS, "--off-duration", "0.001", "--set", "contact.nodes_radial=1")),
)
EPILOG = render_epilog(EXAMPLES, """\
Every study writes results.json, CSV tables, PNG figures and index.html into --out;
uncertainty also summary.md (docs/uncertainty.md explains it).
The same --seed gives the same numbers in process (--workers 0), on the local cluster
and on a remote scheduler.""")

STUDIES = ("speed-torque", "cases", "monte-carlo", "uncertainty")
#: the studies that run the thesis cases (config/thesis_case1..4.yaml)
CASE_STUDIES = ("cases", "uncertainty")
#: the studies that draw --samples random samples from --seed
SAMPLED_STUDIES = ("monte-carlo", "uncertainty")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", choices=STUDIES, help="which study")
    parser.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    parser.add_argument("--config", type=Path, default=None,
                        help="base parameter YAML (default: hdd_pull_spring; the cases and uncertainty "
                             "studies use the thesis_case1..4 configs)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter of every run (repeatable)")
    parser.add_argument("--model", choices=MODELS, default=None,
                        help="integrator (default resolved; averaged for uncertainty)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=nonnegative_int, default=None, metavar="N",
                       help="LocalCluster worker processes (default: CPU count; 0: in process)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on the dask scheduler at ADDRESS instead of a LocalCluster")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    st = parser.add_argument_group("speed-torque")
    st.add_argument("--vary", default="preload", metavar="NAME",
                    help=f"{', '.join(SPEED_TORQUE_PARAMETERS)} or a parameter key (default preload)")
    st.add_argument("--values", default=None, metavar="V1,V2,...", help="values of the swept parameter")
    st.add_argument("--speeds", type=nonnegative_int, default=6, metavar="N", help="speeds per curve, stall to no load (default 6)")
    st.add_argument("--guess", type=finite_float, default=-100.0, metavar="RAD_S",
                    help="start of the no-load speed search; its sign is the spin direction (default -100)")
    st.add_argument("--retune", action="store_true",
                    help="drive every value at the base config's ratio of drive to (0,4) frequency: the teeth's "
                         "height and span move the stator's mode, so a fixed drive frequency detunes the others")
    vib = parser.add_argument_group("cases, monte-carlo and uncertainty")
    vib.add_argument("--duration", type=positive_float, default=None, metavar="SECONDS",
                     help="run length (default 0.03 for cases, 0.02 for monte-carlo; uncertainty: the drive-on "
                          "part, 0.02)")
    vib.add_argument("--settle", type=nonnegative_float, default=0.005, metavar="SECONDS",
                     help="settling skipped before measuring (default 0.005)")
    vib.add_argument("--initial-spin", type=finite_float, default=-65.0, metavar="RAD_S",
                     help="rotor spin at t = 0, below the no-load speed to skip most of the spin-up (default -65, "
                          "0.8 of the shipped motors' ≈ 82 rad/s: a rotor started above it overruns the wave and "
                          "grows a tilt whirl; uncertainty: its warm start)")
    vib.add_argument("--scatter-rms", type=nonnegative_float, default=10e-9, metavar="M",
                     help="cases: tooth-height scatter RMS of the second set of runs (default 10e-9; 0: none)")
    vib.add_argument("--scatter-seed", type=nonnegative_int, default=7, help="cases: seed of that scatter (default 7)")
    vib.add_argument("--samples", type=nonnegative_int, default=32, metavar="N",
                     help="monte-carlo, uncertainty: samples (default 32)")
    vib.add_argument("--seed", type=nonnegative_int, default=0,
                     help="monte-carlo, uncertainty: seed of the draws (default 0)")
    vib.add_argument("--dist", action="append", default=[], metavar="KEY=KIND:A:B",
                     help="monte-carlo: a drawn parameter, KIND normal (A mean, B SD) or uniform "
                          "(A low, B high); repeatable; default: "
                          + "; ".join(str(d) for d in DEFAULT_DISTRIBUTIONS))
    unc = parser.add_argument_group("uncertainty (every parameter with a plausible range, sampled within it)")
    unc.add_argument("--design", choices=DESIGNS, default="lhs",
                     help="Latin hypercube or scrambled Sobol (best with a power-of-2 --samples); default lhs")
    unc.add_argument("--cases", default=",".join(THESIS_CASES), metavar="C1,C2,...",
                     help=f"thesis cases to run (default {','.join(THESIS_CASES)})")
    unc.add_argument("--off-duration", type=positive_float, default=0.01, metavar="SECONDS",
                     help="drive-off run after the drive-on one, for the switch-off transient (default 0.01)")


def command_line(args: argparse.Namespace) -> str:
    """The `trum sweep` command that reproduces a study (explicit defaults included)."""
    parts = ["trum", "sweep", args.study, "--out", str(args.out), "--model", args.model]
    if args.config is not None:
        parts += ["--config", str(args.config)]
    for override in args.overrides:
        parts += ["--set", override]
    if args.study == "speed-torque":
        parts += ["--vary", args.vary, "--speeds", str(args.speeds), "--guess", repr(args.guess)]
        if args.values:
            parts += ["--values", args.values]
        if args.retune:
            parts.append("--retune")
    else:
        parts += ["--settle", repr(args.settle), "--initial-spin", repr(args.initial_spin)]
        if args.duration is not None:
            parts += ["--duration", repr(args.duration)]
    if args.study == "cases":
        parts += ["--scatter-rms", repr(args.scatter_rms), "--scatter-seed", str(args.scatter_seed)]
    if args.study in SAMPLED_STUDIES:
        parts += ["--samples", str(args.samples), "--seed", str(args.seed)]
    if args.study == "monte-carlo":
        for dist in args.dist:
            parts += ["--dist", dist]
    if args.study == "uncertainty":
        parts += ["--design", args.design, "--cases", args.cases, "--off-duration", repr(args.off_duration)]
    return shlex.join(parts)


def _progress(quiet: bool):
    return (lambda label: None) if quiet else (lambda label: ProgressLine(label, unit_scale=1.0, unit="tasks"))


def _values(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--values {text!r} must be numbers separated by commas") from None


def _swept(args: argparse.Namespace, base: ModelParams) -> tuple[str, list[float]]:
    """The swept parameter's key and values, each checked against the parameter's range.

    Raises
    ------
    UsageError, ParameterError
        No values, an unknown parameter, a value out of range or fewer than 2 speeds.
    """
    key, default_values = SPEED_TORQUE_PARAMETERS.get(args.vary, (args.vary, ()))
    values = _values(args.values) if args.values else list(default_values)
    if not values:
        raise UsageError(f"--vary {args.vary}: give --values")
    if args.speeds < 2:
        raise UsageError(f"--speeds {args.speeds}: need at least 2 (stall and no load)")
    for value in values:
        studies.with_values(base, {key: value})
    return key, values


def _duration(args: argparse.Namespace) -> float:
    """Run length of a vibration study; the window after the settling must hold the ripple band.

    Raises
    ------
    UsageError
        The measured window is shorter than one period of the band's top frequency.
    """
    duration = {"cases": 0.03, "monte-carlo": 0.02, "uncertainty": 0.02}[args.study] if args.duration is None \
        else args.duration
    if duration - args.settle < 1.0 / RIPPLE_BAND_HZ[1]:
        raise UsageError(f"--duration {duration:g} s leaves {max(0.0, duration - args.settle) * 1e3:.3g} ms after "
                         f"--settle {args.settle:g} s; the ripple band ({RIPPLE_BAND_HZ[0]:g}-{RIPPLE_BAND_HZ[1]:g} Hz) "
                         f"needs at least {1e3 / RIPPLE_BAND_HZ[1]:.2g} ms")
    return duration


def _check(args: argparse.Namespace, base: ModelParams) -> None:
    """Every check that needs no model run, before a cluster starts.

    Raises
    ------
    UsageError, ParameterError
        A bad argument or combination of arguments.
    """
    if args.study == "speed-torque":
        _swept(args, base)
        return
    _duration(args)
    if args.study in SAMPLED_STUDIES and args.samples < 1:
        raise UsageError(f"--samples {args.samples}: need at least 1")
    if args.study == "uncertainty":
        draws = draw_uncertain(uncertain_parameters(), args.samples, args.seed, args.design)
        for case in _case_params(args).values():
            for values in draws:
                studies.with_values(case, values)
    if args.study == "monte-carlo":
        distributions = [Distribution.parse(text) for text in args.dist] or list(DEFAULT_DISTRIBUTIONS)
        spinning = studies.with_values(base, {"solver.initial_spin_rad_s": args.initial_spin})
        for values in studies.draw_samples(distributions, args.samples, args.seed):
            studies.with_values(spinning, values)


def _speed_torque(args: argparse.Namespace, runner, base: ModelParams) -> tuple[dict, list[tuple[str, str]], list[Path]]:
    from trum_ros.analysis import plots, report

    key, values = _swept(args, base)
    result = studies.speed_torque_study(base, key, values, runner, model=args.model, speeds=args.speeds,
                                        guess_rad_s=args.guess, retune=args.retune,
                                        progress=_progress(args.quiet))
    report.write_csv(args.out / "points.csv", result["points"])
    report.write_csv(args.out / "summary.csv", result["summary"])
    curves = {f"{v:g}": [p for p in result["points"] if p["value"] == v] for v in values}
    images = [plots.plot_speed_torque(curves, key, args.out / "speed_torque.png"),
              plots.plot_trends(result["summary"], key, args.out / "trends.png")]
    sections = [("Per value", report.html_table(result["summary"])),
                ("Points (held spin)", report.html_table(result["points"]))]
    return result, sections, images


def _chosen_cases(args: argparse.Namespace) -> list[str]:
    """The thesis cases a study runs: all for cases, --cases for uncertainty.

    Raises
    ------
    UsageError
        An unknown or no case.
    """
    if args.study != "uncertainty":
        return list(THESIS_CASES)
    chosen = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [c for c in chosen if c not in THESIS_CASES]
    if unknown or not chosen:
        raise UsageError(f"--cases {args.cases!r}: choose from {', '.join(THESIS_CASES)}")
    return chosen


def _case_params(args: argparse.Namespace) -> dict[str, ModelParams]:
    spin = [f"solver.initial_spin_rad_s={args.initial_spin}"]
    return {case: load_params(config_path(f"{THESIS_CASES[case][0]}.yaml"), spin + args.overrides)
            for case in _chosen_cases(args)}


def _cases(args: argparse.Namespace, runner, _base: ModelParams) -> tuple[dict, list[tuple[str, str]], list[Path]]:
    from trum_ros.analysis import plots, report

    duration = _duration(args)
    result = studies.thesis_cases_study(_case_params(args), runner, model=args.model, duration_s=duration,
                                        settle_s=args.settle, scatter_rms_m=args.scatter_rms,
                                        scatter_seed=args.scatter_seed, progress=_progress(args.quiet))
    rows = result["rows"]
    report.write_csv(args.out / "cases.csv", rows)
    labels = [f"{r['case']} {r['spring']}\n{r['imperfection']}\n{r['teeth']}" for r in rows]
    images = [plots.plot_grouped_bars(labels, {"radial (tip x)": [r["ripple_radial_nm"] for r in rows],
                                               "axial (tip z)": [r["ripple_axial_nm"] for r in rows]},
                                      "amplitude (nm)", "arm-tip ripple, 100-3000 Hz (Table 6.7)",
                                      args.out / "ripple.png"),
              plots.plot_grouped_bars(labels, {"radial (tip x)": [r["ultrasonic_radial_nm"] for r in rows],
                                               "axial (tip z)": [r["ultrasonic_axial_nm"] for r in rows]},
                                      "amplitude (nm)", "arm-tip drive line (Table 6.6)", args.out / "ultrasonic.png")]
    table = ["case", "spring", "imperfection", "teeth", "ripple_frequency_Hz", *VIBRATION_OUTPUTS,
             "ripple_axial_at_edge", "rotor_ripple_x_nm", "rotor_ripple_y_nm", "omega_z_rad_s"]
    return result, [("Cases (arm-tip amplitudes, nm)", report.html_table(rows, table))], images


def _monte_carlo(args: argparse.Namespace, runner, base: ModelParams) -> tuple[dict, list[tuple[str, str]], list[Path]]:
    from trum_ros.analysis import plots, report

    distributions = [Distribution.parse(text) for text in args.dist] or list(DEFAULT_DISTRIBUTIONS)
    duration = _duration(args)
    base = studies.with_values(base, {"solver.initial_spin_rad_s": args.initial_spin})
    result = studies.monte_carlo_study(base, distributions, samples=args.samples, seed=args.seed, runner=runner,
                                       model=args.model, duration_s=duration, settle_s=args.settle,
                                       progress=_progress(args.quiet))
    report.write_csv(args.out / "samples.csv", result["rows"])
    ranking_rows = [{"output": name, "input": key, "spearman_rho": rho}
                    for name, ranks in result["ranking"].items() for key, rho in ranks.items()]
    report.write_csv(args.out / "ranking.csv", ranking_rows)
    statistics = [{"output": name, **stats} for name, stats in result["statistics"].items()]
    outputs = {name: np.array([row[name] for row in result["rows"]]) for name in VIBRATION_OUTPUTS}
    images = [plots.plot_monte_carlo(outputs, result["ranking"], args.out / "monte_carlo.png")]
    sections = [("Distributions", "<ul>" + "".join(f"<li>{d}</li>" for d in result["distributions"]) + "</ul>"),
                ("Output statistics (nm)", report.html_table(statistics)),
                ("Parameter ranking (Spearman rank correlation)", report.html_table(ranking_rows)),
                ("Samples", report.html_table(result["rows"]))]
    return result, sections, images


def _uncertainty(args: argparse.Namespace, runner,
                 _base: ModelParams) -> tuple[dict, list[tuple[str, str]], list[Path]]:
    from trum_ros.analysis import plots, report

    result = uncertainty_study(_case_params(args), runner, samples=args.samples, seed=args.seed, design=args.design,
                               model=args.model, warm_spin_rad_s=args.initial_spin, on_s=_duration(args),
                               settle_s=args.settle, off_s=args.off_duration, progress=_progress(args.quiet))
    rows = result["rows"]
    report.write_csv(args.out / "samples.csv", rows)
    report.write_csv(args.out / "nominal.csv", result["nominal"])
    bands = [{"start": start, "case": case, "output": name, **stats}
             for start, by_case in result["statistics"].items() for case, by_name in by_case.items()
             for name, stats in by_name.items()]
    report.write_csv(args.out / "bands.csv", bands)
    ranking = [{"start": start, "output": name, "parameter": key, "spearman_rho": rho}
               for start, by_name in result["ranking"].items() for name, ranks in by_name.items()
               for key, rho in ranks.items()]
    report.write_csv(args.out / "ranking.csv", ranking)
    images = []
    for start in STARTS:
        outputs = {name: {case: np.array([r[name] for r in rows if r["start"] == start and r["case"] == case])
                          for case in result["cases"]} for name in OUTPUTS}
        images.append(plots.plot_bands(outputs, OUTPUTS, THESIS_REFERENCES, f"{start} start: {args.samples} samples",
                                       args.out / f"bands_{start}.png"))
        images.append(plots.plot_tornado(result["ranking"][start], OUTPUTS, args.samples,
                                         f"{start} start: sensitivities (pooled over the cases)",
                                         args.out / f"tornado_{start}.png"))
    (args.out / "summary.md").write_text(summary_markdown(result, command_line(args)) + "\n", encoding="utf-8")
    sections = [("Bands (median, 5-95 %)", report.html_table(bands)),
                ("Sensitivities (Spearman rank correlation, pooled over the cases)", report.html_table(ranking)),
                ("Runs at the cases' own values", report.html_table(result["nominal"])),
                ("Runs", report.html_table(rows))]
    return result, sections, images


_RUNNERS = {"speed-torque": _speed_torque, "cases": _cases, "monte-carlo": _monte_carlo, "uncertainty": _uncertainty}

_INTROS = {
    "speed-torque": "Held-spin speed-torque points from stall to the no-load speed for each value of one "
                    "parameter (thesis section 7.3). Efficiency = torque x speed / electrical input power.",
    "cases": "Thesis Table 6.1 cases at the arm tip: ripple = largest line in 100-3000 Hz, ultrasonic = the "
             "line at the drive frequency; radial = across-track (tip x), axial = tip z. The second set adds a "
             "seeded tooth-height scatter (the perfect-period cases have no drive line by symmetry).",
    "monte-carlo": "Random assembly tolerances drawn from the listed distributions; arm-tip ripple and drive-line "
                   "amplitudes, and the inputs ranked by Spearman rank correlation with each output.",
    "uncertainty": "The parameters without a thesis or datasheet value sampled within their plausible ranges, on "
                   "each thesis case, warm (near the running speed) and cold (from rest), each followed by a "
                   "switch-off; bands (median, 5-95 %) beside the thesis and the sensitivities (summary.md).",
}


def run(args: argparse.Namespace) -> int:
    if args.study in CASE_STUDIES and args.config is not None:
        raise UsageError(f"the {args.study} study runs config/thesis_case1..4.yaml; change them with --set, "
                         "not --config")
    if args.model is None:
        args.model = "averaged" if args.study == "uncertainty" else "resolved"
    base = load_params(args.config, args.overrides)
    _check(args, base)
    from trum_ros.analysis import report

    args.out.mkdir(parents=True, exist_ok=True)
    with make_runner(args.workers, args.scheduler) as runner:
        if not args.quiet:
            print(f"trum sweep {args.study}: running {runner.description}", file=sys.stderr)
        result, sections, images = _RUNNERS[args.study](args, runner, base)
    command = command_line(args)
    result = {"study": args.study, "command": command, **result}
    report.write_json(args.out / "results.json", result)
    page = report.write_summary_page(args.out / "index.html", f"trum sweep {args.study}", _INTROS[args.study],
                                     sections, images, command)
    print(f"wrote {page} and {len(images)} figures, CSV and results.json to {args.out}")
    return 0
