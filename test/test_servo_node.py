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


def test_realtime_servo_samples_on_its_timer_and_publishes_drive_and_pes():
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
            Parameter("timing", value="realtime"), Parameter("sample_rate_Hz", value=200.0),
            Parameter("seeks", value=[5.0]), Parameter("dwell_s", value=10.0),
            Parameter("follow_revolutions", value=0)]))
        joint = JointState(name=["trum_arm_joint"], position=[0.0], velocity=[0.0], effort=[0.0])
        tip = PointStamped()
        tip.point.x = 0.02
        wait_for(lambda: joint_pub.get_subscription_count() > 0
                 and tip_pub.get_subscription_count() > 0, 10.0, "the servo's subscriptions")
        joint_pub.publish(joint)
        tip_pub.publish(tip)
        wait_for(lambda: len(pes) >= 3, 10.0, "PES samples")
        target_pub.publish(Float64(data=-3.0))
        wait_for(lambda: any(p[2] == -3.0 for p in pes), 10.0, "the topic target taking over")
    finally:
        ros.close()
    assert len(drives) >= len(pes) - 1
    assert pes[0][2] == 0.0  # the script's lead-in on track 0
    late = [p for p in pes if p[2] == -3.0][-1]
    assert late[1] == pytest.approx(3.0)  # head on track 0, target −3: PES = +3
