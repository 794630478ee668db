"""The servo node against the sim node in lockstep: the same metrics as the in-process run."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")

from node_helpers import Ros, wait_for  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from trum_ros.io.mcap_log import open_log  # noqa: E402
from trum_ros.model.averaged import AveragedStepper  # noqa: E402
from trum_ros.model.params import load_params  # noqa: E402
from trum_ros.nodes.servo import ServoNode  # noqa: E402
from trum_ros.nodes.sim import SimNode  # noqa: E402
from trum_ros.servo.controller import ServoParams  # noqa: E402
from trum_ros.servo.loop import evaluate, run_in_process, seek_script  # noqa: E402

#: the averaged model at its 10 µs step (the 20 µs default diverges after ~10 ms at 0 V)
STEP = "averaged.time_step_s=1e-5"
SEEKS, DWELL_S = [10.0], 4.5e-3


def test_node_and_in_process_give_the_same_seek(tmp_path):
    sp = ServoParams()
    params = load_params(None, [STEP, "solver.initial_spin_rad_s=0"])
    offline = run_in_process(AveragedStepper(params), sp, seek_script(SEEKS, sp, DWELL_S))
    offline_seek = evaluate(offline, sp, 0)[0][0]

    ros = Ros()
    try:
        ros.add(SimNode(parameter_overrides=[
            Parameter("model", value="averaged"), Parameter("timing", value="lockstep"),
            Parameter("control_period_s", value=sp.sample_period_s),
            Parameter("publish_rate_Hz", value=sp.sample_rate_Hz),
            Parameter("averaged.time_step_s", value=1e-5), Parameter("solver.initial_spin_rad_s", value=0.0)]))
        log = tmp_path / "servo.mcap"
        servo = ros.add(ServoNode(parameter_overrides=[
            Parameter("seeks", value=SEEKS), Parameter("dwell_s", value=DWELL_S),
            Parameter("follow_revolutions", value=0), Parameter("record", value=str(log))]))
        wait_for(lambda: servo.done, 60.0, "the servo script to finish")
    finally:
        ros.close()
    node = servo.record.arrays()
    ref = offline.arrays()
    assert node["t_s"].shape == ref["t_s"].shape
    np.testing.assert_allclose(node["t_s"], ref["t_s"], atol=1e-9)
    np.testing.assert_allclose(node["pes_track"], ref["pes_track"], atol=1e-6)
    seek = servo.metrics["seeks"][0]
    assert offline_seek.settle_write_s < DWELL_S
    assert seek["settle_write_s"] == pytest.approx(offline_seek.settle_write_s, abs=1e-9)
    assert seek["overshoot_track"] == pytest.approx(offline_seek.overshoot_track, abs=1e-6)
    reader = open_log(log)
    assert reader.count("/trum/servo/pes") == node["t_s"].size
    assert "metrics" in reader.metadata()["servo"]
