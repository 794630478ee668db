"""The servo node against the sim node in lockstep: the same metrics as the in-process run."""

from __future__ import annotations

import time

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
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        diagnostics: dict[str, str] = {}
        probe = ros.add(rclpy.create_node("diagnostics_probe"))
        probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diagnostics.update(
            {kv.key: kv.value for st in m.status if "servo metrics" in st.name for kv in st.values}), 10)
        log = tmp_path / "servo.mcap"
        servo = ros.add(ServoNode(parameter_overrides=[
            Parameter("seeks", value=SEEKS), Parameter("dwell_s", value=DWELL_S),
            Parameter("follow_revolutions", value=0), Parameter("record", value=str(log))]))
        wait_for(lambda: servo.done, 60.0, "the servo script to finish")
        wait_for(lambda: "seek_+10.settle_write_s" in diagnostics, 10.0, "the metrics on /diagnostics")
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
    assert float(diagnostics["seek_+10.settle_write_s"]) == pytest.approx(seek["settle_write_s"], rel=1e-5)
    reader = open_log(log)
    assert reader.count("/trum/servo/pes") == node["t_s"].size
    assert "metrics" in reader.metadata()["servo"]


def test_realtime_servo_samples_each_new_state_pair_once_steady_and_takes_topic_targets():
    import rclpy
    from geometry_msgs.msg import PointStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, Float64MultiArray

    ros = Ros()
    try:
        probe = ros.add(rclpy.create_node("servo_probe"))
        drives, pes = [], []
        probe.create_subscription(Float64MultiArray, "/trum/cmd/drive", lambda m: drives.append(list(m.data)), 100)
        probe.create_subscription(Float64MultiArray, "/trum/servo/pes", lambda m: pes.append(list(m.data)), 100)
        joint_pub = probe.create_publisher(JointState, "/trum/joint_states", 10)
        tip_pub = probe.create_publisher(PointStamped, "/trum/arm_tip/position", 10)
        target_pub = probe.create_publisher(Float64, "/trum/servo/target", 10)
        servo = ros.add(ServoNode(parameter_overrides=[
            Parameter("timing", value="realtime"), Parameter("steady_s", value=0.0035),
            Parameter("seeks", value=[5.0]), Parameter("dwell_s", value=10.0), Parameter("lead_s", value=0.002),
            Parameter("follow_revolutions", value=0)]))
        assert servo.params.sample_rate_Hz == 1000.0  # the realtime gains by default

        def state(t_s, joint=True, tip=True):
            sec, nanosec = divmod(round(t_s * 1e9), 10**9)
            if joint:
                msg = JointState(name=["trum_arm_joint"], position=[0.0], velocity=[0.0], effort=[0.0])
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                joint_pub.publish(msg)
            if tip:
                msg = PointStamped()
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                msg.point.x = 0.02
                tip_pub.publish(msg)
            time.sleep(0.02)  # one state at a time through the depth-1 subscriptions

        wait_for(lambda: joint_pub.get_subscription_count() > 0 and tip_pub.get_subscription_count() > 0
                 and servo.pes_pub.get_subscription_count() > 0 and servo.drive_pub.get_subscription_count() > 0,
                 10.0, "the servo and the probe to see each other")
        for k in range(4):  # 1 ms apart for 3 ms: not yet steady for 3.5 ms
            state(100.0 + 1e-3 * k)
        assert pes == []
        state(100.0 + 6e-3)  # a gap: the steady time starts again
        for k in range(7, 11):
            state(100.0 + 1e-3 * k)
        wait_for(lambda: len(pes) == 1, 5.0, "the first sample, 4 ms after the gap")
        assert pes[0][0] == pytest.approx(100.010)
        state(100.0105)            # under 3/4 of a period after the last sample: skipped
        state(100.012, tip=False)  # half a pair: waits for the other half
        time.sleep(0.1)
        assert len(pes) == 1
        state(100.012, joint=False)
        wait_for(lambda: len(pes) == 2, 5.0, "the sample of the completed pair")
        assert pes[1][0] == pytest.approx(100.012)
        target_pub.publish(Float64(data=-3.0))
        time.sleep(0.1)
        state(100.013)
        wait_for(lambda: len(pes) == 3, 5.0, "a sample after the topic target")
    finally:
        ros.close()
    assert len(drives) == len(pes) == 3
    assert [p[2] for p in pes] == [0.0, 0.0, -3.0]  # the script's lead-in on track 0, then the topic's
    assert pes[2][1] == pytest.approx(3.0)  # head on track 0, target −3: PES = +3
    timing = servo.record.t_s
    assert timing == pytest.approx([100.010, 100.012, 100.013])


def test_realtime_servo_and_sim_settle_a_ten_track_seek_like_the_in_process_loop_with_the_delay(capsys):
    """Both nodes paced to the wall clock (the sim in a process of its own, as ``trum servo
    --with-sim --timing realtime`` runs them): the seek settles and stays, like the
    in-process loop with the realtime sim's one-period delay."""
    import json

    from trum_ros.cli import main
    from trum_ros.servo.controller import realtime_params
    from trum_ros.servo.loop import SCRIPT_TIMING

    sp, timing = realtime_params(), SCRIPT_TIMING["realtime"]
    offline = run_in_process(AveragedStepper(load_params(None, ["solver.initial_spin_rad_s=0"])), sp,
                             seek_script(SEEKS, sp, timing["dwell_s"], 0, timing["lead_s"]), delay_samples=1)
    expected = evaluate(offline, sp, 0)[0][0]
    assert main(["servo", "--with-sim", "--timing", "realtime", "--seeks", "10", "--revolutions", "0",
                 "--json"]) == 0
    metrics = json.loads(capsys.readouterr().out)
    seek, realtime = metrics["seeks"][0], metrics["realtime"]
    assert seek["distance_track"] == 10.0
    assert abs(seek["final_pes_track"]) < 0.1
    assert seek["settle_write_s"] == pytest.approx(expected.settle_write_s, abs=8e-3)
    assert seek["overshoot_track"] == pytest.approx(expected.overshoot_track, abs=0.5)
    assert realtime["interval_mean_s"] == pytest.approx(1e-3, rel=0.25)
