"""The servo node's sensed benchmark loop against the sim node in lockstep: the same PES as
the in-process sensed run, sample for sample, for the same seed."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rclpy")

from node_helpers import Ros, wait_for  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from trum_ros.io.mcap_log import open_log  # noqa: E402
from trum_ros.model.params import load_params  # noqa: E402
from trum_ros.nodes.servo import SENSED_TIMING, SIM_OUTPUT_RATE_HZ, ServoNode  # noqa: E402
from trum_ros.nodes.sim import SimNode  # noqa: E402
from trum_ros.servo.benchmark_run import BenchmarkSetup, run_benchmark  # noqa: E402

SEEKS, DWELL_S, REVOLUTIONS, SEED = [10.0], 3e-3, 2, 7


def test_sensed_node_and_in_process_give_the_same_pes_with_the_nss_disturbances(tmp_path):
    motor = load_params(None, ["solver.initial_spin_rad_s=0", f"averaged.output_rate_Hz={SIM_OUTPUT_RATE_HZ!r}"])
    offline = run_benchmark(BenchmarkSetup(plant="trum", controller="ptos", timing=SENSED_TIMING, motor=motor,
                                           seeks=SEEKS, dwell_s=DWELL_S, revolutions=REVOLUTIONS, seed=SEED))
    ros = Ros()
    try:
        sim = ros.add(SimNode(parameter_overrides=[
            Parameter("model", value="averaged"), Parameter("timing", value="lockstep"),
            Parameter("control_period_s", value=SENSED_TIMING.sample_period_s),
            Parameter("publish_rate_Hz", value=SENSED_TIMING.sample_rate_Hz),
            Parameter("solver.initial_spin_rad_s", value=0.0),
            Parameter("averaged.output_rate_Hz", value=SIM_OUTPUT_RATE_HZ)]))
        log = tmp_path / "sensed.mcap"
        servo = ros.add(ServoNode(parameter_overrides=[
            Parameter("controller", value="ptos"), Parameter("seed", value=SEED),
            Parameter("seeks", value=SEEKS), Parameter("dwell_s", value=DWELL_S),
            Parameter("follow_revolutions", value=REVOLUTIONS), Parameter("record", value=str(log))]))
        wait_for(lambda: servo.done, 120.0, "the sensed script to finish")
        loads = sim._counts["load_accepted"], sim._counts["load_received"]
    finally:
        ros.close()
    node = servo.sensed.record()
    ref = offline.record
    assert node.pes_track.size == ref.pes_track.size
    assert np.std(ref.pes_track) > 0.01  # the disturbances are in it
    np.testing.assert_allclose(node.pes_track, ref.pes_track, rtol=0, atol=1e-9)
    np.testing.assert_allclose(node.true_error_track, ref.true_error_track, rtol=0, atol=1e-9)
    assert loads == (ref.pes_track.size, ref.pes_track.size)  # every force sample taken as a load, none refused
    assert servo.metrics["nrpe_3sigma_percent"] == pytest.approx(offline.summary["nrpe_3sigma_percent"], abs=1e-6)
    assert open_log(log).count("/trum/servo/pes") == node.pes_track.size


def test_another_seed_gives_another_pes_in_the_node_script():
    ros = Ros()
    try:
        a, b = (ros.add(ServoNode(node_name=f"servo_{seed}", parameter_overrides=[
            Parameter("controller", value="ptos"), Parameter("seed", value=seed), Parameter("seeks", value=SEEKS),
            Parameter("follow_revolutions", value=REVOLUTIONS)])) for seed in (1, 2))
        assert not np.allclose(a.load_torque_Nm, b.load_torque_Nm)
        with pytest.raises(Exception, match="follow_revolutions"):
            ServoNode(node_name="short", parameter_overrides=[Parameter("controller", value="ptos"),
                                                              Parameter("follow_revolutions", value=1)])
    finally:
        ros.close()
