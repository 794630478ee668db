#!/usr/bin/env python3
"""The averaged and the resolved model under a weak wave, braking a rotor or starting it
from rest (a benchmark of agreement, not a test: it prints numbers).

A rotor spinning at ``--spin`` rad/s, faster than the wave of ``--volts`` per phase can
drive it, slows towards that wave's steady speed, as in the braking half of a servo seek;
from rest (``--spin 0``) it starts as in a seek's first samples. Prints the spin rate and
the rotor angle of both models every ``--every`` seconds (each model advanced in chunks of
that length), and their differences at the end. The resolved model runs at 144 steps per
drive period and 2 contact nodes per tooth (converged for a seek, docs/servo.md).

Examples::

    tools/braking_agreement.py --spin -1 --volts 3 --duration 2e-3
    tools/braking_agreement.py --spin 0 --volts 8.6 --duration 1.5e-4 --every 2.5e-5
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from trum_ros.model.api import DriveCommand  # noqa: E402
from trum_ros.model.averaged import AveragedStepper  # noqa: E402
from trum_ros.model.params import load_params  # noqa: E402
from trum_ros.model.resolved import ResolvedStepper  # noqa: E402

RESOLVED_NUMERICS = ("solver.steps_per_period=144", "contact.nodes_per_tooth=2")


def braking_run(stepper_class, overrides: list[str], spin_rad_s: float, volts: float, duration_s: float,
                every_s: float) -> list[tuple[float, float, float]]:
    """(t, spin rate, rotor angle) every ``every_s`` of one model's run."""
    params = load_params(None, [f"solver.initial_spin_rad_s={spin_rad_s}", *overrides])
    stepper = stepper_class(params)
    stepper.set_drive(DriveCommand(amplitude_A_V=volts, amplitude_B_V=volts, phase_rad=params.drive.phase_rad,
                                   frequency_Hz=params.drive.frequency_Hz))
    rows = []
    for k in range(round(duration_s / every_s)):
        tr = stepper.advance(every_s)
        rows.append(((k + 1) * every_s, float(tr.angular_velocity_rad_s[-1, 2]), float(tr.theta_z_rad[-1])))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     epilog="example: tools/braking_agreement.py --spin -1 --volts 3",
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--spin", type=float, default=-1.0, help="rotor spin at t = 0, rad/s (default -1)")
    parser.add_argument("--volts", type=float, default=3.0, help="drive amplitude per phase, V (default 3)")
    parser.add_argument("--duration", type=float, default=2e-3, help="simulated seconds (default 2e-3)")
    parser.add_argument("--every", type=float, default=0.04e-3, help="print interval, s (default 4e-5)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a parameter of both models (repeatable)")
    args = parser.parse_args()
    averaged = braking_run(AveragedStepper, args.overrides, args.spin, args.volts, args.duration, args.every)
    resolved = braking_run(ResolvedStepper, [*RESOLVED_NUMERICS, *args.overrides], args.spin, args.volts,
                           args.duration, args.every)
    print(f"from {args.spin} rad/s under {args.volts} V: t (ms), spin (rad/s) averaged / resolved, "
          "rotor angle (µrad) averaged / resolved")
    for (t, wa, ta), (_, wr, tr) in zip(averaged, resolved):
        print(f"{t * 1e3:7.3f}  {wa:9.4f} {wr:9.4f}  {ta * 1e6:10.3f} {tr * 1e6:10.3f}")
    (_, wa, ta), (_, wr, tr) = averaged[-1], resolved[-1]
    print(f"at the end: spin {100 * (wa / wr - 1):+.2f} %, angle {1e6 * (ta - tr):+.3f} µrad "
          f"({100 * (ta / tr - 1):+.2f} %) averaged against resolved")


if __name__ == "__main__":
    main()
