"""`trum servo frf`: the servo plant's frequency response (multisine, H1, coherence), Bode
plots and CSV, and the linear plant fitted to it."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from trum_ros.cli.arguments import float_list, nonnegative_int, positive_float
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.model.parameter import ParameterError
from trum_ros.servo.benchmark_run import PLANTS
from trum_ros.servo.controller import DRIVE_MODES
from trum_ros.servo.frf import INJECTION_POINTS, OPERATING_POINTS, MultisineParams
from trum_ros.servo.frf_points import SEEK_SPEED_U
from trum_ros.servo.vcm_plant import VcmParams

#: the VCM's multisine unless --multisine-set says otherwise: 25.8 Hz lines, and four periods
#: (155 ms) for its 5 kHz mode (ζ = 0.001, 32 ms) to ring down after each new realization
PLANT_MULTISINE = {"vcm-nss": {"period_samples": 1024, "transient_periods": 4, "periods": 2, "realizations": 2}}
HELP = "frequency response of the servo plant (TRUM or VCM) and its sensitivity; Bode PNG, CSV, a linear model"
#: the test's short multisines: 64 lines of 413 Hz, two realizations
_QUICK = {"--multisine-set": "period_samples=128"}
_SHORT = ("--multisine-set", "period_samples=128", "--multisine-set", "realizations=2")
EXAMPLES = (
    Example("trum servo frf --plant vcm-nss --out runs/frf", "the VCM open loop against the benchmark's TF",
            quick=_SHORT),
    Example("trum servo frf --plant vcm-nss --point tracking --controller nss-pid --inject pes --out runs/frf",
            "S(f) of the benchmark's example controller", quick=_SHORT),
    Example("trum servo frf --plant trum --point held --rms 1e-5,1e-4,1e-3 --out runs/frf",
            "the TRUM held by friction, three amplitudes", replace={"--rms": "1e-4"}, quick=_SHORT),
    Example("trum servo frf --plant trum --point tracking --out runs/frf", "closed loop with the PTOS: H and S",
            quick=_SHORT),
    Example("trum servo frf --plant trum --point seeking --speed 0.01 --drive-mode frequency --out runs/frf",
            "at a steady speed, u on the frequency", quick=_SHORT),
    Example("trum servo frf --plant trum --multisine-set realizations=8 --fit runs/frf/trum_plant.json "
            "--out runs/frf", "fit and export the linear plant", replace={"--multisine-set": "realizations=2"},
            quick=("--multisine-set", "period_samples=128")),
)
EPILOG = render_epilog(EXAMPLES)


def _rms_list(text: str) -> list[float]:
    values = float_list(text)
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: one or more positive amplitudes")
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--plant", choices=PLANTS, default="trum", help="the TRUM model (default) or the NSS VCM")
    parser.add_argument("--point", choices=OPERATING_POINTS, default="held",
                        help="held (open loop about u = 0: the TRUM's friction holds it; default), tracking "
                             "(closed loop on track 0, also S) or seeking (open loop at the constant u --speed)")
    parser.add_argument("--drive-mode", choices=DRIVE_MODES, default=None,
                        help="TRUM: the drive input u moves (default the servo's, amplitude)")
    parser.add_argument("--speed", type=float, default=SEEK_SPEED_U, metavar="U",
                        help=f"seeking: the constant u (default {SEEK_SPEED_U:g}: 1 %% of the speed map's fastest)")
    parser.add_argument("--controller", default=None, metavar="NAME|MODULE:ATTR",
                        help="tracking: the controller (default ptos on trum, nss-pid on vcm-nss)")
    parser.add_argument("--inject", choices=INJECTION_POINTS, default="u",
                        help="where the excitation enters: u (default; the plant and S) or the PES (S only; "
                             "for multirate controllers such as nss-pid)")
    parser.add_argument("--rms", type=_rms_list, default=None, metavar="A,A,...",
                        help="excitation RMS in units of u, one measurement each (default 1e-4 on trum, "
                             "1e-3 A on vcm-nss)")
    parser.add_argument("--multisine-set", dest="multisine_overrides", action="append", default=[],
                        metavar="KEY=VALUE",
                        help="multisine parameter, e.g. period_samples=1024 (on vcm-nss the defaults are "
                        "period_samples=1024, transient_periods=4, periods=2, realizations=2; keys: "
                        f"{', '.join(f.name for f in dataclasses.fields(MultisineParams) if f.name != 'rms')})")
    parser.add_argument("--disturbances", choices=("nss", "none"), default="none",
                        help="the NSS benchmark's disturbances during the measurement (default none)")
    parser.add_argument("--seed", type=nonnegative_int, default=1, help="seed of the disturbances (default 1)")
    parser.add_argument("--config", type=Path, default=None, help="motor parameter YAML (TRUM)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one motor parameter (repeatable)")
    parser.add_argument("--vcm-set", dest="vcm_overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="VCM parameter, e.g. variant=3")
    parser.add_argument("--track-pitch", type=positive_float, default=None, metavar="M",
                        help="track pitch of the PES (default the benchmark's 254 nm)")
    parser.add_argument("--fit", type=Path, default=None, metavar="FILE.json|.npz",
                        help="fit a discrete linear plant to the (first amplitude's) FRF and export it")
    parser.add_argument("--integrators", type=nonnegative_int, default=None, metavar="N",
                        help="--fit: poles fixed at z = 1 (default 1 on trum, a speed source; 0 on vcm-nss)")
    parser.add_argument("--model", type=Path, default=None, metavar="FILE",
                        help="a saved linear plant to compare with the measurement")
    parser.add_argument("--out", type=Path, default=Path("runs/frf"), metavar="DIR",
                        help="folder of the CSV, PNG and summary JSON (default runs/frf)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")


def _setup(args: argparse.Namespace):
    from trum_ros.cli.servo import dataclass_overrides
    from trum_ros.model.params import load_params
    from trum_ros.servo.benchmark_run import BenchmarkSetup
    from trum_ros.servo.plugins import sensed_servo_params
    from trum_ros.servo.sectors import SectorTiming

    motor = load_params(args.config, args.overrides)
    servo = sensed_servo_params(arm_length_m=motor.rotor.arm_length_m,
                                **({} if args.drive_mode is None else {"drive_mode": args.drive_mode}))
    timing = SectorTiming(**({} if args.track_pitch is None else {"track_pitch_m": args.track_pitch}))
    return BenchmarkSetup(plant=args.plant, controller=args.controller, disturbances=args.disturbances == "nss",
                          timing=timing, servo_params=servo, motor=motor, seed=args.seed,
                          vcm=dataclass_overrides(VcmParams, dataclasses.asdict(VcmParams()), args.vcm_overrides,
                                                  "--vcm-set"))


def _errors(frf, response: np.ndarray) -> dict:
    """Largest |error| in dB and degrees over the lines of coherence > 0.9."""
    from trum_ros.servo.frf import errors_dB_deg

    mask = frf.band(0.9)
    if not np.any(mask):
        return {"max_error_dB": None, "max_error_deg": None}
    db, deg = errors_dB_deg(frf.plant[mask], response[mask])
    return {"max_error_dB": float(np.max(np.abs(db))), "max_error_deg": float(np.max(np.abs(deg)))}


def run(args: argparse.Namespace) -> int:
    from trum_ros.analysis.report import json_safe
    from trum_ros.cli.servo import dataclass_overrides
    from trum_ros.servo.frf import response_of
    from trum_ros.servo.frf_points import measure_point, reference
    from trum_ros.servo.frf_report import Curve, plot_bode, write_frf_csv
    from trum_ros.servo.linear_plant import LinearPlant

    if args.point != "tracking" and (args.controller or args.inject != "u"):
        raise ParameterError("--controller and --inject pes need --point tracking")
    if args.fit is not None and args.fit.suffix not in (".npz", ".json"):
        raise ParameterError(f"--fit {args.fit}: a linear plant is saved as .npz or .json")
    setup = _setup(args)
    base = dataclass_overrides(MultisineParams, {**dataclasses.asdict(MultisineParams()),
                                                 **PLANT_MULTISINE.get(args.plant, {})},
                               args.multisine_overrides, "--multisine-set")
    amplitudes = args.rms or [1e-4 if args.plant == "trum" else 1e-3]
    mode = f"_{setup.servo_params.drive_mode}" if args.plant == "trum" else ""
    name = f"{args.plant}_{args.point}{mode}"
    frfs = [measure_point(setup, args.point, dataclasses.replace(base, rms=rms), args.inject, args.speed)
            for rms in amplitudes]
    model = None if args.model is None else LinearPlant.load(args.model)
    if args.fit is not None:
        model = _fit(args, frfs, setup, f"u ({name}), excitation RMS {amplitudes[0]:g}")
    analytic = reference(setup)
    args.out.mkdir(parents=True, exist_ok=True)
    curves, rows = [], []
    for frf in frfs:
        others = {} if analytic is None else {"reference": response_of(analytic, frf.frequency_Hz)}
        if model is not None:
            others["model"] = model.response(frf.frequency_Hz)
        rms = frf.info["excitation_rms_u"]
        write_frf_csv(args.out / f"{name}_rms{rms:g}.csv", frf, others)
        row = {**frf.info, "lines": int(frf.frequency_Hz.size), **_coherence("plant", frf.plant, frf.coherence),
               **_coherence("sensitivity", frf.sensitivity, frf.sensitivity_coherence)}
        rows.append({**row, **{key: _errors(frf, response) for key, response in others.items()}})
        if not np.all(np.isnan(frf.plant)):
            curves.append(Curve(f"measured, rms {rms:g}", frf.frequency_Hz, frf.plant, frf.coherence))
        if frf.sensitivity is not None:
            curves.append(Curve(f"S, rms {rms:g}", frf.frequency_Hz, frf.sensitivity, frf.sensitivity_coherence))
    dense = np.geomspace(frfs[0].frequency_Hz[0], frfs[0].frequency_Hz[-1], 400)
    if analytic is not None:
        curves.append(Curve("benchmark TF", dense, response_of(analytic, dense)))
    if model is not None:
        curves.append(Curve(f"linear model ({model.poles} poles, {model.zeros} zeros, {model.integrators} "
                            "integrator)", dense, model.response(dense)))
    plot_bode(curves, f"{name.replace('_', ', ')}: u → head, inject at {args.inject}", args.out / f"{name}.png",
              "m/A" if args.plant == "vcm-nss" else "m/u")
    summary = {"name": name, "measurements": rows}
    if args.fit is not None:
        summary["fit"] = {"path": str(model.save(args.fit)), "poles": model.poles, "zeros": model.zeros,
                          "integrators": model.integrators, **model.valid}
    (args.out / f"{name}.json").write_text(json.dumps(json_safe(summary), indent=2))
    if args.json:
        print(json.dumps(json_safe(summary), indent=2))
        return 0
    _print_summary(summary, args.out / f"{name}.png")
    return 0


def _fit(args: argparse.Namespace, frfs: list, setup, source: str):
    """The linear plant fitted to the first amplitude's FRF, with the amplitude range (among
    the measured) where it predicts the FRF within 2 dB and 10°."""
    from trum_ros.servo.linear_plant import fit_lowest, holding_range

    integrators = args.integrators if args.integrators is not None else int(args.plant == "trum")
    model = fit_lowest(frfs[0], setup.timing.sample_period_s, integrators, tolerance_dB=1.0, tolerance_deg=5.0)
    rms = frfs[0].info["excitation_rms_u"]
    model.valid.update(input=source, output="head position (m)", excitation_rms_u=rms,
                       holds_for_rms_u=holding_range(model, frfs, rms), holds_within_dB=2.0,
                       holds_within_deg=10.0, measurement={k: v for k, v in frfs[0].info.items() if k != "wall_s"})
    return model


def _coherence(name: str, response: np.ndarray | None, coherence: np.ndarray | None) -> dict:
    """How many lines of a measured response have a coherence above 0.9, and its least (none
    where it was not measured)."""
    if response is None or np.all(np.isnan(response)):
        return {}
    return {f"{name}_coherent_lines": int(np.sum(coherence > 0.9)), f"{name}_min_coherence": float(np.min(coherence))}


def _print_summary(summary: dict, plot: Path) -> None:
    for row in summary["measurements"]:
        parts = [f"{name} {row[f'{name}_coherent_lines']}/{row['lines']} lines with coherence > 0.9 (min "
                 f"{row[f'{name}_min_coherence']:.3f})" for name in ("plant", "sensitivity")
                 if f"{name}_coherent_lines" in row]
        line = (f"rms {row['excitation_rms_u']:g}: {'; '.join(parts)}; {row['simulated_s'] * 1e3:.0f} ms simulated "
                f"in {row['wall_s']:.1f} s")
        for key in ("reference", "model"):
            if key in row and row[key]["max_error_dB"] is not None:
                line += f"; vs {key} ≤ {row[key]['max_error_dB']:.2f} dB, {row[key]['max_error_deg']:.2f}°"
        print(line)
    if "fit" in summary:
        fit = summary["fit"]
        holds = fit["holds_for_rms_u"]
        where = ("not within 2 dB and 10° at any measured amplitude" if holds is None else
                 f"within 2 dB and 10° for excitation RMS {holds[0]:g}–{holds[1]:g} (of those measured)")
        print(f"fitted {fit['poles']} poles, {fit['zeros']} zeros, {fit['integrators']} integrators: "
              f"≤ {fit['fit_error_dB']:.2f} dB, {fit['fit_error_deg']:.2f}° over {fit['band_Hz'][0]:.0f}–"
              f"{fit['band_Hz'][1]:.0f} Hz; {where}; wrote {fit['path']}")
    print(f"wrote {plot} and its CSV and JSON")
