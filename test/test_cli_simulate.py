"""`trum simulate` end to end: JSON summary, a log that rosbags reads, clear errors."""

import json
import re

import pytest
from rosbags.highlevel import AnyReader

from trum_ros.cli import main

DESIGN_TOPICS = {
    "/trum/rotor/pose": "geometry_msgs/msg/PoseStamped",
    "/trum/rotor/twist": "geometry_msgs/msg/TwistStamped",
    "/trum/joint_states": "sensor_msgs/msg/JointState",
    "/trum/arm_tip/position": "geometry_msgs/msg/PointStamped",
    "/trum/arm_tip/vibration": "geometry_msgs/msg/Vector3Stamped",
    "/trum/arm_tip/quasi_static": "geometry_msgs/msg/Vector3Stamped",
    "/trum/arm_tip/waveform": "std_msgs/msg/Float64MultiArray",
    "/trum/electrical": "std_msgs/msg/Float64MultiArray",
}


@pytest.mark.parametrize("model", ["resolved", "averaged"])
def test_simulate_writes_a_readable_log_and_a_json_summary(model, tmp_path, capsys):
    out = tmp_path / "run.mcap"
    code = main(["simulate", "--model", model, "--duration", "0.002", "--out", str(out), "--json",
                 "--set", "solver.initial_spin_rad_s=-100", "--rate", "100000"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["model"] == model and summary["simulated_s"] == pytest.approx(0.002, rel=1e-3)
    steady = summary["steady"]
    for key in ("omega_z_rad_s", "axial_position_m", "tilt_rad", "input_power_W", "output_power_W",
                "efficiency", "arm_tip_rms_m"):
        assert key in steady
    assert steady["omega_z_rad_s"] < -90 and steady["input_power_W"] > 0.1
    with AnyReader([out]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert DESIGN_TOPICS.items() <= topics.items()
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert counts["/trum/rotor/pose"] == pytest.approx(200, abs=2)  # 2 ms at 100 kHz
        pose = next(reader.deserialize(raw, conn.msgtype) for conn, _, raw in
                    reader.messages(connections=[c for c in reader.connections if c.topic == "/trum/rotor/pose"]))
        assert pose.header.frame_id == "trum_stator"


def test_bad_override_is_a_clear_error(tmp_path, capsys):
    code = main(["simulate", "--duration", "0.001", "--out", str(tmp_path / "x.mcap"), "--set", "teeth.count=-3"])
    assert code == 2
    assert "teeth.count = -3 is outside the allowed range" in capsys.readouterr().err
    assert not (tmp_path / "x.mcap").exists()


#: a lightly damped stator driven hard at its resonance with the rotor lifted off: the wave
#: grows past the 0.1 mm bound within the millisecond
RESONANT_RUNAWAY = ["--set", "stator.quality_factor=1e5", "--set", "drive.frequency_Hz=121425",
                    "--set", "drive.amplitude_A_V=1000", "--set", "drive.amplitude_B_V=1000",
                    "--set", "spring.preload_N=0"]


def test_divergence_writes_no_log(tmp_path, capsys):
    out = tmp_path / "x.mcap"
    code = main(["simulate", "--duration", "0.001", "--out", str(out), "--quiet",
                 *RESONANT_RUNAWAY])
    assert code == 3
    assert re.search(r"diverged at t = [0-9.e-]+ s: xi_. = [-0-9.e]+ m \(limit ±0.0001 m\)", capsys.readouterr().err)
    assert not out.exists()
