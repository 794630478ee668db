"""Tests of trum_ros.io.mcap_log: rosbag2-profile MCAP writing and reading."""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

import trum_ros
from trum_ros.io import ros2_messages as rm
from trum_ros.io.background_writer import BackgroundWriter
from trum_ros.io.mcap_log import LIBRARY, Ros2McapWriter, offered_qos_profiles, open_log
from trum_ros.io.recover import NotMcapError, recover

# Keys rosbag2's YAML decoder of BagMetadata (version 9) requires.
BAG_INFO_KEYS = {"version", "storage_identifier", "duration", "starting_time", "message_count",
                 "topics_with_message_count", "compression_format", "compression_mode",
                 "relative_file_paths", "files", "custom_data", "ros_distro"}
QOS_KEYS = {"history", "depth", "reliability", "durability", "deadline", "lifespan",
            "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions"}


def _write_small_log(path: Path, compression: str = "zstd", count: int = 50) -> None:
    with Ros2McapWriter(path, compression=compression, chunk_size=2048) as log:
        clock = log.add_channel("/clock", "rosgraph_msgs/msg/Clock", qos_depth=1,
                                reliability="best_effort")
        pose = log.add_channel("/trum/rotor/pose", "geometry_msgs/PoseStamped")
        point = log.add_channel("/trum/arm_tip/position", "geometry_msgs/msg/PointStamped",
                                durability="transient_local")
        for k in range(count):
            stamp = 1_000_000 * k
            log.write(clock, stamp, rm.encode_clock(stamp))
            log.write(pose, stamp, rm.encode_pose_stamped(
                stamp, "trum_stator", [k, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]), stamp + 5)
            if k % 2 == 0:
                log.write(point, stamp, rm.encode_point_stamped(stamp, "trum_stator", [0, k, 0]))


def test_rosbags_reads_the_log(tmp_path: Path) -> None:
    path = tmp_path / "small.mcap"
    _write_small_log(path)
    with AnyReader([path]) as reader:
        connections = {c.topic: c for c in reader.connections}
        assert {topic: c.msgtype for topic, c in connections.items()} == {
            "/clock": "rosgraph_msgs/msg/Clock",
            "/trum/rotor/pose": "geometry_msgs/msg/PoseStamped",
            "/trum/arm_tip/position": "geometry_msgs/msg/PointStamped"}
        assert [connections[t].msgcount for t in connections] == [50, 50, 25]
        qos = connections["/clock"].ext.offered_qos_profiles[0]
        assert (qos.depth, qos.reliability.name, qos.durability.name) == (
            1, "BEST_EFFORT", "VOLATILE")
        qos = connections["/trum/arm_tip/position"].ext.offered_qos_profiles[0]
        assert (qos.depth, qos.reliability.name, qos.durability.name) == (
            10, "RELIABLE", "TRANSIENT_LOCAL")
        poses = [(t, reader.deserialize(raw, c.msgtype)) for c, t, raw
                 in reader.messages(connections=[connections["/trum/rotor/pose"]])]
    assert [t for t, _ in poses] == [1_000_000 * k for k in range(50)]
    assert [m.pose.position.x for _, m in poses] == list(range(50))
    assert {m.header.frame_id for _, m in poses} == {"trum_stator"}


def _plain(value: object) -> object:
    """A decoded message as nested dicts and lists, whichever library decoded it."""
    if dataclasses.is_dataclass(value):  # rosbags, with its type name and the constants
        value = {field.name: getattr(value, field.name) for field in dataclasses.fields(value)
                 if field.name != "__msgtype__" and not field.name.isupper()}
    elif isinstance(value, SimpleNamespace):  # mcap_ros2, its fields in __slots__
        value = {name: getattr(value, name) for name in value.__slots__}
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(item) for item in value]
    return value


def test_mcap_ros2_decodes_every_logged_type(tmp_path: Path) -> None:
    """mcap_ros2 decodes from the schema text alone; it must read what rosbags' Jazzy type
    store reads from the same bytes."""
    messages = {
        "geometry_msgs/msg/PoseStamped": rm.encode_pose_stamped(5, "s", [1, 2, 3], [0, 0, 0, 1]),
        "geometry_msgs/msg/TwistStamped": rm.encode_twist_stamped(5, "s", [1, 2, 3], [4, 5, 6]),
        "geometry_msgs/msg/PointStamped": rm.encode_point_stamped(5, "s", [1, 2, 3]),
        "geometry_msgs/msg/Vector3Stamped": rm.encode_vector3_stamped(5, "s", [1, 2, 3]),
        "geometry_msgs/msg/WrenchStamped": rm.encode_wrench_stamped(5, "s", [1, 2, 3], [4, 5, 6]),
        "sensor_msgs/msg/JointState": rm.encode_joint_state(5, ["a", "b"], [1, 2], [3, 4], []),
        "std_msgs/msg/Float64MultiArray": rm.encode_float64_multi_array([1, 2], [("x", 2, 2)], 1),
        "rosgraph_msgs/msg/Clock": rm.encode_clock(5),
        "diagnostic_msgs/msg/DiagnosticArray": rm.encode_diagnostic_array(
            5, [{"level": 2, "name": "n", "message": "m", "values": {"k": "v"}}], frame_id="s"),
    }
    assert set(messages) == set(rm.LOGGED_TYPES)
    path = tmp_path / "every_type.mcap"
    with Ros2McapWriter(path) as log:
        for msgtype, data in messages.items():
            log.write(log.add_channel(f"/{msgtype.replace('/', '_')}", msgtype), 1, data)
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = {schema.name: _plain(message)
                   for schema, _, _, message in reader.iter_decoded_messages()}
    assert decoded == {msgtype: _plain(typestore.deserialize_cdr(data, msgtype))
                       for msgtype, data in messages.items()}


def test_file_follows_the_ros2_profile(tmp_path: Path) -> None:
    path = tmp_path / "small.mcap"
    _write_small_log(path)
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
        messages = list(reader.iter_messages(topics=["/trum/rotor/pose"]))
    assert (header.profile, header.library) == ("ros2", f"trum_ros {trum_ros.__version__}")
    assert header.library == LIBRARY
    assert {(s.name, s.encoding, s.data.decode()) for s in summary.schemas.values()} == {
        (name, "ros2msg", rm.schema_text(name)) for name in (
            "rosgraph_msgs/msg/Clock", "geometry_msgs/msg/PoseStamped",
            "geometry_msgs/msg/PointStamped")}
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        schema = summary.schemas[channel.schema_id]
        assert channel.metadata["topic_type_hash"] == rm.TYPE_HASHES[schema.name]
        (qos,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert set(qos) == QOS_KEYS
        assert qos["history"] == "keep_last" and qos["liveliness"] == "automatic"
        assert qos["deadline"] == {"sec": 9223372036, "nsec": 854775807}
    assert len(summary.chunk_indexes) > 1
    assert all(ci.compression == "zstd" and ci.message_index_offsets
               for ci in summary.chunk_indexes)
    assert summary.statistics.message_count == 125
    assert messages[0][2].publish_time == messages[0][2].log_time + 5


def test_rosbag2_metadata_record(tmp_path: Path) -> None:
    path = tmp_path / "small.mcap"
    _write_small_log(path)
    info = yaml.safe_load(open_log(path).metadata()["rosbag2"]["serialized_metadata"])
    assert set(info) == BAG_INFO_KEYS
    assert (info["version"], info["storage_identifier"], info["ros_distro"]) == (
        9, "mcap", "jazzy")
    assert info["message_count"] == 125
    assert info["duration"] == {"nanoseconds": 49_000_000}
    assert info["starting_time"] == {"nanoseconds_since_epoch": 0}
    assert info["relative_file_paths"] == ["small.mcap"]
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in info["topics_with_message_count"]}
    assert counts == {"/clock": 50, "/trum/rotor/pose": 50, "/trum/arm_tip/position": 25}
    for topic in info["topics_with_message_count"]:
        meta = topic["topic_metadata"]
        assert meta["serialization_format"] == "cdr"
        assert meta["type_description_hash"] == rm.TYPE_HASHES[meta["type"]]
        assert set(yaml.safe_load(meta["offered_qos_profiles"])[0]) == QOS_KEYS


def test_lz4_and_log_reader(tmp_path: Path) -> None:
    path = tmp_path / "small.mcap"
    _write_small_log(path, compression="lz4")
    log = open_log(path)
    assert log.indexed
    assert log.topics()["/trum/rotor/pose"] == "geometry_msgs/msg/PoseStamped"
    assert (log.count("/clock"), log.count("/trum/arm_tip/position"), log.count("/nope")) == (
        50, 25, 0)
    points = list(log.messages(["/trum/arm_tip/position"]))
    assert [t for _, t, _ in points] == [2_000_000 * k for k in range(25)]
    assert [m.point.y for _, _, m in points] == [2.0 * k for k in range(25)]
    raw = list(log.raw_messages(["/clock"]))
    assert raw[3] == ("/clock", 3_000_000, rm.encode_clock(3_000_000))
    with open(path, "rb") as stream:
        assert {ci.compression for ci in make_reader(stream).get_summary().chunk_indexes} == {
            "lz4"}


def test_writer_checks(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="compression"):
        Ros2McapWriter(tmp_path / "x.mcap", compression="gzip")
    log = Ros2McapWriter(tmp_path / "y.mcap")
    channel = log.add_channel("/clock", "rosgraph_msgs/msg/Clock")
    with pytest.raises(ValueError, match="already registered"):
        log.add_channel("/clock", "rosgraph_msgs/msg/Clock")
    with pytest.raises(ValueError, match="reliability"):
        log.add_channel("/other", "rosgraph_msgs/msg/Clock", reliability="sometimes")
    with pytest.raises(ValueError, match="unknown channel"):
        log.write(channel + 1, 0, rm.encode_clock(0))
    with pytest.raises(TypeError, match="str"):
        log.add_metadata("run", {"steps": 3})
    log.write(channel, 0, rm.encode_clock(0))
    log.close()
    log.close()
    assert open_log(tmp_path / "y.mcap").count("/clock") == 1
    with pytest.raises(ValueError):
        offered_qos_profiles(depth=0)


def _chunk_count(path: Path) -> int:
    """Chunks of an unfinished file (read until the missing footer)."""
    count = 0
    with open(path, "rb") as stream:
        try:
            for record in StreamReader(stream, emit_chunks=True).records:
                count += isinstance(record, Chunk)
        except EndOfFile:
            pass
    return count


def test_open_file_copy_is_readable(tmp_path: Path) -> None:
    path, copy = tmp_path / "open.mcap", tmp_path / "copy.mcap"
    log = Ros2McapWriter(path, chunk_size=4096)
    clock = log.add_channel("/clock", "rosgraph_msgs/msg/Clock")
    for k in range(1990):  # about 90 kB of message records: many full chunks
        log.write(clock, k, rm.encode_clock(k))
    log.flush()
    shutil.copyfile(path, copy)
    stamps = []
    with open(copy, "rb") as stream:
        try:
            for _, _, message in NonSeekingReader(stream).iter_messages(log_time_order=False):
                stamps.append(message.log_time)
        except EndOfFile:  # no summary and footer yet
            pass
    log.close()
    assert _chunk_count(copy) > 1
    assert stamps == list(range(1990))  # flush() finished the chunk in progress
    assert open_log(copy).count("/clock") == len(stamps)


def test_killed_writer_leaves_a_readable_log(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    script = textwrap.dedent(f"""
        import os
        from trum_ros.io.mcap_log import Ros2McapWriter
        from trum_ros.io.ros2_messages import encode_clock
        log = Ros2McapWriter({str(path)!r}, chunk_size=4096)
        log.add_metadata("trum_ros", {{"config": "test"}})
        clock = log.add_channel("/clock", "rosgraph_msgs/msg/Clock")
        for k in range(5000):
            log.write(clock, k, encode_clock(k))
        os._exit(0)  # no close, no flush: the buffered tail is lost
    """)
    root = str(Path(trum_ros.__file__).resolve().parent.parent)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        filter(None, [root, os.environ.get("PYTHONPATH")]))}
    subprocess.run([sys.executable, "-c", script], check=True, env=env, timeout=60)
    log = open_log(path)
    assert not log.indexed
    assert log.topics() == {"/clock": "rosgraph_msgs/msg/Clock"}
    assert log.metadata()["trum_ros"] == {"config": "test"}
    count = log.count("/clock")
    assert 4000 < count < 5000
    decoded = [(t, m.clock.nanosec) for _, t, m in log.messages()]
    assert decoded == [(k, k) for k in range(count)]
    with pytest.raises(Exception):  # what `trum log recover` is for
        with open(path, "rb") as stream:
            make_reader(stream).get_summary()
    assert recover(path).messages == count
    with open(path, "rb") as stream:
        assert make_reader(stream).get_summary().statistics.message_count == count
    with AnyReader([path]) as reader:
        assert [c.msgcount for c in reader.connections] == [count]
    assert open_log(path).metadata()["trum_ros"] == {"config": "test"}


def first_records(path: Path) -> tuple[dict[str, int], dict[str, int], dict[str, int]]:
    """Stream order of a file: the position of each topic's Channel record, of its Schema
    record and of its first Message (the stream reader, chunks opened)."""
    channel_at, schema_at, first_message = {}, {}, {}
    schema_ids, topics = {}, {}
    with open(path, "rb") as stream:
        try:
            for k, record in enumerate(StreamReader(stream).records):
                if isinstance(record, Schema):
                    schema_ids.setdefault(record.id, k)
                elif isinstance(record, Channel) and record.topic not in channel_at:
                    channel_at[record.topic] = k
                    schema_at[record.topic] = schema_ids.get(record.schema_id, 1 << 60)
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    first_message.setdefault(topics.get(record.channel_id, f"unknown {record.channel_id}"), k)
        except EndOfFile:  # an unfinished file
            pass
    return channel_at, schema_at, first_message


def assert_channels_precede_messages(path: Path) -> None:
    channel_at, schema_at, first_message = first_records(path)
    assert first_message and set(first_message) <= set(channel_at), first_message
    for topic, k in first_message.items():
        assert schema_at[topic] < channel_at[topic] < k, topic


def test_background_writer_registers_in_queue_order(tmp_path: Path) -> None:
    """A topic registered from another thread while messages stream has its Schema and
    Channel in the data section before its first message; a chunk reaches the file every
    flush period, without close."""
    path = tmp_path / "threads.mcap"
    writer = BackgroundWriter(Ros2McapWriter(path, chunk_size=1 << 20), flush_period_s=0.05)
    clock = writer.add_channel("/clock", "rosgraph_msgs/msg/Clock")
    late: list[int] = []
    for k in range(3000):
        writer.write(clock, k, rm.encode_clock(k))
        if k == 1500:
            thread = threading.Thread(target=lambda: late.append(
                writer.add_channel("/late", "geometry_msgs/msg/PointStamped")))
            thread.start()
            thread.join()
        if late:
            writer.write(late[0], k, rm.encode_point_stamped(k, "f", [k, 0, 0]))
    deadline = time.monotonic() + 30
    while _chunk_count(path) == 0 and time.monotonic() < deadline:
        time.sleep(0.02)
    assert _chunk_count(path) >= 1, "no chunk reached the file before close"
    writer.close()
    assert writer.error is None and writer.written == 3000 + 1500
    assert_channels_precede_messages(path)
    with AnyReader([path]) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {"/clock": 3000, "/late": 1500}


def _log_content(path: Path) -> tuple:
    """Everything a reader sees of a log: channels with schemas and metadata, messages in
    file order, metadata records but the rosbag2 one."""
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        channels = sorted((c.topic, summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].data,
                           tuple(sorted(c.metadata.items()))) for c in summary.channels.values())
        messages = [(channel.topic, m.log_time, m.publish_time, m.data)
                    for _, channel, m in reader.iter_messages(log_time_order=False)]
        metadata = sorted((m.name, tuple(sorted(m.metadata.items())))
                          for m in reader.iter_metadata() if m.name != "rosbag2")
    return channels, messages, metadata


def test_recover_a_finished_log_rewrites_the_same_content(tmp_path: Path) -> None:
    path, out = tmp_path / "small.mcap", tmp_path / "again.mcap"
    _write_small_log(path)
    with Ros2McapWriter(tmp_path / "meta.mcap") as log:  # (a metadata record too)
        log.add_metadata("trum_ros", {"config": "x"})
        log.write(log.add_channel("/clock", "rosgraph_msgs/msg/Clock"), 7, rm.encode_clock(7))
    result = recover(path, out)
    assert (result.messages, result.topics, result.dropped_bytes) == (125, 3, 0)
    assert _log_content(out) == _log_content(path)
    recover(tmp_path / "meta.mcap")  # in place
    assert _log_content(tmp_path / "meta.mcap")[2] == [("trum_ros", (("config", "x"),))]
    assert not list(tmp_path.glob("*.recovering"))
    bag_info = open_log(out).metadata()["rosbag2"]["serialized_metadata"]
    assert yaml.safe_load(bag_info)["message_count"] == 125


def test_recover_refuses_what_is_not_mcap(tmp_path: Path) -> None:
    text = tmp_path / "notes.mcap"
    text.write_text("not a log\n")
    with pytest.raises(NotMcapError):
        recover(text)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        filter(None, [str(Path(trum_ros.__file__).resolve().parent.parent), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.run([sys.executable, "-m", "trum_ros.cli", "log", "recover", str(text)],
                          env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "not an MCAP file" in proc.stderr
    assert text.read_text() == "not a log\n"
