#!/usr/bin/env python3
"""How smooth the averaged model's torque is in speed for a quadrature (a benchmark, not a
test: it prints numbers).

Runs a motor 10 ms held at ``--hold`` rad/s, then evaluates the averaged right-hand side
at that state with the rotor's spin swept over ``--speeds``, for each number of Gauss
points per panel in ``--points`` and for the model's own choice; prints the largest
deviation of each from the finest, in mN·m and as a share of the largest torque, and the
wall time of one right-hand side.

Example::

    tools/quadrature_staircase.py --config config/usr60_class.yaml --hold -20 --points 3,4,6,200
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from trum_ros.model import layout as L  # noqa: E402
from trum_ros.model.averaged import AveragedStepper  # noqa: E402
from trum_ros.model.averaged.contact import rhs_averaged  # noqa: E402
from trum_ros.model.params import load_params  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=None)
    parser.add_argument("--hold", type=float, default=-20.0, help="held spin of the 10 ms run, rad/s")
    parser.add_argument("--speeds", default="0,-40,41", help="start,stop,count of the swept spin, rad/s")
    parser.add_argument("--points", default="3,4,6,16,200", help="Gauss points per panel; the last is the reference")
    args = parser.parse_args()
    stepper = AveragedStepper(load_params(args.config, [f"solver.prescribed_spin_rad_s={args.hold}"]))
    stepper.advance(0.01)
    y0, system = stepper.state.copy(), stepper.system
    start, stop, count = args.speeds.split(",")
    speeds = np.linspace(float(start), float(stop), int(count))

    def torques(n: int) -> tuple[np.ndarray, float]:
        x, w = np.polynomial.legendre.leggauss(n)
        dy, aux, out = np.empty(L.N_STATE), np.empty(L.N_AUX_AVERAGED), []
        began = time.perf_counter()
        for spin in speeds:
            y = y0.copy()
            y[L.S_OMB + 2] = spin
            rhs_averaged(y, system.packed, system.nodes.table, x, w, dy, aux, np.empty(0))
            out.append(aux[L.AA_MOMENT + 2])
        return np.array(out), (time.perf_counter() - began) / len(speeds)

    points = [int(n) for n in args.points.split(",")]
    torques(points[0])  # compile
    reference, _ = torques(points[-1])
    scale = np.abs(reference).max()
    print(f"model's choice: {stepper.arc_points} points per panel; largest torque {scale * 1e3:.1f} mN·m")
    for n in sorted(set(points[:-1] + [stepper.arc_points])):
        t, wall = torques(n)
        worst = np.abs(t - reference).max()
        print(f"{n:4d} points per panel: largest deviation {worst * 1e3:8.3f} mN·m ({100 * worst / scale:.2f} %), "
              f"{wall * 1e6:.1f} µs per right-hand side")


if __name__ == "__main__":
    main()
