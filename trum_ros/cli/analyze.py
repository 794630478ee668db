"""`trum analyze`: spectral peak tables, drive line, mean speed, power and efficiency of a log
(of `trum simulate`, the sim node, the record node or `ros2 bag record`: whatever topics it holds)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from trum_ros.analysis.log_analysis import DEFAULT_START_S, NothingToAnalyse, analyze_record
from trum_ros.analysis.peaks import CHANNEL_BY_NAME
from trum_ros.analysis.report import json_safe
from trum_ros.cli.arguments import UsageError, existing_file, nonnegative_float, nonnegative_int, positive_float
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.cli.simulate import CASE1_RUN
from trum_ros.io.published_log import LogContentError, LogRecord, read_log_record

HELP = ("spectral peak tables (thesis Tables 6.2-6.5), drive line, speed, power and efficiency of an MCAP log "
        "(any subset of the run's topics)")
EXAMPLES = (
    CASE1_RUN,
    Example("trum analyze runs/case1.mcap --start 0.005 --plots runs/case1_plots", needs=(CASE1_RUN,)),
    Example("trum analyze runs/case1.mcap --json > runs/case1_peaks.json", needs=(CASE1_RUN,)),
    "a log of some of the sim node's topics (the record node's, the sim's own, ros2 bag record's)",
    Example("ros2 bag record -s mcap -o runs/bag /trum/rotor/pose /trum/joint_states /trum/arm_tip/waveform",
            requires="ros2cli"),
    Example("trum analyze runs/bag/bag_0.mcap --drive-frequency 121e3", requires="ros2cli"),
)
EPILOG = render_epilog(EXAMPLES, (
    "\nWhat the log lacks is named, one line each, on stderr (and under 'missing' in --json): the rotor's\n"
    "channels need NS/rotor/pose (θz NS/joint_states), the arm tip NS/arm_tip/vibration or\n"
    "NS/arm_tip/waveform, the means NS/rotor/twist or NS/joint_states, NS/electrical and NS/stator/modal\n"
    "(NS/samples holds them all). A topic sampled at fs shows lines up to fs/2 only: the drive line\n"
    "(~121 kHz) needs the waveform or NS/samples. See docs/analysis.md."))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", type=existing_file, metavar="LOG.mcap",
                        help="log written by `trum simulate`, the sim node, the record node or `ros2 bag record`")
    parser.add_argument("--start", type=nonnegative_float, default=None, metavar="SECONDS",
                        help=f"start of the analysed window (default {DEFAULT_START_S * 1e3:g} ms after the first "
                             "sample, at most half the record)")
    parser.add_argument("--stop", type=nonnegative_float, default=None, metavar="SECONDS", help="end of the window (default: end)")
    parser.add_argument("--peaks", type=nonnegative_int, default=4, metavar="N", help="other peaks listed per channel (default 4)")
    parser.add_argument("--namespace", default=None,
                        help="topic namespace (default /trum, else the only one the log has)")
    parser.add_argument("--drive-frequency", type=positive_float, default=None, metavar="HZ",
                        help="drive frequency (default: from the log's electrical, samples or cmd/drive topic)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    parser.add_argument("--plots", type=Path, default=None, metavar="DIR", help="write PNG figures into DIR")


def analyze(path: Path, start_s: float | None = None, stop_s: float | None = None, others: int = 4,
            namespace: str | None = None, drive_frequency_Hz: float | None = None) -> tuple[LogRecord, dict, dict]:
    """Read a log and return what it holds, the analysis as a JSON-ready dict (see
    :func:`~trum_ros.analysis.log_analysis.analyze_record`) and each channel's samples.

    Raises
    ------
    UsageError
        The file is no MCAP log, holds nothing to analyse, or its namespace is ambiguous.
    """
    from mcap.exceptions import McapError

    try:
        record = read_log_record(path, namespace)
        result, sampled = analyze_record(record, start_s, stop_s, others, drive_frequency_Hz)
    except McapError as exc:
        raise UsageError(f"{path} is not a readable MCAP log ({exc})") from None
    except (LogContentError, NothingToAnalyse) as exc:
        raise UsageError(str(exc)) from None
    return record, result, sampled


def _plots(record: LogRecord, result: dict, sampled: dict, out_dir: Path) -> list[Path]:
    """The run's figures: all of them when the log holds every trajectory field, else the
    channels' (their time signal and spectrum)."""
    from trum_ros.analysis.plots import plot_signal, write_run_plots

    f_drive = result["drive_frequency_Hz"]
    traj = record.trajectory() if f_drive is not None else None
    if traj is not None:
        traj = traj.window(result["window_s"][0], result["window_s"][1] + 1e-12)
        if len(traj) >= 16:
            return write_run_plots(traj, f_drive, out_dir)
    result["notes"].append("plots: the X-Y and speed figures need every topic of `trum simulate`; "
                           "the channels' figures only")
    return [plot_signal(CHANNEL_BY_NAME[name], float(data.series.t_s[0]), data.columns[CHANNEL_BY_NAME[name].column],
                        data.sample_rate_Hz, f_drive, out_dir / f"{name}.png") for name, data in sampled.items()]


def _value(value: float | None, scale: float, form: str, unit: str) -> str:
    return "-" if value is None else f"{value * scale:{form}}{unit}"


def run(args: argparse.Namespace) -> int:
    record, result, sampled = analyze(args.log, args.start, args.stop, args.peaks, args.namespace,
                                      args.drive_frequency)
    if args.plots is not None:
        result["plots"] = [str(p) for p in _plots(record, result, sampled, args.plots)]
    for line in result["missing"] + result["notes"]:
        print(line, file=sys.stderr)
    if args.json:
        result.pop("table")
        print(json.dumps(json_safe(result), indent=2, allow_nan=False))
        return 0
    m = result["means"]
    w = result["window_s"]
    f_drive = result["drive_frequency_Hz"]
    rate = result["sample_rate_Hz"]
    print(f"{args.log}: window {w[0] * 1e3:.2f}-{w[1] * 1e3:.2f} ms, {result['samples']} samples at "
          f"{_value(rate, 1e-3, '.1f', ' kHz')}, drive {_value(f_drive, 1e-3, '.2f', ' kHz')}")
    rpm = "" if m["speed_rpm"] is None else f" ({m['speed_rpm']:.1f} rpm)"
    print(f"mean speed {_value(m['omega_z_rad_s'], 1, '.3f', ' rad/s')}{rpm}, "
          f"torque {_value(m['motor_torque_Nm'], 1e3, '.4f', ' mN·m')}, "
          f"P_in {_value(m['input_power_W'], 1, '.4f', ' W')}, P_out {_value(m['output_power_W'], 1, '.5f', ' W')}, "
          f"efficiency {_value(m['efficiency'], 100, '.2f', ' %')}, "
          f"stator amplitude {_value(m['stator_amplitude_m'], 1e9, '.1f', ' nm')}")
    if result["table"]:
        print(result["table"])
        print("RMS about the mean: " + ", ".join(f"{name} {value:.4g} {result['peaks'][name]['unit']}"
                                                 for name, value in result["rms"].items()))
    if args.plots is not None:
        print(f"wrote {len(result['plots'])} figures to {args.plots}")
    return 0
