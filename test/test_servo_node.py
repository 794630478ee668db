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
from trum_ros.servo.controller import ServoParams, realtime_params  # noqa: E402
from trum_ros.servo.loop import evaluate, run_in_process, seek_script  # noqa: E402

SEEKS, DWELL_S = [10.0], 4.5e-3


def test_node_and_in_process_give_the_same_seek(tmp_path):
    sp = ServoParams()
    params = load_params(None, ["solver.initial_spin_rad_s=0"])
    offline = run_in_process(AveragedStepper(params), sp, seek_script(SEEKS, sp, DWELL_S))
    offline_seek = evaluate(offline, sp, 0)[0][0]

    ros = Ros()
    try:
        ros.add(SimNode(parameter_overrides=[
            Parameter("model", value="averaged"), Parameter("timing", value="lockstep"),
            Parameter("control_period_s", value=sp.sample_period_s),
            Parameter("publish_rate_Hz", value=sp.sample_rate_Hz),
            Parameter("solver.initial_spin_rad_s", value=0.0)]))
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


def test_servo_parameters_are_described_read_only_and_validated():
    ros = Ros()
    try:
        servo = ros.add(ServoNode(parameter_overrides=[Parameter("drive_mode", value="frequency")]))
        pitch = servo.describe_parameter("track_pitch_m")
        assert "track pitch" in pitch.description and pitch.floating_point_range[0].from_value > 0 and pitch.read_only
        assert "phase" in servo.describe_parameter("drive_mode").additional_constraints
        assert servo.params.drive_mode == "frequency"
        assert not servo.set_parameters([Parameter("track_pitch_m", value=1e-7)])[0].successful
        with pytest.raises(ValueError, match="sample_rate_Hz"):
            ServoNode(node_name="bad_servo", parameter_overrides=[Parameter("sample_rate_Hz", value=-1.0)])
    finally:
        ros.close()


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
        period = 0.05  # long enough for the wall clock of this test to keep up
        servo = ros.add(ServoNode(parameter_overrides=[
            Parameter("timing", value="realtime"), Parameter("steady_s", value=3.5 * period),
            Parameter("sample_rate_Hz", value=1.0 / period), Parameter("seeks", value=[5.0]),
            Parameter("dwell_s", value=100.0), Parameter("lead_s", value=2 * period),
            Parameter("follow_revolutions", value=0)]))
        assert servo.params.speed_gain_1_s == realtime_params().speed_gain_1_s  # realtime gains by default
        base = probe.get_clock().now().nanoseconds * 1e-9  # state k is stamped and sent about base + k periods

        def state(k, joint=True, tip=True):
            """The state stamped k periods after ``base``, one period (wall) after the last."""
            time.sleep(period)
            sec, nanosec = divmod(round((base + k * period) * 1e9), 10**9)
            if joint:
                msg = JointState(name=["trum_arm_joint"], position=[0.0], velocity=[0.0], effort=[0.0])
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                joint_pub.publish(msg)
            if tip:
                msg = PointStamped()
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                msg.point.x = 0.02
                tip_pub.publish(msg)

        wait_for(lambda: joint_pub.get_subscription_count() > 0 and tip_pub.get_subscription_count() > 0
                 and servo.pes_pub.get_subscription_count() > 0 and servo.drive_pub.get_subscription_count() > 0,
                 10.0, "the servo and the probe to see each other")
        for k in range(4):  # one period apart for 3 periods: not yet steady for 3.5
            state(k)
        state(6)  # a jump in the stamps (the sim catching up): the steady time starts again
        for k in range(7, 11):  # steady from 6 on: the first sample is the state stamped 10
            state(k)
        wait_for(lambda: len(pes) == 1, 5.0, "the first sample, 4 periods after the jump")
        state(10.5)                # under 3/4 of a period after the last sample: skipped
        state(12, tip=False)       # half a pair: waits for the other half
        time.sleep(2 * period)
        assert len(pes) == 1
        state(12, joint=False)
        wait_for(lambda: len(pes) == 2, 5.0, "the sample of the completed pair")
        target_pub.publish(Float64(data=-3.0))
        time.sleep(2 * period)
        state(13)
        wait_for(lambda: len(pes) == 3, 5.0, "a sample after the topic target")
    finally:
        ros.close()
    assert len(drives) == len(pes) == 3
    assert [p[2] for p in pes] == [0.0, 0.0, -3.0]  # the script's lead-in on track 0, then the topic's
    assert pes[2][1] == pytest.approx(3.0)  # head on track 0, target −3: PES = +3
    assert (np.asarray(servo.record.t_s) - base) / period == pytest.approx([10, 12, 13], abs=1e-4)


def test_realtime_servo_and_sim_settle_a_ten_track_seek_like_the_in_process_loop_with_the_delay():
    """Both nodes paced to the wall clock, as ``trum servo --with-sim --timing realtime``
    runs them (the servo in its process, the sim in one of its own): the seek settles and
    stays. The in-process loop with the realtime sim's one-period delay is the ideal timing;
    over ROS a state that comes late costs its command one period more or changes which
    state a command answers, so the realtime seek settles near it (16–22 ms in six runs
    here, 22 ms ideal, amplitude drive; mixed delays are not bounded by the pure ones: the
    in-process loop with no delay settles in 34 ms, with two periods in 42 ms). Settling
    times are whole periods, so they are compared in periods: a stamp difference carries
    rounding of ~1e-7 s."""
    import json
    import subprocess
    import sys

    from trum_ros.servo.loop import SCRIPT_TIMING

    command = [sys.executable, "-m", "trum_ros.cli", "servo", "--with-sim", "--timing", "realtime",
               "--seeks", "10", "--revolutions", "0", "--json"]
    for attempt in range(2):
        run = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=150)
        # the one failure that is the host's, not the servo's: the servo refuses to start
        # because the sim did not keep real time (a busy 2-core machine); tried once more
        if run.returncode == 0 or "did not come steadily" not in run.stderr:
            break
    assert run.returncode == 0, run.stderr[-3000:]
    metrics = json.loads(run.stdout)
    sp, timing = realtime_params(), SCRIPT_TIMING["realtime"]
    offline = run_in_process(AveragedStepper(load_params(None, ["solver.initial_spin_rad_s=0"])), sp,
                             seek_script(SEEKS, sp, timing["dwell_s"], 0, timing["lead_s"]), delay_samples=1)
    expected = evaluate(offline, sp, 0)[0][0]
    seek, realtime = metrics["seeks"][0], metrics["realtime"]
    assert seek["distance_track"] == 10.0
    assert abs(seek["final_pes_track"]) < 0.1
    settle_periods = round(seek["settle_write_s"] / sp.sample_period_s)
    # a seek in less than half the ideal time would be missing dynamics, not a lucky timing
    assert expected.settle_write_s / 2 <= settle_periods * sp.sample_period_s < timing["dwell_s"]
    # the stamps are sim time on the period's grid: never closer than a period; a servo
    # that misses states spaces them wider (on the busy 2-core CI host it once took two of
    # three, 3.0 ms apart, and still settled), but it must take at least every other one
    assert sp.sample_period_s * (1 - 1e-6) <= realtime["interval_mean_s"] <= 2 * sp.sample_period_s
