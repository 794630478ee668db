"""The sensed servo loop closed around the resolved model and around the averaged one: the
same controller (PTOS), script (1- and 10-track seeks 2.5 ms apart, two revolutions of
following) and NSS disturbances (seed 1) give the same settling times and PES, on the
default motor and on thesis case 4 (cylinder spring, bias).

The resolved model runs 144 steps per drive period with 2 contact nodes per tooth (the
figures of 8). Measured here, averaged / resolved, default motor: 1 track 0.379 / 0.379 ms
to write, 0.341 / 0.341 ms to read; 10 tracks 1.098 / 1.098 ms both ways, overshoot 0.959 /
0.975 track; PES 3σ 0.0811 / 0.0812 track, true error 0.0670 / 0.0671. Case 4: 0.379 /
0.341 and 0.341 / 0.341 ms; 1.136 / 1.098 and 1.098 / 1.098 ms, overshoot 1.159 / 1.089;
0.0812 / 0.0813 and 0.0671 / 0.0672 track. Settling times are whole samples (37.9 µs), so
they are compared to 5 % or one sample, whichever is larger; the overshoot to 10 % (case
4 differs by 6 %, and the sign of that difference changes with the script, docs/servo.md).
"""

import functools

import numpy as np
import pytest

from conftest import CONFIG_DIR
from trum_ros.model.params import load_params
from trum_ros.servo.benchmark_run import BenchmarkSetup, make_actuator, prepare_benchmark
from trum_ros.servo.loop import SERVO_MOTOR_OVERRIDES
from trum_ros.servo.sensed_loop import evaluate_sensed, run_sensed

RESOLVED = ("solver.steps_per_period=144", "contact.nodes_per_tooth=2")


@functools.lru_cache(maxsize=None)
def _metrics(config: str, model: str):
    overrides = list(SERVO_MOTOR_OVERRIDES) + (list(RESOLVED) if model == "resolved" else [])
    setup = BenchmarkSetup(plant="trum", model=model, seeks=(1.0, 10.0), dwell_s=2.5e-3, revolutions=2,
                           motor=load_params(CONFIG_DIR / f"{config}.yaml", overrides))
    run = prepare_benchmark(setup)
    record = run_sensed(make_actuator(setup), run.controller, setup.timing, run.disturbances, run.targets)
    return evaluate_sensed(record, setup.timing, run.follow_start), setup.timing.sample_period_s


@pytest.mark.parametrize("config", ["hdd_pull_spring", "thesis_case4"])
def test_the_servo_settles_and_follows_alike_on_both_models(config):
    (averaged, sample_s), (resolved, _) = _metrics(config, "averaged"), _metrics(config, "resolved")
    assert [s.distance_track for s in averaged.seeks] == [s.distance_track for s in resolved.seeks] == [1.0, 10.0]
    for a, r in zip(averaged.seeks, resolved.seeks):
        for name in ("settle_write_s", "settle_read_s"):
            a_s, r_s = getattr(a, name), getattr(r, name)
            assert np.isfinite(a_s) and np.isfinite(r_s), (a.distance_track, name)
            assert abs(a_s - r_s) <= max(0.05 * r_s, sample_s * (1 + 1e-9)), (a.distance_track, name, a_s, r_s)
    ten_a, ten_r = averaged.seeks[1].overshoot_track, resolved.seeks[1].overshoot_track
    assert ten_a == pytest.approx(ten_r, rel=0.10), (ten_a, ten_r)
    # measured 0.1–0.15 % (PES and true error); the bound is 10 %
    assert averaged.following.pes_3sigma_track == pytest.approx(resolved.following.pes_3sigma_track, rel=0.01)
    assert averaged.true_error_3sigma_track == pytest.approx(resolved.true_error_3sigma_track, rel=0.01)
