"""The sim node's diagnostics: period summaries, real-time factor, step-time percentiles,
and the ``DiagnosticStatus`` level and message."""

from __future__ import annotations

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from trum_ros.model.outputs import period_summary
from trum_ros.model.trajectory import Trajectory


# The columns of a period's summary row.
WALL, SIM, STEP, P_IN, P_OUT, CONTACT, AMPLITUDE, OMEGA = range(8)
TIP_MEAN = slice(8, 11)
TIP_VARIANCE = slice(11, 14)
TIP_STATIC = slice(14, 17)  # the mean of the tip's quasi-static deviation (z: the lift)
COLUMNS = 17


class PeriodLog:
    """The summaries of the last control periods, appended on the simulation thread and
    read on any other.

    Rows of NumPy columns in a ring (``capacity`` periods: 16 s at 1 ms periods), so a
    reader's window is one slice and its statistics are vectorised: the diagnostics and the
    status line read it several times a second while the model thread waits for the GIL.
    """

    def __init__(self, capacity: int = 16384) -> None:
        self._rows = np.zeros((capacity, COLUMNS))
        self._count = 0  # rows written; a row is complete before the count includes it

    def add(self, traj: Trajectory, started_s: float, finished_s: float) -> None:
        """Summarise one control period stepped between wall times ``started_s`` and ``finished_s``."""
        p_in, p_out, share, amplitude, tip_mean, tip_variance, tip_static = period_summary(
            traj.input_power_W, traj.output_power_W, traj.contact_fraction, traj.modal_m, traj.arm_tip_vibration_m,
            traj.arm_tip_quasi_static_m)
        row = self._rows[self._count % len(self._rows)]
        row[:8] = (finished_s, traj.t_s[-1], finished_s - started_s, p_in, p_out, share, amplitude,
                   traj.angular_velocity_rad_s[-1, 2])
        row[TIP_MEAN], row[TIP_VARIANCE], row[TIP_STATIC] = tip_mean, tip_variance, tip_static
        self._count += 1

    def recent(self, window_s: float = 1.0) -> np.ndarray:
        """The rows of the periods finished within ``window_s`` of wall time before the last
        one, oldest first."""
        count, capacity = self._count, len(self._rows)
        head = count % capacity
        # oldest first; the row at ``head`` is the next one the writer fills
        parts = [self._rows[head + 1:], self._rows[:head]] if count > capacity else [self._rows[:count]]
        parts = [part for part in parts if len(part)]
        if not parts:
            return np.zeros((0, COLUMNS))
        since = parts[-1][-1, WALL] - window_s
        if len(parts) == 2 and parts[1][0, WALL] >= since:
            older = parts[0][np.searchsorted(parts[0][:, WALL], since):]
            return np.concatenate([older, parts[1]])
        newest = parts[-1]
        return newest[np.searchsorted(newest[:, WALL], since):].copy()

    def real_time_factor(self, window_s: float = 1.0) -> float:
        """Sim time over wall time across the last ``window_s`` of wall time (0 when idle)."""
        recent = self.recent(window_s)
        if len(recent) < 2 or time.perf_counter() - recent[-1, WALL] > window_s:
            return 0.0
        return (recent[-1, SIM] - recent[0, SIM]) / max(recent[-1, WALL] - recent[0, WALL], 1e-9)

    def step_percentile(self, q: float | list[float]) -> float | np.ndarray:
        """The ``q``-th percentile(s) of the wall time one period took to step, over the last 10 s."""
        steps = self.recent(10.0)[:, STEP]
        return np.percentile(steps, q) if len(steps) else np.zeros_like(q, dtype=float)

    def speed_rad_s(self) -> float:
        """ωz at the end of the last period (0 before the first)."""
        count = self._count
        return float(self._rows[(count - 1) % len(self._rows), OMEGA]) if count else 0.0

    def tip_mean_m(self) -> np.ndarray:
        """Mean arm-tip deviation (x, y, z) over the last second, quasi-static part and
        vibration together: the static deviation, e.g. the rotor's lift on the wave in z."""
        recent = self.recent()
        return (recent[:, TIP_STATIC] + recent[:, TIP_MEAN]).mean(axis=0) if len(recent) else np.zeros(3)

    def tip_rms_m(self) -> np.ndarray:
        """RMS of the arm-tip vibration (x, y, z) about its mean over the last second: the
        periods' variances plus the spread of their means (the periods are equally long)."""
        recent = self.recent()
        if not len(recent):
            return np.zeros(3)
        return np.sqrt(recent[:, TIP_VARIANCE].mean(axis=0) + recent[:, TIP_MEAN].var(axis=0))

    def tip_values(self) -> dict[str, str]:
        """The diagnostic values of the arm tip over the last second: ``arm_tip_rms_m``, the
        vibration about the mean, and ``arm_tip_mean_m``, the static deviation (x y z)."""
        return {"arm_tip_rms_m": " ".join(f"{v:.4g}" for v in self.tip_rms_m()),
                "arm_tip_mean_m": " ".join(f"{v:.4g}" for v in self.tip_mean_m())}

    def timing_values(self, rtf: float, control_period_s: float) -> dict[str, str]:
        """The diagnostic values of the pace: real-time factor, step times, control period."""
        p50, p99, p100 = 1e3 * self.step_percentile([50, 99, 100])
        return {"real_time_factor": f"{rtf:.4g}", "step_time_p50_ms": f"{p50:.3f}",
                "step_time_p99_ms": f"{p99:.3f}", "step_time_max_ms": f"{p100:.3f}",
                "control_period_ms": f"{1e3 * control_period_s:g}"}

    def motor_values(self) -> dict[str, str]:
        """The diagnostic values of the motor over the last second: speed, power, efficiency,
        stator amplitude, contact."""
        recent = self.recent()
        p_in, p_out, share, amplitude = recent[:, [P_IN, P_OUT, CONTACT, AMPLITUDE]].mean(axis=0) \
            if len(recent) else np.zeros(4)
        return {"speed_rad_s": f"{self.speed_rad_s():.6g}",
                "input_power_W": f"{p_in:.6g}", "output_power_W": f"{p_out:.6g}",
                "efficiency": f"{p_out / p_in:.4g}" if p_in > 0 else "nan",
                "stator_amplitude_m": f"{amplitude:.4g}",
                "contact_fraction": f"{share:.4g}",
                "contact_state": "in contact" if share > 0 else "no contact"}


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
