"""`trum servo`: the HDD track-seek / track-following servo on the virtual TRUM."""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from trum_ros.cli import servo_frf
from trum_ros.cli.arguments import float_list, nonnegative_float, nonnegative_int, positive_float, revolutions
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.model.parameter import ParameterError
from trum_ros.servo.controller import ServoParams
from trum_ros.servo.benchmark_run import MODELS, PLANTS
from trum_ros.servo.disturbances import SOURCES
from trum_ros.servo.loop import BENCHMARK_SEEKS, SCRIPT_TIMING, TIMINGS
from trum_ros.servo.plugins import BUILTINS
from trum_ros.servo.sensed_loop import format_summary
from trum_ros.servo.vcm_plant import VcmParams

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
    "the NSS benchmark: the controller sees only the sensed PES, under the benchmark's disturbances:",
    Example("trum servo --plant vcm-nss --revolutions 1000 --json", "nss-pid on the benchmark's VCM",
            replace={"--revolutions": "3"}),
    Example("trum servo --plant vcm-nss --vcm-set variant=3 --vcm-set loop_gain=0.9 --out runs/nss.mcap",
            "a perturbed VCM of the benchmark", quick=("--revolutions", "3")),
    Example("trum servo --plant trum --seeks 10 --revolutions 20", "the PTOS seek on the TRUM, disturbed",
            replace={"--revolutions": "2"}),
    Example("trum servo --plant trum --controller trum-pi --revolutions 20",
            "an LTI controller on the TRUM: the compiled loop", replace={"--revolutions": "2"}),
    Example("trum servo --plant trum --model resolved --seeks 1,10 --revolutions 2 \\\n"
            "    --set solver.steps_per_period=144 --set contact.nodes_per_tooth=2",
            "the same loop on the resolved model, converged (≈ 40 s)",
            quick=("--set", "solver.steps_per_period=36", "--set", "contact.nodes_per_tooth=1",
                   "--set", "contact.nodes_radial=1")),
    Example("trum servo --plant trum --seeks 10 --disturbance-gain rro=0,noise=2 --seed 7",
            "no runout, twice the sensor noise", quick=("--revolutions", "2")),
    Example("trum servo --plant vcm-nss --controller nss-pid --disturbances none", "the loop undisturbed",
            quick=("--revolutions", "3")),
    Example("trum servo --plant vcm-nss --variants runs/vcm_variants --revolutions 100 --workers 2",
            "nss-pid across the benchmark's 30 VCM plants: mean and worst", replace={"--revolutions": "2"}),
    Example("trum servo --plant trum --seeks 10 --variants runs/trum_mc --samples 16 --revolutions 20 --workers 0",
            "the PTOS across drawn TRUM imperfections", replace={"--samples": "1", "--revolutions": "2"}),
    "against a sim started on its own (in lockstep, one servo period per command):",
    Example("ros2 run trum_ros sim --timing lockstep --ros-args -p control_period_s:=4e-05 -p publish_rate_Hz:=25000.0",
            requires="ros2cli"),
    Example("ros2 run trum_ros servo --seeks 10,100 --revolutions 2", requires="ros2cli"),
    "against a sim paced to the wall clock, with the realtime servo's 2 ms periods:",
    Example("ros2 run trum_ros sim --no-demo --ros-args -p control_period_s:=0.002 -p publish_rate_Hz:=500.0",
            requires="ros2cli"),
    Example("ros2 run trum_ros servo --timing realtime --seeks 10,100", requires="ros2cli"),
    "the plant's frequency response (`trum servo frf --help`):",
    *servo_frf.EXAMPLES,
)
EPILOG = render_epilog(EXAMPLES)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="servo_command", metavar="frf", help=f"frf: {servo_frf.HELP}")
    frf = sub.add_parser("frf", help=servo_frf.HELP, description=servo_frf.HELP, epilog=servo_frf.EPILOG,
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    servo_frf.add_arguments(frf)
    frf.set_defaults(handler=servo_frf.run)
    parser.add_argument("--config", type=Path, default=None,
                        help="motor parameter YAML (default: the packaged hdd_pull_spring.yaml)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one motor parameter (repeatable)")
    parser.add_argument("--servo-set", dest="servo_overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one servo parameter, e.g. --servo-set track_pitch_m=1e-7 "
                             f"(keys: {', '.join(f.name for f in dataclasses.fields(ServoParams))})")
    parser.add_argument("--seeks", type=float_list, default=None, metavar="N,N,...",
                        help="successive seek lengths in tracks (default 1,10,100,1000; with --plant vcm-nss "
                             "none: track following only)")
    parser.add_argument("--dwell", type=nonnegative_float, default=None, metavar="S",
                        help="time on each target before the next seek (default 5 ms in lockstep, 120 ms in "
                             "realtime; doubled for ≥ 1000 tracks)")
    parser.add_argument("--revolutions", type=revolutions, default=None, metavar="N",
                        help="spindle revolutions of track following at the end (default 3, with --plant 100; "
                             "the NSS benchmark evaluates 1000; 0: none)")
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
    sensed = parser.add_argument_group(
        "sensed benchmark loop (the controller sees only the sensed PES; in-process; NSS benchmark timing: "
        "220 sectors at 7200 rpm, 254 nm tracks)")
    sensed.add_argument("--plant", choices=PLANTS, default=None,
                        help="run the sensed loop on the TRUM model or on the NSS benchmark's VCM")
    sensed.add_argument("--model", choices=MODELS, default="averaged",
                        help="--plant trum: the averaged model (default) or the resolved one, its check (each "
                             "sample through Python, ≈ 800× slower than real time: a 37 ms script takes ≈ 30 s)")
    sensed.add_argument("--controller", default=None, metavar="NAME|MODULE:ATTR",
                        help=f"built-in ({', '.join(BUILTINS)}; default ptos on trum, nss-pid on vcm-nss), "
                             "a name in the trum_ros.controllers entry-point group, or an importable controller, "
                             "LTI system or factory; LTI controllers run in the compiled loop")
    sensed.add_argument("--disturbances", choices=("nss", "none"), default="nss",
                        help="the NSS benchmark's runout, flutter, sensor noise and force disturbance (default), "
                             "or none")
    sensed.add_argument("--disturbance-gain", type=_gains, default={}, metavar="SRC=G,...",
                        help=f"gain per source ({', '.join(SOURCES)}), e.g. rro=1,flutter=1,noise=1,force=1")
    sensed.add_argument("--seed", type=int, default=1, help="seed of the disturbances (default 1)")
    sensed.add_argument("--track-pitch", type=positive_float, default=None, metavar="M",
                        help="track pitch of the PES (default the benchmark's 254 nm)")
    sensed.add_argument("--variants", type=Path, default=None, metavar="DIR",
                        help="run the controller across the plant's variants (vcm-nss: the benchmark's 10 "
                             "resonance variants × 3 loop gains; trum: --samples Monte Carlo draws of the "
                             "assembly imperfections); mean and worst in DIR/variants.json, .csv, .png")
    sensed.add_argument("--samples", type=nonnegative_int, default=8, metavar="N",
                        help="--variants on trum: Monte Carlo draws (default 8)")
    sensed.add_argument("--draw-seed", type=nonnegative_int, default=0,
                        help="--variants on trum: seed of the draws (default 0; the disturbances keep --seed)")
    sensed.add_argument("--workers", type=nonnegative_int, default=None, metavar="N",
                        help="--variants: LocalCluster worker processes (default: CPU count; 0: in process)")
    sensed.add_argument("--vcm-set", dest="vcm_overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="VCM parameter, e.g. variant=3 or loop_gain=1.1 (keys: "
                             f"{', '.join(f.name for f in dataclasses.fields(VcmParams))})")


def _gains(text: str) -> dict[str, float]:
    gains = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        if not sep or key.strip() not in SOURCES:
            raise argparse.ArgumentTypeError(f"{item!r}: SOURCE=GAIN with SOURCE one of {', '.join(SOURCES)}")
        try:
            gains[key.strip()] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{item!r}: the gain must be a number") from None
    return gains


def dataclass_overrides(cls: type, defaults: dict, texts: list[str], option: str) -> Any:
    """``cls`` from ``defaults`` (a mapping) with the ``KEY=VALUE`` texts of ``option`` over them."""
    import yaml

    fields = {f.name: f for f in dataclasses.fields(cls)}
    values = dict(defaults)
    for text in texts:
        key, sep, raw = text.partition("=")
        if not sep or key not in fields:
            raise ParameterError(f"{option} {text!r}: key must be one of {', '.join(sorted(fields))}")
        value = yaml.safe_load(raw)
        if isinstance(values.get(key), float) and not isinstance(value, bool):
            # 1000 is a float where the parameter is one (ROS parameters are typed), and so is
            # 1e8 (a string to YAML 1.1, which wants 1.0e8)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"{option} {text!r}: {key} must be a number") from None
        values[key] = value
    return cls(**values)


def servo_params(args: argparse.Namespace, arm_length_m: float) -> ServoParams:
    """Servo parameters from the defaults (the sensed loop's with ``--plant``), the motor's
    arm length and ``--servo-set``."""
    from trum_ros.servo.loop import default_servo_params
    from trum_ros.servo.plugins import sensed_servo_params

    defaults = sensed_servo_params() if getattr(args, "plant", None) else default_servo_params(args.timing)
    return dataclass_overrides(ServoParams, {**dataclasses.asdict(defaults), "arm_length_m": arm_length_m},
                               args.servo_overrides, "--servo-set")


def _print(metrics: dict, as_json: bool) -> None:
    from trum_ros.servo.metrics import format_metrics

    print(json.dumps(metrics, indent=2) if as_json else format_metrics(metrics))


def run(args: argparse.Namespace, ros_args: list[str] | None = None) -> int:
    from trum_ros.model.params import load_params

    from trum_ros.servo.loop import SERVO_MOTOR_OVERRIDES

    # the arm between the HDD's crash stops, in-process and in a sim node alike
    args.overrides = [*SERVO_MOTOR_OVERRIDES, *args.overrides]
    params = load_params(args.config, args.overrides)
    sp = servo_params(args, params.rotor.arm_length_m)
    if args.dwell is None:
        args.dwell = SCRIPT_TIMING[args.timing]["dwell_s"]
    if args.seeks is None:
        args.seeks = [] if args.plant == "vcm-nss" else list(BENCHMARK_SEEKS)
    if args.plant is not None:
        if args.with_sim or args.report is not None or args.timing != "lockstep":
            raise ParameterError("--plant runs the sensed loop in-process: no --with-sim, --report or --timing")
        return _run_sensed(args, params, sp)
    if args.revolutions is None:
        args.revolutions = 3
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


def _sensed_setup(args, params, sp: ServoParams):
    """The :class:`~trum_ros.servo.benchmark_run.BenchmarkSetup` of the sensed-loop options."""
    from trum_ros.servo.benchmark_run import BenchmarkSetup
    from trum_ros.servo.disturbances import NssDisturbanceParams
    from trum_ros.servo.sectors import SectorTiming

    timing = SectorTiming(**({} if args.track_pitch is None else {"track_pitch_m": args.track_pitch}))
    revolutions = 100 if args.revolutions is None else args.revolutions
    if revolutions < 2:
        raise ParameterError("--plant needs --revolutions of 2 or more (the RPE is a mean over revolutions)")
    setup = BenchmarkSetup(
        plant=args.plant, model=args.model, controller=args.controller, disturbances=args.disturbances == "nss",
        timing=timing,
        disturbance_params=NssDisturbanceParams(**{f"{k}_gain": v for k, v in args.disturbance_gain.items()}),
        vcm=dataclass_overrides(VcmParams, dataclasses.asdict(VcmParams()), args.vcm_overrides, "--vcm-set"),
        servo_params=sp, motor=params,
        seeks=args.seeks, dwell_s=args.dwell,
        revolutions=revolutions, seed=args.seed)
    return setup


def _run_sensed(args, params, sp: ServoParams) -> int:
    from trum_ros.servo.benchmark_run import run_benchmark

    started = time.perf_counter()
    setup = _sensed_setup(args, params, sp)
    if args.variants is not None:
        return _run_variants(args, setup)
    result = run_benchmark(setup)
    if args.out is not None:
        from trum_ros.servo.log import write_servo_log
        write_servo_log(args.out, result.record.log_arrays(), result.summary, "/" + args.namespace.strip("/"),
                        {"plant": args.plant, "controller": args.controller or "default",
                         "disturbances": args.disturbances, "seed": str(args.seed)})
    if args.json:
        print(json.dumps(result.summary, indent=2, allow_nan=False))
        return 0
    print(format_summary(result.summary))
    plant = f"{args.plant}, {args.model} model" if args.plant == "trum" else args.plant
    print(f"{result.record.t_s[-1] * 1e3:.1f} ms simulated ({plant}, sensed PES, in-process) in "
          f"{time.perf_counter() - started:.1f} s wall")
    return 0


def _run_variants(args, setup) -> int:
    """``--variants DIR``: the controller across the plant's variants, DIR/variants.json,
    .csv and .png."""
    from trum_ros.analysis.report import json_safe, write_csv
    from trum_ros.analysis.sweep import make_runner
    from trum_ros.progress import ProgressLine
    from trum_ros.servo.variants import FIGURES, plot_variants, sweep_variants, trum_variants, vcm_variants

    variants = (vcm_variants(setup) if args.plant == "vcm-nss"
                else trum_variants(setup, args.samples, args.draw_seed))
    args.variants.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    with make_runner(args.workers) as runner:
        progress = None if args.json else ProgressLine(f"{args.plant} variants", unit_scale=1.0, unit="runs")
        result = sweep_variants(variants, runner, progress)
        where = runner.description
    controller = setup.controller or ("nss-pid" if args.plant == "vcm-nss" else "ptos")
    result.update(plant=args.plant, controller=controller, revolutions=setup.revolutions, seed=setup.seed,
                  seeks=list(setup.seeks), runner=where, wall_s=time.perf_counter() - started)
    (args.variants / "variants.json").write_text(json.dumps(json_safe(result), indent=2))
    write_csv(args.variants / "variants.csv", result["rows"])
    plot_variants(result, f"{controller} on {args.plant}: {len(variants)} variants, {setup.revolutions} revolutions",
                  args.variants / "variants.png")
    if args.json:
        print(json.dumps(json_safe(result["statistics"]), indent=2))
        return 0
    print(f"{controller} on {len(variants)} {args.plant} variants ({where}, {result['wall_s']:.1f} s), % of track:")
    for name in FIGURES:
        stats = result["statistics"][name]
        print(f"  {name.replace('_percent', ''):<12} mean {stats['mean']:8.3f}   worst {stats['worst']:8.3f}")
    print(f"wrote {args.variants}/variants.json, variants.csv, variants.png")
    return 0


#: The realtime sim's output samples: the servo reads one state a period, and the arm tip's
#: modes are below 25 kHz; the default 500 kHz (which resolves the drive's carrier) cost
#: 0.3 ms of each 2 ms period in rebuilt samples, a fifth of a seek's budget (an --set
#: of averaged.output_rate_Hz overrides it)
REALTIME_SIM_OUTPUT_RATE_HZ = 50e3


def start_sim_process(args: argparse.Namespace, sp: ServoParams) -> subprocess.Popen:
    """A realtime sim node in a process of its own (in this one, the two nodes' Python would
    share one interpreter lock and the servo would fall behind the states)."""
    from trum_ros.nodes.runtime import sim_process

    options = ["--no-record", "--timing", "realtime", "--namespace", args.namespace,
               "--publish-rate", repr(sp.sample_rate_Hz)]
    options += ["--config", str(args.config)] if args.config else []
    for text in [f"averaged.output_rate_Hz={REALTIME_SIM_OUTPUT_RATE_HZ!r}", *args.overrides]:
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
