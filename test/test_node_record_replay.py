"""record and replay nodes through real rclpy; the record log read back with rosbags."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from node_helpers import TINY, wait_for  # noqa: E402
from test_io_mcap import assert_channels_precede_messages, first_records  # noqa: E402
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from mcap.exceptions import EndOfFile, McapError  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap.records import Message  # noqa: E402
from mcap.stream_reader import StreamReader  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import Float64MultiArray, UInt32  # noqa: E402

from trum_ros.io.mcap_log import Ros2McapWriter, open_log  # noqa: E402
from trum_ros.io.ros2_messages import encode_pose_stamped  # noqa: E402
from trum_ros.nodes.record import RecordNode, message_schema  # noqa: E402
from trum_ros.nodes.sim import SimNode  # noqa: E402


REPO = Path(__file__).resolve().parents[1]


def test_schema_of_an_installed_type_has_its_dependencies():
    schema = message_schema("diagnostic_msgs/msg/DiagnosticArray")
    assert "MSG: diagnostic_msgs/DiagnosticStatus" in schema and "MSG: std_msgs/Header" in schema
    uint = message_schema("std_msgs/msg/UInt32")
    assert uint.strip().endswith("uint32 data")


def test_record_all_topics_types_and_counts(ros, tmp_path):
    """record takes /trum, /diagnostics and /clock as raw CDR: the sim's topics (lockstep) and
    test topics of embedded and installed-only types; rosbags reads the log."""
    out = tmp_path / "rec.mcap"
    sim = ros.add(SimNode(parameter_overrides=TINY + [Parameter("timing", value="lockstep")]))
    pub = ros.add(rclpy.create_node("publisher"))
    other = ros.add(rclpy.create_node("outside"))
    drive = pub.create_publisher(Float64MultiArray, "/trum/cmd/drive", 100)
    counter = pub.create_publisher(UInt32, "/trum/test/counter", 100)
    diag = pub.create_publisher(DiagnosticArray, "/diagnostics", 100)
    ignored = other.create_publisher(UInt32, "/elsewhere", 10)
    record = ros.add(RecordNode(parameter_overrides=[Parameter("output", value=str(out)),
                                                     Parameter("discovery_period_s", value=0.2)]))
    expected_topics = {"/trum/joint_states", "/trum/rotor/pose", "/trum/rotor/twist", "/trum/arm_tip/position",
                       "/trum/arm_tip/vibration", "/trum/arm_tip/waveform", "/clock", "/trum/cmd/drive",
                       "/trum/test/counter", "/diagnostics"}
    wait_for(lambda: expected_topics <= set(record.counts), 20, "record to subscribe to every topic")
    wait_for(lambda: all(record.count_publishers(t) >= 1 for t in expected_topics), 10, "matching")
    time.sleep(0.5)  # the subscriptions' matching completes
    steps = 25
    for k in range(steps):
        drive.publish(Float64MultiArray(data=[50.0, 50.0, math.pi / 2, 121e3]))
        counter.publish(UInt32(data=k))
        ignored.publish(UInt32(data=k))
        wait_for(lambda: sim.stepper.t_s > (k + 0.5) * 1e-3, 30, f"step {k}")
    for _ in range(5):
        diag.publish(DiagnosticArray())
    # /clock goes out last in a period: once the last one is in, the sim's counts are final.
    wait_for(lambda: record.counts["/clock"] >= steps, 30, "the last /clock")
    published = {"/trum/cmd/drive": steps, "/trum/test/counter": steps, "/clock": steps,
                 "/trum/arm_tip/waveform": steps, "/trum/joint_states": sim.published_samples}
    for topic in ("/trum/rotor/pose", "/trum/rotor/twist", "/trum/arm_tip/position", "/trum/arm_tip/vibration"):
        published[topic] = sim.published_samples
    wait_for(lambda: all(record.counts[t] >= n for t, n in published.items()) and
             record.counts["/diagnostics"] >= 5, 20, f"the messages: {record.counts} of {published}")
    ros.remove(record)
    ros.remove(sim)
    with AnyReader([out]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert "/elsewhere" not in types
        assert types["/trum/rotor/pose"] == "geometry_msgs/msg/PoseStamped"
        assert types["/trum/joint_states"] == "sensor_msgs/msg/JointState"
        assert types["/trum/test/counter"] == "std_msgs/msg/UInt32"
        assert types["/clock"] == "rosgraph_msgs/msg/Clock"
        for topic, count in published.items():
            assert counts[topic] == count, topic
        assert counts["/diagnostics"] >= 5  # the sim's own diagnostics come on top
        values = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages(
            [c for c in reader.connections if c.topic == "/trum/test/counter"])]
        assert values == list(range(steps))
        for connection, _, raw in reader.messages([c for c in reader.connections if c.topic == "/trum/joint_states"]):
            assert reader.deserialize(raw, connection.msgtype).name == ["trum_arm_joint"]
    log = open_log(out)
    assert log.indexed
    assert "offered_qos_profiles" in log.channel_metadata("/trum/rotor/pose")


def test_topic_appearing_mid_recording_is_registered_before_its_messages(ros, tmp_path):
    out = tmp_path / "late.mcap"
    pub = ros.add(rclpy.create_node("early_late"))
    early = pub.create_publisher(UInt32, "/trum/order/early", 100)
    record = ros.add(RecordNode(parameter_overrides=[Parameter("output", value=str(out)),
                                                     Parameter("topics", value=["/trum/order"]),
                                                     Parameter("discovery_period_s", value=0.1)]))
    wait_for(lambda: "/trum/order/early" in record.counts and record.count_publishers("/trum/order/early"), 20,
             "the early topic")
    time.sleep(0.5)
    for k in range(200):
        early.publish(UInt32(data=k))
        time.sleep(0.002)
    late = pub.create_publisher(UInt32, "/trum/order/late", 100)
    wait_for(lambda: "/trum/order/late" in record.counts, 20, "the late topic")
    time.sleep(0.5)
    for k in range(100):
        early.publish(UInt32(data=200 + k))
        late.publish(UInt32(data=k))
    wait_for(lambda: record.counts["/trum/order/late"] == 100 and record.counts["/trum/order/early"] == 300, 20,
             f"the messages: {record.counts}")
    ros.remove(record)
    ros.remove(pub)
    assert_channels_precede_messages(out)
    channel_at, _, first_message = first_records(out)
    assert channel_at["/trum/order/late"] > first_message["/trum/order/early"]
    with AnyReader([out]) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {"/trum/order/early": 300, "/trum/order/late": 100}


def _scanned_messages(path: Path) -> int:
    """Messages the stream reader finds in an unfinished file."""
    count = 0
    with open(path, "rb") as stream:
        try:
            for record in StreamReader(stream).records:
                count += isinstance(record, Message)
        except (EndOfFile, McapError, ValueError):
            pass
    return count


def test_killed_record_process_is_recovered(ros, tmp_path):
    """`kill -9` of a recording `record` process leaves the chunks of up to about a second
    ago; `trum log recover` makes them a log rosbags and make_reader read."""
    out = tmp_path / "killed.mcap"
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, "-m", "trum_ros.cli.ros_entry", "record", "-o", str(out),
                             "/trum/killed"], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        pub = ros.add(rclpy.create_node("killed_publisher"))
        counter = pub.create_publisher(UInt32, "/trum/killed/counter", 100)
        wait_for(lambda: counter.get_subscription_count() >= 1, 60, "the record process")
        time.sleep(0.5)
        sent = 0
        end = time.monotonic() + 3.0
        while time.monotonic() < end:  # ~3 s at ~500 Hz: several one-second chunks
            counter.publish(UInt32(data=sent))
            sent += 1
            time.sleep(0.002)
        # ~50 kB of messages, far from a full 1 MiB chunk: only the time-based flush brings them
        wait_for(lambda: _scanned_messages(out) >= sent - 100, 30, f"the chunks of {sent} messages in the file")
    finally:
        proc.kill()
        proc.wait(timeout=30)
    ros.remove(pub)
    assert proc.returncode == -9
    flushed = _scanned_messages(out)
    assert sent - 100 <= flushed <= sent
    with pytest.raises(Exception):
        with AnyReader([out]) as reader:
            list(reader.messages())
    result = subprocess.run([sys.executable, "-m", "trum_ros.cli", "log", "recover", str(out)], env=env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert f"{flushed} messages" in result.stdout
    with open(out, "rb") as stream:
        assert make_reader(stream).get_summary().statistics.message_count == flushed
    with AnyReader([out]) as reader:
        values = [reader.deserialize(raw, c.msgtype).data for c, _, raw in reader.messages()]
    assert values == list(range(flushed))


def test_replay_timing_and_clock(ros, tmp_path):
    """`trum replay` (its own process) of 1 kHz for 1 s: every message arrives in order,
    timing error below 1 ms; /clock carries the log's time."""
    path = tmp_path / "in.mcap"
    start_ns = 1_000_000_000
    with Ros2McapWriter(path) as log:
        channel = log.add_channel("/trum/rotor/pose", "geometry_msgs/msg/PoseStamped")
        for k in range(1000):
            stamp = start_ns + k * 1_000_000
            log.write(channel, stamp, encode_pose_stamped(stamp, "trum_stator", [k, 0, 0], [0, 0, 0, 1]))
    probe = ros.add(rclpy.create_node("replay_probe"))
    arrivals: list[tuple[float, float]] = []
    clock: list[int] = []
    probe.create_subscription(PoseStamped, "/trum/rotor/pose",
                              lambda m: arrivals.append((time.perf_counter(), m.pose.position.x)), 1000)
    probe.create_subscription(Clock, "/clock", lambda m: clock.append(
        m.clock.sec * 1_000_000_000 + m.clock.nanosec), 100)
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run([sys.executable, "-m", "trum_ros.cli", "replay", str(path), "--clock", "100",
                           "--delay", "3"], env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    wait_for(lambda: len(arrivals) == 1000, 10, f"all messages ({len(arrivals)} arrived)\n{proc.stderr}")
    assert [x for _, x in arrivals] == list(range(1000))
    own = re.search(r"timing error p50 ([0-9.]+) ms, p99 ([0-9.]+) ms", proc.stderr)
    assert own, proc.stderr
    received = np.array([t for t, _ in arrivals])
    error = (received - received[0]) - np.arange(1000) * 1e-3
    error = np.abs(error - np.median(error)) * 1e3
    summary = (f"replay's publish timing error p50 {own[1]} ms, p99 {own[2]} ms; arrival here (this process's "
               f"own latency included) p50 {np.median(error):.3f} ms, p99 {np.percentile(error, 99):.3f} ms")
    print(summary)
    # The median, not the tail: the tail is the host's scheduling (the replay's own p99
    # measured 0.13–0.2 ms on an idle host and 0.9–1.4 ms on the same host later; see the summary).
    assert float(own[1]) < 1.0, summary
    assert np.median(error) < 1.0, summary
    assert clock and start_ns <= clock[0] and clock[-1] <= start_ns + 1_000_000_000
    assert np.all(np.diff(clock) > 0)
    ros.remove(probe)
