"""Track-seek and track-following controller for a TRUM-driven HDD arm.

Units: positions in tracks, speeds in tracks/s; positive tracks are positive θz (the drive
phase φ = −90° turns the rotor that way). The controller is a mode-switching servo:

* **seek and settle**: a proximate time-optimal servo (PTOS, Workman 1987): the speed
  reference is √(2·a·|e|) − a/(2·k1) far from the target (a =
  ``profile_acceleration_track_s2``) and k1·e near it, and the effort is proportional to
  the speed error.
  Near the target a speed integral (``integral_band_track``) cancels the slow push of the
  standing wave, and a phase lead cancels the lag of the stator's wave envelope.
* **hold** (optional, off by default): when the point where the rotor would stop with the
  drive off (the position plus speed × ``coast_time_s``) lies within ``hold_band_track``
  of the target, and the speed is below ``hold_speed_track_s``, the drive is switched off:
  the rotor coasts to a stop and friction holds it there (what a TRUM does with no drive),
  until the predicted stop leaves ``release_band_track``. Measured: each release, the
  50 V drive coming back on, kicks the head by 0.1–0.3 track, while the continuous loop
  (phase mode) holds the PES within ±0.01 track; hence off by default.

The effort u ∈ [−1, 1] becomes a drive command by :class:`DriveMap` in one of three ways a
TRUM is driven: the voltage amplitude of both phases, the phase difference magnitude (sin φ
scales the travelling part of the wave) or the drive frequency (the speed falls away from
the resonance); the direction is the sign of φ in every mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trum_ros.model.stepper import DriveCommand

DRIVE_MODES = ("amplitude", "phase", "frequency")


@dataclass
class ServoParams:
    """Servo parameters (SI units unless the name says tracks).

    Attributes
    ----------
    track_pitch_m : track pitch at the head. 75 nm: ≈ 340 ktpi, a 2015-era 2.5" drive
        (500 GB–1 TB per platter, 300–400 ktpi); assumed.
    arm_length_m : moment arm from the motor axis to the head (the model's
        ``rotor.arm_length_m``, 20 mm).
    sample_rate_Hz : servo sample rate (servo sectors per second). 25 kHz: a 2.5" drive at
        7200 rpm with ≈ 210 servo sectors; 40 µs is a whole number of the averaged model's step.
    spindle_rpm : spindle speed; one revolution is the period of the repeatable runout.
    drive_mode : ``amplitude``, ``phase`` or ``frequency`` (see :class:`DriveMap`).
    max_voltage_V : amplitude of both phases at full effort (the motor's 50 V rating).
    dead_voltage_V : amplitude at the smallest effort (``amplitude`` mode). 0: the model
        has no starting voltage: from rest at 121 kHz the rotor turns at 0.13 mrad/s at
        0.25 V, 2.3 mrad/s at 1 V and 82 mrad/s (22000 tracks/s) at 4 V, the no-load speed
        growing as ≈ V^2.2 (measured; the friction drags the rotor at the wave's crest
        speed whatever its size).
    frequency_Hz : drive frequency at full effort (just below the loaded resonance).
    far_frequency_Hz : drive frequency at the smallest effort (``frequency`` mode).
    min_sin_phase : sin φ at the smallest effort (``phase`` mode).
    acceleration_track_s2 : A, the acceleration per unit effort at small effort (measured
        in ``phase`` mode on the default motor: ≈ 9000 rad/s² per unit sin φ, 2.5·10⁹
        tracks/s²; the rotor floats on the standing wave and the travelling part pushes it).
    profile_acceleration_track_s2 : deceleration the PTOS profile asks for: half the
        ≈ 3000 rad/s² (8·10⁸ tracks/s²) the motor gives at full effort (stall torque over
        the rotor inertia).
    position_gain_1_s : k1, the slope of the linear part of the speed reference.
    speed_gain_1_s : k2: the effort is k2·(speed reference − speed)/A. With
        k1 = ωn/(2ζ) and k2 = 2ζωn the linear zone is a double integrator closed at ωn
        (5000 rad/s, ζ = 0.9 by default: 7000 rad/s overshoots a
        10-track seek by half a track, 3000 rad/s settles it 0.8 ms later).
    speed_integral_gain_1_s2 : ki: the integral of ki·(speed reference − speed)/A is added
        to the effort; it cancels the small push of the standing wave (≈ 0.1 % effort)
        that would otherwise leave a static PES.
    integral_band_track : the speed integral runs only while |PES| is below this (no
        wind-up during a seek) and is cleared outside it.
    lead_time_s : phase lead on the effort, u + τ·du/dt: cancels the lag of the stator's
        wave envelope (τ = 2Q/ω ≈ 0.3 ms for Q = 120 at 121 kHz).
    coast_time_s : stopping distance over speed after the drive is switched off (the wave
        decays and friction stops the rotor; measured on the default motor: 0.8–1.4 ms
        after a steady or accelerating drive; 0.5 ms, shorter, as the servo switches off
        while decelerating).
    hold_band_track : |predicted stop − target| below which (and speed below
        ``hold_speed_track_s``) the drive is switched off; 0: never (the default).
    hold_speed_track_s : speed below which the hold may begin.
    release_band_track : |predicted stop − target| above which a hold ends.
    """

    track_pitch_m: float = 75e-9
    arm_length_m: float = 20e-3
    sample_rate_Hz: float = 25e3
    spindle_rpm: float = 7200.0
    drive_mode: str = "phase"
    max_voltage_V: float = 50.0
    dead_voltage_V: float = 0.0
    frequency_Hz: float = 121e3
    far_frequency_Hz: float = 130e3
    min_sin_phase: float = 0.0
    acceleration_track_s2: float = 2.5e9
    profile_acceleration_track_s2: float = 4e8
    position_gain_1_s: float = 2778.0
    speed_gain_1_s: float = 9000.0
    speed_integral_gain_1_s2: float = 1.67e7
    integral_band_track: float = 20.0
    lead_time_s: float = 0.3e-3
    coast_time_s: float = 0.5e-3
    hold_band_track: float = 0.0
    hold_speed_track_s: float = 1000.0
    release_band_track: float = 0.08

    def __post_init__(self) -> None:
        if self.drive_mode not in DRIVE_MODES:
            raise ValueError(f"drive_mode = {self.drive_mode!r} is not one of {', '.join(DRIVE_MODES)}")
        for name in ("track_pitch_m", "arm_length_m", "sample_rate_Hz", "spindle_rpm", "max_voltage_V",
                     "frequency_Hz", "acceleration_track_s2", "profile_acceleration_track_s2", "position_gain_1_s",
                     "speed_gain_1_s", "integral_band_track", "release_band_track"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r} must be a positive number")
        if not (math.isfinite(self.speed_integral_gain_1_s2) and self.speed_integral_gain_1_s2 >= 0):
            raise ValueError(f"speed_integral_gain_1_s2 = {self.speed_integral_gain_1_s2!r} must be >= 0")
        for name in ("lead_time_s", "coast_time_s", "hold_band_track"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} = {value!r} must be >= 0")
        if not 0 <= self.dead_voltage_V <= self.max_voltage_V:
            raise ValueError(f"dead_voltage_V = {self.dead_voltage_V} must lie in [0, max_voltage_V]")
        if not 0 <= self.min_sin_phase <= 1:
            raise ValueError(f"min_sin_phase = {self.min_sin_phase} must lie in [0, 1]")
        if self.release_band_track < self.hold_band_track:
            raise ValueError("release_band_track must not be below hold_band_track")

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
#: acceleration follows the effort as A·u, A ≈ 7800 rad/s² per unit effort measured in
#: ``phase`` mode, through the wave envelope's ≈ 0.3 ms lag; 2 ms samples, one period of
#: delay): ωn = 150 rad/s, ζ = 0.7 (k1 = ωn/2ζ, k2 = 2ζωn), ki = 4.5·10⁴ 1/s² (the integral's
#: zero at ≈ 1.4·ωn) and a 2 ms lead put the slowest closed-loop pole at |z| = 0.85 per
#: sample, the best of a grid over ωn, ζ, ki and τ. The integral is never cleared (band
#: 10⁶ tracks): at this bandwidth the standing wave's push (≈ 0.1 % effort, 7 rad/s²) would
#: otherwise throw the head tens of tracks after every long seek, so the integral is kept as
#: the estimate of that push; the lead-in on track 0 (the node's ``lead_s``) lets it learn
#: the push before the first seek.
REALTIME_GAINS = {
    "sample_rate_Hz": 500.0,
    "position_gain_1_s": 107.0,
    "speed_gain_1_s": 210.0,
    "speed_integral_gain_1_s2": 4.5e4,
    "lead_time_s": 2e-3,
    "integral_band_track": 1e6,
}


def realtime_params(**overrides) -> ServoParams:
    """Servo parameters for ``realtime`` timing: :data:`REALTIME_GAINS` over the defaults,
    then ``overrides``."""
    return ServoParams(**{**REALTIME_GAINS, **overrides})


class DriveMap:
    """Effort u ∈ [−1, 1] to a drive command; u = 0 switches the drive off (0 V).

    Parameters
    ----------
    params : the servo parameters (mode, voltages, frequencies).
    """

    def __init__(self, params: ServoParams) -> None:
        self.params = params

    def __call__(self, effort: float) -> DriveCommand:
        p = self.params
        magnitude = min(1.0, abs(effort))
        if magnitude == 0.0:
            return DriveCommand(0.0, 0.0, -math.pi / 2, p.frequency_Hz)
        direction = -math.copysign(1.0, effort)  # φ = −90° turns the rotor in +z
        if p.drive_mode == "amplitude":
            volts = p.dead_voltage_V + (p.max_voltage_V - p.dead_voltage_V) * magnitude
            return DriveCommand(volts, volts, direction * math.pi / 2, p.frequency_Hz)
        if p.drive_mode == "phase":
            sin_phi = p.min_sin_phase + (1.0 - p.min_sin_phase) * magnitude
            return DriveCommand(p.max_voltage_V, p.max_voltage_V, direction * math.asin(sin_phi), p.frequency_Hz)
        frequency = p.far_frequency_Hz + (p.frequency_Hz - p.far_frequency_Hz) * magnitude
        return DriveCommand(p.max_voltage_V, p.max_voltage_V, direction * math.pi / 2, frequency)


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

    Notes
    -----
    Track 0 is where the head is at the first sample (the rotor angle there is the origin).
    """

    def __init__(self, params: ServoParams) -> None:
        self.params = params
        self.drive_map = DriveMap(params)
        self.state = ServoState()

    def set_target(self, track: float) -> None:
        """Seek to ``track`` (tracks from the origin); takes effect at the next sample."""
        if not math.isfinite(track):
            raise ValueError(f"target track {track!r} must be finite")
        self.state.target_track = float(track)

    def speed_reference(self, error_track: float) -> float:
        """PTOS speed reference (tracks/s) for the error target − head (tracks)."""
        p = self.params
        a = p.profile_acceleration_track_s2
        k1 = p.position_gain_1_s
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
        error = -s.pes_track
        stop_error = abs(error - speed * p.coast_time_s)
        if s.mode == "hold" and stop_error > p.release_band_track:
            s.mode = "seek"
        elif s.mode == "seek" and stop_error < p.hold_band_track and abs(speed) < p.hold_speed_track_s:
            s.mode = "hold"
        if s.mode == "hold":
            s.effort = s.integral = s.command = 0.0
        else:
            speed_error = (self.speed_reference(error) - speed) / p.acceleration_track_s2
            integral = 0.0
            if abs(error) < p.integral_band_track:
                integral = s.integral + p.speed_integral_gain_1_s2 * speed_error * p.sample_period_s
            u = p.speed_gain_1_s * speed_error + integral
            s.effort = float(np.clip(u, -1.0, 1.0))
            if s.effort == u:  # no wind-up while saturated
                s.integral = integral
            previous, s.command = s.command, s.effort
            s.effort = float(np.clip(s.command + p.lead_time_s * p.sample_rate_Hz * (s.command - previous),
                                     -1.0, 1.0))
        return self.drive_map(s.effort)
