"""`trum sim`: the ROS 2 sim node (what ``ros2 run trum_ros sim`` runs); alone, the recorded 10 s demo.

`trum simulate` is the offline run of the model to a log, without ROS.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from trum_ros.cli.arguments import positive_float
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.model.runs import MODELS

if TYPE_CHECKING:
    from trum_ros.nodes.runtime import Shutdown
    from trum_ros.nodes.sim import SimNode

HELP = ("the ROS 2 sim node, what `ros2 run trum_ros sim` runs (alone: a recorded 10 s real-time demo; "
        "`trum simulate` is the offline run)")
#: What the node logs once it is up and waiting for commands.
READY = "idle at 0 V"
#: The test runs the node without the demo's 10 s, as fast as it goes, and stops it once it is up.
_BRIEFLY = dict(stop_on=READY, quick=("--no-demo", "--timing", "fast"))
EXAMPLES = (
    Example("trum sim", "demo profile, real time, recorded under runs/", **_BRIEFLY),
    Example("trum sim --no-demo --timing fast --record runs/fast.mcap", stop_on=READY),
    Example("ros2 run trum_ros sim --ros-args -p model:=resolved -p contact.nodes_per_tooth:=2", requires="ros2cli"),
    Example("ros2 topic pub --once /trum/cmd/drive std_msgs/msg/Float64MultiArray \"{data: [50, 50, 1.5708, 121000]}\"",
            requires="ros2cli"),
    Example("ros2 run trum_ros sim --timing fast --ros-args -p controller:=trum-pi -p \"servo_seeks:=[1.0, 10.0]\"",
            "a 26.4 kHz servo in the sim's own loop: PES on servo/samples, seeks' figures on servo/seeks, "
            "targets on servo/target",
            requires="ros2cli"),
)
EPILOG = render_epilog(EXAMPLES, "Runs until stopped (Ctrl-C or SIGTERM: a log is finished, exit status 0), "
                                 "or until the demo ends.")


def add_arguments(parser: argparse.ArgumentParser, *, demo_default: bool = True) -> None:
    parser.add_argument("--config", type=Path, default=None,
                        help="parameter YAML (default: the packaged hdd_pull_spring.yaml)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one physics parameter, e.g. --set spring.preload_N=1.5 (repeatable)")
    parser.add_argument("--model", choices=MODELS, default=None, help="averaged (default) or resolved")
    parser.add_argument("--timing", choices=("realtime", "fast", "lockstep"), default=None,
                        help="pacing (default realtime)")
    recording = parser.add_mutually_exclusive_group()
    recording.add_argument("--record", default=None, metavar="FILE.mcap",
                           help="log every topic the node publishes and the commands to this file (the demo "
                                "records to runs/sim_<UTC time>.mcap)")
    recording.add_argument("--no-record", action="store_true", help="do not record, not even the demo")
    parser.add_argument("--record-samples", action="store_true",
                        help="the log also holds every model sample (~134 MB per simulated second; "
                             "the sim no longer keeps real time)")
    parser.add_argument("--publish-rate", type=positive_float, default=None, metavar="HZ",
                        help="rate of pose, twist, joint state and arm tip (default 1000)")
    parser.add_argument("--namespace", default="trum", help="node namespace (default trum)")
    parser.add_argument("--demo", action=argparse.BooleanOptionalAction, default=demo_default,
                        help="play the built-in 10 s drive profile and exit "
                             f"(default: {'on' if demo_default else 'off'})")
    parser.add_argument("--status", action=argparse.BooleanOptionalAction, default=None,
                        help="live status line on stderr (default: on with --demo)")


def _status_text(status: dict, timing: str) -> str:
    """Sim time, real-time factor, speed; the tip's vibration (RMS about the mean) apart from
    its static deviation (the mean: in z the rotor's lift on the wave)."""
    rpm = status["omega_z_rad_s"] * 60.0 / (2.0 * 3.141592653589793)
    tip = " / ".join(f"{1e9 * v:.3g}" for v in status["tip_rms_m"])
    text = (f"t {status['t_s']:8.3f} s | RTF {status['rtf']:5.3f} | omega_z {status['omega_z_rad_s']:8.2f} rad/s "
            f"({rpm:6.0f} rpm) | tip vibration RMS x/y/z {tip} nm | static z {1e9 * status['tip_mean_m'][2]:.4g} nm")
    if timing == "realtime" and 0 < status["rtf"] < 0.95:
        text += " | BEHIND REAL TIME"
    if status["paused"]:
        text += " | paused"
    if status["diverged"]:
        text += " | MODEL STOPPED"
    return text


def run(args: argparse.Namespace, ros_args: list[str] | None = None) -> int:
    from trum_ros.nodes.parameters import override_parameters
    from trum_ros.nodes.runtime import ros_session
    from trum_ros.nodes.sim import SimNode, parameter_overrides

    record = None if args.no_record else args.record
    if record is None and args.demo and not args.no_record:
        record = f"runs/sim_{time.strftime('%Y%m%d_%H%M%S', time.gmtime())}.mcap"
    overrides = parameter_overrides(
        {"config": str(args.config) if args.config else None, "model": args.model, "timing": args.timing,
         "record": record, "record_samples": args.record_samples or None, "publish_rate_Hz": args.publish_rate},
        override_parameters(args.overrides))
    show_status = args.demo if args.status is None else args.status
    with ros_session(ros_args) as shutdown:
        node = SimNode(namespace=args.namespace, parameter_overrides=overrides, start=False)
        try:
            _spin(node, args, show_status, shutdown)
        finally:
            node.destroy_node()
    return 0


def _spin(node: SimNode, args: argparse.Namespace, show_status: bool, shutdown: Shutdown) -> None:
    """Run ``node`` (and the demo's driver) until stopped or the demo ends; close the node
    (the log is finished) and print the demo's summary."""
    from trum_ros.nodes.demo import DemoDriver, demo_profile
    from trum_ros.nodes.runtime import fast_executor

    executor = fast_executor()
    executor.add_node(node)
    driver = None
    if args.demo:
        driver = DemoDriver(node.motion,
                            profile=demo_profile(node.params.drive), namespace=args.namespace)
        executor.add_node(driver)
    started = time.perf_counter()
    node.start()
    tty = sys.stderr.isatty()
    last_print = 0.0
    try:
        while shutdown.running() and not (driver is not None and driver.done):
            executor.spin_once(timeout_sec=0.05)
            now = time.perf_counter()
            if show_status and now - last_print >= (0.25 if tty else 1.0):
                last_print = now
                text = _status_text(node.status(), node.timing)
                sys.stderr.write(f"\r{text}\033[K" if tty else text + "\n")
                sys.stderr.flush()
    finally:
        status = node.status()
        sim_s = node.stepper.t_s
        node.close()
        if show_status and tty:
            sys.stderr.write("\n")
        if driver is not None:
            _print_summary(driver, node, sim_s, time.perf_counter() - started, status)
            executor.remove_node(driver)
            driver.destroy_node()
        executor.remove_node(node)


def _print_summary(driver, node, sim_s: float, wall_s: float, status: dict) -> None:
    finished = "done" if driver.done else "interrupted"
    print(f"demo {finished}: {sim_s:.3f} s of sim time in {wall_s:.1f} s wall "
          f"(mean real-time factor {sim_s / wall_s:.3g}, {status['overruns']} overruns, "
          f"{status['rejected']} rejected commands; model {node.model})")
    width = max((len(label) for label, _ in driver.speeds), default=0)
    for label, omega in driver.speeds:
        print(f"  {label:<{width}} omega_z at its end {omega:9.2f} rad/s ({omega * 30 / 3.141592653589793:7.0f} rpm)")
    if node.record_path is not None:
        size = node.record_path.stat().st_size / 1e6 if node.record_path.exists() else 0.0
        print(f"log: {node.record_path} ({size:.1f} MB, {size / sim_s if sim_s > 0 else 0.0:.2f} MB per simulated s; "
              f"every published topic{', every model sample' if node.settings.record_samples else ''}: "
              "rosbags, `ros2 bag info`, `trum replay`)")
