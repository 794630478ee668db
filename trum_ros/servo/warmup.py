"""Compile the compiled servo loop's kernels (:mod:`trum_ros.servo.inloop`) ahead of the first run.

As :mod:`trum_ros.model.warmup` does for the models: numba compiles on the first call
(``run_trum`` takes about a minute: it holds the averaged model's integrator) and caches
next to the source. ``tools/setup.sh`` runs ``python -m trum_ros.servo.warmup`` once.
"""

from __future__ import annotations

import argparse
import time

from trum_ros.model.params import ModelParams
from trum_ros.servo.disturbances import Disturbances, NssDisturbanceParams
from trum_ros.servo.loop_speed import CONTROLLERS, plant_and_controller, warm_up_loop
from trum_ros.servo.sectors import SectorTiming


def warm_up(motor: ModelParams | None = None) -> float:
    """Compile (or load) the kernels for the VCM and the TRUM's averaged model, each with
    its LTI controller; returns the wall seconds it took."""
    started = time.perf_counter()
    timing = SectorTiming()
    disturbances = Disturbances.nss(NssDisturbanceParams(), timing, 2, 1)
    for plant in CONTROLLERS:
        warm_up_loop(*plant_and_controller(plant, timing, motor or ModelParams()), timing, disturbances)
    return time.perf_counter() - started


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m trum_ros.servo.warmup", description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example:\n  python -m trum_ros.servo.warmup                 # what tools/setup.sh runs")
    parser.parse_args(argv)
    print(f"servo loop kernels ready in {warm_up():.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
