"""`trum servo`: the HDD track-seek / track-following servo on the virtual TRUM."""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import time
from pathlib import Path

from trum_ros.cli.arguments import nonnegative_float, revolutions
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.model.parameter import ParameterError
from trum_ros.servo.controller import ServoParams
from trum_ros.servo.loop import BENCHMARK_SEEKS, SCRIPT_TIMING, TIMINGS

HELP = "closed-loop HDD servo: scripted seeks and track following, with metrics (in-process or as a ROS 2 node)"
#: The test's short scripts: one or two seeks, the two revolutions track following needs.
_ONE_SEEK = {"--seeks": "10"}
_SHORT = ("--seeks", "10", "--revolutions", "2")
EXAMPLES = (
    Example("trum servo --in-process --seeks 1,10,100,1000 --revolutions 3 --out runs/servo.mcap",
            replace={"--seeks": "1,10", "--revolutions": "2"}),
    Example("trum servo --with-sim --seeks 10,100 --revolutions 2", "servo and sim nodes, lockstep", replace=_ONE_SEEK),
    Example("trum servo --in-process --servo-set drive_mode=phase", "drive by the phase difference", quick=_SHORT),
    Example("trum servo --with-sim --timing realtime --seeks 10,100", "both paced to the wall clock, 500 Hz",
            replace=_ONE_SEEK, quick=("--revolutions", "2")),
    Example("trum servo --in-process --timing realtime --seeks 10,100", "what realtime should give, offline",
            replace=_ONE_SEEK, quick=("--revolutions", "2")),
    Example("trum servo --report docs", "docs/servo_report.md and plots", quick=_SHORT),
    "against a sim started on its own (in lockstep, one servo period per command):",
    Example("ros2 run trum_ros sim --timing lockstep --ros-args -p control_period_s:=4e-05 -p publish_rate_Hz:=25000.0",
            requires="ros2cli"),
    Example("ros2 run trum_ros servo --seeks 10,100 --revolutions 2", requires="ros2cli"),
    "against a sim paced to the wall clock, with the realtime servo's 2 ms periods:",
    Example("ros2 run trum_ros sim --no-demo --ros-args -p control_period_s:=0.002 -p publish_rate_Hz:=500.0",
            requires="ros2cli"),
    Example("ros2 run trum_ros servo --timing realtime --seeks 10,100", requires="ros2cli"),
)
EPILOG = render_epilog(EXAMPLES)


def _floats(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of numbers") from None
    if not values:
        raise argparse.ArgumentTypeError(f"{text!r} holds no number")
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, default=None,
                        help="motor parameter YAML (default: the packaged hdd_pull_spring.yaml)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one motor parameter (repeatable)")
    parser.add_argument("--servo-set", dest="servo_overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one servo parameter, e.g. --servo-set track_pitch_m=1e-7 "
                             f"(keys: {', '.join(f.name for f in dataclasses.fields(ServoParams))})")
    parser.add_argument("--seeks", type=_floats, default=list(BENCHMARK_SEEKS), metavar="N,N,...",
                        help="successive seek lengths in tracks (default 1,10,100,1000)")
    parser.add_argument("--dwell", type=nonnegative_float, default=None, metavar="S",
                        help="time on each target before the next seek (default 5 ms in lockstep, 120 ms in "
                             "realtime; doubled for ≥ 1000 tracks)")
    parser.add_argument("--revolutions", type=revolutions, default=3, metavar="N",
                        help="spindle revolutions of track following at the end (default 3; 0: none)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--in-process", action="store_true",
                       help="run the controller in-process with the averaged model (no ROS), with the "
                            "sim node's timing of --timing")
    where.add_argument("--with-sim", action="store_true",
                       help="start a sim node of the same timing beside the servo node (realtime: in a "
                            "process of its own; default: a sim must be running)")
    where.add_argument("--report", type=Path, default=None, metavar="DIR",
                       help="in-process runs of both springs with and without imperfections: "
                            "DIR/servo_report.md and PNG plots")
    parser.add_argument("--timing", choices=TIMINGS, default="lockstep",
                        help="lockstep (default: deterministic, 25 kHz, the sim must be in lockstep too) or "
                             "realtime (the sim paced to the wall clock; 500 Hz, the servo gains of "
                             "REALTIME_GAINS)")
    parser.add_argument("--namespace", default="trum", help="node namespace (default trum)")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE.mcap",
                        help="write the PES (topic servo/pes) and the metrics to an MCAP log")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")


def servo_params(args: argparse.Namespace, arm_length_m: float) -> ServoParams:
    """Servo parameters from the defaults, the motor's arm length and ``--servo-set``."""
    import yaml

    from trum_ros.servo.loop import default_servo_params

    defaults = default_servo_params(args.timing)
    fields = {f.name for f in dataclasses.fields(ServoParams)}
    values: dict = {**dataclasses.asdict(defaults), "arm_length_m": arm_length_m}
    for text in args.servo_overrides:
        key, sep, raw = text.partition("=")
        if not sep or key not in fields:
            raise ParameterError(f"--servo-set {text!r}: key must be one of {', '.join(sorted(fields))}")
        value = yaml.safe_load(raw)
        if isinstance(getattr(defaults, key), float) and not isinstance(value, bool):
            # 1000 is a float where the parameter is one (ROS parameters are typed), and so is
            # 1e8 (a string to YAML 1.1, which wants 1.0e8)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"--servo-set {text!r}: {key} must be a number") from None
        values[key] = value
    return ServoParams(**values)


def _print(metrics: dict, as_json: bool) -> None:
    from trum_ros.servo.metrics import format_metrics

    print(json.dumps(metrics, indent=2) if as_json else format_metrics(metrics))


def run(args: argparse.Namespace, ros_args: list[str] | None = None) -> int:
    from trum_ros.model.params import load_params

    params = load_params(args.config, args.overrides)
    sp = servo_params(args, params.rotor.arm_length_m)
    if args.dwell is None:
        args.dwell = SCRIPT_TIMING[args.timing]["dwell_s"]
    if args.report is not None:
        from trum_ros.servo.report import write_report
        path = write_report(args.report, sp, args.seeks, args.dwell, max(args.revolutions, 2))
        print(f"wrote {path}")
        return 0
    if args.in_process:
        return _run_in_process(args, params, sp)
    return _run_nodes(args, params, sp, ros_args)


def _run_in_process(args, params, sp: ServoParams) -> int:
    from trum_ros.model.averaged import AveragedStepper
    from trum_ros.servo.log import write_servo_log
    from trum_ros.servo.loop import DELAY_SAMPLES, evaluate, run_in_process, seek_script
    from trum_ros.servo.metrics import metrics_dict

    started = time.perf_counter()
    steps = seek_script(args.seeks, sp, args.dwell, args.revolutions, SCRIPT_TIMING[args.timing]["lead_s"])
    record = run_in_process(AveragedStepper(params), sp, steps, delay_samples=DELAY_SAMPLES[args.timing])
    metrics = metrics_dict(*evaluate(record, sp, args.revolutions))
    if args.out is not None:
        write_servo_log(args.out, record.arrays(), metrics, "/" + args.namespace.strip("/"),
                        {"config": str(args.config or "hdd_pull_spring.yaml (packaged)"),
                         "servo_params": json.dumps(dataclasses.asdict(sp))})
    _print(metrics, args.json)
    if not args.json:
        print(f"{record.t_s[-1] * 1e3:.1f} ms simulated (averaged model, in-process, {args.timing} timing) in "
              f"{time.perf_counter() - started:.1f} s wall" + (f"; log {args.out}" if args.out else ""))
    return 0


def start_sim_process(args: argparse.Namespace, sp: ServoParams) -> subprocess.Popen:
    """A realtime sim node in a process of its own (in this one, the two nodes' Python would
    share one interpreter lock and the servo would fall behind the states)."""
    from trum_ros.nodes.runtime import sim_process

    options = ["--no-record", "--timing", "realtime", "--namespace", args.namespace,
               "--publish-rate", repr(sp.sample_rate_Hz)]
    options += ["--config", str(args.config)] if args.config else []
    for text in args.overrides:
        options += ["--set", text]
    return sim_process(options + ["--ros-args", "-p", f"control_period_s:={sp.sample_period_s!r}"])


def _run_nodes(args, params, sp: ServoParams, ros_args: list[str] | None) -> int:
    from rclpy.parameter import Parameter

    from trum_ros.nodes.runtime import fast_executor, ros_session, stop_process
    from trum_ros.nodes.servo import ServoNode

    overrides = [Parameter(f.name, value=getattr(sp, f.name)) for f in dataclasses.fields(ServoParams)]
    overrides += [Parameter("timing", value=args.timing), Parameter("seeks", value=[float(s) for s in args.seeks]),
                  Parameter("dwell_s", value=float(args.dwell)),
                  Parameter("lead_s", value=SCRIPT_TIMING[args.timing]["lead_s"]),
                  Parameter("follow_revolutions", value=int(args.revolutions)),
                  Parameter("drive_frequency_Hz", value=float(params.drive.frequency_Hz)),
                  Parameter("record", value=str(args.out or ""))]
    nodes, sim_process, servo = [], None, None
    with ros_session(ros_args) as shutdown:
        executor = fast_executor()
        try:
            if args.with_sim and args.timing == "realtime":
                sim_process = start_sim_process(args, sp)
            elif args.with_sim:
                from trum_ros.nodes.parameters import override_parameters
                from trum_ros.nodes.sim import SimNode, parameter_overrides
                sim_params = parameter_overrides(
                    {"config": str(args.config) if args.config else None, "model": "averaged",
                     "timing": "lockstep", "control_period_s": sp.sample_period_s,
                     "publish_rate_Hz": sp.sample_rate_Hz},
                    override_parameters(args.overrides))
                nodes.append(SimNode(namespace=args.namespace, parameter_overrides=sim_params))
            servo = ServoNode(namespace=args.namespace, parameter_overrides=overrides)
            nodes.append(servo)
            for node in nodes:
                executor.add_node(node)
            started = time.perf_counter()
            while shutdown.running() and not servo.done:
                executor.spin_once(timeout_sec=0.05)
                if sim_process is not None and sim_process.poll() is not None:
                    raise SystemExit(f"trum servo: the sim process ended (exit code {sim_process.returncode})")
        finally:
            for node in nodes:
                if node in executor.get_nodes():
                    executor.remove_node(node)
                node.destroy_node()
            if sim_process is not None:
                stop_process(sim_process)
    if servo is None or not servo.done:  # stopped (the script's log is written only at its end)
        return 0
    if servo.failed:
        print(f"trum servo: {servo.failed}", file=sys.stderr)
        return 1
    _print(servo.metrics, args.json)
    if not args.json:
        span = servo.record.t_s[-1] - servo.record.t_s[0]
        print(f"{span * 1e3:.1f} ms of servo samples ({args.timing}) in "
              f"{time.perf_counter() - started:.1f} s wall" + (f"; log {args.out}" if args.out else ""))
    return 0
