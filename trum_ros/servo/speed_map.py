"""The TRUM as a speed source: its steady no-load speed along a drive curve, and the inverse.

With a travelling wave (φ = ±90°) the teeth grip the rotor: while it is slower than the
wave, friction gives nearly the stall torque at any voltage or frequency, and the rotor
runs up within ≈ 0.3 ms (the wave envelope's lag) at small speeds, a few ms at large ones,
to a no-load speed set by the wave. So in the ``amplitude`` and ``frequency`` drive modes
the servo commands a *speed*, and a :class:`SpeedMap` turns it into the drive whose steady
speed it is. Measured on the default motor, driven at 121 kHz (:func:`measure_speed_map`):

* at the drive frequency the no-load speed spans six decades over 0.1–50 V (≈ V² below
  1 V, steeper above);
* at 50 V it falls only 5.6× from 121 to 128 kHz, and further above the resonance it is not
  unique: the contact stiffens the resonance as the amplitude falls, so the speed jumps
  (at 126 kHz: 1.6·10⁶ tracks/s at 8 V, 1.1·10⁵ at 4 V, 14× for 2× the voltage); on the
  stator with massless teeth it came out the same at 132 and 136 kHz, and at 140 kHz 30 V
  ran slower than 16 V. So the frequency curve goes on at
  128 kHz by lowering the voltage: with the frequency alone no speed below ≈ 14 rad/s
  (3.8·10⁶ tracks/s) is reliably there, and no settling to a tenth of a track.

The curves are stored relative to the drive frequency and the speeds as measured
(:data:`MEASURED_SPEEDS`); ``python -m trum_ros.servo.speed_map`` measures the two curves
again on any config, at its drive frequency.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from trum_ros.model.api import DriveCommand
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.params import ModelParams


@dataclass(frozen=True)
class SpeedMap:
    """Drive points ordered by their steady no-load speed, interpolated in log speed.

    Attributes
    ----------
    speed_track_s : steady no-load speed of each point, increasing (tracks/s).
    amplitude_V : voltage amplitude of both phases at each point.
    frequency_Hz : drive frequency at each point.
    """

    speed_track_s: tuple[float, ...]
    amplitude_V: tuple[float, ...]
    frequency_Hz: tuple[float, ...]

    def __post_init__(self) -> None:
        speed = np.asarray(self.speed_track_s)
        if speed.ndim != 1 or speed.size < 2 or not len(self.amplitude_V) == len(self.frequency_Hz) == speed.size:
            raise ValueError("a speed map needs two or more points with a speed, an amplitude and a frequency each")
        if not (np.all(speed > 0) and np.all(np.diff(speed) > 0)):
            raise ValueError(f"speed_track_s = {self.speed_track_s} must be positive and increasing")
        if min(self.amplitude_V) <= 0 or min(self.frequency_Hz) <= 0:
            raise ValueError("amplitudes and frequencies of a speed map must be positive")

    @classmethod
    def from_curve(cls, curve: Sequence[tuple[float, float]], speeds_track_s: Sequence[float]) -> "SpeedMap":
        """The map of a drive curve ((V, Hz) from full effort down) and its speeds, in the
        curve's order."""
        return cls(tuple(speeds_track_s[::-1]), tuple(v for v, _ in curve[::-1]), tuple(f for _, f in curve[::-1]))

    @cached_property
    def _log_table(self) -> tuple[np.ndarray, np.ndarray]:
        """log speed and log amplitude of the points (interpolated once per servo sample)."""
        return np.log(self.speed_track_s), np.log(self.amplitude_V)

    @property
    def top_speed_track_s(self) -> float:
        """The fastest point's speed: full effort."""
        return self.speed_track_s[-1]

    def drive(self, speed_track_s: float) -> tuple[float, float]:
        """(amplitude V, frequency Hz) whose steady no-load speed is ``|speed_track_s|``.

        0 gives 0 V. Below the slowest point the amplitude goes as √speed at that point's
        frequency (speed ∝ V² at small amplitude, measured: exponent 2.0 over 0.1–0.5 V);
        above the fastest it stays at the fastest point.
        """
        speed = abs(speed_track_s)
        slowest = self.speed_track_s[0]
        if speed < slowest:
            return self.amplitude_V[0] * math.sqrt(speed / slowest), self.frequency_Hz[0]
        if speed >= self.top_speed_track_s:
            return self.amplitude_V[-1], self.frequency_Hz[-1]
        x = math.log(speed)
        log_speed, log_amplitude = self._log_table
        return (math.exp(float(np.interp(x, log_speed, log_amplitude))),
                float(np.interp(x, log_speed, self.frequency_Hz)))


#: drive curves of the two speed-source modes, from full effort down: (V, Hz above the
#: motor's drive frequency), so that a config's ``drive.frequency_Hz`` moves them along
AMPLITUDE_CURVE = tuple((volts, 0.0) for volts in (50.0, 30.0, 16.0, 8.0, 4.0, 2.0, 1.0, 0.5, 0.25, 0.1))
FREQUENCY_CURVE = (tuple((50.0, kHz * 1e3) for kHz in (0.0, 3.0, 5.0, 7.0))
                   + tuple((volts, 7e3) for volts in (30.0, 16.0, 8.0, 4.0, 2.0, 1.0, 0.5, 0.25, 0.1)))
DRIVE_CURVES = {"amplitude": AMPLITUDE_CURVE, "frequency": FREQUENCY_CURVE}


def absolute_curve(curve: Sequence[tuple[float, float]], drive_frequency_Hz: float) -> tuple[tuple[float, float], ...]:
    """A drive curve's (V, Hz above the drive frequency) points as (V, Hz)."""
    return tuple((volts, drive_frequency_Hz + detuning) for volts, detuning in curve)


def steady_speed_rad_s(params: ModelParams, amplitude_V: float, frequency_Hz: float, chunk_s: float = 5e-3,
                       tolerance: float = 5e-3, max_s: float = 0.3) -> float:
    """Steady no-load speed from rest with a travelling wave (φ = −90°), averaged model.

    Runs ``chunk_s`` at a time until the mean speed of a chunk is within ``tolerance``
    (relative) of the one before; raises if that takes longer than ``max_s``.
    """
    stepper = AveragedStepper(params)
    stepper.set_drive(DriveCommand(amplitude_V, amplitude_V, -math.pi / 2, frequency_Hz))
    previous, t = math.inf, 0.0
    while t < max_s:
        mean = float(np.mean(stepper.advance(chunk_s).angular_velocity_rad_s[:, 2]))
        t += chunk_s
        if abs(mean - previous) <= tolerance * abs(mean):
            return mean
        previous = mean
    raise RuntimeError(f"no steady speed within {max_s} s at {amplitude_V} V, {frequency_Hz} Hz (last {previous} rad/s)")


def measure_speed_map(params: ModelParams, curve: Sequence[tuple[float, float]], track_per_rad: float,
                      progress: Callable[[int, int], None] | None = None) -> SpeedMap:
    """The :class:`SpeedMap` of a drive curve, measured point by point on the averaged model.

    Parameters
    ----------
    params : the motor (its initial spin should be 0: the map is the speed reached from rest).
    curve : (amplitude V, Hz above ``params.drive.frequency_Hz``) points, from full effort
        down; their speeds must fall.
    track_per_rad : tracks per radian of arm rotation.
    progress : called with (points done, points) after each point.
    """
    points = absolute_curve(curve, params.drive.frequency_Hz)
    speeds = []
    for k, (volts, frequency) in enumerate(points):
        speeds.append(abs(steady_speed_rad_s(params, volts, frequency)) * track_per_rad)
        if progress is not None:
            progress(k + 1, len(points))
    if np.any(np.diff(speeds) >= 0):
        raise ValueError(f"the speed does not fall along the curve {list(points)}: {speeds} tracks/s")
    return SpeedMap.from_curve(points, speeds)


#: steady no-load speeds (tracks/s) along each drive curve, from full effort down: measured
#: on the default motor (``hdd_pull_spring.yaml``, drive frequency 121 kHz,
#: solver.initial_spin_rad_s = 0) at 75 nm tracks on the 20 mm arm by
#: ``python -m trum_ros.servo.speed_map``; another config's motor uses them unchanged at its
#: own drive frequency (the servo's speed feedback covers the difference)
MEASURED_SPEEDS = {
    "amplitude": (2.1846e7, 9.0804e6, 1.4998e6, 2.0075e5, 30024, 3972.3, 810.95, 192.44, 47.484, 7.5695),
    "frequency": (2.1846e7, 1.0146e7, 5.6736e6, 3.8828e6, 2.5742e6, 1.6342e6, 1.0529e6, 6.1541e5, 6311.4, 1080.4,
                  247.63, 60.602, 9.6388),
}


@lru_cache(maxsize=None)
def speed_map_at(mode: str, drive_frequency_Hz: float) -> SpeedMap:
    """The speed map of a speed-source drive mode (``amplitude`` or ``frequency``) for a
    motor driven at ``drive_frequency_Hz``."""
    return SpeedMap.from_curve(absolute_curve(DRIVE_CURVES[mode], drive_frequency_Hz), MEASURED_SPEEDS[mode])


def main(argv: list[str] | None = None) -> int:
    """Measure and print the speed maps of a config (the source of the constants above)."""
    from trum_ros.model.params import load_params
    from trum_ros.resources import config_path
    from trum_ros.servo.controller import ServoParams  # it imports this module

    parser = argparse.ArgumentParser(
        prog="python -m trum_ros.servo.speed_map",
        description="Measure the steady no-load speed along the amplitude and frequency drive curves.",
        epilog="example:\n  python -m trum_ros.servo.speed_map --config config/thesis_case4.yaml",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default=None, help="motor YAML (default: the packaged hdd_pull_spring.yaml)")
    pitch = ServoParams().track_pitch_m
    parser.add_argument("--track-pitch", type=float, default=pitch, metavar="M",
                        help=f"track pitch (default the servo's, {pitch:g} m)")
    args = parser.parse_args(argv)
    params = load_params(args.config or config_path("hdd_pull_spring.yaml"), ["solver.initial_spin_rad_s=0"])
    track_per_rad = params.rotor.arm_length_m / args.track_pitch
    for name, curve in DRIVE_CURVES.items():
        speed_map = measure_speed_map(params, curve, track_per_rad,
                                      lambda k, n: print(f"{name}: {k}/{n} points", file=sys.stderr, flush=True))
        print(f"{name} speeds from full effort down (tracks/s): "
              f"({', '.join(f'{s:.5g}' for s in speed_map.speed_track_s[::-1])})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
