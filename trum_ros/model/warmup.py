"""Compile the models' numba kernels ahead of the first run.

numba compiles a kernel on its first call and caches the machine code next to the source
(``__pycache__``); the first run after an install would otherwise spend about a minute on it.
``tools/setup.sh`` runs ``python -m trum_ros.model.warmup`` once; the sim node calls
:func:`warm_up` while it starts, where later starts only load the cached kernels.
"""

from __future__ import annotations

import argparse
import sys
import time

from trum_ros.model.api import LoadCommand
from trum_ros.model.outputs import period_summary
from trum_ros.model.params import ModelParams, ParameterError, load_params
from trum_ros.model.runs import MODELS, stepper_class


def warm_up(model: str, params: ModelParams) -> float:
    """Run a throwaway stepper of ``model`` for two output samples and summarise them as the
    sim node summarises each control period, which compiles (or loads from the cache) every
    kernel a run calls; returns the wall seconds it took."""
    started = time.perf_counter()
    stepper = stepper_class(model)(params)
    traj = stepper.advance(2 * stepper.sample_period_s)
    stepper.set_load(LoadCommand())  # a command between periods (the averaged model's reapply_inputs)
    period_summary(traj.input_power_W, traj.output_power_W, traj.contact_fraction, traj.modal_m,
                   traj.arm_tip_vibration_m, traj.arm_tip_quasi_static_m)
    return time.perf_counter() - started


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m trum_ros.model.warmup", description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  python -m trum_ros.model.warmup                 # what tools/setup.sh runs\n"
               "  python -m trum_ros.model.warmup --config config/thesis_case1.yaml")
    parser.add_argument("--config", default=None, help="parameter YAML (default: the packaged hdd_pull_spring.yaml)")
    args = parser.parse_args(argv)
    try:
        params = load_params(args.config)
    except (ParameterError, OSError) as exc:
        print(f"{parser.prog}: {exc}", file=sys.stderr)
        return 2
    for model in MODELS:
        print(f"{model} model kernels ready in {warm_up(model, params):.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
