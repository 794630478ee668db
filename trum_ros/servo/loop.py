"""The servo in-process with a model stepper, and the scripted seek list both runs share.

The loop reproduces the ``sim`` node's lockstep timing exactly: the first servo period runs
with the drive off (the node's idle command), then each sample of the period's end is read,
the controller computes the next drive and the model advances one servo period with it.
The ``servo`` node does the same over ``cmd/drive``, ``joint_states`` and
``arm_tip/position``, so both give the same samples. With ``delay_samples=1`` the loop
has the realtime sim node's timing instead: each command drives the period after the next.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from trum_ros.model.api import DriveCommand
from trum_ros.model.trajectory import Trajectory
from trum_ros.servo.controller import Measurement, ServoParams, TrackServo, realtime_params
from trum_ros.servo.metrics import FollowingMetrics, SeekMetrics, following_metrics, seek_metrics
from trum_ros.servo.sectors import SectorTiming

#: the seek lengths the benchmark reports (tracks)
BENCHMARK_SEEKS = (1, 10, 100, 1000)
#: timings of the servo node (and of the sim node it runs against)
TIMINGS = ("lockstep", "realtime")
#: the script's timing per node timing: the realtime loop is ≈ 20× slower (500 Hz, one
#: period of delay), and its longer lead-in on track 0 lets the speed integral learn the
#: standing wave's push before the first seek
SCRIPT_TIMING: dict[str, dict[str, float]] = {
    "lockstep": {"dwell_s": 5e-3, "lead_s": 0.4e-3},
    "realtime": {"dwell_s": 120e-3, "lead_s": 80e-3},
}
#: servo periods between a sample and the period its command drives, per timing
DELAY_SAMPLES = {"lockstep": 0, "realtime": 1}


def default_servo_params(timing: str) -> ServoParams:
    """The servo parameters a timing starts from (realtime: :data:`REALTIME_GAINS
    <trum_ros.servo.controller.REALTIME_GAINS>`)."""
    return realtime_params() if timing == "realtime" else ServoParams()


@dataclass(frozen=True)
class ScriptStep:
    """Seek to ``target_track`` and stay there for ``samples`` servo samples."""

    target_track: float
    samples: int


def seek_script(lengths: Sequence[float], params: ServoParams | SectorTiming, dwell_s: float = 5e-3,
                follow_revolutions: int = 0, lead_s: float = 0.4e-3) -> list[ScriptStep]:
    """Track 0 for ``lead_s``, then successive seeks of ``lengths`` tracks (signed), each
    followed for ``dwell_s``, and then ``follow_revolutions`` spindle revolutions on the
    last target.

    Seeks of 1000 tracks or more get twice the dwell (the seek alone takes a few ms)."""
    per_s = params.sample_rate_Hz
    steps, target = [ScriptStep(0.0, max(1, int(round(lead_s * per_s))))], 0.0
    for length in lengths:
        target += float(length)
        dwell = dwell_s * (2.0 if abs(length) >= 1000 else 1.0)
        steps.append(ScriptStep(target, int(round(dwell * per_s))))
    if follow_revolutions:
        steps.append(ScriptStep(target, follow_samples(follow_revolutions, params)))
    return steps


def follow_samples(revolutions: int, params: ServoParams | SectorTiming) -> int:
    """Servo samples that span ``revolutions`` whole spindle revolutions."""
    return int(math.ceil(revolutions * params.samples_per_revolution - 1e-9)) + 1


class ScriptRunner:
    """Hands the scripted targets out sample by sample.

    Parameters
    ----------
    steps : the script; after its last sample :meth:`target` returns None.
    """

    def __init__(self, steps: Sequence[ScriptStep]) -> None:
        self.steps = list(steps)
        self.sample = 0
        self._ends = np.cumsum([s.samples for s in self.steps])

    @property
    def total_samples(self) -> int:
        """Samples in the whole script."""
        return int(self._ends[-1]) if self.steps else 0

    def target(self) -> float | None:
        """Target of the next sample (and count it), None once the script is done."""
        if self.sample >= self.total_samples:
            return None
        index = int(np.searchsorted(self._ends, self.sample, side="right"))
        self.sample += 1
        return self.steps[index].target_track


@dataclass
class ServoRecord:
    """Servo samples of a run (one row per servo sample).

    Attributes
    ----------
    t_s : sample time; pes_track : head − target; target_track, head_track : tracks;
    omega_z_rad_s : rotor speed; effort : controller effort u; hold : drive off by the hold;
    drive : (n, 4) the drive commanded after the sample [V_A, V_B, φ, f].
    """

    t_s: list[float] = field(default_factory=list)
    pes_track: list[float] = field(default_factory=list)
    target_track: list[float] = field(default_factory=list)
    head_track: list[float] = field(default_factory=list)
    omega_z_rad_s: list[float] = field(default_factory=list)
    effort: list[float] = field(default_factory=list)
    hold: list[bool] = field(default_factory=list)
    drive: list[list[float]] = field(default_factory=list)

    def append(self, servo: TrackServo, meas: Measurement, drive: DriveCommand) -> None:
        """Add the controller's view of one sample."""
        s = servo.state
        self.t_s.append(meas.t_s)
        self.pes_track.append(s.pes_track)
        self.target_track.append(s.target_track)
        self.head_track.append(s.head_track)
        self.omega_z_rad_s.append(meas.omega_z_rad_s)
        self.effort.append(s.effort)
        self.hold.append(s.mode == "hold")
        self.drive.append(drive.values())

    def arrays(self) -> dict[str, np.ndarray]:
        """Every column as an array."""
        return {name: np.asarray(getattr(self, name)) for name in self.__dataclass_fields__}


def last_measurement(traj: Trajectory) -> Measurement:
    """The servo's reading of a chunk's last sample."""
    tip = traj.arm_tip_position_m[-1]
    return Measurement(float(traj.t_s[-1]), float(traj.theta_z_rad[-1]),
                       float(traj.angular_velocity_rad_s[-1, 2]), (float(tip[0]), float(tip[1]), float(tip[2])))


def run_in_process(stepper, params: ServoParams, steps: Sequence[ScriptStep],
                   progress: Callable[[float, float], None] | None = None, delay_samples: int = 0) -> ServoRecord:
    """Run the scripted seeks with the controller in the loop of ``stepper``, driving at the
    stepper's drive frequency (``stepper.params.drive.frequency_Hz``).

    Parameters
    ----------
    stepper : :class:`~trum_ros.model.averaged.AveragedStepper` or
        :class:`~trum_ros.model.resolved.ResolvedStepper`, at rest.
    params : servo parameters.
    steps : the script (:func:`seek_script`).
    progress : called with (simulated s, total s) after each sample.
    delay_samples : servo periods between a sample and the period its command drives: 0 is
        the lockstep sim node; 1 is the realtime one, which is already computing the next
        period when the command arrives.
    """
    drive_frequency_Hz = stepper.params.drive.frequency_Hz
    servo, script, record = TrackServo(params, drive_frequency_Hz), ScriptRunner(steps), ServoRecord()
    period = params.sample_period_s
    idle = DriveCommand.off(drive_frequency_Hz)  # the sim's idle
    in_flight = deque([idle] * (delay_samples + 1))
    total = script.total_samples * period
    stepper.set_drive(in_flight.popleft())
    traj = stepper.advance(period)
    while (target := script.target()) is not None:
        servo.set_target(target)
        meas = last_measurement(traj)
        drive = servo.step(meas)
        record.append(servo, meas, drive)
        in_flight.append(drive)
        stepper.set_drive(in_flight.popleft())
        traj = stepper.advance(period)
        if progress is not None:
            progress(script.sample * period, total)
    return record


def evaluate(record: ServoRecord, params: ServoParams, follow_revolutions: int
             ) -> tuple[list[SeekMetrics], FollowingMetrics | None]:
    """Seek metrics of every target change and, when the script ends with
    ``follow_revolutions`` of track following, its PES 3σ figures."""
    a = record.arrays()
    target = a["target_track"]
    seeks = seek_metrics(a["t_s"], a["pes_track"], target)
    following = None
    if follow_revolutions:
        revolution = 60.0 / params.spindle_rpm
        samples = follow_samples(follow_revolutions, params)
        following = following_metrics(a["t_s"][-samples:], a["pes_track"][-samples:], revolution,
                                      int(round(params.samples_per_revolution)))
    return seeks, following
