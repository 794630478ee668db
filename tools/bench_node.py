#!/usr/bin/env python3
"""Benchmark of the ``sim`` node (a benchmark, not a test: it prints numbers).

1. realtime: ``trum sim --no-demo`` in a process of its own for ``--duration`` s (60 by
   default) driven at 50 V / 90° / 121 kHz; from its ``/diagnostics`` the mean and 1st
   percentile of the real-time factor and the step-time p99; the achieved publish rate of
   ``/trum/joint_states`` as received here; the sim process's CPU share of one core. With
   ``--record`` it records (every published topic, the batched ``arm_tip/waveform``
   included; ``--record-samples``: every model sample too) and prints the log's size per
   simulated second and the writer thread's CPU share.
2. demo (``--demo``): the ``trum sim`` demo itself (its 10 s profile, realtime, recording
   as ``--record``/``--record-samples`` say), its own summary line, and from its
   ``/diagnostics`` (10 Hz) the mean and 1st percentile of the real-time factor, the sim
   process's and the writer thread's CPU, the log size.
3. lockstep: control periods per second with this process as the controller (one
   ``cmd/drive``, wait for ``/clock``, repeat).
4. baseline, same run, same machine: the model stepped offline (no ROS) — periods per
   second, and the ratios of the node's figures to it; and its speed in 1 s windows (1st
   percentile and minimum against the median): how steadily the host runs a busy thread,
   beside which the node's 1st-percentile real-time factor is read.

Every run prints the host's load average before and after it (other work on the cores
shows in the real-time factor).

Example::

    tools/bench_node.py --duration 60 --model averaged
    tools/bench_node.py --demo --record --duration 30      # the demo and a 30 s recorded run
    tools/bench_node.py --duration 10 --model resolved --set contact.nodes_per_tooth=2
"""

from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 200))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

import numpy as np  # noqa: E402

from trum_ros.nodes.runtime import sim_process, stop_process  # noqa: E402
from trum_ros.model.api import DriveCommand  # noqa: E402

DRIVE = [50.0, 50.0, math.pi / 2, 121e3]


def start_sim(timing: str, model: str | None, overrides: list[str], record: str | None = None,
              record_samples: bool = False, demo: bool = False, **popen) -> subprocess.Popen:
    """``trum sim`` in a process of its own (no status line; the demo only with ``demo``)."""
    options = ["--timing", timing] + (["--model", model] if model else [])
    options += ["--record", record] if record else ["--no-record"]
    options += ["--record-samples"] if record_samples else []
    for text in overrides:
        options += ["--set", text]
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    popen = {"env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.PIPE, "text": True, **popen}
    if demo:
        return subprocess.Popen([sys.executable, "-m", "trum_ros.cli.ros_entry", "sim", "--demo", "--no-status",
                                 *options, "--ros-args", "-p", "diagnostics_rate_Hz:=10.0"], **popen)
    return sim_process(options, **popen)


def stop(proc: subprocess.Popen) -> None:
    """Stop the sim, giving a recording sim a minute to finish its log."""
    stop_process(proc, timeout_s=60.0)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (s)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def rss_MB(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


class Probe:
    """A node here: drives the sim, counts joint states, collects diagnostics and /clock."""

    def __init__(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import Float64MultiArray

        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node("bench_probe")
        self.Float64MultiArray = Float64MultiArray
        self.drive = self.node.create_publisher(Float64MultiArray, "/trum/cmd/drive", 100)
        self.joint_times: list[float] = []
        self.diagnostics: list[dict[str, str]] = []
        self.clock = 0
        self.node.create_subscription(JointState, "/trum/joint_states",
                                      lambda m: self.joint_times.append(time.perf_counter()), 1000)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diagnostics, 100)
        self.node.create_subscription(Clock, "/clock", self._on_clock, 100)

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.name.startswith("trum_ros sim"):
                self.diagnostics.append({kv.key: kv.value for kv in status.values})

    def _on_clock(self, msg) -> None:
        self.clock += 1

    def spin_for(self, seconds: float) -> None:
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            self.rclpy.spin_once(self.node, timeout_sec=0.01)

    def wait_matched(self, timeout_s: float = 120.0) -> None:
        end = time.perf_counter() + timeout_s
        while self.drive.get_subscription_count() == 0:
            if time.perf_counter() > end:
                raise SystemExit("the sim did not come up")
            self.spin_for(0.1)

    def publish_drive(self) -> None:
        self.drive.publish(self.Float64MultiArray(data=DRIVE))

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def offline_periods_per_s(model: str | None, overrides: list[str], seconds: float = 30.0) -> dict[str, float]:
    """Control periods of 1 ms per wall second of the stepper alone (no ROS), overall and
    in 1 s windows: their 1st percentile and minimum against their median are what the
    host gives a thread that is busy all the time (a steady drive is the same work every
    period), the baseline of the node's 1st-percentile real-time factor."""
    from trum_ros.model.params import load_params
    from trum_ros.model.runs import stepper_class

    stepper = stepper_class(model or "averaged")(load_params(None, overrides))
    stepper.set_drive(DriveCommand(*DRIVE))
    stepper.advance(1e-3)  # compile
    windows, start = [], time.perf_counter()
    while time.perf_counter() - start < seconds:
        count, window_start = 0, time.perf_counter()
        while time.perf_counter() - window_start < 1.0:
            stepper.advance(1e-3)
            count += 1
        windows.append(count / (time.perf_counter() - window_start))
    rates = np.array(windows)
    median = float(np.median(rates))
    return {"periods_per_s": float(rates.mean()), "window_p1": float(np.percentile(rates, 1)) / median,
            "window_min": float(rates.min()) / median, "windows": len(rates)}


def rtf_figures(diagnostics: list[dict[str, str]]) -> dict[str, float]:
    """Mean and 1st percentile of the real-time factor the sim reported."""
    rtf = np.array([float(d["real_time_factor"]) for d in diagnostics]) if diagnostics else np.zeros(1)
    return {"rtf_mean": float(rtf.mean()), "rtf_p1": float(np.percentile(rtf, 1)), "rtf_samples": len(rtf)}


def record_figures(diagnostics: list[dict[str, str]], log: Path | None, sim_s: float, wall_s: float) -> dict:
    """Log size per simulated second and the writer thread's CPU share, from the last diagnostics."""
    if log is None or not diagnostics or "record_cpu_s" not in diagnostics[-1]:
        return {}
    first, last = diagnostics[0], diagnostics[-1]
    size = log.stat().st_size / 1e6 if log.exists() else float("nan")
    return {"log_MB": size, "log_MB_per_sim_s": size / sim_s if sim_s > 0 else float("nan"),
            "writer_cpu_share": (float(last["record_cpu_s"]) - float(first["record_cpu_s"])) / wall_s,
            "record_messages": int(last["record_messages"]), "backlog_max": max(
                int(d["record_backlog"]) for d in diagnostics)}


def describe_record(record: dict) -> str:
    if not record:
        return ""
    return (f"; log {record['log_MB']:.1f} MB ({record['log_MB_per_sim_s']:.2f} MB per simulated s), writer "
            f"thread CPU {100 * record['writer_cpu_share']:.0f} % of one core, backlog max {record['backlog_max']}")


def bench_realtime(probe: Probe, args, folder: Path) -> dict[str, float]:
    log = folder / "realtime.mcap" if args.record else None
    sim = start_sim("realtime", args.model, args.overrides, record=str(log) if log else None,
                    record_samples=args.record_samples)
    try:
        probe.wait_matched()
        probe.publish_drive()
        probe.spin_for(2.0)  # settle in
        probe.joint_times.clear()
        probe.diagnostics.clear()
        cpu0, wall0 = cpu_seconds(sim.pid), time.perf_counter()
        probe.spin_for(args.duration)
        wall = time.perf_counter() - wall0
        cpu = (cpu_seconds(sim.pid) - cpu0) / wall
        rss = rss_MB(sim.pid)
    finally:
        stop(sim)
    diagnostics = probe.diagnostics
    p99 = max((float(d["step_time_p99_ms"]) for d in diagnostics), default=float("nan"))
    times = np.array(probe.joint_times)
    rate = (len(times) - 1) / (times[-1] - times[0]) if len(times) > 1 else 0.0
    sim_s = float(diagnostics[-1]["sim_time_s"]) if diagnostics else 0.0
    return {**rtf_figures(diagnostics), "publish_rate_Hz": rate, "step_p99_ms": p99, "cpu_share": cpu,
            "rss_MB": rss, "overruns": float(diagnostics[-1]["overruns"]) if diagnostics else float("nan"),
            "record": record_figures(diagnostics, log, sim_s, wall)}


def bench_demo(probe: Probe, args, folder: Path) -> dict:
    """The ``trum sim`` demo, recording as asked: its summary line, RTF from /diagnostics, CPU."""
    log = folder / "demo.mcap" if args.record else None
    probe.diagnostics.clear()
    sim = start_sim("realtime", args.model, args.overrides, record=str(log) if log else None,
                    record_samples=args.record_samples, demo=True, stdout=subprocess.PIPE)
    cpu, wall0 = 0.0, time.perf_counter()
    while sim.poll() is None:
        probe.spin_for(0.1)
        try:
            cpu = cpu_seconds(sim.pid)
        except OSError:  # (exited meanwhile)
            break
    wall = time.perf_counter() - wall0
    out = sim.stdout.read()
    summary = next((line for line in out.splitlines() if line.startswith("demo ")), f"no summary: {out[-500:]}")
    logline = next((line.strip() for line in out.splitlines() if line.startswith("log:")), "")
    running = [d for d in probe.diagnostics if float(d.get("sim_time_s", 0)) > 0.1]  # the demo's run
    match = re.search(r"([0-9.]+) s of sim time in ([0-9.]+) s wall", summary)
    sim_s, demo_wall = (float(match[1]), float(match[2])) if match else (float("nan"), float("nan"))
    return {"summary": summary, "logline": logline, **rtf_figures(running),
            "cpu_share": cpu / demo_wall if match else float("nan"), "process_wall_s": wall,
            "record": record_figures(running, log, sim_s, demo_wall)}


def bench_lockstep(probe: Probe, args) -> float:
    sim = start_sim("lockstep", args.model, args.overrides)
    try:
        probe.wait_matched()
        probe.spin_for(1.0)
        count, start = 0, time.perf_counter()
        while time.perf_counter() - start < args.lockstep_duration:
            seen = probe.clock
            probe.publish_drive()
            while probe.clock == seen:
                probe.rclpy.spin_once(probe.node, timeout_sec=1.0)
            count += 1
        return count / (time.perf_counter() - start)
    finally:
        stop(sim)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=60.0, help="realtime run, s (default 60)")
    parser.add_argument("--lockstep-duration", type=float, default=10.0, help="lockstep run, s (default 10)")
    parser.add_argument("--model", default=None, help="averaged (default) or resolved")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--record", action="store_true", help="the realtime run and the demo record")
    parser.add_argument("--record-samples", action="store_true", help="... every model sample too")
    parser.add_argument("--demo", action="store_true", help="also run the trum sim demo")
    parser.add_argument("--no-lockstep", dest="lockstep", action="store_false", help="skip the lockstep run")
    parser.add_argument("--baseline-seconds", type=float, default=30.0, metavar="S",
                        help="offline stepper baseline, s (default 30)")
    args = parser.parse_args()
    args.record = args.record or args.record_samples
    load = [f"{os.getloadavg()[0]:.1f}"]
    baseline = offline_periods_per_s(args.model, args.overrides, args.baseline_seconds)
    offline = baseline["periods_per_s"]
    probe = Probe()
    folder = Path(tempfile.mkdtemp(prefix="trum_bench_"))
    try:
        demo = bench_demo(probe, args, folder) if args.demo else None
        load.append(f"{os.getloadavg()[0]:.1f}")
        rt = bench_realtime(probe, args, folder) if args.duration > 0 else None
        load.append(f"{os.getloadavg()[0]:.1f}")
        lockstep = bench_lockstep(probe, args) if args.lockstep else None
    finally:
        probe.close()
        for path in folder.iterdir():
            path.unlink()
        folder.rmdir()
    recording = ("recording" + (" with every model sample" if args.record_samples else "")) if args.record \
        else "not recording"
    print(f"model {args.model or 'default'} {' '.join(args.overrides)}; {recording}; host {os.cpu_count()} cores, "
          f"1-min load average before/between/after the runs {' / '.join(load)}")
    print(f"baseline  offline stepper: {offline:9.1f} control periods/s (offline real-time factor {offline / 1e3:.3f}); "
          f"in {baseline['windows']} windows of 1 s the 1st percentile {baseline['window_p1']:.3f} and the minimum "
          f"{baseline['window_min']:.3f} of the median: the host's own steadiness for a busy thread")
    if demo is not None:
        print(f"demo      {demo['summary']}")
        print(f"          real-time factor mean {demo['rtf_mean']:.3f}, 1st percentile {demo['rtf_p1']:.3f} "
              f"({demo['rtf_samples']} samples at 10 Hz); sim process CPU {100 * demo['cpu_share']:.0f} % of one "
              f"core{describe_record(demo['record'])}")
        if demo["logline"]:
            print(f"          {demo['logline']}")
    if rt is not None:
        print(f"realtime  {args.duration:g} s: real-time factor mean {rt['rtf_mean']:.3f}, 1st percentile "
              f"{rt['rtf_p1']:.3f} (ratio to offline {rt['rtf_mean'] / (offline / 1e3):.2f}); publish rate "
              f"{rt['publish_rate_Hz']:.0f} Hz; step time p99 {rt['step_p99_ms']:.2f} ms; "
              f"CPU {100 * rt['cpu_share']:.0f} % "
              f"of one core; RSS {rt['rss_MB']:.0f} MB; overruns {rt['overruns']:.0f}{describe_record(rt['record'])}")
    if lockstep is not None:
        print(f"lockstep  {args.lockstep_duration:g} s: {lockstep:9.1f} control periods/s "
              f"(ratio to offline {lockstep / offline:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
