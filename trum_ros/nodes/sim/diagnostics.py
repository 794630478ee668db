"""The sim node's diagnostics: period summaries, real-time factor, step-time percentiles,
and the ``DiagnosticStatus`` level and message."""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from trum_ros.model.outputs import period_summary
from trum_ros.model.trajectory import Trajectory


@dataclass
class Period:
    """Summary of one control period (for diagnostics and the status line)."""

    wall_s: float
    sim_s: float
    step_s: float
    input_power_W: float
    output_power_W: float
    contact_fraction: float
    stator_amplitude_m: float
    tip_mean_m: np.ndarray
    tip_variance_m2: np.ndarray
    omega_z_rad_s: float


class PeriodLog:
    """The summaries of the last control periods (4096 of them: seconds at 1 ms periods),
    appended on the simulation thread and read on any other."""

    def __init__(self) -> None:
        self._periods: deque[Period] = deque(maxlen=4096)

    def add(self, traj: Trajectory, started_s: float, finished_s: float) -> None:
        """Summarise one control period stepped between wall times ``started_s`` and ``finished_s``."""
        p_in, p_out, share, amplitude, tip_mean, tip_variance = period_summary(
            traj.input_power_W, traj.output_power_W, traj.contact_fraction, traj.modal_m, traj.arm_tip_vibration_m)
        self._periods.append(Period(finished_s, float(traj.t_s[-1]), finished_s - started_s, p_in, p_out, share,
                                    amplitude, tip_mean, tip_variance, float(traj.angular_velocity_rad_s[-1, 2])))

    def recent(self, window_s: float = 1.0) -> list[Period]:
        """The periods finished within ``window_s`` of wall time before the last one, oldest
        first (walked from the newest: the status line and the demo read this often)."""
        periods = list(self._periods)  # (one C call: atomic against the sim thread's append)
        if not periods:
            return []
        start, since = len(periods) - 1, periods[-1].wall_s - window_s
        while start > 0 and periods[start - 1].wall_s >= since:
            start -= 1
        return periods[start:]

    def real_time_factor(self, window_s: float = 1.0) -> float:
        """Sim time over wall time across the last ``window_s`` of wall time (0 when idle)."""
        recent = self.recent(window_s)
        if len(recent) < 2 or time.perf_counter() - recent[-1].wall_s > window_s:
            return 0.0
        return (recent[-1].sim_s - recent[0].sim_s) / max(recent[-1].wall_s - recent[0].wall_s, 1e-9)

    def step_percentile(self, q: float) -> float:
        """The ``q``-th percentile of the wall time one period took to step, over the last 10 s."""
        steps = [p.step_s for p in self.recent(10.0)]
        return float(np.percentile(steps, q)) if steps else 0.0

    def speed_rad_s(self) -> float:
        """ωz at the end of the last period (0 before the first)."""
        try:
            return self._periods[-1].omega_z_rad_s
        except IndexError:
            return 0.0

    def tip_mean_m(self) -> np.ndarray:
        """Mean arm-tip deviation (x, y, z) over the last second: the static part, e.g. the
        rotor's lift on the wave in z."""
        recent = self.recent()
        return np.mean([p.tip_mean_m for p in recent], axis=0) if recent else np.zeros(3)

    def tip_rms_m(self) -> np.ndarray:
        """RMS of the arm-tip vibration (x, y, z) about its mean over the last second: the
        periods' variances plus the spread of their means (the periods are equally long)."""
        recent = self.recent()
        if not recent:
            return np.zeros(3)
        means = np.array([p.tip_mean_m for p in recent])
        variance = np.mean([p.tip_variance_m2 for p in recent], axis=0) + means.var(axis=0)
        return np.sqrt(variance)

    def tip_values(self) -> dict[str, str]:
        """The diagnostic values of the arm tip over the last second: ``arm_tip_rms_m``, the
        vibration about the mean, and ``arm_tip_mean_m``, the static deviation (x y z)."""
        return {"arm_tip_rms_m": " ".join(f"{v:.4g}" for v in self.tip_rms_m()),
                "arm_tip_mean_m": " ".join(f"{v:.4g}" for v in self.tip_mean_m())}

    def timing_values(self, rtf: float, control_period_s: float) -> dict[str, str]:
        """The diagnostic values of the pace: real-time factor, step times, control period."""
        return {"real_time_factor": f"{rtf:.4g}",
                "step_time_p50_ms": f"{1e3 * self.step_percentile(50):.3f}",
                "step_time_p99_ms": f"{1e3 * self.step_percentile(99):.3f}",
                "step_time_max_ms": f"{1e3 * self.step_percentile(100):.3f}",
                "control_period_ms": f"{1e3 * control_period_s:g}"}

    def motor_values(self) -> dict[str, str]:
        """The diagnostic values of the motor over the last second: speed, power, efficiency,
        stator amplitude, contact."""
        recent = self.recent()

        def mean(attr: str) -> float:
            return float(np.mean([getattr(p, attr) for p in recent])) if recent else 0.0

        p_in, p_out = mean("input_power_W"), mean("output_power_W")
        return {"speed_rad_s": f"{recent[-1].omega_z_rad_s if recent else 0.0:.6g}",
                "input_power_W": f"{p_in:.6g}", "output_power_W": f"{p_out:.6g}",
                "efficiency": f"{p_out / p_in:.4g}" if p_in > 0 else "nan",
                "stator_amplitude_m": f"{mean('stator_amplitude_m'):.4g}",
                "contact_fraction": f"{mean('contact_fraction'):.4g}",
                "contact_state": "in contact" if mean("contact_fraction") > 0 else "no contact"}


def diagnostic_status(name: str, hardware_id: str, values: dict[str, str], *, paused: bool, realtime: bool,
                      rtf: float, wrong_type: dict[bytes, str], record_error: BaseException | None,
                      diverged: str) -> DiagnosticStatus:
    """The status with its level and message: the worst of paused (OK), behind real time or
    wrong-type publishers (WARN), a failed log or a stopped model (ERROR)."""
    level, message = DiagnosticStatus.OK, "running"
    if paused:
        message = "paused"
    if realtime and not paused and 0 < rtf < 0.95:
        level, message = DiagnosticStatus.WARN, f"falling behind real time (real-time factor {rtf:.3g})"
    if wrong_type:
        level = DiagnosticStatus.WARN
        message = f"wrong-type publishers on the command topics: {sorted(wrong_type.values())}"
    if record_error is not None:
        level, message = DiagnosticStatus.ERROR, f"recording failed: {record_error}"
    if diverged:
        level, message = DiagnosticStatus.ERROR, f"model stopped: {diverged}"
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])
