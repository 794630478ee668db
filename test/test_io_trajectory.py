"""Tests of trum_ros.io.trajectory_log: a Trajectory as a ROS 2 MCAP log and back."""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from trum_ros.io.mcap_log import open_log
from trum_ros.io.trajectory_log import (
    read_trajectory,
    read_waveform,
    tilt_from_quaternion,
    write_trajectory,
)
from trum_ros.model.trajectory import Trajectory

RATE_HZ = 20_000.0
TOPICS = {
    "/trum/rotor/pose": "geometry_msgs/msg/PoseStamped",
    "/trum/rotor/twist": "geometry_msgs/msg/TwistStamped",
    "/trum/joint_states": "sensor_msgs/msg/JointState",
    "/trum/arm_tip/position": "geometry_msgs/msg/PointStamped",
    "/trum/arm_tip/vibration": "geometry_msgs/msg/Vector3Stamped",
    "/trum/arm_tip/quasi_static": "geometry_msgs/msg/Vector3Stamped",
    "/trum/stator/modal": "std_msgs/msg/Float64MultiArray",
    "/trum/electrical": "std_msgs/msg/Float64MultiArray",
    "/trum/contact": "std_msgs/msg/Float64MultiArray",
}
WAVEFORM = "/trum/arm_tip/waveform"


def _sines(t: np.ndarray, columns: int, amplitude: float, seed: int) -> np.ndarray:
    """Columns of sinusoids with distinct known frequencies and phases."""
    k = np.arange(columns)
    frequency = 50.0 * (seed + 1) + 13.0 * k
    return amplitude * np.sin(2 * np.pi * frequency * t[:, None] + 0.3 * seed + k)


def _axis_quaternion(axis: int, angle: np.ndarray) -> np.ndarray:
    q = np.zeros((angle.size, 4))
    q[:, axis] = np.sin(angle / 2)
    q[:, 3] = np.cos(angle / 2)
    return q


def _multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton products of (x, y, z, w) quaternions."""
    pv, pw, qv, qw = p[:, :3], p[:, 3:], q[:, :3], q[:, 3:]
    return np.hstack([pw * qv + qw * pv + np.cross(pv, qv),
                      pw * qw - np.sum(pv * qv, axis=1, keepdims=True)])


def synthetic_trajectory(n: int = 1001) -> Trajectory:
    """A trajectory of known sinusoids; the orientation is Rx(a)·Ry(b)·Rz(theta_z)."""
    t = np.arange(n) / RATE_HZ
    tilt = _sines(t, 2, 1e-3, 0)
    theta_z = 0.2 * t + 0.01 * np.sin(2 * np.pi * 30.0 * t)
    quaternion = _multiply(_multiply(_axis_quaternion(0, tilt[:, 0]),
                                     _axis_quaternion(1, tilt[:, 1])),
                           _axis_quaternion(2, theta_z))
    return Trajectory(
        t_s=t, modal_m=_sines(t, 2, 1e-6, 1), modal_velocity_m_s=_sines(t, 2, 1e-1, 2),
        position_m=_sines(t, 3, 1e-6, 3), velocity_m_s=_sines(t, 3, 1e-3, 4),
        quaternion_xyzw=quaternion, tilt_rad=tilt, theta_z_rad=theta_z,
        angular_velocity_rad_s=_sines(t, 3, 0.5, 5), arm_tip_position_m=_sines(t, 3, 0.02, 6),
        arm_tip_vibration_m=_sines(t, 3, 1e-7, 7), arm_tip_quasi_static_m=_sines(t, 3, 1e-6, 17),
        voltage_V=_sines(t, 2, 120.0, 8),
        current_A=_sines(t, 2, 0.2, 9), input_power_W=_sines(t, 1, 3.0, 10)[:, 0],
        output_power_W=_sines(t, 1, 0.5, 11)[:, 0],
        contact_fraction=0.4 + _sines(t, 1, 0.1, 12)[:, 0],
        motor_torque_Nm=_sines(t, 1, 1e-3, 13)[:, 0], contact_force_N=_sines(t, 3, 5.0, 14),
        contact_moment_Nm=_sines(t, 3, 1e-3, 15),
        drive_frequency_Hz=40e3 + _sines(t, 1, 50.0, 16)[:, 0])


@pytest.fixture(scope="module")
def traj() -> Trajectory:
    return synthetic_trajectory()


@pytest.fixture(scope="module")
def log_path(tmp_path_factory: pytest.TempPathFactory, traj: Trajectory) -> Path:
    path = tmp_path_factory.mktemp("traj") / "run.mcap"
    write_trajectory(path, traj, decimate=3, waveform_batch=64,
                     metadata={"config": "hdd_pull_spring", "model": "resolved"})
    return path


def _read_all(path: Path) -> dict[str, list[tuple[int, object]]]:
    with AnyReader([path]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == {
            **TOPICS, WAVEFORM: "std_msgs/msg/Float64MultiArray"}
        messages: dict[str, list[tuple[int, object]]] = {c.topic: [] for c in reader.connections}
        for connection, stamp, raw in reader.messages():
            messages[connection.topic].append(
                (stamp, reader.deserialize(raw, connection.msgtype)))
        for connection in reader.connections:
            assert connection.msgcount == len(messages[connection.topic])
            (qos,) = connection.ext.offered_qos_profiles
            assert (qos.depth, qos.reliability.name) == (10, "RELIABLE")
    return messages


def test_rosbags_reads_every_topic(log_path: Path, traj: Trajectory) -> None:
    messages = _read_all(log_path)
    rows = np.arange(0, len(traj), 3)
    stamps = np.rint(traj.t_s[rows] * 1e9).astype(np.int64).tolist()
    for topic in TOPICS:
        assert [stamp for stamp, _ in messages[topic]] == stamps, topic

    pose = [m for _, m in messages["/trum/rotor/pose"]]
    assert {m.header.frame_id for m in pose} == {"trum_stator"}
    assert [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in pose] == stamps
    position = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                         for m in pose])
    orientation = np.array([[m.pose.orientation.x, m.pose.orientation.y,
                             m.pose.orientation.z, m.pose.orientation.w] for m in pose])
    assert np.array_equal(position, traj.position_m[rows])
    assert np.array_equal(orientation, traj.quaternion_xyzw[rows])

    twist = [m.twist for _, m in messages["/trum/rotor/twist"]]
    assert np.array_equal([[v.linear.x, v.linear.y, v.linear.z] for v in twist],
                          traj.velocity_m_s[rows])
    assert np.array_equal([[v.angular.x, v.angular.y, v.angular.z] for v in twist],
                          traj.angular_velocity_rad_s[rows])

    joints = [m for _, m in messages["/trum/joint_states"]]
    assert {tuple(m.name) for m in joints} == {("trum_arm_joint",)}
    assert np.array_equal([m.position[0] for m in joints], traj.theta_z_rad[rows])
    assert np.array_equal([m.velocity[0] for m in joints],
                          traj.angular_velocity_rad_s[rows, 2])
    assert np.array_equal([m.effort[0] for m in joints], traj.motor_torque_Nm[rows])

    tip = [m for _, m in messages["/trum/arm_tip/position"]]
    vibration = [m for _, m in messages["/trum/arm_tip/vibration"]]
    assert {m.header.frame_id for m in tip} == {"trum_stator"}
    assert {m.header.frame_id for m in vibration} == {"trum_arm_tip"}
    assert np.array_equal([[m.point.x, m.point.y, m.point.z] for m in tip],
                          traj.arm_tip_position_m[rows])
    assert np.array_equal([[m.vector.x, m.vector.y, m.vector.z] for m in vibration],
                          traj.arm_tip_vibration_m[rows])


def test_float64_multi_arrays(log_path: Path, traj: Trajectory) -> None:
    messages = _read_all(log_path)
    rows = np.arange(0, len(traj), 3)
    expected = {
        "/trum/stator/modal": ("modal", np.column_stack(
            [traj.modal_m, traj.modal_velocity_m_s])),
        "/trum/electrical": ("channels", np.column_stack(
            [traj.voltage_V, traj.current_A, traj.input_power_W, traj.output_power_W,
             traj.drive_frequency_Hz])),
        "/trum/contact": ("channels", np.column_stack(
            [traj.contact_fraction, traj.contact_force_N, traj.contact_moment_Nm])),
    }
    for topic, (label, values) in expected.items():
        arrays = [m for _, m in messages[topic]]
        width = values.shape[1]
        assert {(d.label, d.size, d.stride) for m in arrays for d in m.layout.dim} == {
            (label, width, width)}
        assert {m.layout.data_offset for m in arrays} == {0}
        assert np.array_equal([m.data for m in arrays], values[rows])


def test_waveform_at_full_rate(log_path: Path, traj: Trajectory) -> None:
    waves = _read_all(log_path)[WAVEFORM]
    starts = list(range(0, len(traj), 64))
    assert len(waves) == len(starts) == 16
    assert [stamp for stamp, _ in waves] == np.rint(traj.t_s[starts] * 1e9).astype(int).tolist()
    for (_, message), start in zip(waves, starts):
        count = min(64, len(traj) - start)
        assert [(d.label, d.size, d.stride) for d in message.layout.dim] == [
            ("samples", count, 3 * count), ("xyz", 3, 3)]
        assert message.layout.data_offset == 0
        assert np.array_equal(message.data, traj.arm_tip_vibration_m[start:start + count].ravel())
    t_s, vibration = read_waveform(log_path)
    assert np.array_equal(vibration, traj.arm_tip_vibration_m)
    assert np.allclose(t_s, traj.t_s, rtol=0.0, atol=1e-9)


def test_metadata_and_indexes(log_path: Path, traj: Trajectory) -> None:
    entries = open_log(log_path).metadata()["trum_ros"]
    assert entries["config"] == "hdd_pull_spring" and entries["model"] == "resolved"
    assert float(entries["sample_rate_Hz"]) == pytest.approx(RATE_HZ, rel=1e-12)
    assert float(entries["waveform_sample_period_s"]) == pytest.approx(1 / RATE_HZ, rel=1e-12)
    assert (entries["decimate"], entries["waveform_batch"]) == ("3", "64")
    with open(log_path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
    assert summary.chunk_indexes and all(ci.message_index_offsets
                                         for ci in summary.chunk_indexes)
    for channel in summary.channels.values():
        (qos,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert (qos["history"], qos["depth"], qos["reliability"], qos["durability"]) == (
            "keep_last", 10, "reliable", "volatile")


def test_read_trajectory_round_trip(log_path: Path, traj: Trajectory) -> None:
    back = read_trajectory(log_path)
    rows = np.arange(0, len(traj), 3)
    assert len(back) == rows.size
    assert np.allclose(back.t_s, traj.t_s[rows], rtol=0.0, atol=1e-9)
    for field in fields(Trajectory):
        if field.name not in ("t_s", "tilt_rad"):
            assert np.array_equal(getattr(back, field.name),
                                  getattr(traj, field.name)[rows]), field.name
    assert np.allclose(back.tilt_rad, traj.tilt_rad[rows], rtol=0.0, atol=1e-12)


def test_tilt_from_quaternion_inverts_rx_ry_rz() -> None:
    angles = np.array([[0.3, -0.2, 1.0], [-1.0, 1.2, -2.5], [0.0, 0.0, 3.0]])
    q = _multiply(_multiply(_axis_quaternion(0, angles[:, 0]), _axis_quaternion(1, angles[:, 1])),
                  _axis_quaternion(2, angles[:, 2]))
    assert np.allclose(tilt_from_quaternion(-2.0 * q), angles[:, :2], rtol=0.0, atol=1e-12)


def test_defaults_without_decimation_or_waveform(tmp_path: Path, traj: Trajectory) -> None:
    path = tmp_path / "plain.mcap"
    write_trajectory(path, traj, namespace="/motor2/")
    log = open_log(path)
    assert log.topics() == {topic.replace("/trum", "/motor2"): msgtype
                            for topic, msgtype in TOPICS.items()}
    assert {log.count(topic) for topic in log.topics()} == {len(traj)}
    back = read_trajectory(path, namespace="/motor2")
    assert np.array_equal(back.current_A, traj.current_A)
    assert open_log(path).metadata()["trum_ros"]["waveform_batch"] == "0"


@pytest.mark.parametrize(("name", "index"), [
    ("current_A", (5, 1)), ("quaternion_xyzw", (0, 3)), ("t_s", (7,)),
    ("drive_frequency_Hz", (1000,)),
])
def test_non_finite_values_raise(tmp_path: Path, traj: Trajectory, name: str,
                                 index: tuple[int, ...]) -> None:
    array = getattr(traj, name).copy()
    array[index] = np.inf if name == "t_s" else np.nan
    path = tmp_path / "bad.mcap"
    with pytest.raises(ValueError, match=name):
        write_trajectory(path, replace(traj, **{name: array}))
    assert not path.exists()


def test_bad_arguments_raise(tmp_path: Path, traj: Trajectory) -> None:
    with pytest.raises(ValueError, match="decimate"):
        write_trajectory(tmp_path / "a.mcap", traj, decimate=0)
    with pytest.raises(ValueError, match="position_m"):
        write_trajectory(tmp_path / "b.mcap", replace(traj, position_m=traj.position_m[:, :2]))
    write_trajectory(tmp_path / "c.mcap", traj)
    with pytest.raises(ValueError, match="no topic"):
        read_trajectory(tmp_path / "c.mcap", namespace="/other")
