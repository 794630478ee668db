"""The ``sim`` node: topics, services and parameters around the stepped model (see the
package docstring for the interface)."""

from __future__ import annotations

import math
import queue
import threading
import time
from dataclasses import replace
from difflib import get_close_matches
from pathlib import Path
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.time import Time
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger

from trum_ros.io.ros2_messages import DIAGNOSTIC_ARRAY, FLOAT64_MULTI_ARRAY
from trum_ros.model.api import (REASONS, CommandLimits, CommandRejected, DriveCommand, LoadCapacity, LoadCommand,
                                check_drive, check_load)
from trum_ros.model.parameter import build
from trum_ros.model.params import ModelParams, ParameterError, load_params, params_from_dict, params_to_dict
from trum_ros.model.runs import stepper_class
from trum_ros.model.trajectory import Trajectory
from trum_ros.model.warmup import warm_up
from trum_ros.nodes.parameters import REBUILD_NOTE, declare, declare_fields, physics_fields, ros_value
from trum_ros.nodes.runtime import interruptible
from trum_ros.nodes.sim.diagnostics import PeriodLog, diagnostic_status
from trum_ros.nodes.sim.inloop import InLoopServo, servo_motor
from trum_ros.nodes.sim.pacing import Pacing, sim_ns
from trum_ros.nodes.sim.parameters import LIMITS, SimSettings, declarations, read
from trum_ros.nodes.sim.publisher import StatePublisher
from trum_ros.nodes.sim.recorder import WRENCH_STAMPED, Recorder
from trum_ros.resources import config_path

#: why a physics parameter (or ``model``) set while running is refused, and what allows it
#: (formatted with the node's fully qualified name; a reset does not: the model runs on)
NEEDS_PAUSE = ("taken only while paused: pause first (ros2 service call {node}/pause std_srvs/srv/SetBool "
               "\"{{data: true}}\"), set it again (the model is rebuilt from rest), then resume with data: false")
IDLE = DriveCommand(0.0, 0.0, math.pi / 2, 0.0)


class SimNode(Node):
    """The motor model behind the ROS 2 interface of :mod:`trum_ros.nodes.sim`.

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
        self.settings: SimSettings = build(SimSettings, declare_fields(self, SimSettings))
        self._limits = build(CommandLimits, declare_fields(self, CommandLimits, LIMITS), LIMITS)
        config = self.settings.config or str(config_path("hdd_pull_spring.yaml"))
        self.config = config
        base = params_to_dict(load_params(config))
        self._physics = physics_fields()
        for name, (section, f) in self._physics.items():
            declare(self, name, f, base[section][f.name], REBUILD_NOTE)
        self._check_unknown_overrides()
        self._base = base
        self.params = self._model_params({})
        if self.settings.controller:
            if self.model != "averaged":
                raise ParameterError(f"controller {self.settings.controller!r} runs on the averaged model, not "
                                     f"model = {self.model}")
            self.params = servo_motor(self.params)
        self._prepare_kernels()
        self._lock = threading.Lock()  # commands and counters
        self._step_lock = threading.RLock()  # the model (re-entered: a request may advance)
        self._requests: queue.SimpleQueue = queue.SimpleQueue()
        self._applied: tuple[DriveCommand, LoadCommand] | None = None
        self.drive = replace(IDLE, frequency_Hz=self.params.drive.frequency_Hz)
        self.load = LoadCommand()
        self.stepper = stepper_class(self.model)(self.params)
        self.paused = False
        self.diverged = ""
        self._counts = {"drive_received": 0, "drive_accepted": 0, "load_received": 0, "load_accepted": 0,
                        "command_timeouts": 0, "overruns": 0, "rebuilds": 0}
        self._rejected = dict.fromkeys(REASONS, 0)
        self._last_drive_s = 0.0
        self._periods = PeriodLog()
        self._pacing = Pacing()
        self.recorded_samples = 0
        self._wrong_type: dict[bytes, str] = {}  # endpoint gid -> who
        self._stop = threading.Event()
        self._wake = threading.Event()
        self._thread: threading.Thread | None = None

        self.record_path = Path(self.settings.record) if self.settings.record else None
        self._recorder = None
        if self.record_path:
            metadata = {"config": config, "model": self.model, "timing": self.timing,
                        "name": self.params.name, "parameters": repr(params_to_dict(self.params))}
            self._recorder = Recorder(self.record_path, self.get_namespace(), metadata,
                                      samples=self.settings.record_samples)
        self._outputs = StatePublisher(self, clock=self.timing != "realtime", start_s=self.stepper.t_s,
                                       recorder=self._recorder)
        self._servo: InLoopServo | None = None
        self._servo_rows = None  # the last period's servo samples, published with its states
        if self.settings.controller:
            s = self.settings
            self._servo = InLoopServo(self, self.stepper, s.controller, s.servo_seed, s.servo_disturbances,
                                      list(s.servo_seeks), s.servo_dwell_s, self._step_on_command,
                                      self._recorder.put_message if self._recorder is not None else None)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", QoSProfile(depth=10))
        command_qos = QoSProfile(depth=100)
        self._drive_sub = self.create_subscription(Float64MultiArray, "cmd/drive", self._on_drive,
                                                   command_qos, raw=True)
        self._load_sub = self.create_subscription(WrenchStamped, "cmd/load", self._on_load, command_qos, raw=True)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/pause", self._on_pause)
        self.create_service(Trigger, "~/step", self._on_step)
        self._diag_timer = self.create_timer(1.0 / self.settings.diagnostics_rate_Hz, self._publish_diagnostics)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self.get_logger().info(
            f"{self.model} model of {self.params.name!r} ({Path(config).name}), timing {self.timing}, "
            f"control period {self.control_period_s * 1e3:g} ms, publishing at "
            f"{self.settings.publish_rate_Hz:g} Hz"
            + (f", recording to {self.record_path}" if self.record_path else "")
            + (f"; controller {self.settings.controller} in the loop at {self._servo.timing.sample_rate_Hz:g} Hz, "
               f"{self._servo.samples_per_period(self.control_period_s)} samples per period"
               if self._servo else "; idle at 0 V"))

    def _prepare_kernels(self) -> None:
        """Compile the model's kernels (or load them from numba's cache) before the node is
        up, saying so: the first start after an install takes about a minute."""
        self.get_logger().info(f"preparing the {self.model} model's kernels (compiled on the first start, "
                               "then loaded from the cache; tools/setup.sh compiles them ahead)")
        with interruptible():  # a stop signal ends a minute of compiling at once
            seconds = warm_up(self.model, self.params)
        self.get_logger().info(f"model kernels ready in {seconds:.1f} s")

    def _check_unknown_overrides(self) -> None:
        declared = set(self._parameters)
        for name in sorted(set(self._parameter_overrides) - declared):
            close = get_close_matches(name, declared, n=1)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise ParameterError(f"unknown parameter {name}{hint}")

    def _node_values(self, changes: dict[str, Any]) -> dict[str, Any]:
        """The node parameters' declared values, with ``changes`` on top."""
        return {name: ros_value(changes[name] if name in changes else self.get_parameter(name).value, f)
                for name, f in declarations().items()}

    def _model_params(self, changes: dict[str, Any]) -> ModelParams:
        """The model parameters from the declared values plus ``changes`` (validated)."""
        data = {section: dict(values) if isinstance(values, dict) else values
                for section, values in self._base.items()}
        for name, (section, f) in self._physics.items():
            value = changes[name] if name in changes else self.get_parameter_or(name).value
            data[section][f.name] = ros_value(value, f)
        return params_from_dict(data)

    @property
    def model(self) -> str:
        """The integrator running (``averaged`` or ``resolved``)."""
        return self.settings.model

    @property
    def timing(self) -> str:
        """``realtime``, ``fast`` or ``lockstep``."""
        return self.settings.timing

    @property
    def control_period_s(self) -> float:
        return self.settings.control_period_s

    @property
    def published_samples(self) -> int:
        """State samples published so far (each on every state topic)."""
        return self._outputs.published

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
        """Hand the commands in force to the model (and the log) if they changed; with an
        in-loop controller only the load (the controller drives)."""
        with self._lock:
            wanted = (self.drive, self.load)
        if wanted == self._applied:
            return
        (drive, load), before = wanted, self._applied
        if self._servo is None:
            self.stepper.set_drive(drive)
            self.stepper.set_load(load)
        else:
            self._servo.set_load(load)
        self._applied = wanted
        if self._recorder is None:
            return
        stamp = int(self._pacing.stamps(np.array([self.stepper.t_s]))[0])
        if before is None or before[0] != drive:
            self._recorder.put_drive(stamp, drive)
        if before is None or before[1] != load:
            self._recorder.put_load(stamp, load)

    def advance(self, periods: int = 1) -> None:
        """Advance ``periods`` control periods and publish each (unpaced)."""
        with self._step_lock:
            for _ in range(periods):
                traj = self._advance_one()
                if traj is None:
                    return
                self._publish(traj)

    def _check_timeout(self) -> None:
        timeout = self.settings.command_timeout_s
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
            if self._servo is None:
                traj = self.stepper.advance(self.control_period_s)
            else:
                traj, self._servo_rows = self._servo.advance(self.control_period_s)
        except Exception as exc:  # DivergenceError, or a model bug: never silently
            self.diverged = str(exc)
            self.paused = True
            self.get_logger().error(f"model stopped: {exc}; paused (call ~/reset to go on)")
            return None
        finished = time.perf_counter()
        if self._recorder is not None and self.settings.record_samples:
            # logged on the clock of the other topics' stamps (ROS time in realtime)
            self._recorder.put_samples(traj, int(self._pacing.stamps(traj.t_s[:1])[0]) - sim_ns(traj.t_s[0]))
            self.recorded_samples += len(traj)
        self._periods.add(traj, started, finished)
        return traj

    def _publish(self, traj: Trajectory) -> None:
        self._outputs.publish(traj, self._pacing.stamps, self.settings.publish_rate_Hz,
                              self.settings.waveform_decimation, self.stepper.sample_period_s)
        if self._servo is not None and self._servo_rows is not None:
            rows, self._servo_rows = self._servo_rows, None
            self._servo.publish(rows, int(self._pacing.stamps(rows[:1, 0])[0]))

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
                self._pacing.stop()
                self._wake.wait(0.05)
                self._wake.clear()
                continue
            if self.timing == "realtime" and self._pacing.origin is None:
                self._pacing.start(self.stepper.t_s, self.get_clock().now().nanoseconds)
            with self._step_lock:
                traj = self._advance_one()
            if traj is None:
                continue
            if self.timing == "realtime":
                self._pace(float(traj.t_s[-1]))
            self._publish(traj)

    def _pace(self, sim_end_s: float) -> None:
        """Keep the wall clock's pace; a lag given up counts as an overrun and is reported."""
        if self._pacing.wait(sim_end_s, self.settings.max_lag_s, self._stop) > 0:
            self._counts["overruns"] += 1
            self.get_logger().warning(
                f"falling behind real time: real-time factor {self.real_time_factor():.3g} "
                f"(model {self.model}; step p99 {1e3 * self._periods.step_percentile(99):.2f} ms for a "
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

    def _log_now_ns(self) -> int:
        """The stamp of now: ROS time in realtime, sim time otherwise."""
        return self.get_clock().now().nanoseconds if self.timing == "realtime" else sim_ns(self.stepper.t_s)

    def _record_received(self, subscription, msgtype: str, data: bytes) -> None:
        if self._recorder is not None:
            self._recorder.put_message(subscription.topic_name, msgtype, self._log_now_ns(), data)

    def _on_drive(self, data: bytes) -> None:
        self._record_received(self._drive_sub, FLOAT64_MULTI_ARRAY, data)
        if self._servo is not None:
            with self._lock:
                self._counts["drive_received"] += 1
            self.get_logger().warning(f"cmd/drive ignored: controller {self.settings.controller} drives the motor "
                                      "(targets go to servo/target)", throttle_duration_sec=5.0)
            return

        def apply(drive: DriveCommand) -> None:
            self._last_drive_s = self.stepper.t_s
            self.drive = drive

        self._receive("drive", data, Float64MultiArray, lambda msg: check_drive(msg.data, self._limits), apply)
        self._step_on_command()

    def _step_on_command(self) -> None:
        """lockstep: a command (cmd/drive, or servo/target with an in-loop controller) advances one period."""
        if self.timing == "lockstep" and not self.paused:
            self.advance(1)

    def _on_load(self, data: bytes) -> None:
        self._record_received(self._load_sub, WRENCH_STAMPED, data)

        def check(msg: WrenchStamped) -> LoadCommand:
            f, m = msg.wrench.force, msg.wrench.torque
            return check_load((f.x, f.y, f.z), (m.x, m.y, m.z), self._limits, LoadCapacity.of_params(self.params))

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
        if self._servo is not None:
            self._servo.start(self.stepper)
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
        periods = self.settings.step_periods
        self._in_sim(lambda: self.advance(periods))
        response.success = not self.diverged
        response.message = f"advanced {periods} control period(s) to t = {self.stepper.t_s:.6f} s"
        return response

    # ------------------------------------------------------------ parameters

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in params}
        rebuild = [name for name in changes if name in self._physics or name == "model"]
        if rebuild and not self.paused:
            return SetParametersResult(successful=False, reason=f"{', '.join(rebuild)}: "
                                       + NEEDS_PAUSE.format(node=self.get_fully_qualified_name()))
        try:
            values = self._node_values(changes)
            settings = read(SimSettings, values)
            limits = read(CommandLimits, values, LIMITS)
            if rebuild:
                self._in_sim(lambda: self._rebuild(settings.model, changes))
        except ParameterError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.settings, self._limits = settings, limits
        self._check_load_in_force()
        if "diagnostics_rate_Hz" in changes:
            self._diag_timer.timer_period_ns = int(1e9 / settings.diagnostics_rate_Hz)
        return SetParametersResult(successful=True)

    def _check_load_in_force(self) -> None:
        """Drop a load in force that the limits or the (rebuilt) motor no longer allow: a load
        accepted for a stronger contact would run the rotor away."""
        with self._lock:
            try:
                check_load(*self.load.wrench(), self._limits, LoadCapacity.of_params(self.params))
            except CommandRejected as exc:
                self.load = LoadCommand()
                self.get_logger().warning(f"load in force dropped: {exc}")

    def _rebuild(self, model: str, changes: dict[str, Any]) -> None:
        params = self._model_params(changes)
        if self._servo is not None:
            if model != "averaged":
                raise ParameterError(f"controller {self.settings.controller!r} runs on the averaged model only")
            params = servo_motor(params)
        try:
            stepper = stepper_class(model)(params)
        except Exception as exc:
            raise ParameterError(f"cannot build the {model} model: {exc}") from None
        stepper.t_s = self.stepper.t_s
        self.stepper, self.params = stepper, params
        self._applied = None
        if self._servo is not None:
            self._servo.start(self.stepper)
        self._apply_commands()
        self.diverged = ""
        self._counts["rebuilds"] += 1
        self.get_logger().info(f"model rebuilt ({model}) at t = {stepper.t_s:.6f} s, from rest: "
                               + ", ".join(f"{k} = {v}" for k, v in changes.items()))

    # ----------------------------------------------------------- diagnostics

    def real_time_factor(self, window_s: float = 1.0) -> float:
        """Sim time over wall time across the last ``window_s`` of wall time (0 when idle or paused)."""
        return 0.0 if self.paused else self._periods.real_time_factor(window_s)

    def motion(self) -> tuple[float, float]:
        """Sim time (s) and ωz (rad/s) at the end of the last period: cheap enough to poll."""
        return self.stepper.t_s, self._periods.speed_rad_s()

    def status(self) -> dict[str, Any]:
        """Sim time, real-time factor, speed, and over the last second the arm tip's vibration
        (RMS about the mean, ``tip_rms_m``) and static deviation (``tip_mean_m``), x y z."""
        return {"t_s": self.stepper.t_s, "rtf": self.real_time_factor(),
                "omega_z_rad_s": self._periods.speed_rad_s(), "tip_rms_m": self._periods.tip_rms_m(),
                "tip_mean_m": self._periods.tip_mean_m(),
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
        """The node's diagnostic status (see the package docstring)."""
        self._check_command_publishers()
        with self._lock:
            rtf = self.real_time_factor()
            values = {
                "model": self.model, "timing": self.timing, "paused": str(self.paused),
                "sim_time_s": f"{self.stepper.t_s:.6f}",
                **self._periods.timing_values(rtf, self.control_period_s),
                "published_samples": str(self.published_samples),
                **self._periods.motor_values(),
                **self._periods.tip_values(),
                "drive": " ".join(f"{v:.6g}" for v in self.drive.values()),
                "load_torque_z_Nm": f"{self.load.torque_z_Nm:.6g}",
                "rejected_commands": str(sum(self._rejected.values())),
                **{f"rejected_{reason}": str(count) for reason, count in self._rejected.items()},
                **{key: str(count) for key, count in self._counts.items()},
                "wrong_type_publishers": str(len(self._wrong_type)),
                **(self._servo.values() if self._servo is not None else {}),
            }
            recorder = self._recorder
            if recorder is not None:
                values.update(record=str(self.record_path), record_messages=str(recorder.written),
                              record_backlog=str(recorder.backlog), recorded_samples=str(self.recorded_samples),
                              record_cpu_s=f"{recorder.cpu_s:.3f}")
        return diagnostic_status(
            f"trum_ros sim: {self.get_fully_qualified_name()}", f"trum_{self.params.name}", values,
            paused=self.paused, realtime=self.timing == "realtime", rtf=rtf, wrong_type=self._wrong_type,
            record_error=recorder.error if recorder is not None else None, diverged=self.diverged)

    def _publish_diagnostics(self) -> None:
        msg = DiagnosticArray(status=[self.diagnostics()])
        stamp = self._log_now_ns()
        msg.header.stamp = Time(nanoseconds=stamp).to_msg()
        data = serialize_message(msg)
        self._diag_pub.publish(data)
        if self._recorder is not None:
            self._recorder.put_message(self._diag_pub.topic_name, DIAGNOSTIC_ARRAY, stamp, data)
