"""`trum analyze`: spectral peak tables, mean speed, power and efficiency of a log."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from trum_ros.analysis.peaks import format_peak_table, peak_table, peaks_to_dict
from trum_ros.cli.arguments import UsageError, existing_file, nonnegative_float, nonnegative_int
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.cli.simulate import CASE1_RUN
from trum_ros.model.trajectory import Trajectory

HELP = "spectral peak tables (thesis Tables 6.2-6.5), speed, power and efficiency of an MCAP log"
EXAMPLES = (
    CASE1_RUN,
    Example("trum analyze runs/case1.mcap --start 0.005 --plots runs/case1_plots", needs=(CASE1_RUN,)),
    Example("trum analyze runs/case1.mcap --json > runs/case1_peaks.json", needs=(CASE1_RUN,)),
)
EPILOG = render_epilog(EXAMPLES)

#: Default settling time skipped before the analysed window (capped at half the record).
DEFAULT_START_S = 5e-3


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", type=existing_file, metavar="LOG.mcap", help="log written by `trum simulate` or the recorder")
    parser.add_argument("--start", type=nonnegative_float, default=None, metavar="SECONDS",
                        help=f"start of the analysed window (default {DEFAULT_START_S * 1e3:g} ms, "
                             "at most half the record)")
    parser.add_argument("--stop", type=nonnegative_float, default=None, metavar="SECONDS", help="end of the window (default: end)")
    parser.add_argument("--peaks", type=nonnegative_int, default=4, metavar="N", help="other peaks listed per channel (default 4)")
    parser.add_argument("--namespace", default="/trum", help="topic namespace (default /trum)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    parser.add_argument("--plots", type=Path, default=None, metavar="DIR", help="write PNG figures into DIR")


def run_means(traj: Trajectory) -> dict:
    """Mean speed, torque, powers, efficiency and stator amplitude over a window."""
    omega = float(traj.angular_velocity_rad_s[:, 2].mean())
    p_in = float(traj.input_power_W.mean())
    p_out = float(traj.output_power_W.mean())
    return {"omega_z_rad_s": omega, "speed_rpm": omega * 60 / (2 * math.pi),
            "motor_torque_Nm": float(traj.motor_torque_Nm.mean()), "input_power_W": p_in,
            "output_power_W": p_out, "efficiency": p_out / p_in if p_in > 0 else None,
            "stator_amplitude_m": float(np.hypot(traj.modal_m[:, 0], traj.modal_m[:, 1]).mean())}


def _tip_waveform(path: Path, namespace: str, start_s: float, stop_s: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Full-rate arm-tip record of the window, or None when the log has no waveform topic."""
    from trum_ros.io.trajectory_log import read_waveform

    try:
        t, vib = read_waveform(path, namespace)
    except (KeyError, ValueError):
        return None
    keep = (t >= start_s) & (t < stop_s)
    return (t[keep], vib[keep]) if keep.sum() > 16 else None


def analyze(path: Path, start_s: float | None = None, stop_s: float | None = None, others: int = 4,
            namespace: str = "/trum") -> tuple[Trajectory, dict]:
    """Read a log and return its window and the analysis as a JSON-ready dict.

    The arm-tip channels use the full-rate waveform topic when the other topics are
    decimated below 2.5 samples per drive period (the drive line needs it).

    Raises
    ------
    UsageError
        The file is no MCAP log, or the window holds too few samples.
    """
    from mcap.exceptions import McapError

    from trum_ros.io.trajectory_log import read_trajectory

    try:
        full = read_trajectory(path, namespace)
    except McapError as exc:
        raise UsageError(f"{path} is not a readable MCAP log ({exc})") from None
    if len(full) < 16:
        raise UsageError(f"{path} holds {len(full)} samples; too few to analyse")
    t0, t1 = float(full.t_s[0]), float(full.t_s[-1])
    start = min(t0 + DEFAULT_START_S, t0 + 0.5 * (t1 - t0)) if start_s is None else start_s
    stop = t1 + 1.0 if stop_s is None else stop_s
    traj = full.window(start, stop)
    if len(traj) < 16:
        raise UsageError(f"window [{start}, {stop}) s of {path} holds {len(traj)} samples")
    f_drive = float(np.median(traj.drive_frequency_Hz))
    waveform = _tip_waveform(path, namespace, start, stop) if traj.sample_rate_Hz < 2.5 * f_drive else None
    rows = peak_table(traj, f_drive, others, waveform)
    result = {"log": str(path), "window_s": [float(traj.t_s[0]), float(traj.t_s[-1])],
              "samples": len(traj), "sample_rate_Hz": traj.sample_rate_Hz,
              "tip_from_waveform": waveform is not None, "drive_frequency_Hz": f_drive,
              "ripple_band_Hz": [100.0, 3000.0], "means": run_means(traj), "peaks": peaks_to_dict(rows),
              "table": format_peak_table(rows, f_drive)}
    return traj, result


def run(args: argparse.Namespace) -> int:
    from trum_ros.analysis.plots import write_run_plots

    traj, result = analyze(args.log, args.start, args.stop, args.peaks, args.namespace)
    if args.plots is not None:
        result["plots"] = [str(p) for p in write_run_plots(traj, result["drive_frequency_Hz"], args.plots)]
    if args.json:
        result.pop("table")
        print(json.dumps(result, indent=2))
        return 0
    m = result["means"]
    w = result["window_s"]
    efficiency = "-" if m["efficiency"] is None else f"{100 * m['efficiency']:.2f} %"
    print(f"{args.log}: window {w[0] * 1e3:.2f}-{w[1] * 1e3:.2f} ms, {result['samples']} samples at "
          f"{result['sample_rate_Hz'] / 1e3:.1f} kHz, drive {result['drive_frequency_Hz'] / 1e3:.2f} kHz")
    print(f"mean speed {m['omega_z_rad_s']:.3f} rad/s ({m['speed_rpm']:.1f} rpm), torque "
          f"{m['motor_torque_Nm'] * 1e3:.4f} mN·m, P_in {m['input_power_W']:.4f} W, "
          f"P_out {m['output_power_W']:.5f} W, efficiency {efficiency}, stator amplitude "
          f"{m['stator_amplitude_m'] * 1e9:.1f} nm")
    print(result["table"])
    if args.plots is not None:
        print(f"wrote {len(result['plots'])} figures to {args.plots}")
    return 0
