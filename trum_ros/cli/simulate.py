"""`trum simulate`: an offline run of the motor model to an MCAP log, without ROS (`trum sim` is the ROS 2 node)."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from trum_ros.analysis.summary import steady_summary, steady_window
from trum_ros.cli.arguments import nonnegative_float, nonnegative_int, positive_float
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.model.params import load_params, params_to_dict
from trum_ros.model.api import DivergenceError
from trum_ros.model.runs import MODELS, run_model
from trum_ros.progress import ProgressLine

HELP = "offline run of the motor model to an MCAP log, without ROS (`trum sim` is the ROS 2 node)"
#: The default config for 50 ms (a short run in the test).
DEFAULT_RUN = Example("trum simulate --duration 0.05 --out runs/default.mcap --json", replace={"--duration": "0.002"})
#: Thesis case 1 from a spinning start: the log `trum analyze` reads in its examples.
CASE1_RUN = Example("trum simulate --config config/thesis_case1.yaml --set solver.initial_spin_rad_s=-65 \\\n"
                    "      --duration 0.03 --out runs/case1.mcap", replace={"--duration": "0.006"})
EXAMPLES = (DEFAULT_RUN, CASE1_RUN)
EPILOG = render_epilog(EXAMPLES, "Writes the log offline, as fast as the model runs; nothing is published on ROS topics.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=None,
                        help="parameter YAML (default: the packaged hdd_pull_spring.yaml)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one parameter, e.g. --set spring.preload_N=1.5 (repeatable)")
    parser.add_argument("--model", choices=MODELS, default="resolved",
                        help="resolved (the wave resolved in time, ground truth) or averaged (period-averaged, fast)")
    parser.add_argument("--duration", type=positive_float, required=True, metavar="SECONDS", help="simulated time")
    parser.add_argument("--out", type=Path, required=True, metavar="FILE.mcap", help="MCAP log to write")
    parser.add_argument("--rate", type=nonnegative_float, default=0.0, metavar="HZ",
                        help="sample rate of the logged topics (default 0: every model sample: "
                             "1.09 MHz resolved, 500 kHz averaged, with the default settings)")
    parser.add_argument("--waveform-batch", type=nonnegative_int, default=1000, metavar="N",
                        help="samples per /trum/arm_tip/waveform message at the full model rate "
                             "(0: no waveform topic; default 1000)")
    parser.add_argument("--json", action="store_true", help="print one JSON object with the run's summary")
    parser.add_argument("--quiet", action="store_true", help="no progress line")


def _decimation(rate_Hz: float, sample_rate_Hz: float) -> int:
    if rate_Hz <= 0:
        return 1
    return max(1, int(round(sample_rate_Hz / rate_Hz)))


#: what the summary's efficiency is (``--json`` carries it with the value)
EFFICIENCY_DEFINITION = ("shaft power / electrical input power over the steady window, while motoring (input "
                         "power positive, shaft power not negative: 0 running free; null otherwise); shaft "
                         "power = the work per second against the torques about "
                         "the spin axis (load.torque_z_Nm and, at a prescribed spin, the holding torque); the "
                         "lateral forces' and tilting torques' work is not output")


def _motoring_efficiency(steady: dict, traj, params) -> None:
    """Add ``shaft_power_W`` and the definition to ``steady`` and set its ``efficiency`` as
    :data:`EFFICIENCY_DEFINITION` says (None unless motoring)."""
    w = steady_window(traj, params.solver.steady_window_fraction)
    lateral = (w.velocity_m_s[:, 0] * params.load.force_x_N + w.velocity_m_s[:, 1] * params.load.force_y_N
               + w.angular_velocity_rad_s[:, 0] * params.load.bias_torque_x_Nm
               + w.angular_velocity_rad_s[:, 1] * params.load.bias_torque_y_Nm)
    shaft = float((w.output_power_W + lateral).mean())
    p_in = steady["input_power_W"]
    steady["shaft_power_W"] = shaft
    steady["efficiency"] = shaft / p_in if p_in > 0 and shaft >= 0 else None
    steady["efficiency_definition"] = EFFICIENCY_DEFINITION


def _finite_or_null(value):
    """``value`` with every non-finite float (NaN, ±inf) as None: strict JSON has no NaN."""
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite_or_null(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def run(args: argparse.Namespace) -> int:
    from trum_ros.io.trajectory_log import write_trajectory

    params = load_params(args.config, args.overrides)
    progress = None if args.quiet else ProgressLine("simulate")
    started = time.perf_counter()
    try:
        traj, integration_wall_s = run_model(args.model, params, args.duration, progress)
    except DivergenceError as exc:
        print(f"trum simulate: {exc}; no log written", file=sys.stderr)
        return 3
    args.out.parent.mkdir(parents=True, exist_ok=True)
    decimate = _decimation(args.rate, traj.sample_rate_Hz)
    metadata = {"config": str(args.config or "hdd_pull_spring.yaml (packaged)"), "model": args.model,
                "name": params.name, "parameters": json.dumps(params_to_dict(params)),
                "overrides": json.dumps(args.overrides)}
    write_trajectory(args.out, traj, decimate=decimate, waveform_batch=args.waveform_batch, metadata=metadata)
    summary = {
        "model": args.model,
        "config": params.name,
        "simulated_s": float(traj.t_s[-1]),
        "integration_wall_s": integration_wall_s,
        "total_wall_s": time.perf_counter() - started,
        "log": str(args.out),
        "log_sample_rate_Hz": traj.sample_rate_Hz / decimate,
        "steady_window_fraction": params.solver.steady_window_fraction,
        "steady": steady_summary(traj, params.solver.steady_window_fraction, params.rotor.com_height_m),
    }
    _motoring_efficiency(summary["steady"], traj, params)
    if args.json:
        print(json.dumps(_finite_or_null(summary), indent=2, allow_nan=False))
    else:
        s = summary["steady"]
        print(f"wrote {args.out}: {traj.t_s[-1] * 1e3:.2f} ms simulated by the {args.model} model "
              f"in {integration_wall_s:.1f} s wall")
        print(f"steady ({100 * params.solver.steady_window_fraction:.0f} % tail): "
              f"omega_z {s['omega_z_rad_s']:.2f} rad/s ({s['speed_rpm']:.0f} rpm), "
              f"P_in {s['input_power_W']:.3f} W, P_out {s['output_power_W']:.4f} W, "
              f"tip RMS x/y/z {s['arm_tip_rms_m']['x'] * 1e9:.2f}/{s['arm_tip_rms_m']['y'] * 1e9:.2f}/"
              f"{s['arm_tip_rms_m']['z'] * 1e9:.2f} nm")
    return 0
