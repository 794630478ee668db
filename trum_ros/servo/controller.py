"""Track-seek and track-following controller for a TRUM-driven HDD arm.

Units: positions in tracks, speeds in tracks/s; positive tracks are positive θz (the drive
phase φ = −90° turns the rotor that way). The controller is a mode-switching servo whose
law depends on what the drive mode makes of the TRUM:

* **phase mode: a floating double integrator.** At full voltage the standing part of the
  wave (cos φ) lifts the rotor off the teeth and the travelling part (sin φ) pushes it. The
  law is a proximate time-optimal servo (PTOS, Workman 1987): the speed reference is
  √(2·a·|e|) − a/(2·k1) far from the target (a = ``profile_acceleration_track_s2``) and
  k1·e near it, and the effort is proportional to the speed error. Near the target a speed
  integral (``integral_band_track``) cancels the slow push of the standing wave, and a
  phase lead cancels the lag of the stator's wave envelope.
* **amplitude and frequency modes: a speed source.** With a travelling wave the teeth grip
  the rotor and drag it to the wave's no-load speed within ≈ 0.3 ms at small speeds
  (:mod:`trum_ros.servo.speed_map`). The same PTOS reference, with its own slope
  ``source_position_gain_1_s``, is the speed command, plus ``source_speed_feedback`` times
  the speed error; the mode's measured speed map turns it into the drive whose steady speed
  it is. At the target the command, and with it the voltage, goes to 0 and friction holds
  the rotor.
* **hold** (optional, off by default): when the point where the rotor would stop with the
  drive off (the position plus speed × ``coast_time_s``) lies within ``hold_band_track``
  of the target, and the speed is below ``hold_speed_track_s``, the drive is switched off:
  the rotor coasts to a stop and friction holds it there (what a TRUM does with no drive),
  until the predicted stop leaves ``release_band_track``. Measured: each release, the
  50 V drive coming back on, kicks the head by 0.1–0.3 track, while the continuous loop
  (phase mode) holds the PES within ±0.01 track; hence off by default.

The effort u ∈ [−1, 1] becomes a drive command by :class:`DriveMap` in one of three ways a
TRUM is driven: the phase difference magnitude (sin φ scales the travelling part of the
wave), the voltage amplitude of both phases, or the drive frequency (the speed falls above
the resonance; the slowest fifth of the speed range is reached by the voltage at the
highest frequency, see :mod:`trum_ros.servo.speed_map`). In the speed-source modes u is the
commanded speed as a fraction of the map's fastest. The direction is the sign of φ in every
mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trum_ros.model.api import DriveCommand
from trum_ros.model.parameter import ParameterError, param, validate
from trum_ros.model.params import ModelParams
from trum_ros.servo.speed_map import SpeedMap, speed_map_at

DRIVE_MODES = ("amplitude", "phase", "frequency")


#: the default motor, whose arm the servo's defaults are for
_MOTOR = ModelParams()


@dataclass
class ServoParams:
    """Servo parameters (SI units unless the name says tracks); every field is a
    :func:`~trum_ros.model.parameter.param` with its meaning, range and source.

    The drive frequency is the motor's (``drive.frequency_Hz`` of its config): the
    controller is given it (:class:`TrackServo`), it is not a servo parameter.
    """

    track_pitch_m: float = param(
        75e-9, 1e-9, 1e-5, read_only=True, description="track pitch at the head",
        source='assumed: ≈ 340 ktpi, a 2015-era 2.5" drive (500 GB–1 TB per platter, 300–400 ktpi)')
    arm_length_m: float = param(
        _MOTOR.rotor.arm_length_m, 1e-4, 1.0, read_only=True,
        description="moment arm from the motor axis to the head",
        source="the model's rotor.arm_length_m (chapter 6: 20 mm)")
    sample_rate_Hz: float = param(
        25e3, 1.0, 1e6, read_only=True, description="servo sample rate (servo sectors per second)",
        source='assumed: a 2.5" drive at 7200 rpm with ≈ 210 servo sectors; 40 µs is a whole number of '
               "the averaged model's step")
    spindle_rpm: float = param(
        7200.0, 1.0, 1e5, read_only=True,
        description="spindle speed; one revolution is the period of the repeatable runout",
        source="assumed: a 7200 rpm drive")
    drive_mode: str = param(
        "amplitude", choices=DRIVE_MODES, read_only=True,
        description="how the effort drives the TRUM (see DriveMap): the voltage amplitude of both phases, "
                    "the phase difference, or the drive frequency",
        source="measured: the amplitude mode's speed-source law settles every benchmark seek on both springs "
               "with and without the imperfections of cases 3 and 4, and the rotor stands still on the track "
               "with the drive off; in the phase mode the floating rotor settles faster over one track but is "
               "moved by the imperfections (the 100-track seek of case 3 and the 10- and 100-track seeks of "
               "case 4 do not settle in 5 ms)")
    max_voltage_V: float = param(
        50.0, 1e-3, 1000.0, read_only=True,
        description="amplitude of both phases at full effort; in the speed-source modes a limit on the speed "
                    "map's voltages",
        source="the motor's 50 V rating (the speed maps' full-effort voltage)")
    min_sin_phase: float = param(
        0.0, 0.0, 1.0, unit="1", read_only=True, description="sin φ at the smallest effort (phase mode)",
        source="assumed: the whole range of sin φ")
    acceleration_track_s2: float = param(
        2.735e9, 1.0, 1e15, read_only=True,
        description="A, the rotor's acceleration per unit effort at small effort (phase mode)",
        source="measured in phase mode on the default motor by python -m trum_ros.servo.push_gain: 10 255 rad/s² "
               "per unit sin φ about sin φ = 0 (the rotor floats on the standing wave and the travelling part "
               "pushes it)")
    profile_acceleration_track_s2: float = param(
        4e8, 1.0, 1e15, read_only=True, description="deceleration the PTOS speed profile asks for",
        source="half the ≈ 3000 rad/s² the default motor gives at full effort (stall torque over the rotor "
               "inertia)")
    position_gain_1_s: float = param(
        2778.0, 1e-3, 1e7, read_only=True,
        description="k1 of the phase mode: the slope of the linear part of the speed reference",
        source="k1 = ωn/(2ζ) with ωn = 5000 rad/s, ζ = 0.9 (measured: 7000 rad/s overshoots a 10-track seek "
               "by half a track, 3000 rad/s settles it 0.8 ms later)")
    speed_gain_1_s: float = param(
        9000.0, 1e-3, 1e8, read_only=True,
        description="k2 of the phase mode: the effort is k2·(speed reference − speed)/A",
        source="k2 = 2ζωn with ωn = 5000 rad/s, ζ = 0.9: the linear zone is a double integrator closed at ωn")
    speed_integral_gain_1_s2: float = param(
        1.67e7, 0.0, 1e12, read_only=True,
        description="ki of the phase mode: the integral of ki·(speed reference − speed)/A is added to the "
                    "effort; it cancels the small push of the standing wave (≈ 0.1 % effort) that would "
                    "otherwise leave a static PES",
        source="assumed: the integral's zero at ki/k2 ≈ 1900 rad/s, below ωn = 5000 rad/s")
    integral_band_track: float = param(
        20.0, 1e-6, 1e9, read_only=True,
        description="the speed integral runs only while |PES| is below this (no wind-up during a seek) and is "
                    "cleared outside it",
        source="assumed: about the linear zone of the speed reference (a/(2·k1²) ≈ 26 tracks)")
    lead_time_s: float = param(
        0.3e-3, 0.0, 1.0, read_only=True,
        description="phase lead τ on the effort (phase mode), u + τ·du/dt: cancels the lag of the stator's "
                    "wave envelope",
        source="the envelope's time constant 2Q/ω ≈ 0.3 ms for Q = 120 at 121 kHz")
    source_position_gain_1_s: float = param(
        5000.0, 1e-3, 1e7, read_only=True,
        description="k1 of the speed-source modes (amplitude, frequency): the slope of the speed command's "
                    "linear part",
        source="measured at 25 kHz: the plant is the speed map behind the envelope's lag (90 % of a speed step "
               "in 0.3 ms); 5000 1/s settles the 1- to 1000-track seeks with no overshoot on both springs, "
               "with and without the imperfections of cases 3 and 4; 8000 1/s overshoots a 10-track seek by "
               "half a track")
    source_speed_feedback: float = param(
        4.0, 0.0, 1e3, unit="1", read_only=True,
        description="the speed command is the reference plus this times the speed error",
        source="measured: 4 makes the loop 5× less sensitive to a speed map that is off (another motor, a "
               "load), at the same settling")
    coast_time_s: float = param(
        0.5e-3, 0.0, 1.0, read_only=True,
        description="stopping distance over speed after the drive is switched off (the wave decays and "
                    "friction stops the rotor)",
        source="measured on the default motor: 0.8–1.4 ms after a steady or accelerating drive; 0.5 ms, "
               "shorter, as the servo switches off while decelerating")
    hold_band_track: float = param(
        0.0, 0.0, 1e6, read_only=True,
        description="|predicted stop − target| below which (and speed below hold_speed_track_s) the drive "
                    "is switched off; 0: never",
        source="measured: each release kicks the head by 0.1–0.3 track, the continuous loop holds ±0.01 "
               "track; hence off")
    hold_speed_track_s: float = param(
        1000.0, 0.0, 1e12, read_only=True, description="speed below which the hold may begin",
        source="assumed: a slow approach (75 µm/s at 75 nm tracks)")
    release_band_track: float = param(
        0.08, 1e-6, 1e6, read_only=True, description="|predicted stop − target| above which a hold ends",
        source="assumed: inside the ±0.1 track write window")

    def __post_init__(self) -> None:
        validate(self)
        if self.release_band_track < self.hold_band_track:
            raise ParameterError(f"release_band_track = {self.release_band_track} must not be below "
                                 f"hold_band_track = {self.hold_band_track}")

    @property
    def sample_period_s(self) -> float:
        """One servo sample."""
        return 1.0 / self.sample_rate_Hz

    @property
    def samples_per_revolution(self) -> float:
        """Servo samples per spindle revolution (need not be whole)."""
        return self.sample_rate_Hz * 60.0 / self.spindle_rpm

    @property
    def track_per_rad(self) -> float:
        """Tracks per radian of arm rotation."""
        return self.arm_length_m / self.track_pitch_m


#: The servo's gains for ``realtime`` timing over ROS (:func:`realtime_params`): 500 Hz
#: against a sim node paced to the wall clock with 2 ms control periods (at the sim's default
#: 1 ms the node takes ≈ 92 % of a core on its own and, with a command arriving every
#: period, falls behind: its lag adds periods of delay and the loop goes unstable). The
#: command answering the state at t_k arrives while [t_k, t_k + T] is already being
#: computed, so it acts over [t_k + T, t_k + 2T]: one period of delay on top of the
#: zero-order hold. Derived from the discrete-time loop of the linearised plant (the rotor's
#: acceleration follows the effort as A·u through the wave envelope's ≈ 0.3 ms lag; 2 ms
#: samples, one period of delay): ωn = 150 rad/s, ζ = 0.7 (k1 = ωn/2ζ, k2 = 2ζωn),
#: ki = 4.5·10⁴ 1/s² (the integral's zero at ≈ 1.4·ωn) and a 2 ms lead put the slowest
#: closed-loop pole at |z| = 0.85 per sample, the best of a grid over ωn, ζ, ki and τ. The
#: model's plant has more lag at this loop's crossover than that double integrator (the
#: friction's drag, ≈ 95 1/s at the hold point, and the floating rotor's height), so the loop
#: runs below its design gain: its A is 1.45 times the measured one (``phase`` mode,
#: 10 255 rad/s² per unit effort, :mod:`trum_ros.servo.push_gain`). Measured in-process
#: with the delay: at the measured A a 10-track seek rings at ±20 tracks, at 1.45 times it
#: settles on both springs (at 1.16 times, which the staircase quadrature's plant took, it
#: does not settle within 0.1 track). The integral is never cleared (band
#: 10⁶ tracks): at this bandwidth the standing wave's push (≈ 0.1 % effort, 7 rad/s²) would
#: otherwise throw the head tens of tracks after every long seek, so the integral is kept as
#: the estimate of that push; the lead-in on track 0 (the node's ``lead_s``) lets it learn
#: the push before the first seek. The speed-source modes (the default ``amplitude``), a
#: pure integrator behind the delay, take k1 = 120 1/s and no speed feedback (measured
#: in-process with the delay: 150 1/s overshoots a 10-track seek by 0.07 track, 0.5 speed
#: feedback at 150 1/s by 0.4 track) and settle 1-, 10-, 100- and 1000-track seeks in 14,
#: 22, 32 and 36 ms, against the phase mode's 34, 38, 56 and 92 ms; at the target the
#: rotor stands on the teeth with the drive off, so a late state does not disturb it.
REALTIME_GAINS = {
    "sample_rate_Hz": 500.0,
    "acceleration_track_s2": 1.45 * ServoParams().acceleration_track_s2,
    "position_gain_1_s": 107.0,
    "speed_gain_1_s": 210.0,
    "speed_integral_gain_1_s2": 4.5e4,
    "lead_time_s": 2e-3,
    "integral_band_track": 1e6,
    "source_position_gain_1_s": 120.0,
    "source_speed_feedback": 0.0,
}


def realtime_params(**overrides) -> ServoParams:
    """Servo parameters for ``realtime`` timing: :data:`REALTIME_GAINS` over the defaults,
    then ``overrides``."""
    return ServoParams(**{**REALTIME_GAINS, **overrides})


class DriveMap:
    """Effort u ∈ [−1, 1] to a drive command; u = 0 switches the drive off (0 V).

    Parameters
    ----------
    params : the servo parameters (mode, voltages).
    drive_frequency_Hz : the motor's drive frequency (its config's ``drive.frequency_Hz``):
        the phase mode's frequency and the base of the speed maps' frequencies.
    """

    def __init__(self, params: ServoParams, drive_frequency_Hz: float) -> None:
        self.params = params
        self.drive_frequency_Hz = drive_frequency_Hz
        self.speed_map: SpeedMap | None = (None if params.drive_mode == "phase"
                                           else speed_map_at(params.drive_mode, drive_frequency_Hz))

    def __call__(self, effort: float) -> DriveCommand:
        p = self.params
        magnitude = min(1.0, abs(effort))
        if magnitude == 0.0:
            return DriveCommand(0.0, 0.0, -math.pi / 2, self.drive_frequency_Hz)
        direction = -math.copysign(1.0, effort)  # φ = −90° turns the rotor in +z
        if self.speed_map is None:
            sin_phi = p.min_sin_phase + (1.0 - p.min_sin_phase) * magnitude
            return DriveCommand(p.max_voltage_V, p.max_voltage_V, direction * math.asin(sin_phi),
                                self.drive_frequency_Hz)
        volts, frequency = self.speed_map.drive(magnitude * self.speed_map.top_speed_track_s)
        volts = min(volts, p.max_voltage_V)
        return DriveCommand(volts, volts, direction * math.pi / 2, frequency)


@dataclass(frozen=True)
class Measurement:
    """What the servo reads at one sample: ``joint_states`` and ``arm_tip/position``.

    Attributes
    ----------
    t_s : sample time.
    theta_z_rad : rotor angle (joint position).
    omega_z_rad_s : rotor speed (joint velocity).
    tip_m : arm-tip point (x, y, z) in ``trum_stator``.
    """

    t_s: float
    theta_z_rad: float
    omega_z_rad_s: float
    tip_m: tuple[float, float, float]


def head_angle_rad(theta_z_rad: float, tip_x_m: float, tip_y_m: float) -> float:
    """Angle of the arm tip about the motor axis, continuous with θz.

    The tip's own angle, atan2(y, x), carries the rotor's lateral motion and the arm's
    vibration across the tracks; it is unwrapped onto θz's turn.
    """
    offset = math.atan2(tip_y_m, tip_x_m) - theta_z_rad
    return theta_z_rad + math.remainder(offset, 2.0 * math.pi)


@dataclass
class ServoState:
    """What the controller keeps between samples."""

    target_track: float = 0.0
    mode: str = "seek"
    effort: float = 0.0
    integral: float = 0.0
    command: float = 0.0
    pes_track: float = math.nan
    head_track: float = math.nan
    origin_rad: float = math.nan


class TrackServo:
    """The seek / track-following controller: one :meth:`step` per servo sample.

    Parameters
    ----------
    params : servo parameters.
    drive_frequency_Hz : the motor's drive frequency (its config's ``drive.frequency_Hz``).

    Notes
    -----
    Track 0 is where the head is at the first sample (the rotor angle there is the origin).
    """

    def __init__(self, params: ServoParams, drive_frequency_Hz: float) -> None:
        self.params = params
        self.drive_map = DriveMap(params, drive_frequency_Hz)
        self.state = ServoState()

    def set_target(self, track: float) -> None:
        """Seek to ``track`` (tracks from the origin); takes effect at the next sample."""
        if not math.isfinite(track):
            raise ValueError(f"target track {track!r} must be finite")
        self.state.target_track = float(track)

    def speed_reference(self, error_track: float, position_gain_1_s: float) -> float:
        """PTOS speed reference (tracks/s) for the error target − head (tracks), linear
        zone of slope ``position_gain_1_s``."""
        a = self.params.profile_acceleration_track_s2
        k1 = position_gain_1_s
        linear = a / (2.0 * k1 * k1)  # where √(2 a |e|) − a / (2 k1) meets k1·e with equal slope
        if abs(error_track) <= linear:
            return k1 * error_track
        return math.copysign(math.sqrt(2.0 * a * abs(error_track)) - a / (2.0 * k1), error_track)

    def step(self, meas: Measurement) -> DriveCommand:
        """Read one sample and return the drive for the next servo period."""
        p, s = self.params, self.state
        angle = head_angle_rad(meas.theta_z_rad, meas.tip_m[0], meas.tip_m[1])
        if math.isnan(s.origin_rad):
            s.origin_rad = angle
        s.head_track = (angle - s.origin_rad) * p.track_per_rad
        speed = meas.omega_z_rad_s * p.track_per_rad
        s.pes_track = s.head_track - s.target_track
        return self.drive_map(self.effort(-s.pes_track, speed))

    def effort(self, error_track: float, speed_track_s: float) -> float:
        """The effort u for the error target − head and the head's speed (tracks, tracks/s);
        keeps the mode, the integral and the lead's memory in :attr:`state`."""
        p, s = self.params, self.state
        error, speed = error_track, speed_track_s
        stop_error = abs(error - speed * p.coast_time_s)
        if s.mode == "hold" and stop_error > p.release_band_track:
            s.mode = "seek"
        elif s.mode == "seek" and stop_error < p.hold_band_track and abs(speed) < p.hold_speed_track_s:
            s.mode = "hold"
        if s.mode == "hold":
            s.effort = s.integral = s.command = 0.0
        elif p.drive_mode == "phase":
            s.effort = self._push_effort(error, speed)
        else:
            s.effort = self._speed_effort(error, speed)
        return s.effort

    def _push_effort(self, error: float, speed: float) -> float:
        """Phase mode: the effort accelerates the floating rotor (PTOS, speed integral, lead)."""
        p, s = self.params, self.state
        speed_error = (self.speed_reference(error, p.position_gain_1_s) - speed) / p.acceleration_track_s2
        integral = 0.0
        if abs(error) < p.integral_band_track:
            integral = s.integral + p.speed_integral_gain_1_s2 * speed_error * p.sample_period_s
        u = p.speed_gain_1_s * speed_error + integral
        effort = float(np.clip(u, -1.0, 1.0))
        if effort == u:  # no wind-up while saturated
            s.integral = integral
        previous, s.command = s.command, effort
        return float(np.clip(s.command + p.lead_time_s * p.sample_rate_Hz * (s.command - previous), -1.0, 1.0))

    def _speed_effort(self, error: float, speed: float) -> float:
        """Speed-source modes: the effort is the commanded speed over the map's fastest."""
        p = self.params
        reference = self.speed_reference(error, p.source_position_gain_1_s)
        command = reference + p.source_speed_feedback * (reference - speed)
        return float(np.clip(command / self.drive_map.speed_map.top_speed_track_s, -1.0, 1.0))
