"""`trum analyze` on logs of some of the run's topics, as the sim node publishes them and a
recorder (the record node, ``ros2 bag record``) writes them: the lines of a synthetic run
whose sinusoids are known (test_analysis_analyze), what is missing named in one line."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_analysis_analyze import F_DRIVE, RATE, SPIN, synthetic_trajectory

from trum_ros.cli import main
from trum_ros.io.mcap_log import Ros2McapWriter
from trum_ros.io.published_log import read_log_record
from trum_ros.io.ros2_messages import (encode_float64_multi_array, joint_state_template, stamped_template)
from trum_ros.io.trajectory_log import ARM_JOINT, ARM_TIP_FRAME, STATOR_FRAME

#: Every 45th model sample: a 24.2 kHz state rate (the sim node's publish_rate_Hz), at which
#: the 121 kHz drive line aliases to 0 Hz, not into the rippling band.
STATE_STEP = 45
#: Model samples per waveform message (one control period of the sim node: ~1 ms).
WAVEFORM_BATCH = 1089


def _published(traj, namespace: str, topics: tuple[str, ...],
               clock_ns: int = 0) -> list[tuple[str, str, list[tuple[int, bytes]]]]:
    """(topic, type, [(log time, data)]) of the state topics at the state rate and the waveform
    in the sim node's layout ([sec, nanosec, period, x, y, z, ...], data_offset 3), stamped
    ``clock_ns`` + sim time."""
    rows = np.arange(0, len(traj), STATE_STEP)
    stamps = clock_ns + np.rint(traj.t_s[rows] * 1e9).astype(np.int64)
    state = {
        "rotor/pose": ("geometry_msgs/msg/PoseStamped", stamped_template("geometry_msgs/msg/PoseStamped", STATOR_FRAME),
                       np.hstack([traj.position_m[rows], traj.quaternion_xyzw[rows]])),
        "joint_states": ("sensor_msgs/msg/JointState", joint_state_template([ARM_JOINT]),
                         np.column_stack([traj.theta_z_rad[rows], traj.angular_velocity_rad_s[rows, 2],
                                          traj.motor_torque_Nm[rows]])),
        "arm_tip/vibration": ("geometry_msgs/msg/Vector3Stamped",
                              stamped_template("geometry_msgs/msg/Vector3Stamped", ARM_TIP_FRAME),
                              traj.arm_tip_vibration_m[rows]),
    }
    out = []
    for suffix in topics:
        name = f"{namespace}/{suffix}"
        if suffix in state:
            msgtype, template, values = state[suffix]
            # (a recorder's log time is its receive time, later than the header stamp)
            out.append((name, msgtype, list(zip((stamps + 3_000_000).tolist(), template.encode_many(values, stamps)))))
        elif suffix == "arm_tip/waveform":
            messages = []
            for begin in range(0, len(traj), WAVEFORM_BATCH):
                tip = traj.arm_tip_vibration_m[begin:begin + WAVEFORM_BATCH]
                stamp = clock_ns + int(round(traj.t_s[begin] * 1e9))
                sec, nanosec = divmod(stamp, 1_000_000_000)
                data = encode_float64_multi_array(np.concatenate([[sec, nanosec, 1.0 / RATE], tip.ravel()]),
                                                  [("samples", len(tip), 3 * len(tip)), ("xyz", 3, 3)], data_offset=3)
                messages.append((stamp + 5_000_000, data))
            out.append((name, "std_msgs/msg/Float64MultiArray", messages))
        elif suffix == "cmd/drive":
            out.append((name, "std_msgs/msg/Float64MultiArray",
                        [(clock_ns, encode_float64_multi_array([50.0, 50.0, np.pi / 2, F_DRIVE], [("command", 4, 4)]))]))
    return out


def write_published_log(path, topics, namespace: str = "/trum", close: bool = True, clock_ns: int = 0) -> None:
    """A log as a recorder writes the sim node's topics: messages in log-time order, each
    channel with its QoS metadata; ``close=False`` leaves it as a killed recorder does;
    ``clock_ns`` is the stamp of sim time 0 (a realtime sim stamps by the wall clock)."""
    log = Ros2McapWriter(path, chunk_size=1 << 14)
    messages = []
    for name, msgtype, items in _published(synthetic_trajectory(), namespace, topics, clock_ns):
        channel = log.add_channel(name, msgtype, reliability="best_effort")
        messages += [(stamp, channel, data) for stamp, data in items]
    for stamp, channel, data in sorted(messages, key=lambda m: m[0]):
        log.write(channel, stamp, data)
    if close:
        log.close()
    else:
        log.flush()


SOME_TOPICS = ("rotor/pose", "joint_states", "arm_tip/vibration", "arm_tip/waveform", "cmd/drive")


def _analyze_json(capsys, *argv) -> tuple[dict, list[str]]:
    assert main(["analyze", *argv, "--json"]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out, parse_constant=lambda name: pytest.fail(f"{name} in --json"))
    return result, captured.err.splitlines()


def test_published_topics_give_the_ripple_and_drive_lines(tmp_path, capsys):
    """Pose and joint states at 24.2 kHz give the rotor's rippling lines; the arm tip's
    drive line comes from the waveform, at the frequency of cmd/drive; what is absent is named."""
    path = tmp_path / "published.mcap"
    write_published_log(path, SOME_TOPICS)
    result, err = _analyze_json(capsys, str(path), "--start", "0")
    assert result["drive_frequency_Hz"] == pytest.approx(F_DRIVE)
    assert result["drive_frequency_source"] == "/trum/cmd/drive"
    assert result["sample_rate_Hz"] == pytest.approx(RATE / STATE_STEP, rel=1e-3)
    peaks = result["peaks"]
    for name, f_Hz, amplitude in (("theta_x", 1165.5, 0.3), ("theta_y", 1165.5, 1.5), ("theta_z", 700.0, 0.8),
                                  ("x", 1165.5, 54.72), ("y", 1165.5, 9.51), ("z", 383.85, 2.0),
                                  ("tip_x", 383.85, 220.0), ("tip_z", 2500.0, 5.0)):
        assert peaks[name]["ripple"]["frequency_Hz"] == pytest.approx(f_Hz, rel=2e-3), name
        assert peaks[name]["ripple"]["amplitude"] == pytest.approx(amplitude, rel=0.03), name
    assert result["tip_from_waveform"] and result["sources"]["tip_z"]["topic"] == "/trum/arm_tip/waveform"
    assert result["sources"]["x"]["topic"] == "/trum/rotor/pose"
    assert peaks["tip_z"]["drive_line_amplitude"] == pytest.approx(6.58, rel=0.02)
    assert peaks["tip_x"]["drive_line_amplitude"] == pytest.approx(1.184, rel=0.02)
    assert peaks["x"]["drive_line_amplitude"] is None  # 121 kHz lies above the pose's 12.1 kHz Nyquist
    assert result["means"]["omega_z_rad_s"] == pytest.approx(SPIN)  # from joint_states
    # x: 54.72 nm at 1165.5 Hz and 3.0 nm at 60 kHz (aliased to 11.6 kHz), RMS of the raw samples
    assert result["rms"]["x"] == pytest.approx(np.sqrt((54.72 ** 2 + 3.0 ** 2) / 2), rel=0.02)
    assert result["means"]["motor_torque_Nm"] == pytest.approx(-1.2e-3)
    assert result["means"]["input_power_W"] is None and result["means"]["efficiency"] is None
    assert any(line.startswith("no /trum/electrical or /trum/samples in ") and "efficiency not computed" in line
               for line in err), err
    assert any("/trum/rotor/pose at 24.2 kHz shows lines up to 12.1 kHz" in line for line in err), err
    assert result["missing"] == [line for line in err if line.startswith("no ")]


def test_the_same_run_analyses_alike_from_the_published_and_the_full_topics(tmp_path, capsys):
    """The rippling lines of the 24.2 kHz published topics match those of the full-rate
    `trum simulate` log of the same run (frequency within 0.2 %, amplitude within 3 %)."""
    from trum_ros.io.trajectory_log import write_trajectory

    full_path, published_path = tmp_path / "full.mcap", tmp_path / "published.mcap"
    write_trajectory(full_path, synthetic_trajectory())
    write_published_log(published_path, SOME_TOPICS)
    full, _ = _analyze_json(capsys, str(full_path))
    published, _ = _analyze_json(capsys, str(published_path))
    assert published["window_s"][0] == pytest.approx(full["window_s"][0], abs=STATE_STEP / RATE)
    for name, row in full["peaks"].items():
        other = published["peaks"][name]
        assert other["ripple"]["frequency_Hz"] == pytest.approx(row["ripple"]["frequency_Hz"], rel=2e-3), name
        assert other["ripple"]["amplitude"] == pytest.approx(row["ripple"]["amplitude"], rel=0.03), name


def test_another_namespace_is_found_and_several_are_named(tmp_path, capsys):
    one = tmp_path / "one.mcap"
    write_published_log(one, ("rotor/pose", "cmd/drive"), namespace="/robot1/trum")
    result, err = _analyze_json(capsys, str(one))
    assert result["namespace"] == "/robot1/trum"
    assert any("no topics below /trum; read those below /robot1/trum" in line for line in err), err
    assert result["peaks"]["x"]["ripple"]["amplitude"] == pytest.approx(54.72, rel=0.03)
    assert "peaks" in result and "tip_x" not in result["peaks"]
    assert any("no /robot1/trum/arm_tip/vibration or /robot1/trum/arm_tip/waveform or /robot1/trum/samples in "
               in line and "tip_x, tip_y, tip_z not analysed" in line for line in err), err
    assert main(["analyze", str(one), "--namespace", "/trum"]) == 2
    assert "has no topic of the run below /trum; it has them below /robot1/trum" in capsys.readouterr().err

    two = tmp_path / "two.mcap"
    with Ros2McapWriter(two) as log:
        for namespace in ("/a", "/b"):
            name, msgtype, items = _published(synthetic_trajectory(), namespace, ("rotor/pose",))[0]
            channel = log.add_channel(name, msgtype)
            for stamp, data in items[:50]:
                log.write(channel, stamp, data)
    assert main(["analyze", str(two)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "several namespaces (/a, /b)" in err and "--namespace" in err


def test_a_log_cut_short_is_analysed_up_to_its_last_chunk(tmp_path, capsys):
    path = tmp_path / "killed.mcap"
    write_published_log(path, ("rotor/pose", "joint_states"), close=False)
    record = read_log_record(path)
    assert [s.source for s in record.series] == ["/trum/rotor/pose", "/trum/joint_states"]
    result, err = _analyze_json(capsys, str(path), "--drive-frequency", str(F_DRIVE))
    assert result["drive_frequency_source"] == "given"
    assert result["peaks"]["y"]["ripple"]["amplitude"] == pytest.approx(9.51, rel=0.05)


def test_a_log_with_lost_messages_is_interpolated_and_says_so(tmp_path, capsys):
    path = tmp_path / "lossy.mcap"
    name, msgtype, items = _published(synthetic_trajectory(), "/trum", ("rotor/pose",))[0]
    with Ros2McapWriter(path) as log:
        channel = log.add_channel(name, msgtype)
        for k, (stamp, data) in enumerate(items):
            if k % 97 != 5:
                log.write(channel, stamp, data)
    result, err = _analyze_json(capsys, str(path), "--start", "0")
    assert result["sources"]["x"]["resampled"]
    assert any(line.startswith("/trum/rotor/pose: sample intervals deviate up to 100.0% from their median")
               and "gaps (lost messages); interpolated linearly" in line for line in err), err
    assert result["peaks"]["x"]["ripple"]["frequency_Hz"] == pytest.approx(1165.5, rel=2e-3)
    assert result["peaks"]["x"]["ripple"]["amplitude"] == pytest.approx(54.72, rel=0.05)
    assert result["drive_frequency_Hz"] is None
    assert any("no drive frequency, drive line not computed (give it with --drive-frequency)" in line for line in err)


def test_a_log_of_one_unrelated_topic_is_a_one_line_error(tmp_path, capsys):
    path = tmp_path / "other.mcap"
    with Ros2McapWriter(path) as log:
        channel = log.add_channel("/chatter", "std_msgs/msg/Float64MultiArray")
        log.write(channel, 1, encode_float64_multi_array([1.0], [("x", 1, 1)]))
    assert main(["analyze", str(path)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1, lines
    assert "holds nothing to analyse: /chatter (std_msgs/msg/Float64MultiArray)" in lines[0]
    assert "NS/rotor/pose" in lines[0] and "NS/arm_tip/waveform" in lines[0]


def test_plots_of_a_partial_log_are_the_channels_figures(tmp_path, capsys):
    path = tmp_path / "published.mcap"
    write_published_log(path, ("rotor/pose", "cmd/drive"))
    assert main(["analyze", str(path), "--plots", str(tmp_path / "plots")]) == 0
    captured = capsys.readouterr()
    assert "torque -, P_in -" in captured.out and "wrote 5 figures" in captured.out
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == sorted(
        f"{c}.png" for c in ("theta_x", "theta_y", "x", "y", "z"))
    assert "the X-Y and speed figures need every topic" in captured.err


def test_joint_states_of_a_prefixed_joint_without_effort_and_a_topic_of_another_type(tmp_path):
    """A JointState of ``robot1/trum_arm_joint`` with position and velocity only gives θz and
    the speed, no torque; a known topic name of another type is noted and skipped."""
    from trum_ros.io.ros2_messages import encode_joint_state, encode_point_stamped

    path = tmp_path / "joints.mcap"
    with Ros2McapWriter(path) as log:
        joints = log.add_channel("/trum/joint_states", "sensor_msgs/msg/JointState")
        pose = log.add_channel("/trum/rotor/pose", "geometry_msgs/msg/PointStamped")
        for k in range(100):
            stamp = 1_000_000 * k
            log.write(joints, stamp, encode_joint_state(stamp, ["robot1/trum_arm_joint", "other"],
                                                        [-0.1 * k, 5.0], [-100.0, 0.0], []))
            log.write(pose, stamp, encode_point_stamped(stamp, "trum_stator", [0.0, 0.0, 0.0]))
    record = read_log_record(path)
    (joint_states,) = record.series
    assert sorted(joint_states.columns) == ["angular_velocity_rad_s[2]", "theta_z_rad"]
    assert np.all(joint_states.columns["angular_velocity_rad_s[2]"] == -100.0)
    assert record.notes == ("/trum/rotor/pose is geometry_msgs/msg/PointStamped, not geometry_msgs/msg/PoseStamped: "
                            "not read",)


def test_wall_clock_stamps_keep_the_waveforms_sample_times(tmp_path, capsys):
    """Stamps of 2026 (1.8e18 ns) as float seconds would round the 0.92 µs waveform intervals
    by 0.24 µs; the record counts from a whole second before the first stamp instead."""
    path = tmp_path / "realtime.mcap"
    clock_ns = 1_797_000_000_123_456_789
    write_published_log(path, SOME_TOPICS, clock_ns=clock_ns)
    result, err = _analyze_json(capsys, str(path), "--start", "0.123")
    assert result["time_origin_s"] == 1_797_000_000
    assert any("wall-clock stamps; times are counted from 1797000000 s since the epoch" in line for line in err), err
    assert not result["sources"]["tip_z"]["resampled"] and not result["sources"]["x"]["resampled"]
    assert result["sources"]["tip_z"]["sample_rate_Hz"] == pytest.approx(RATE, rel=1e-6)
    assert result["peaks"]["tip_z"]["drive_line_amplitude"] == pytest.approx(6.58, rel=0.02)
    assert result["peaks"]["x"]["ripple"]["amplitude"] == pytest.approx(54.72, rel=0.03)


def test_a_log_whose_run_topics_hold_no_message_is_a_one_line_error(tmp_path, capsys):
    path = tmp_path / "empty.mcap"
    with Ros2McapWriter(path) as log:
        log.add_channel("/trum/rotor/pose", "geometry_msgs/msg/PoseStamped")
    assert main(["analyze", str(path), "--json"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.strip().splitlines() == [f"trum analyze: {path} holds no message of the run's topics below /trum"]
