"""The phase mode's plant gain: the rotor's acceleration per unit sin φ, measured on the model.

In the ``phase`` drive mode (full voltage on both phases) the standing part of the wave
floats the rotor and the travelling part, sin φ, pushes it: at small effort the rotor's
acceleration is A·sin φ plus the standing wave's own small push. The servo's
``acceleration_track_s2`` is this A, measured here on the averaged model as the slope of
the acceleration in sin φ about 0 (where the servo holds the rotor), over a millisecond
after the wave envelope has risen; ``python -m trum_ros.servo.push_gain`` measures it on any
config.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from trum_ros.model.api import DriveCommand
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.params import ModelParams, load_params
from trum_ros.resources import config_path
from trum_ros.servo.controller import ServoParams

#: the window of the measurement after the drive comes on: past the envelope's rise
#: (2Q/ω ≈ 0.3 ms on the default motor), before the speed is large enough to drag
WINDOW_S = (1e-3, 2e-3)


def _acceleration_rad_s2(params: ModelParams, sin_phi: float, voltage_V: float) -> float:
    """The rotor's mean acceleration over :data:`WINDOW_S` from rest at ``sin_phi``."""
    stepper = AveragedStepper(params)
    stepper.set_drive(DriveCommand(voltage_V, voltage_V, -math.asin(sin_phi), params.drive.frequency_Hz))
    samples = stepper.advance(WINDOW_S[1] + 1e-4)
    speeds = np.interp(WINDOW_S, samples.t_s, samples.angular_velocity_rad_s[:, 2])
    return float(speeds[1] - speeds[0]) / (WINDOW_S[1] - WINDOW_S[0])


def phase_acceleration_rad_s2(params: ModelParams, voltage_V: float = 50.0, sin_phi: float = 2e-3) -> float:
    """A: d(acceleration)/d(sin φ) about sin φ = 0 at ``voltage_V`` on both phases, by a
    central difference of ±``sin_phi`` (params: initial spin 0, the rotor starts at rest)."""
    return (_acceleration_rad_s2(params, sin_phi, voltage_V)
            - _acceleration_rad_s2(params, -sin_phi, voltage_V)) / (2.0 * sin_phi)


def main(argv: list[str] | None = None) -> int:
    """Measure and print A of a config (the source of ServoParams.acceleration_track_s2)."""
    parser = argparse.ArgumentParser(
        prog="python -m trum_ros.servo.push_gain",
        description="Measure the phase mode's acceleration per unit sin φ at small effort.",
        epilog="example:\n  python -m trum_ros.servo.push_gain --config config/thesis_case3.yaml",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default=None, help="motor YAML (default: the packaged hdd_pull_spring.yaml)")
    args = parser.parse_args(argv)
    params = load_params(args.config or config_path("hdd_pull_spring.yaml"), ["solver.initial_spin_rad_s=0"])
    acceleration = phase_acceleration_rad_s2(params)
    track_per_rad = params.rotor.arm_length_m / ServoParams().track_pitch_m
    print(f"A = {acceleration:.5g} rad/s² per unit sin φ = {acceleration * track_per_rad:.4g} tracks/s²")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
