"""The sensed loop run chunk by chunk (the sim node's in-loop controller) against the loop in
one go, and the disturbances generated block by block."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from trum_ros.servo.benchmark_run import BenchmarkSetup, make_actuator
from trum_ros.servo.disturbances import (SOURCES, DisturbanceStream, Disturbances, NssDisturbanceParams,
                                         flutter_filters)
from trum_ros.servo.plugins import ControllerContext, load_controller, sensed_servo_params
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import run_sensed
from trum_ros.servo.streaming import StreamingServo

TIMING = SectorTiming()


def test_the_first_block_is_the_one_shot_sequence_and_the_flutter_runs_on_across_blocks():
    params = NssDisturbanceParams()
    stream = DisturbanceStream(params, TIMING, seed=3, block_samples=440)
    n = stream.block_samples
    first, second = stream.take(n), stream.take(n)
    one_shot = Disturbances.nss(params, TIMING, n, 3)
    for name in ("runout_m", "flutter_m", "noise_m", "force_A"):
        np.testing.assert_array_equal(getattr(first, name), getattr(one_shot, name))
    np.testing.assert_array_equal(second.runout_m, first.runout_m)  # whole revolutions: the same runout
    # the flutter of both blocks is each mode's filter over both blocks' noise in one go: no restart at the edge
    period = TIMING.sample_period_s
    generators = [np.random.default_rng([3, SOURCES.index("flutter")]),
                  np.random.default_rng([3, SOURCES.index("flutter"), 1])]
    drives = [[g.standard_normal(n) for _ in flutter_filters(params, TIMING)] for g in generators]
    expected = sum(signal.lfilter(num, den, np.concatenate([drives[0][i], drives[1][i]]) / np.sqrt(2 * period))
                   for i, (num, den) in enumerate(flutter_filters(params, TIMING)))
    np.testing.assert_allclose(np.concatenate([first.flutter_m, second.flutter_m]), params.gain("flutter") * expected,
                               rtol=0, atol=1e-12 * np.abs(expected).max())
    assert not np.array_equal(second.noise_m, first.noise_m)


def test_takes_of_any_size_join_into_the_blocks():
    whole = DisturbanceStream(NssDisturbanceParams(), TIMING, seed=1, block_samples=220).take(700)
    stream = DisturbanceStream(NssDisturbanceParams(), TIMING, seed=1, block_samples=220)
    parts = [stream.take(k) for k in (26, 200, 1, 473)]
    np.testing.assert_array_equal(np.concatenate([p.noise_m for p in parts]), whole.noise_m)
    np.testing.assert_array_equal(np.concatenate([p.force_A for p in parts]), whole.force_A)


@pytest.mark.parametrize("spec", ["trum-pi", "ptos"])
def test_chunk_after_chunk_gives_the_loop_in_one_go(spec):
    """Same targets (a seek at a chunk's edge and one inside none: targets change between
    chunks only), same disturbances: the same PES, true error and u. trum-pi runs in the
    compiled loop, ptos (it has a seek) sample by sample."""
    chunk, chunks = 26, 12
    targets = np.repeat([0.0, 0.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 6.0, 6.0, 6.0, 6.0], chunk)
    context = ControllerContext(TIMING, sensed_servo_params())
    setup = BenchmarkSetup(plant="trum")

    stream = DisturbanceStream(NssDisturbanceParams(), TIMING, seed=2)
    servo = StreamingServo(make_actuator(setup), load_controller(spec, context), TIMING, stream)
    rows = []
    for k in range(chunks):
        servo.set_target(targets[k * chunk])
        rows.append(servo.run(chunk))
    pes = np.concatenate([r.pes_track for r in rows])

    disturbances = DisturbanceStream(NssDisturbanceParams(), TIMING, seed=2).take(targets.size)
    whole = run_sensed(make_actuator(setup), load_controller(spec, context), TIMING, disturbances, targets)
    scale = np.abs(whole.pes_track).max()
    np.testing.assert_allclose(pes, whole.pes_track, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(np.concatenate([r.u for r in rows]), whole.u, rtol=0,
                               atol=1e-12 * max(1.0, np.abs(whole.u).max()))
    np.testing.assert_array_equal(np.concatenate([r.t_s for r in rows]), whole.t_s)
    np.testing.assert_array_equal(np.concatenate([r.sector for r in rows]), whole.sector)
    assert np.ptp(whole.target_track + whole.true_error_track) > 4.0  # the head went most of the 6 tracks
