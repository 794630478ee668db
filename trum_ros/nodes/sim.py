"""The ``sim`` node: the motor model as a virtual actuator.

Interface (names relative to the node's namespace, ``/trum`` by default; SI units, REP-103):

==========================  ==============================  ===================================
name                        type                            meaning
==========================  ==============================  ===================================
``cmd/drive`` (sub)         std_msgs/Float64MultiArray      [V_A V, V_B V, phase of B rad,
                                                            frequency Hz]
``cmd/load`` (sub)          geometry_msgs/WrenchStamped     torque.z load, torque.x/y bias,
                                                            force.x/y lateral (force.z must be 0)
``rotor/pose``              geometry_msgs/PoseStamped       rotor body in ``trum_stator``
``rotor/twist``             geometry_msgs/TwistStamped      rotor velocity in ``trum_stator``
``joint_states``            sensor_msgs/JointState          ``trum_arm_joint``: θz, ωz, torque
``arm_tip/position``        geometry_msgs/PointStamped      arm tip in ``trum_stator``
``arm_tip/vibration``       geometry_msgs/Vector3Stamped    tip deviation, frame ``trum_arm_tip``
``arm_tip/waveform``        std_msgs/Float64MultiArray      every tip sample, batched (below)
``/diagnostics``            diagnostic_msgs/DiagnosticArray RTF, step times, power, counters
``/clock``                  rosgraph_msgs/Clock             sim time (``fast``, ``lockstep``)
``~/reset`` (srv)           std_srvs/Trigger                back to rest, drive 0 V, no load
``~/pause`` (srv)           std_srvs/SetBool                true pauses, false resumes
``~/step`` (srv)            std_srvs/Trigger                while paused: advance
                                                            ``step_periods`` control periods
==========================  ==============================  ===================================

The state topics carry the model sample at (or just after) each multiple of
``1 / publish_rate_Hz`` of sim time. ``arm_tip/waveform`` carries, once per control period,
every ``waveform_decimation``-th model sample of ``arm_tip_vibration_m`` (x across tracks,
y along the arm, z axial, m): data ``[sec, nanosec, dt, x0, y0, z0, x1, ...]`` with layout
dims ``[("samples", n, 3 n), ("xyz", 3, 3)]`` and ``data_offset`` 3 — the three leading
values are the stamp of the first sample (as ``builtin_interfaces/Time`` seconds and
nanoseconds) and the sample period in s; sample k lies ``k * dt`` after the first.

Stamps: in ``realtime`` the node's ROS time of the sample (sim time mapped onto the wall
clock; when the model falls behind by more than ``max_lag_s`` the mapping is moved on, counted
as an overrun and reported); in ``fast`` and ``lockstep`` the sim time itself, also
published on ``/clock`` after every control period (subscribers use ``use_sim_time``).

Timing (``timing``, read at start): ``realtime`` paces the model to the wall clock;
``fast`` runs as fast as it can; ``lockstep`` advances exactly one control period
(``control_period_s``) per ``cmd/drive`` message received (valid or not: a rejected command
steps with the last valid one in force), so the same config and command sequence give a
bit-identical ``record`` log.

Physics parameters (``spring.preload_N`` ...; see :mod:`trum_ros.nodes.parameters`) are
taken while the node is paused: the model is rebuilt at the current sim time, from rest.
While it runs they are refused ("needs a reset: call ~/reset ..."). ``~/reset`` keeps the
sim time running (logs and ``/clock`` stay monotonic): the motor is back at rest, 0 V, no
load.
"""

from __future__ import annotations

import bisect
import math
import queue
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, replace
from difflib import get_close_matches
from pathlib import Path
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped, Vector3Stamped, WrenchStamped
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger

from trum_ros.io.ros2_messages import (FLOAT64_MULTI_ARRAY, encode_clock,
                                       encode_float64_multi_array, encode_wrench_stamped,
                                       joint_state_template, stamped_template)
from trum_ros.io.sample_log import SampleLogWriter
from trum_ros.io.trajectory_log import ARM_JOINT, ARM_TIP_FRAME, STATOR_FRAME
from trum_ros.model.outputs import period_summary
from trum_ros.model.params import ModelParams, ParameterError, load_params, params_from_dict, params_to_dict
from trum_ros.model.runs import MODELS, stepper_class
from trum_ros.model.api import (REASONS, CommandLimits, CommandRejected, DriveCommand, LoadCommand,
                                check_drive, check_load)
from trum_ros.model.trajectory import Trajectory
from trum_ros.nodes.parameters import (REBUILD_NOTE, declared_value, descriptor, physics_fields,
                                           ros_value)
from trum_ros.resources import config_path

TIMINGS = ("realtime", "fast", "lockstep")
NEEDS_RESET = "needs a reset: call ~/reset (physics parameters are taken while the sim is paused: ~/pause first)"


@dataclass(frozen=True)
class _NodeParam:
    """A node (non-physics) parameter: default, description, range, read-only."""

    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None
    read_only: bool = False

    def descriptor(self, name: str) -> ParameterDescriptor:
        desc = ParameterDescriptor(name=name, description=self.description, read_only=self.read_only)
        if isinstance(self.default, float) and self.lo is not None:
            desc.floating_point_range = [FloatingPointRange(from_value=self.lo, to_value=self.hi, step=0.0)]
        elif isinstance(self.default, int) and self.lo is not None:
            desc.integer_range = [IntegerRange(from_value=int(self.lo), to_value=int(self.hi), step=1)]
        return desc


NODE_PARAMS = {
    "config": _NodeParam("", "parameter YAML (empty: the packaged hdd_pull_spring.yaml); read at start",
                         read_only=True),
    "model": _NodeParam("averaged", "integrator: averaged (the default) or resolved; "
                            "a change rebuilds the model (while paused)"),
    "timing": _NodeParam("realtime", "realtime, fast (publishes /clock) or lockstep (one control period per "
                                     "cmd/drive, publishes /clock); read at start", read_only=True),
    "control_period_s": _NodeParam(1e-3, "sim time advanced per model call (and per cmd/drive in lockstep)",
                                   1e-5, 1.0),
    "publish_rate_Hz": _NodeParam(1000.0, "rate (in sim time) of pose, twist, joint state and arm tip",
                                  1.0, 1e5),
    "diagnostics_rate_Hz": _NodeParam(2.0, "rate (wall clock) of /diagnostics", 1.0, 10.0),
    "waveform_decimation": _NodeParam(1, "arm_tip/waveform carries every N-th model sample", 1, 1000),
    "step_periods": _NodeParam(1, "control periods ~/step advances", 1, 1_000_000),
    "command_timeout_s": _NodeParam(0.0, "drop the drive to 0 V after this much sim time without a valid "
                                         "cmd/drive (0: never)", 0.0, 1e6),
    "max_lag_s": _NodeParam(0.1, "realtime: a lag behind the wall clock beyond this is given up "
                                 "(an overrun) instead of caught up", 1e-3, 10.0),
    "record": _NodeParam("", "MCAP file for every model sample (empty: no log); read at start",
                         read_only=True),
    "limits.max_voltage_V": _NodeParam(200.0, "cmd/drive amplitudes above this are rejected", 0.0, 1000.0),
    "limits.min_frequency_Hz": _NodeParam(100e3, "cmd/drive frequencies below this are rejected", 1.0, 1e7),
    "limits.max_frequency_Hz": _NodeParam(150e3, "cmd/drive frequencies above this are rejected", 1.0, 1e7),
    "limits.max_torque_Nm": _NodeParam(0.01, "cmd/load torques beyond ±this are rejected", 0.0, 1.0),
    "limits.max_force_N": _NodeParam(10.0, "cmd/load lateral forces beyond ±this are rejected", 0.0, 100.0),
}

# Live state topics: (suffix, message class, template, columns taken from a trajectory).
_STATE_TOPICS = (
    ("rotor/pose", PoseStamped, stamped_template("geometry_msgs/msg/PoseStamped", STATOR_FRAME),
     lambda tr, rows: np.hstack([tr.position_m[rows], tr.quaternion_xyzw[rows]])),
    ("rotor/twist", TwistStamped, stamped_template("geometry_msgs/msg/TwistStamped", STATOR_FRAME),
     lambda tr, rows: np.hstack([tr.velocity_m_s[rows], tr.angular_velocity_rad_s[rows]])),
    ("joint_states", JointState, joint_state_template([ARM_JOINT]),
     lambda tr, rows: np.column_stack([tr.theta_z_rad[rows], tr.angular_velocity_rad_s[rows, 2],
                                       tr.motor_torque_Nm[rows]])),
    ("arm_tip/position", PointStamped, stamped_template("geometry_msgs/msg/PointStamped", STATOR_FRAME),
     lambda tr, rows: tr.arm_tip_position_m[rows]),
    ("arm_tip/vibration", Vector3Stamped, stamped_template("geometry_msgs/msg/Vector3Stamped", ARM_TIP_FRAME),
     lambda tr, rows: tr.arm_tip_vibration_m[rows]),
)

IDLE = DriveCommand(0.0, 0.0, math.pi / 2, 0.0)


@dataclass
class _Period:
    """Summary of one control period (for diagnostics and the status line)."""

    wall_s: float
    sim_s: float
    step_s: float
    input_power_W: float
    output_power_W: float
    contact_fraction: float
    stator_amplitude_m: float
    tip_square_m2: np.ndarray
    omega_z_rad_s: float


class _Recorder:
    """Writes chunks to a :class:`SampleLogWriter` on a thread of its own (lossless: a full
    queue makes the simulation wait, it never drops a chunk)."""

    def __init__(self, writer: SampleLogWriter) -> None:
        self.writer = writer
        self._queue: queue.Queue = queue.Queue(maxsize=256)
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="trum-record", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            try:
                if isinstance(item, Trajectory):
                    self.writer.append(item)
                else:
                    self.writer.write(*item)
            except BaseException as exc:  # reported in diagnostics; the sim keeps running
                self.error = exc

    @property
    def backlog(self) -> int:
        return self._queue.qsize()

    def put(self, item: Trajectory | tuple) -> None:
        self._queue.put(item)

    def close(self) -> None:
        self._queue.put(None)
        self._thread.join()
        self.writer.close()


class SimNode(Node):
    """The motor model behind the ROS 2 interface of the module docstring.

    Parameters
    ----------
    node_name, namespace : str, optional
        Defaults ``sim`` in ``/trum`` (``--ros-args -r __ns:=/other`` overrides).
    parameter_overrides : list of rclpy.parameter.Parameter, optional
        Parameter values; they take precedence over the command line's ``-p``.
    start : bool, optional
        Start the simulation thread (``realtime``, ``fast``); False leaves it to
        :meth:`start`.

    Raises
    ------
    trum_ros.model.params.ParameterError
        Unknown parameter, malformed or out-of-range config or override, unknown model or
        timing; the node is destroyed before it raises.
    """

    def __init__(self, *, node_name: str = "sim", namespace: str = "trum",
                 parameter_overrides: list[Parameter] | None = None, start: bool = True) -> None:
        super().__init__(node_name, namespace=namespace, parameter_overrides=parameter_overrides)
        try:
            self._setup()
        except BaseException:
            self.destroy_node()
            raise
        if start:
            self.start()

    # ------------------------------------------------------------------ setup

    def _setup(self) -> None:
        for name, spec in NODE_PARAMS.items():
            self._declare(name, spec.default, spec.descriptor(name))
        self.timing = self.get_parameter("timing").value
        if self.timing not in TIMINGS:
            raise ParameterError(f"timing = {self.timing!r} is not one of {', '.join(TIMINGS)}")
        self.model = self.get_parameter("model").value
        if self.model not in MODELS:
            raise ParameterError(f"model = {self.model!r} is not one of {', '.join(MODELS)}")
        config = self.get_parameter("config").value or str(config_path("hdd_pull_spring.yaml"))
        self.config = config
        base = params_to_dict(load_params(config))
        self._physics = physics_fields()
        for name, (section, f) in self._physics.items():
            self._declare(name, declared_value(base[section][f.name], f), descriptor(name, f, REBUILD_NOTE))
        self._check_unknown_overrides()
        self._base = base
        self.params = self._model_params({})
        self._lock = threading.Lock()  # commands and counters
        self._step_lock = threading.RLock()  # the model (re-entered: a request may advance)
        self._requests: queue.SimpleQueue = queue.SimpleQueue()
        self._applied: tuple[DriveCommand, LoadCommand] | None = None
        self._limits = self._read_limits({})
        self.drive = replace(IDLE, frequency_Hz=self.params.drive.frequency_Hz)
        self.load = LoadCommand()
        self.stepper = stepper_class(self.model)(self.params)
        self.paused = False
        self.diverged = ""
        self._counts = {"drive_received": 0, "drive_accepted": 0, "load_received": 0, "load_accepted": 0,
                        "command_timeouts": 0, "overruns": 0, "rebuilds": 0}
        self._rejected = dict.fromkeys(REASONS, 0)
        self._last_drive_s = 0.0
        self._periods: deque[_Period] = deque(maxlen=4096)
        self._publish_next_s = self.stepper.t_s
        self._published = 0
        self.recorded_samples = 0
        self._wrong_type: dict[bytes, str] = {}  # endpoint gid -> who
        self._origin: tuple[float, float, int] | None = None  # wall, sim, ROS ns (realtime)
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._thread: threading.Thread | None = None

        qos = QoSProfile(depth=10)
        self._state_pubs = [(self.create_publisher(cls, suffix, qos), template, columns)
                            for suffix, cls, template, columns in _STATE_TOPICS]
        self._waveform_pub = self.create_publisher(Float64MultiArray, "arm_tip/waveform", qos)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", qos)
        self._clock_pub = self.create_publisher(Clock, "/clock", qos) if self.timing != "realtime" else None
        command_qos = QoSProfile(depth=100)
        self._drive_sub = self.create_subscription(Float64MultiArray, "cmd/drive", self._on_drive,
                                                   command_qos, raw=True)
        self._load_sub = self.create_subscription(WrenchStamped, "cmd/load", self._on_load, command_qos, raw=True)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/pause", self._on_pause)
        self.create_service(Trigger, "~/step", self._on_step)
        self._diag_timer = self.create_timer(1.0 / self.get_parameter("diagnostics_rate_Hz").value,
                                             self._publish_diagnostics)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        record = self.get_parameter("record").value
        self.record_path = Path(record) if record else None
        self._recorder = None
        if self.record_path:
            self.record_path.parent.mkdir(parents=True, exist_ok=True)
            metadata = {"config": config, "model": self.model, "timing": self.timing,
                        "name": self.params.name, "parameters": repr(params_to_dict(self.params))}
            self._recorder = _Recorder(SampleLogWriter(self.record_path, namespace=self.get_namespace(),
                                                       metadata=metadata, compression="lz4"))
        self.get_logger().info(
            f"{self.model} model of {self.params.name!r} ({Path(config).name}), timing {self.timing}, "
            f"control period {self.control_period_s * 1e3:g} ms, publishing at "
            f"{self.get_parameter('publish_rate_Hz').value:g} Hz"
            + (f", recording to {self.record_path}" if self.record_path else "") + "; idle at 0 V")

    def _declare(self, name: str, value: Any, desc: ParameterDescriptor) -> None:
        try:
            self.declare_parameter(name, value, desc)
        except Exception as exc:  # rclpy's InvalidParameter*Exception: name the parameter
            raise ParameterError(f"parameter {name}: {exc}") from None

    def _check_unknown_overrides(self) -> None:
        declared = set(self._parameters)
        for name in sorted(set(self._parameter_overrides) - declared):
            close = get_close_matches(name, declared, n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise ParameterError(f"unknown parameter {name}{hint}")

    def _model_params(self, changes: dict[str, Any]) -> ModelParams:
        """The model parameters from the declared values plus ``changes`` (validated)."""
        data = {section: dict(values) if isinstance(values, dict) else values
                for section, values in self._base.items()}
        for name, (section, f) in self._physics.items():
            value = changes[name] if name in changes else self.get_parameter_or(name).value
            data[section][f.name] = ros_value(value, f)
        return params_from_dict(data)

    def _read_limits(self, changes: dict[str, Any]) -> CommandLimits:
        def value(key: str) -> float:
            return float(changes.get(f"limits.{key}", self.get_parameter(f"limits.{key}").value))

        limits = CommandLimits(value("max_voltage_V"), value("min_frequency_Hz"), value("max_frequency_Hz"),
                               value("max_torque_Nm"), value("max_force_N"))
        if limits.min_frequency_Hz >= limits.max_frequency_Hz:
            raise ParameterError(f"limits.min_frequency_Hz = {limits.min_frequency_Hz} must be below "
                                 f"limits.max_frequency_Hz = {limits.max_frequency_Hz}")
        return limits

    @property
    def control_period_s(self) -> float:
        return float(self.get_parameter("control_period_s").value)

    # ------------------------------------------------------------ life cycle

    def start(self) -> None:
        """Start the simulation thread (not in ``lockstep``, which steps on commands)."""
        if self.timing != "lockstep" and self._thread is None:
            self._thread = threading.Thread(target=self._loop, name="trum-sim", daemon=True)
            self._thread.start()

    def close(self) -> None:
        """Stop the simulation and finish the record log (idempotent)."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None
        if self._recorder is not None:
            self._recorder.close()
            self._recorder = None

    def destroy_node(self) -> None:
        if hasattr(self, "_stop"):
            self.close()
        super().destroy_node()

    # ------------------------------------------------------------- stepping

    @staticmethod
    def _sim_ns(t_s: float) -> int:
        return int(round(t_s * 1e9))

    def _in_sim(self, fn):
        """Run ``fn`` where the model is stepped: on the simulation thread between two control
        periods, or here and now when there is none (``lockstep``); returns its result."""
        if self._thread is None or threading.current_thread() is self._thread:
            with self._step_lock:
                return fn()
        done, box = threading.Event(), {}

        def call() -> None:
            try:
                box["value"] = fn()
            except BaseException as exc:  # handed to the caller
                box["error"] = exc
            finally:
                done.set()

        self._requests.put(call)
        self._wake.set()
        while not done.wait(0.1):
            if self._stop.is_set():
                raise RuntimeError("the simulation has stopped")
        if "error" in box:
            raise box["error"]
        return box.get("value")

    def _run_requests(self) -> None:
        while True:
            try:
                call = self._requests.get_nowait()
            except queue.Empty:
                return
            with self._step_lock:
                call()

    def _apply_commands(self) -> None:
        """Hand the commands in force to the model (and the log) if they changed."""
        with self._lock:
            wanted = (self.drive, self.load)
        if wanted == self._applied:
            return
        (d, load), before = wanted, self._applied
        self.stepper.set_drive(d)
        self.stepper.set_load(load)
        self._applied = wanted
        if self._recorder is None:
            return
        stamp = self._sim_ns(self.stepper.t_s)
        if before is None or before[0] != d:
            self._recorder.put(("cmd/drive", FLOAT64_MULTI_ARRAY, stamp,
                                encode_float64_multi_array(d.values(), [("command", 4, 4)])))
        if before is None or before[1] != load:
            self._recorder.put(("cmd/load", "geometry_msgs/msg/WrenchStamped", stamp, encode_wrench_stamped(
                stamp, STATOR_FRAME, [load.force_x_N, load.force_y_N, 0.0],
                [load.bias_x_Nm, load.bias_y_Nm, load.torque_z_Nm])))

    def advance(self, periods: int = 1) -> None:
        """Advance ``periods`` control periods and publish each (unpaced)."""
        with self._step_lock:
            for _ in range(periods):
                traj = self._advance_one()
                if traj is None:
                    return
                self._publish(traj)

    def _check_timeout(self) -> None:
        timeout = float(self.get_parameter("command_timeout_s").value)
        with self._lock:
            if (timeout > 0 and self.drive.amplitude_A_V + self.drive.amplitude_B_V > 0
                    and self.stepper.t_s - self._last_drive_s > timeout):
                self._counts["command_timeouts"] += 1
                self.drive = replace(self.drive, amplitude_A_V=0.0, amplitude_B_V=0.0)
                self.get_logger().warning(f"no valid cmd/drive for {timeout:g} s of sim time: drive set to 0 V")

    def _advance_one(self) -> Trajectory | None:
        """One control period (the caller holds the step lock); None once the model stopped."""
        if self.diverged:
            return None
        self._check_timeout()
        self._apply_commands()
        started = time.perf_counter()
        try:
            traj = self.stepper.advance(self.control_period_s)
        except Exception as exc:  # DivergenceError, or a model bug: never silently
            self.diverged = str(exc)
            self.paused = True
            self.get_logger().error(f"model stopped: {exc}; paused (call ~/reset to go on)")
            return None
        finished = time.perf_counter()
        if self._recorder is not None:
            self._recorder.put(traj)
            self.recorded_samples += len(traj)
        p_in, p_out, share, amplitude, tip_square = period_summary(
            traj.input_power_W, traj.output_power_W, traj.contact_fraction, traj.modal_m, traj.arm_tip_vibration_m)
        self._periods.append(_Period(finished, float(traj.t_s[-1]), finished - started, p_in, p_out, share,
                                     amplitude, tip_square, float(traj.angular_velocity_rad_s[-1, 2])))
        return traj

    def _stamps(self, t_s: np.ndarray) -> np.ndarray:
        if self.timing == "realtime" and self._origin is not None:
            _, sim0, ros0 = self._origin
            return ros0 + np.rint((t_s - sim0) * 1e9).astype(np.int64)
        return np.rint(t_s * 1e9).astype(np.int64)

    def _publish(self, traj: Trajectory) -> None:
        t = traj.t_s
        step = 1.0 / float(self.get_parameter("publish_rate_Hz").value)
        if self._publish_next_s < t[0] - step:
            self._publish_next_s = float(t[0])
        instants = np.arange(self._publish_next_s, t[-1] + 1e-12, step)
        if instants.size:
            self._publish_next_s = float(instants[-1] + step)
            rows = np.unique(np.minimum(np.searchsorted(t, instants - 1e-12), len(t) - 1))
            stamps = self._stamps(t[rows])
            for publisher, template, columns in self._state_pubs:
                for data in template.encode_many(columns(traj, rows), stamps):
                    publisher.publish(data)
            self._published += len(rows)
        decimation = int(self.get_parameter("waveform_decimation").value)
        tip = traj.arm_tip_vibration_m[::decimation]
        period = float(t[decimation] - t[0]) if len(t) > decimation else self.stepper.sample_period_s * decimation
        sec, nanosec = divmod(int(self._stamps(t[:1])[0]), 1_000_000_000)
        self._waveform_pub.publish(encode_float64_multi_array(
            np.concatenate([[sec, nanosec, period], tip.ravel()]),
            [("samples", len(tip), 3 * len(tip)), ("xyz", 3, 3)], data_offset=3))
        if self._clock_pub is not None:
            self._clock_pub.publish(encode_clock(self._sim_ns(t[-1])))

    def _loop(self) -> None:
        """realtime and fast: advance period after period until closed."""
        try:
            self._periods_until_stopped()
        except Exception as exc:
            if not self.context.ok():  # shut down (SIGINT) while publishing: the end
                return
            self.diverged = f"simulation thread failed: {exc!r}"
            self.paused = True
            self.get_logger().error(self.diverged)

    def _periods_until_stopped(self) -> None:
        while not self._stop.is_set():
            self._run_requests()
            if self.paused:
                self._origin = None
                self._wake.wait(0.05)
                self._wake.clear()
                continue
            if self.timing == "realtime" and self._origin is None:
                self._origin = (time.perf_counter(), self.stepper.t_s, self.get_clock().now().nanoseconds)
            with self._step_lock:
                traj = self._advance_one()
            if traj is None:
                continue
            if self.timing == "realtime":
                self._pace(float(traj.t_s[-1]))
            self._publish(traj)

    def _pace(self, sim_end_s: float) -> None:
        """Sleep until the wall clock reaches ``sim_end_s``, or move the origin on when the
        model lags by more than ``max_lag_s``."""
        wall0, sim0, ros0 = self._origin
        lag = time.perf_counter() - (wall0 + sim_end_s - sim0)
        if lag < 0:
            self._stop.wait(-lag)
            return
        if lag > float(self.get_parameter("max_lag_s").value):
            self._counts["overruns"] += 1
            self._origin = (wall0 + lag, sim0, ros0 + int(lag * 1e9))
            self.get_logger().warning(
                f"falling behind real time: real-time factor {self.real_time_factor():.3g} "
                f"(model {self.model}; step p99 {1e3 * self._step_percentile(99):.2f} ms for a "
                f"{self.control_period_s * 1e3:g} ms period)", throttle_duration_sec=5.0)

    # -------------------------------------------------------------- commands

    def _reject(self, topic: str, exc: CommandRejected) -> None:
        self._rejected[exc.reason] += 1
        self.get_logger().warning(f"{topic} rejected ({exc.reason}): {exc}; the last valid command stays in "
                                  f"force ({sum(self._rejected.values())} rejected so far)",
                                  throttle_duration_sec=1.0)

    def _receive(self, kind: str, data: bytes, msgtype: type, check, apply) -> None:
        """Deserialise and validate one ``cmd/<kind>`` message and count it: ``apply`` the
        command (under the lock, with the counts), or reject it (counted by reason, logged
        throttled) and keep the last valid one."""
        try:
            try:
                msg = deserialize_message(data, msgtype)
            except Exception as exc:
                raise CommandRejected("malformed", f"cannot deserialise {len(data)} bytes: {exc}") from None
            command = check(msg)
        except CommandRejected as exc:
            with self._lock:
                self._counts[f"{kind}_received"] += 1
                self._reject(f"cmd/{kind}", exc)
            return
        with self._lock:
            self._counts[f"{kind}_received"] += 1
            self._counts[f"{kind}_accepted"] += 1
            apply(command)

    def _on_drive(self, data: bytes) -> None:
        def apply(drive: DriveCommand) -> None:
            self._last_drive_s = self.stepper.t_s
            self.drive = drive

        self._receive("drive", data, Float64MultiArray, lambda msg: check_drive(msg.data, self._limits), apply)
        if self.timing == "lockstep" and not self.paused:
            self.advance(1)

    def _on_load(self, data: bytes) -> None:
        def check(msg: WrenchStamped) -> LoadCommand:
            f, m = msg.wrench.force, msg.wrench.torque
            return check_load((f.x, f.y, f.z), (m.x, m.y, m.z), self._limits)

        self._receive("load", data, WrenchStamped, check, lambda load: setattr(self, "load", load))

    # -------------------------------------------------------------- services

    def _reset_now(self) -> None:
        t_s = self.stepper.t_s
        self.stepper.reset()
        self.stepper.t_s = t_s
        with self._lock:
            self.drive = replace(IDLE, frequency_Hz=self.drive.frequency_Hz)
            self.load = LoadCommand()
        self._applied = None
        self._apply_commands()
        if self.diverged:
            self.diverged = ""
            self.paused = False

    def reset(self) -> None:
        """Back to rest at the current sim time, 0 V, no load; a stopped model goes on."""
        self._in_sim(self._reset_now)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.reset()
        response.success = True
        response.message = f"at rest at t = {self.stepper.t_s:.6f} s, drive 0 V, no load"
        self.get_logger().info(f"reset: {response.message}")
        return response

    def set_paused(self, paused: bool) -> None:
        """Pause (True: returns once the control period in progress is done) or resume."""
        if paused:
            self._in_sim(lambda: setattr(self, "paused", True))
        else:
            self.paused = False
            self._wake.set()

    def _on_pause(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        self.set_paused(request.data)
        response.success = True
        response.message = f"{'paused' if request.data else 'running'} at t = {self.stepper.t_s:.6f} s"
        return response

    def _on_step(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if not self.paused or self.diverged:
            response.success = False
            response.message = (f"the model stopped ({self.diverged}): call ~/reset" if self.diverged
                                else "~/step works while paused (call ~/pause with data: true)")
            return response
        periods = int(self.get_parameter("step_periods").value)
        self._in_sim(lambda: self.advance(periods))
        response.success = not self.diverged
        response.message = f"advanced {periods} control period(s) to t = {self.stepper.t_s:.6f} s"
        return response

    # ------------------------------------------------------------ parameters

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in params}
        rebuild = [name for name in changes if name in self._physics or name == "model"]
        if rebuild and not self.paused:
            return SetParametersResult(successful=False, reason=f"{', '.join(rebuild)}: {NEEDS_RESET}")
        try:
            limits = self._read_limits(changes)
            if rebuild:
                self._in_sim(lambda: self._rebuild(changes))
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._limits = limits
        if "diagnostics_rate_Hz" in changes:
            self._diag_timer.timer_period_ns = int(1e9 / float(changes["diagnostics_rate_Hz"]))
        return SetParametersResult(successful=True)

    def _rebuild(self, changes: dict[str, Any]) -> None:
        model = changes.get("model", self.model)
        if model not in MODELS:
            raise ParameterError(f"model = {model!r} is not one of {', '.join(MODELS)}")
        params = self._model_params(changes)
        try:
            stepper = stepper_class(model)(params)
        except Exception as exc:
            raise ParameterError(f"cannot build the {model} model: {exc}") from None
        stepper.t_s = self.stepper.t_s
        self.stepper, self.params, self.model = stepper, params, model
        self._applied = None
        self._apply_commands()
        self.diverged = ""
        self._counts["rebuilds"] += 1
        self.get_logger().info(f"model rebuilt ({model}) at t = {stepper.t_s:.6f} s, from rest: "
                               + ", ".join(f"{k} = {v}" for k, v in changes.items()))

    # ----------------------------------------------------------- diagnostics

    def _recent(self, window_s: float = 1.0) -> list[_Period]:
        periods = list(self._periods)
        if not periods:
            return []
        walls = [p.wall_s for p in periods]
        return periods[bisect.bisect_left(walls, walls[-1] - window_s):]

    def real_time_factor(self, window_s: float = 1.0) -> float:
        """Sim time over wall time across the last ``window_s`` of wall time (0 when idle)."""
        recent = self._recent(window_s)
        if len(recent) < 2 or self.paused or time.perf_counter() - recent[-1].wall_s > window_s:
            return 0.0
        return (recent[-1].sim_s - recent[0].sim_s) / max(recent[-1].wall_s - recent[0].wall_s, 1e-9)

    def _step_percentile(self, q: float) -> float:
        steps = [p.step_s for p in self._recent(10.0)]
        return float(np.percentile(steps, q)) if steps else 0.0

    def status(self) -> dict[str, Any]:
        """Sim time, real-time factor, speed and tip vibration RMS over the last second."""
        recent = self._recent()
        tip = np.sqrt(np.mean([p.tip_square_m2 for p in recent], axis=0)) if recent else np.zeros(3)
        return {"t_s": self.stepper.t_s, "rtf": self.real_time_factor(),
                "omega_z_rad_s": recent[-1].omega_z_rad_s if recent else 0.0, "tip_rms_m": tip,
                "paused": self.paused, "diverged": self.diverged,
                "rejected": sum(self._rejected.values()), "overruns": self._counts["overruns"]}

    def _check_command_publishers(self) -> None:
        for sub, expected in ((self._drive_sub, "std_msgs/msg/Float64MultiArray"),
                              (self._load_sub, "geometry_msgs/msg/WrenchStamped")):
            for info in self.get_publishers_info_by_topic(sub.topic_name):
                gid = bytes(info.endpoint_gid)
                if info.topic_type == expected or gid in self._wrong_type or "UNKNOWN" in info.node_name:
                    continue  # (a node's name may be discovered after its publisher)
                self._wrong_type[gid] = f"{info.node_namespace.rstrip('/')}/{info.node_name} ({info.topic_type})"
                self.get_logger().warning(f"{self._wrong_type[gid]} publishes {sub.topic_name} with the wrong "
                                          f"type: its messages cannot reach the sim (expected {expected})")

    def diagnostics(self) -> DiagnosticStatus:
        """The node's diagnostic status (see the module docstring)."""
        self._check_command_publishers()
        with self._lock:
            recent = self._recent()
            rtf = self.real_time_factor()
            mean = (lambda attr: float(np.mean([getattr(p, attr) for p in recent]))) if recent else (lambda attr: 0.0)
            p_in, p_out = mean("input_power_W"), mean("output_power_W")
            values = {
                "model": self.model, "timing": self.timing, "paused": str(self.paused),
                "sim_time_s": f"{self.stepper.t_s:.6f}", "real_time_factor": f"{rtf:.4g}",
                "step_time_p50_ms": f"{1e3 * self._step_percentile(50):.3f}",
                "step_time_p99_ms": f"{1e3 * self._step_percentile(99):.3f}",
                "step_time_max_ms": f"{1e3 * self._step_percentile(100):.3f}",
                "control_period_ms": f"{1e3 * self.control_period_s:g}",
                "published_samples": str(self._published),
                "speed_rad_s": f"{recent[-1].omega_z_rad_s if recent else 0.0:.6g}",
                "input_power_W": f"{p_in:.6g}", "output_power_W": f"{p_out:.6g}",
                "efficiency": f"{p_out / p_in:.4g}" if p_in > 0 else "nan",
                "stator_amplitude_m": f"{mean('stator_amplitude_m'):.4g}",
                "contact_fraction": f"{mean('contact_fraction'):.4g}",
                "contact_state": "in contact" if mean("contact_fraction") > 0 else "no contact",
                "drive": " ".join(f"{v:.6g}" for v in self.drive.values()),
                "load_torque_z_Nm": f"{self.load.torque_z_Nm:.6g}",
                "rejected_commands": str(sum(self._rejected.values())),
                **{f"rejected_{reason}": str(count) for reason, count in self._rejected.items()},
                **{key: str(count) for key, count in self._counts.items()},
                "wrong_type_publishers": str(len(self._wrong_type)),
            }
            if self._recorder is not None:
                values.update(record=str(self.record_path), record_samples=str(self._recorder.writer.sample_count),
                              record_backlog_chunks=str(self._recorder.backlog))
        level, message = DiagnosticStatus.OK, "running"
        if self.paused:
            message = "paused"
        if self.timing == "realtime" and not self.paused and 0 < rtf < 0.95:
            level, message = DiagnosticStatus.WARN, f"falling behind real time (real-time factor {rtf:.3g})"
        if self._wrong_type:
            level = DiagnosticStatus.WARN
            message = f"wrong-type publishers on the command topics: {sorted(self._wrong_type.values())}"
        if self._recorder is not None and self._recorder.error is not None:
            level, message = DiagnosticStatus.ERROR, f"recording failed: {self._recorder.error}"
        if self.diverged:
            level, message = DiagnosticStatus.ERROR, f"model stopped: {self.diverged}"
        return DiagnosticStatus(level=level, name=f"trum_ros sim: {self.get_fully_qualified_name()}",
                                message=message, hardware_id=f"trum_{self.params.name}",
                                values=[KeyValue(key=k, value=v) for k, v in values.items()])

    def _publish_diagnostics(self) -> None:
        msg = DiagnosticArray(status=[self.diagnostics()])
        msg.header.stamp = self.get_clock().now().to_msg() if self.timing == "realtime" else \
            Time(nanoseconds=self._sim_ns(self.stepper.t_s)).to_msg()
        self._diag_pub.publish(msg)


def parameter_overrides(values: dict[str, Any], physics: Sequence[Parameter] = ()) -> list[Parameter]:
    """Node parameter values (None: not given) plus physics overrides as ROS parameters."""
    return [Parameter(k, value=v) for k, v in values.items() if v is not None] + list(physics)
