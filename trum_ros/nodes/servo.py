"""The ``servo`` node: track seek and track following of the virtual TRUM's HDD arm.

Interface (names relative to the node's namespace, ``/trum`` by default):

=========================  ==============================  ====================================
name                       type                            meaning
=========================  ==============================  ====================================
``joint_states`` (sub)     sensor_msgs/JointState          θz and ωz of ``trum_arm_joint``
``arm_tip/position`` (sub) geometry_msgs/PointStamped      arm tip in ``trum_stator``
``servo/target`` (sub)     std_msgs/Float64                seek to this track (from track 0)
``cmd/drive`` (pub)        std_msgs/Float64MultiArray      [V_A, V_B, φ rad, f Hz]
``cmd/load`` (pub)         geometry_msgs/WrenchStamped     sensed loop only: the force
                                                           disturbance as torque.z
``servo/pes`` (pub)        std_msgs/Float64MultiArray      one per servo sample: [t s, PES
                                                           track, target track, head track,
                                                           effort, hold (1/0)]
``/diagnostics`` (pub)     diagnostic_msgs/DiagnosticArray ``servo``: target, PES, mode (2 Hz);
                                                           ``servo metrics``: every metric at
                                                           the end of the script
=========================  ==============================  ====================================

PES = head − target in tracks (track pitch ``track_pitch_m`` at ``arm_length_m``); track 0
is the head position at the first sample. Timing: ``lockstep`` (with the ``sim`` node in
lockstep: one ``cmd/drive`` per servo sample; the next sample is computed when the state
stamped one servo period later has arrived, so the run is deterministic and gives the same
samples as :func:`trum_ros.servo.loop.run_in_process`) or ``realtime`` (with the sim paced
to the wall clock: a sample is taken as soon as a ``joint_states`` and an
``arm_tip/position`` of one new stamp, at least 3/4 of a servo period after the last
sample's, have arrived; the script starts once the states of the last ``steady_s`` have
come regularly and on time (not while the sim starts up or catches up with the wall clock),
and the node gives up after ``start_timeout_s`` without that; the servo parameters default to
:data:`~trum_ros.servo.controller.REALTIME_GAINS` (500 Hz: the sim must run 2 ms control
periods and publish at 500 Hz); the metrics add the sample intervals and the delivery latency, receipt minus
stamp). The scripted seek list (``seeks``, tracks, each held ``dwell_s``, then
``follow_revolutions`` of track following, after ``lead_s`` on track 0) runs from the start;
a ``servo/target`` message overrides the script's target from then on. At the end the node
prints the metrics, publishes them on ``/diagnostics`` and, with ``record``, writes the PES
and the metrics to an MCAP log.

The sensed benchmark loop (``controller`` set, lockstep only): the node runs
:class:`~trum_ros.servo.sensed_loop.SensedLoop`, the in-process benchmark's law, on the
sim's arm tip: the head's position from the published θz and arm tip, the NSS disturbances
of ``seed`` (:func:`~trum_ros.servo.benchmark_run.prepare_benchmark`, the TRUM plant) and the
controller plug-in ``controller`` (``ptos``, ``module:attr``) on the sensed PES at the NSS
sector rate (220 sectors, 7200 rpm, 254 nm tracks: the sim's ``control_period_s`` must be
one sector, 1/26400 s, and its ``averaged.output_rate_Hz`` :data:`SIM_OUTPUT_RATE_HZ`),
one output value per sample and no computation delay (the sim steps whole control periods).
The force disturbance goes to the sim as the ``cmd/load`` torque.z of each sample (it
replaces the config's load), sent right after the previous sample's ``cmd/drive`` so that it
is in force when the sample's drive steps the sim. The
script is the benchmark's: ``seeks`` each held ``dwell_s`` after 0.5 ms on track 0, then 10 ms
and ``follow_revolutions`` revolutions (2 or more) on the last target; ``lead_s`` and
``servo/target`` do not apply. The PES equals
:func:`~trum_ros.servo.benchmark_run.run_benchmark`'s for the same setup sample for sample;
the metrics are its :func:`~trum_ros.servo.sensed_loop.summary`.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, WrenchStamped
from rclpy.node import Node
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray, MultiArrayDimension

from trum_ros.model.api import DriveCommand
from trum_ros.model.parameter import ParameterError, build, check, param, spec_of
from trum_ros.model.params import DriveParams, ModelParams
from trum_ros.nodes.parameters import declare, ros_value
from trum_ros.servo.benchmark_run import BenchmarkSetup, prepare_benchmark
from trum_ros.servo.controller import DriveMap, Measurement, ServoParams, TrackServo, head_angle_rad
from trum_ros.servo.disturbances import force_torque_Nm
from trum_ros.servo.log import PES_FIELDS, pes_values, write_servo_log
from trum_ros.servo.loop import (BENCHMARK_SEEKS, SCRIPT_TIMING, TIMINGS, ScriptRunner, ServoRecord,
                                 default_servo_params, evaluate, seek_script)
from trum_ros.servo.metrics import metrics_dict, realtime_timing
from trum_ros.servo.plugins import SENSED_GAINS
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import SensedLoop, evaluate_sensed, summary

#: the sensed loop's timing over ROS: the sim steps whole control periods, one per command
SENSED_TIMING = SectorTiming(multirate_output=False, computation_delay_s=0.0)
#: the sim's averaged output rate for the sensed loop: a whole number of output samples per
#: sector, so that a state lies on each sector's end (the default 500 kHz puts it 0.1 µs
#: after, in the next control period)
SIM_OUTPUT_RATE_HZ = 19 * SENSED_TIMING.sample_rate_Hz


@dataclass
class ServoNodeParams:
    """The servo node's own parameters (besides every :class:`ServoParams` field); read at
    start. ``dwell_s`` and ``lead_s`` default to :data:`SCRIPT_TIMING` of the node's timing."""

    timing: str = param("lockstep", choices=TIMINGS, read_only=True,
                        description="lockstep (one cmd/drive per servo sample, with the sim in lockstep) or "
                                    "realtime (with the sim paced to the wall clock)",
                        source="lockstep: deterministic, the same samples as the in-process loop")
    seeks: list = param([float(s) for s in BENCHMARK_SEEKS], unit="track", read_only=True,
                        description="the scripted successive seek lengths (signed)",
                        source="the seek lengths the benchmark reports")
    dwell_s: float = param(SCRIPT_TIMING["lockstep"]["dwell_s"], 0.0, 1e4, read_only=True,
                           description="time on each target before the next seek (twice that for 1000 "
                                       "tracks or more)", source="SCRIPT_TIMING of the node's timing")
    lead_s: float = param(SCRIPT_TIMING["lockstep"]["lead_s"], 0.0, 1e4, read_only=True,
                          description="time on track 0 before the first seek",
                          source="SCRIPT_TIMING of the node's timing")
    follow_revolutions: int = param(3, 0, 100000, unit="1", read_only=True,
                                    description="spindle revolutions of track following after the last seek",
                                    source="assumed: three revolutions give the repeatable part")
    drive_frequency_Hz: float = param(
        DriveParams().frequency_Hz, 1.0, 1e7, read_only=True, description="the motor's drive frequency (its config's drive.frequency_Hz): the "
                                    "idle command's, the phase mode's and the speed maps' base",
        source="drive.frequency_Hz of the default motor; trum servo passes its config's")
    steady_s: float = param(0.5, 0.0, 1e3, read_only=True,
                            description="realtime: the states of this long must come regularly and on time "
                                        "before the script starts",
                            source="assumed: long enough to see the sim keep real time")
    start_timeout_s: float = param(30.0, 0.0, 1e5, read_only=True,
                                   description="realtime: give up after this long without steady states",
                                   source="assumed: the sim's start-up and a catch-up take seconds")
    record: str = param("", read_only=True, description="MCAP file for the PES and the metrics (empty: none)",
                        source="no log")
    controller: str = param("", read_only=True,
                            description="lockstep: run the sensed benchmark loop with this controller plug-in "
                                        "(ptos, module:attr) on the sensed PES; empty: the true-state servo",
                            source="the true-state servo (the undisturbed benchmark)")
    disturbances: bool = param(True, read_only=True,
                               description="sensed loop: the NSS benchmark's disturbances (else none)",
                               source="the NSS benchmark runs with its disturbances")
    seed: int = param(1, 0, 2**31 - 1, unit="1", read_only=True,
                      description="sensed loop: seed of the disturbances (the in-process run's --seed)",
                      source="trum servo --seed's default")


def _stamp_s(msg: Any) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def flat_metrics(metrics: dict) -> dict[str, str]:
    """Metrics as ``/diagnostics`` key-values (one per figure)."""
    out: dict[str, str] = {}
    for seek in metrics["seeks"]:
        name = f"seek_{seek['distance_track']:+g}"
        for key in ("settle_write_s", "settle_read_s", "overshoot_track", "overshoot_percent"):
            out[f"{name}.{key}"] = f"{seek[key]:.6g}"
    for section in ("following", "realtime"):
        for key, value in (metrics.get(section) or {}).items():
            out[f"{section}.{key}"] = f"{value:.6g}"
    return out


class ServoNode(Node):
    """Seek / track-following servo on ``joint_states`` and ``arm_tip/position``.

    Parameters
    ----------
    node_name, namespace : ROS names (the sim's namespace, ``trum`` by default).
    parameter_overrides : ROS parameters (every :class:`ServoParams` field, plus those of
        :class:`ServoNodeParams`).
    """

    def __init__(self, *, node_name: str = "servo", namespace: str = "trum",
                 parameter_overrides: list | None = None) -> None:
        super().__init__(node_name, namespace=namespace, parameter_overrides=parameter_overrides)
        timing, *node_fields = dataclasses.fields(ServoNodeParams)
        declare(self, timing.name, timing, timing.default)
        self.timing = self.get_parameter("timing").value
        check("timing", self.timing, spec_of(timing))
        servo_defaults = dataclasses.asdict(default_servo_params(self.timing))
        node_defaults = {**dataclasses.asdict(ServoNodeParams()), **SCRIPT_TIMING[self.timing]}
        for f in dataclasses.fields(ServoParams):  # read only: the controller is built from them once
            declare(self, f.name, f, servo_defaults[f.name])
        for f in node_fields:
            declare(self, f.name, f, node_defaults[f.name])
        self.params = ServoParams(**self._values(ServoParams))
        self.node_params = build(ServoNodeParams, self._values(ServoNodeParams))
        n = self.node_params
        self.script = ScriptRunner(seek_script(n.seeks, self.params, n.dwell_s, n.follow_revolutions, n.lead_s))
        self.idle = DriveCommand.off(n.drive_frequency_Hz)
        self.servo = TrackServo(self.params, n.drive_frequency_Hz)
        self.record = ServoRecord()
        self.sensed = self._sensed_loop() if n.controller else None
        self.period_s = SENSED_TIMING.sample_period_s if self.sensed else self.params.sample_period_s
        self.metrics: dict | None = None
        self.failed = ""  # why the script could not run
        self.override_target: float | None = None
        self._joint: tuple[float, float, float] | None = None
        self._tip: tuple[float, tuple[float, float, float]] | None = None
        self._commands = 0
        self._started = False
        self._next_due_s = -math.inf  # realtime: the earliest stamp of the next sample
        # realtime start check: the last state's stamp and receipt, the first receipt, and
        # (regular, latency) of the states of the last steady_s
        self._last_stamp = self._last_receipt_s = -math.inf
        self._first_state_s = math.inf
        self._start_check: deque[tuple[bool, float]] = deque(
            maxlen=max(2, round(n.steady_s / self.params.sample_period_s)))
        self._received: list[tuple[float, float]] = []  # realtime: (stamp, receipt) of each sample
        qos = QoSProfile(depth=100)
        # lockstep must see every state; realtime acts on the newest (a backlog is only latency)
        state_qos = qos if self.timing == "lockstep" else QoSProfile(depth=1)
        self.drive_pub = self.create_publisher(Float64MultiArray, "cmd/drive", qos)
        self.pes_pub = self.create_publisher(Float64MultiArray, "servo/pes", qos)
        self.diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(JointState, "joint_states", self._on_joint, state_qos)
        self.create_subscription(PointStamped, "arm_tip/position", self._on_tip, state_qos)
        self.create_subscription(Float64, "servo/target", self._on_target, 10)
        self.load_pub = self.create_publisher(WrenchStamped, "cmd/load", qos) if self.sensed else None
        self.create_timer(0.5, self._publish_status)
        if self.timing == "lockstep":
            self._kick = self.create_timer(0.05, self._start_lockstep)
        if self.sensed:
            self.get_logger().info(
                f"servo: sensed loop, controller {n.controller}, {SENSED_TIMING.sample_rate_Hz:g} Hz, track pitch "
                f"{SENSED_TIMING.track_pitch_m * 1e9:g} nm, disturbances "
                f"{f'NSS, seed {n.seed}' if n.disturbances else 'none'}; "
                f"script of {self.sensed.targets.size} samples")
        else:
            self.get_logger().info(
                f"servo: {self.params.drive_mode} drive, {self.params.sample_rate_Hz:g} Hz, track pitch "
                f"{self.params.track_pitch_m * 1e9:g} nm, {self.timing}; script of {self.script.total_samples} samples")

    def _sensed_loop(self) -> SensedLoop:
        """The benchmark's sensed loop on the TRUM (the in-process run's controller, script and
        disturbances), its drive map and the force disturbance as torques.

        Raises
        ------
        ParameterError
            Not lockstep, an unknown controller, or too few ``follow_revolutions``.
        """
        n = self.node_params
        if self.timing != "lockstep":
            raise ParameterError("controller (the sensed loop) runs in lockstep only")
        if n.follow_revolutions < 2:
            raise ParameterError("controller (the sensed loop) needs follow_revolutions of 2 or more")
        defaults = ModelParams()
        motor = dataclasses.replace(defaults, drive=dataclasses.replace(defaults.drive,
                                                                        frequency_Hz=n.drive_frequency_Hz))
        servo_params = dataclasses.replace(self.params, **SENSED_GAINS)  # as sensed_servo_params
        setup = BenchmarkSetup(plant="trum", controller=n.controller, disturbances=n.disturbances,
                               timing=SENSED_TIMING, servo_params=servo_params, motor=motor, seeks=n.seeks,
                               dwell_s=n.dwell_s, revolutions=n.follow_revolutions, seed=n.seed)
        run = prepare_benchmark(setup)
        self.follow_start = run.follow_start
        self.drive_map = DriveMap(servo_params, n.drive_frequency_Hz)
        self.load_torque_Nm = force_torque_Nm(run.disturbances.force_A[:, 0], setup.vcm.force_constant_N_A,
                                              self.params.arm_length_m)
        self.origin_rad: float | None = None
        return SensedLoop(run.controller, SENSED_TIMING, run.disturbances, run.targets)

    def _publish_load(self, k: int) -> None:
        """The force disturbance of sample ``k`` as the sim's load torque (none after the last)."""
        if k < self.load_torque_Nm.size:
            msg = WrenchStamped()
            msg.wrench.torque.z = float(self.load_torque_Nm[k])
            self.load_pub.publish(msg)

    def _values(self, cls: type) -> dict[str, Any]:
        """The declared values of every field of ``cls``."""
        return {f.name: ros_value(self.get_parameter(f.name).value, f) for f in dataclasses.fields(cls)}

    @property
    def done(self) -> bool:
        """The script has run to its end and the metrics are out, or it cannot start (``failed``)."""
        return self.metrics is not None or bool(self.failed)

    def _on_target(self, msg: Float64) -> None:
        if math.isfinite(msg.data):
            self.override_target = float(msg.data)
        else:
            self.get_logger().warning(f"servo/target {msg.data!r} rejected: not finite")

    def _on_joint(self, msg: JointState) -> None:
        if msg.position and msg.velocity:
            self._joint = (_stamp_s(msg), float(msg.position[0]), float(msg.velocity[0]))
            self._maybe_step()

    def _on_tip(self, msg: PointStamped) -> None:
        self._tip = (_stamp_s(msg), (msg.point.x, msg.point.y, msg.point.z))
        self._maybe_step()

    def _start_lockstep(self) -> None:
        """Send the first (idle) command once the sim listens; it answers with a sample."""
        if self._started or self.drive_pub.get_subscription_count() == 0:
            return
        self._started = True
        self._kick.cancel()
        self._publish_drive(self.idle)
        if self.sensed:  # after the drive: the sim steps the idle period with no load, as the in-process reset
            self._publish_load(0)

    def _publish_drive(self, drive: DriveCommand) -> None:
        self._commands += 1
        self.drive_pub.publish(Float64MultiArray(data=drive.values()))

    def _maybe_step(self) -> None:
        if self._joint is None or self._tip is None or self.done:
            return
        if self.timing == "lockstep":
            expected = self._commands * self.period_s - 0.5e-6
            if self._started and self._joint[0] >= expected and self._tip[0] >= expected:
                self._sample()
            return
        stamp = self._joint[0]
        if self._tip[0] != stamp or stamp < self._next_due_s:
            return  # the pair of one new sample is not complete
        period = self.params.sample_period_s
        self._next_due_s = stamp + 0.75 * period
        if not self._started:
            if not self._steady(stamp, period):
                return
            self._started = True
        self._received.append((stamp, self.get_clock().now().nanoseconds * 1e-9))
        self._sample()

    def _steady(self, stamp: float, period: float) -> bool:
        """Realtime start check on one more state: True once, over the last ``steady_s``,
        nine states in ten have come one period apart in their stamps and in their arrivals
        alike and the median latency (arrival − stamp) is under a period: the sim has
        started up and keeps real time (not catching up, when it runs periods back to back
        faster than the servo answers). False while not; after ``start_timeout_s`` without
        it the node fails."""
        now_s = self.get_clock().now().nanoseconds * 1e-9
        self._first_state_s = min(self._first_state_s, now_s)
        interval, arrival = stamp - self._last_stamp, now_s - self._last_receipt_s
        self._last_stamp, self._last_receipt_s = stamp, now_s
        window = self._start_check
        window.append((abs(interval - period) < 0.5 * period and abs(arrival - interval) < 0.5 * period,
                       now_s - stamp))
        regular = np.mean([ok for ok, _ in window])
        latency = float(np.median([lat for _, lat in window]))
        if len(window) == window.maxlen and regular >= 0.9 and latency < period:
            return True
        if now_s - self._first_state_s > self.node_params.start_timeout_s:
            self.failed = (f"within start_timeout_s the states did not come steadily one {period * 1e3:g} ms "
                           f"period apart and on time (the last {len(window)}: {100 * regular:.0f} % regular, "
                           f"latency median {latency * 1e3:.3f} ms): the sim does not keep real time at this "
                           "rate (or publishes at another)")
            self.get_logger().error(self.failed)
        return False

    def _sample(self) -> None:
        """One servo sample: read, control, command, publish the PES."""
        if self.sensed:
            self._sensed_sample()
            return
        target = self.script.target()
        if target is None:
            self._finish()
            return
        self.servo.set_target(self.override_target if self.override_target is not None else target)
        meas = Measurement(self._tip[0], self._joint[1], self._joint[2], self._tip[1])
        drive = self.servo.step(meas)
        self.record.append(self.servo, meas, drive)
        self._publish_drive(drive)
        s = self.servo.state
        msg = Float64MultiArray(data=pes_values(meas.t_s, s.pes_track, s.target_track, s.head_track, s.effort,
                                                s.mode == "hold"))
        msg.layout.dim = [MultiArrayDimension(label="pes", size=len(PES_FIELDS), stride=len(PES_FIELDS))]
        self.pes_pub.publish(msg)

    def _sensed_sample(self) -> None:
        """One sample of the sensed loop: the head's position from the arm tip, u, its drive,
        then the next sample's load."""
        loop = self.sensed
        if loop.done:
            self._finish_sensed()
            return
        tip = self._tip[1]
        angle_rad = head_angle_rad(self._joint[1], tip[0], tip[1])
        if self.origin_rad is None:
            self.origin_rad = angle_rad  # track 0: the head at the first sample, as the in-process reset
        k = loop.samples
        u = loop.sample((angle_rad - self.origin_rad) * self.params.arm_length_m)
        self._publish_drive(self.drive_map(float(u[0])))
        self._publish_load(k + 1)
        msg = Float64MultiArray(data=pes_values(
            k * self.period_s, loop.pes[k], float(loop.targets[k]), float(loop.targets[k] + loop.true_error[k]),
            float(u[0]), False))
        msg.layout.dim = [MultiArrayDimension(label="pes", size=len(PES_FIELDS), stride=len(PES_FIELDS))]
        self.pes_pub.publish(msg)

    def _finish_sensed(self) -> None:
        record = self.sensed.record()
        metrics = summary(evaluate_sensed(record, SENSED_TIMING, self.follow_start), SENSED_TIMING)
        n = self.node_params
        if n.record:
            write_servo_log(n.record, record.log_arrays(), metrics, self.get_namespace(),
                            {"plant": "trum (sim node)", "controller": n.controller,
                             "disturbances": "nss" if n.disturbances else "none", "seed": str(n.seed)})
        self._publish_metrics(metrics, {k: f"{v:.6g}" for k, v in metrics.items() if isinstance(v, float)})

    def _publish_metrics(self, metrics: dict, values: dict[str, str]) -> None:
        """Print ``metrics``, publish ``values`` on ``/diagnostics``; the run is done."""
        self.get_logger().info("servo metrics: " + json.dumps(metrics))
        status = DiagnosticStatus(name=f"{self.get_name()}: servo metrics", hardware_id="trum_servo",
                                  level=DiagnosticStatus.OK, message="script done")
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        diag = DiagnosticArray(status=[status])
        diag.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(diag)
        self.metrics = metrics  # done: the log is complete

    def _publish_status(self) -> None:
        """``/diagnostics`` while running: target, PES, mode and samples so far."""
        s, loop = self.servo.state, self.sensed
        if loop is not None and loop.samples:
            last = loop.samples - 1
            target, pes, samples, mode = loop.targets[last], loop.pes[last], loop.samples, "sensed"
        else:
            target, pes, samples, mode = s.target_track, s.pes_track, len(self.record.t_s), s.mode
        status = DiagnosticStatus(name=f"{self.get_name()}: servo", hardware_id="trum_servo",
                                  level=DiagnosticStatus.OK, message="done" if self.done else mode)
        status.values = [KeyValue(key="target_track", value=f"{target:g}"),
                         KeyValue(key="pes_track", value=f"{pes:.6g}"),
                         KeyValue(key="samples", value=str(samples))]
        diag = DiagnosticArray(status=[status])
        diag.header.stamp = self.get_clock().now().to_msg()
        self.diag_pub.publish(diag)

    def _finish(self) -> None:
        seeks, following = evaluate(self.record, self.params, self.node_params.follow_revolutions)
        timing = realtime_timing(np.array(self._received), self.params.sample_period_s) \
            if self.timing == "realtime" else None
        metrics = metrics_dict(seeks, following, timing)
        record = self.node_params.record
        if record:
            write_servo_log(record, self.record.arrays(), metrics, self.get_namespace(),
                            {"servo_params": json.dumps(dataclasses.asdict(self.params))})
        self._publish_metrics(metrics, flat_metrics(metrics))
