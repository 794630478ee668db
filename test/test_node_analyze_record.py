"""`trum analyze` on the log of a real `record` node that took some of a lockstep sim node's
topics, against the sim node's own (full-rate) log of the same run."""

from __future__ import annotations

import json
import math
import time

import pytest

pytest.importorskip("rclpy")

from node_helpers import TINY, Ros, wait_for  # noqa: E402
import rclpy  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from trum_ros.cli import main  # noqa: E402
from trum_ros.nodes.record import RecordNode  # noqa: E402
from trum_ros.nodes.sim import SimNode  # noqa: E402

F_DRIVE = 121e3
STEPS = 30
PUBLISH_RATE_HZ = 20e3
RECORDED = ["/trum/rotor/pose", "/trum/joint_states", "/trum/arm_tip", "/trum/cmd/drive"]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """(record node's log, sim node's own log) of one 30 ms lockstep run."""
    folder = tmp_path_factory.mktemp("analyze_record")
    recorded, own = folder / "recorded.mcap", folder / "own.mcap"
    ros = Ros()
    try:
        sim = ros.add(SimNode(parameter_overrides=TINY + [
            Parameter("timing", value="lockstep"), Parameter("publish_rate_Hz", value=PUBLISH_RATE_HZ),
            Parameter("record", value=str(own))]))
        pub = ros.add(rclpy.create_node("drive_publisher"))
        drive = pub.create_publisher(Float64MultiArray, "/trum/cmd/drive", 100)
        record = ros.add(RecordNode(parameter_overrides=[
            Parameter("output", value=str(recorded)), Parameter("topics", value=RECORDED),
            Parameter("discovery_period_s", value=0.2)]))
        topics = {"/trum/rotor/pose", "/trum/joint_states", "/trum/arm_tip/position", "/trum/arm_tip/vibration",
                  "/trum/arm_tip/waveform", "/trum/cmd/drive"}
        wait_for(lambda: topics <= set(record.counts), 20, "record to subscribe")
        wait_for(lambda: all(record.count_publishers(t) >= 1 for t in topics), 10, "matching")
        time.sleep(0.5)  # the subscriptions' matching completes
        for k in range(STEPS):
            drive.publish(Float64MultiArray(data=[50.0, 50.0, math.pi / 2, F_DRIVE]))
            wait_for(lambda: sim.stepper.t_s > (k + 0.5) * 1e-3, 60, f"step {k}")
        wait_for(lambda: record.counts["/trum/arm_tip/waveform"] >= STEPS
                 and record.counts["/trum/rotor/pose"] >= sim.published_samples, 30, "the messages")
        ros.remove(record)
        ros.remove(sim)
    finally:
        ros.close()
    return recorded, own


def _analyze(capsys, path) -> tuple[dict, list[str]]:
    assert main(["analyze", str(path), "--json"]) == 0
    captured = capsys.readouterr()
    return json.loads(captured.out, parse_constant=lambda name: pytest.fail(f"{name} in --json")), \
        captured.err.splitlines()


def test_a_record_node_log_of_pose_joint_states_and_arm_tip_is_analysed(logs, capsys):
    result, err = _analyze(capsys, logs[0])
    assert set(result["peaks"]) == {"theta_x", "theta_y", "theta_z", "x", "y", "z", "tip_x", "tip_y", "tip_z"}
    assert result["drive_frequency_Hz"] == pytest.approx(F_DRIVE)
    assert result["drive_frequency_source"] == "/trum/cmd/drive"
    assert result["sources"]["x"]["topic"] == "/trum/rotor/pose"
    assert result["sources"]["x"]["sample_rate_Hz"] == pytest.approx(PUBLISH_RATE_HZ, rel=0.02)
    assert result["sources"]["tip_z"]["topic"] == "/trum/arm_tip/waveform"
    assert result["sources"]["tip_z"]["sample_rate_Hz"] > 2.5 * F_DRIVE
    assert result["peaks"]["tip_z"]["drive_line_amplitude"] is not None
    assert result["peaks"]["z"]["drive_line_amplitude"] is None  # above the pose's Nyquist
    assert result["means"]["omega_z_rad_s"] < 0 and result["means"]["motor_torque_Nm"] < 0
    assert any(line.startswith("no /trum/electrical or /trum/samples in ") for line in err), err
    assert any(line.startswith("no /trum/stator/modal or /trum/samples in ") for line in err), err


def test_the_recorded_topics_analyse_like_the_sims_own_log(logs, capsys):
    """Same run: rippling-band maxima within 1 % in frequency, and lines inside the band (not
    a band-edge maximum, which is leakage from a line outside it) within 5 % in amplitude (the
    pose at 20 kHz against the full-rate samples); the arm tip's drive line within 1 % (both
    full rate); RMS about the mean within 5 %; the mean speed within 0.1 %."""
    recorded, _ = _analyze(capsys, logs[0])
    own, _ = _analyze(capsys, logs[1])
    for name, row in own["peaks"].items():
        other = recorded["peaks"][name]
        assert other["ripple"]["frequency_Hz"] == pytest.approx(row["ripple"]["frequency_Hz"], rel=0.01), name
        assert other["ripple"]["at_band_edge"] == row["ripple"]["at_band_edge"], name
        if not row["ripple"]["at_band_edge"]:
            assert other["ripple"]["amplitude"] == pytest.approx(row["ripple"]["amplitude"], rel=0.05), name
    assert own["peaks"]["tip_z"]["drive_line_amplitude"] is not None, own["sources"]["tip_z"]
    assert recorded["peaks"]["tip_z"]["drive_line_amplitude"] == pytest.approx(
        own["peaks"]["tip_z"]["drive_line_amplitude"], rel=0.01)
    for name, value in own["rms"].items():
        assert recorded["rms"][name] == pytest.approx(value, rel=0.05, abs=1e-12), name
    assert recorded["means"]["omega_z_rad_s"] == pytest.approx(own["means"]["omega_z_rad_s"], rel=5e-3)
