"""The sim node's in-loop controller (parameter ``controller``): the servo at its own rate
inside the node's model loop, as ros2_control runs a controller inside the loop of the
hardware it controls; topics carry the targets in and the servo's samples out.

Each control period runs the whole servo samples it holds (26 at 26.4 kHz in a 1 ms
period; the period is rounded to whole samples) through
:class:`~trum_ros.servo.streaming.StreamingServo` with the NSS benchmark's sector timing
and disturbances (seeded, generated ahead in blocks). Targets (tracks) arrive on
``servo/target`` (``std_msgs/Float64``; in lockstep each one also advances a period) or
from the scripted ``servo_seeks``. Published per period, batched:
``servo/samples`` (``std_msgs/Float64MultiArray``, rows of :data:`SAMPLE_FIELDS`); the
state topics carry the period's last instant; ``/diagnostics`` the PES 3σ of the last
revolution. Each seek's figures (:data:`SEEK_FIELDS`, of the true error as ``trum servo``
reports them) go on ``servo/seeks`` once the next seek starts: its settling is the last
entry into the band before that.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from rclpy.node import Node
from rclpy.qos import QoSProfile
from std_msgs.msg import Float64, Float64MultiArray

from trum_ros.io.ros2_messages import FLOAT64_MULTI_ARRAY, encode_float64_multi_array
from trum_ros.model.api import LoadCommand
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.trajectory import Trajectory
from trum_ros.servo.benchmark_run import sample_aligned
from trum_ros.servo.controller import DriveMap
from trum_ros.servo.disturbances import DisturbanceStream, NssDisturbanceParams
from trum_ros.servo.metrics import SeekMetrics, SeekTracker
from trum_ros.servo.plugins import ControllerContext, load_controller, sensed_servo_params
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import TrumActuator
from trum_ros.servo.streaming import StreamingServo
from trum_ros.servo.vcm_plant import VcmParams

#: the columns of each ``servo/samples`` row
SAMPLE_FIELDS = ("t_s", "target_track", "pes_track", "true_error_track", "u")
#: the columns of each ``servo/seeks`` row (sim time; NaN: not settled before the next seek)
SEEK_FIELDS = tuple(f.name for f in dataclasses.fields(SeekMetrics))


def servo_motor(params):
    """The model parameters the in-loop servo runs on: an output sample on every servo
    sample's instant (:func:`~trum_ros.servo.benchmark_run.sample_aligned`)."""
    return sample_aligned(params, SectorTiming().sample_rate_Hz)


class InLoopServo:
    """The controller, its actuator and its topics, for a :class:`~trum_ros.nodes.sim.node.SimNode`.

    Parameters
    ----------
    node : the sim node (its publishers and subscription are made here).
    stepper : the node's model, on which the servo starts (:meth:`start`).
    spec : the controller: a built-in name, an entry point's or ``module:attr``.
    seed : the disturbances' seed; disturbances : False: none.
    seeks : scripted seeks (tracks), one every ``dwell_s`` of sim time from ``dwell_s`` on.
    on_target : called after each target received (the node's lockstep advance).
    put_message : the recorder's (topic, type, stamp ns, CDR), or None.

    Raises
    ------
    ParameterError
        The controller does not resolve.
    """

    def __init__(self, node: Node, stepper: AveragedStepper, spec: str, seed: int, disturbances: bool,
                 seeks: list[float], dwell_s: float, on_target: Callable[[], None],
                 put_message: Callable | None) -> None:
        self.timing = SectorTiming()
        self.spec, self.seed, self.with_disturbances = spec, seed, disturbances
        self.script = np.cumsum(seeks) if seeks else np.zeros(0)
        self.dwell_s = dwell_s
        self._put, self._on_target = put_message, on_target
        self._pub = node.create_publisher(Float64MultiArray, "servo/samples", QoSProfile(depth=10))
        self._seeks_pub = node.create_publisher(Float64MultiArray, "servo/seeks", QoSProfile(depth=100))
        self._sub = node.create_subscription(Float64, "servo/target", self._on_target_msg, QoSProfile(depth=100))
        self.targets_received = 0
        self.start(stepper)

    def start(self, stepper: AveragedStepper) -> None:
        """A fresh run on ``stepper``, reset to rest (sim time goes on, from the next whole
        servo sample): the controller loaded and reset, the head's position now is track 0."""
        # sim time goes on from a whole servo sample: the head is read on the model's output
        # grid, which is aligned with the samples only from a multiple of their period
        period = self.timing.sample_period_s
        now_s = math.ceil(stepper.t_s / period - 1e-9) * period
        params = stepper.params
        servo_params = sensed_servo_params()
        context = ControllerContext(self.timing, servo_params, params.drive.frequency_Hz)
        controller = load_controller(self.spec, context)
        actuator = TrumActuator(stepper, DriveMap(servo_params, params.drive.frequency_Hz), self.timing,
                                VcmParams().force_constant_N_A, params.rotor.arm_length_m)
        stream = DisturbanceStream(NssDisturbanceParams() if self.with_disturbances else None, self.timing, self.seed)
        self.servo = StreamingServo(actuator, controller, self.timing, stream)  # the stepper from t = 0
        stepper.t_s += now_s
        self._origin_s = stepper.t_s  # sample 0's instant: the actuator's reset held the rotor for a hold
        self._topic_target = None
        self._recent = np.zeros((0, 2))
        self._seeks = SeekTracker(0.0)
        self._completed: list[SeekMetrics] = []
        self.seeks_done = 0
        self._last_seek: SeekMetrics | None = None

    def set_load(self, load: LoadCommand) -> None:
        """The external load from the next sample on (the force disturbance's torque adds to it)."""
        actuator = self.servo.actuator
        actuator.base_load = load
        actuator.stepper.set_load(dataclasses.replace(load, torque_z_Nm=load.torque_z_Nm + actuator.torque_Nm))

    def samples_per_period(self, control_period_s: float) -> int:
        """Whole servo samples in one control period (at least one)."""
        return max(1, round(control_period_s / self.timing.sample_period_s))

    def _on_target_msg(self, msg: Float64) -> None:
        self._topic_target = float(msg.data)
        self.targets_received += 1
        self._on_target()

    def _target_now(self, t_s: float) -> float:
        """The topic's last target, else the script's target at sim time ``t_s``."""
        if self._topic_target is not None:
            return self._topic_target
        done = int(np.floor(t_s / self.dwell_s + 1e-9)) if self.dwell_s > 0 else 0
        return float(self.script[min(done, self.script.size) - 1]) if done and self.script.size else 0.0

    def advance(self, control_period_s: float) -> tuple[Trajectory, np.ndarray]:
        """One control period: its samples; returns the state at its end and the rows."""
        servo = self.servo
        servo.set_target(self._target_now(servo.samples * self.timing.sample_period_s))
        record = servo.run(self.samples_per_period(control_period_s))
        rows = np.column_stack([self._origin_s + record.t_s, record.target_track, record.pes_track,
                                record.true_error_track, record.u[:, 0]])
        window = self.timing.sectors_per_revolution
        self._recent = np.concatenate([self._recent, rows[:, [2, 3]]])[-window:]
        self._completed += self._seeks.add(rows[:, 0], rows[:, 3], rows[:, 1])
        return servo.actuator.stepper.now(), rows

    def publish(self, rows: np.ndarray, stamp_ns: int) -> None:
        """The period's rows on ``servo/samples``, and the seeks it completed on
        ``servo/seeks`` (and to the log)."""
        self._publish(self._pub, rows, SAMPLE_FIELDS, "samples", stamp_ns)
        if self._completed:
            seeks = np.array([dataclasses.astuple(m) for m in self._completed])
            self.seeks_done += len(self._completed)
            self._last_seek, self._completed = self._completed[-1], []
            self._publish(self._seeks_pub, seeks, SEEK_FIELDS, "seeks", stamp_ns)

    def _publish(self, publisher, rows: np.ndarray, fields: tuple[str, ...], label: str, stamp_ns: int) -> None:
        data = encode_float64_multi_array(rows, [(label, rows.shape[0], rows.size), ("fields", len(fields), len(fields))])
        publisher.publish(data)
        if self._put is not None:
            self._put(publisher.topic_name, FLOAT64_MULTI_ARRAY, stamp_ns, data)

    def values(self) -> dict[str, str]:
        """Diagnostic values: the controller, the target, the PES and true error 3σ (about
        the mean) over the last revolution, the seeks completed and the last one's settling."""
        sigma = 3.0 * self._recent.std(axis=0) if len(self._recent) else (np.nan, np.nan)
        last = self._last_seek
        return {"servo_controller": self.spec, "servo_samples": str(self.servo.samples),
                "servo_target_track": f"{self.servo.target_track:g}",
                "servo_pes_3sigma_track": f"{sigma[0]:.6g}", "servo_true_error_3sigma_track": f"{sigma[1]:.6g}",
                "servo_targets_received": str(self.targets_received), "servo_seeks_done": str(self.seeks_done),
                "servo_last_seek_track": "" if last is None else f"{last.distance_track:g}",
                "servo_last_settle_write_ms": "" if last is None else f"{1e3 * last.settle_write_s:.4g}"}
