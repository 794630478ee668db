"""The sim node through real rclpy topics, services and parameters (resolved model, tiny grid)."""

from __future__ import annotations

import dataclasses
import math
import re
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from node_helpers import TINY, Ros, diagnostic_values, wait_for  # noqa: E402
from test_io_mcap import assert_channels_precede_messages, first_records  # noqa: E402
import rclpy  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from trum_ros.io.mcap_log import open_log  # noqa: E402
from trum_ros.io.sample_log import read_samples  # noqa: E402
from trum_ros.model.api import CommandLimits, DriveCommand, LoadCommand  # noqa: E402
from trum_ros.model.parameter import default_of, spec_of  # noqa: E402
from trum_ros.model.params import ParameterError, load_params  # noqa: E402
from trum_ros.model.resolved import ResolvedStepper  # noqa: E402
from trum_ros.nodes.demo import DemoDriver, Segment  # noqa: E402
from trum_ros.nodes.sim import SimNode  # noqa: E402
from trum_ros.nodes.sim.parameters import declarations  # noqa: E402

RUN = [50.0, 50.0, math.pi / 2, 121e3]
REVERSE = [50.0, 50.0, -math.pi / 2, 121e3]


class Probe:
    """A test node: command publishers, state subscriptions, service clients."""

    def __init__(self, ros: Ros, name: str = "probe", ns: str = "/trum") -> None:
        self.node = node = ros.add(rclpy_node(name))
        self.drive = node.create_publisher(Float64MultiArray, f"{ns}/cmd/drive", 100)
        self.load = node.create_publisher(WrenchStamped, f"{ns}/cmd/load", 100)
        self.joints: list[tuple[float, float]] = []
        self.clock: list[int] = []
        node.create_subscription(JointState, f"{ns}/joint_states", self._on_joint, 100)
        node.create_subscription(Clock, "/clock", lambda m: self.clock.append(
            m.clock.sec * 1_000_000_000 + m.clock.nanosec), 100)
        self.reset = node.create_client(Trigger, f"{ns}/sim/reset")
        self.pause = node.create_client(SetBool, f"{ns}/sim/pause")
        self.step = node.create_client(Trigger, f"{ns}/sim/step")
        self.set_params = node.create_client(SetParameters, f"{ns}/sim/set_parameters")

    def matched(self) -> bool:
        """Whether both command publishers reach a subscriber."""
        return self.drive.get_subscription_count() >= 1 and self.load.get_subscription_count() >= 1

    def _on_joint(self, msg: JointState) -> None:
        self.joints.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, msg.velocity[0]))

    def publish_load(self, torque_z: float = 0.0, **extra: float) -> None:
        msg = WrenchStamped()
        msg.wrench.torque.z = torque_z
        for key, value in extra.items():
            part, axis = key.split("_")
            setattr(getattr(msg.wrench, part), axis, value)
        self.load.publish(msg)


def rclpy_node(name: str):
    return rclpy.create_node(name)


def other_participant(name: str):
    """A node in a context (a DDS participant) of its own."""
    context = Context()
    rclpy.init(context=context)
    return rclpy.create_node(name, context=context)


def offline_speed(duration_s: float, drive: list[float], torque_z: float = 0.0) -> float:
    """ωz after ``duration_s`` of the same model run offline."""
    params = load_params(None, ["contact.nodes_per_tooth=2", "contact.nodes_radial=1"])
    stepper = ResolvedStepper(params)
    stepper.set_drive(DriveCommand(*drive))
    stepper.set_load(LoadCommand(torque_z))
    return float(stepper.advance(duration_s).angular_velocity_rad_s[-1, 2])


@pytest.fixture(scope="module")
def fast(ros, tmp_path_factory):
    """A sim in fast timing, recording, with a probe."""
    record = tmp_path_factory.mktemp("fast") / "fast.mcap"
    sim = ros.add(SimNode(parameter_overrides=TINY + [Parameter("timing", value="fast"),
                                                      Parameter("record", value=str(record)),
                                                      Parameter("record_samples", value=True)]))
    probe = Probe(ros)
    wait_for(lambda: sim.count_subscribers("/trum/joint_states") >= 1 and probe.matched(), 10, "discovery")
    yield sim, probe, record
    ros.remove(sim)


def speed_after(sim, probe, duration_s: float) -> float:
    """Run the sim ``duration_s`` more sim time; the speed the probe saw last."""
    end = sim.stepper.t_s + duration_s
    wait_for(lambda: probe.joints and probe.joints[-1][0] >= end, 120, f"sim time {end:.3f} s")
    return probe.joints[-1][1]


def test_drive_load_reverse_reset(ros, fast):
    """Speed rises and settles near the offline value, a brake slows it, reversing the phase
    reverses it, a reset returns to rest."""
    sim, probe, _ = fast
    assert abs(speed_after(sim, probe, 0.005)) < 1e-6, "the sim must start idle"
    probe.drive.publish(Float64MultiArray(data=RUN))
    wait_for(lambda: sim.drive.amplitude_A_V == 50.0, 10, "the drive command")
    settled = speed_after(sim, probe, 0.1)
    reference = offline_speed(0.1, RUN)
    assert abs(reference) > 50.0
    assert settled == pytest.approx(reference, rel=0.03)
    assert abs(speed_after(sim, probe, 0.01) - settled) < 0.02 * abs(settled), "not settled"

    brake = -math.copysign(0.7e-3, settled)  # within limits.max_friction_share of μ·F·r_in
    probe.publish_load(brake)
    wait_for(lambda: sim.load.torque_z_Nm == brake, 10, "the load command")
    braked = speed_after(sim, probe, 0.03)
    assert abs(braked) < 0.95 * abs(settled)  # measured 0.93 after 30 ms
    assert np.sign(braked) == np.sign(settled)

    probe.publish_load(0.0)
    probe.drive.publish(Float64MultiArray(data=REVERSE))
    wait_for(lambda: sim.drive.phase_rad < 0, 10, "the reversed drive")
    reversed_speed = speed_after(sim, probe, 0.12)
    assert np.sign(reversed_speed) == -np.sign(settled)
    assert abs(reversed_speed) > 0.5 * abs(settled)

    response = ros.call(probe.reset, Trigger.Request())
    assert response.success
    assert sim.drive.amplitude_A_V == 0.0 and sim.load.torque_z_Nm == 0.0
    assert abs(speed_after(sim, probe, 0.005)) < 1e-3 * abs(settled)


def test_garbage_rejected_and_counted(ros, fast):
    """NaN, inf, wrong length, raw garbage, wrong types, absurd values and a flood of 10,000
    commands are rejected and counted; the last valid command stays; publishing goes on."""
    sim, probe, _ = fast
    probe.drive.publish(Float64MultiArray(data=RUN))
    wait_for(lambda: sim.drive.amplitude_A_V == 50.0, 10, "a valid drive")
    before = diagnostic_values(sim)
    bad_drives = [[math.nan, 50, 1.57, 121e3], [50, math.inf, 1.57, 121e3], [50, 50, 1.57],
                  [50, 50, 1.57, 121e3, 1.0], [], [50, 50, 1.57, 0.0], [50, 50, 1.57, -121e3],
                  [50, 50, 1.57, 1e6], [1e6, 50, 1.57, 121e3], [-5, 50, 1.57, 121e3], [50, 50, 100.0, 121e3]]
    for values in bad_drives:
        probe.drive.publish(Float64MultiArray(data=[float(v) for v in values]))
    raw = probe.node.create_publisher(Float64MultiArray, "/trum/cmd/drive", 10)
    raw.publish(b"\x00\x01\x00\x00this is not a Float64MultiArray")
    intruder = other_participant("intruder")  # DDS allows one type per topic per participant
    wrong_type = intruder.create_publisher(String, "/trum/cmd/drive", 10)
    wrong_type.publish(String(data="50 50 1.57 121000"))
    for torque, extra in ((1e3, {}), (math.nan, {}), (0.0, {"force_z": 1.0}), (0.0, {"force_x": 1e4})):
        probe.publish_load(torque, **extra)
    expected_drive = len(bad_drives) + 1
    wait_for(lambda: int(diagnostic_values(sim)["drive_received"]) -
             int(before["drive_received"]) >= expected_drive, 30, "the bad drive commands")
    wait_for(lambda: int(diagnostic_values(sim)["load_received"]) - int(before["load_received"]) >= 4,
             30, "the bad load commands")
    wait_for(lambda: diagnostic_values(sim)["wrong_type_publishers"] == "1", 10, "the wrong-type publisher")
    after = diagnostic_values(sim)
    assert int(after["rejected_commands"]) - int(before["rejected_commands"]) == expected_drive + 4
    for reason, count in (("non_finite", 3), ("length", 3), ("frequency", 3), ("voltage", 2), ("phase", 1),
                          ("malformed", 1), ("friction", 2), ("force", 1)):
        assert int(after[f"rejected_{reason}"]) - int(before[f"rejected_{reason}"]) == count, reason
    assert after["drive_accepted"] == before["drive_accepted"]
    assert sim.drive.values() == RUN

    flood = Float64MultiArray(data=[math.nan] * 4)
    for _ in range(10_000):
        probe.drive.publish(flood)
    published = len(probe.joints)
    wait_for(lambda: len(probe.joints) > published + 20, 60, "state messages after the flood")
    final = diagnostic_values(sim)
    received = int(final["drive_received"]) - int(after["drive_received"])
    rejected = int(final["rejected_non_finite"]) - int(after["rejected_non_finite"])
    assert received > 100 and rejected == received, (received, rejected)
    assert sim.drive.values() == RUN
    probe.node.destroy_publisher(raw)
    intruder.destroy_node()
    rclpy.shutdown(context=intruder.context)


def test_command_timeout_and_demo_profile(ros, fast):
    """Without a valid cmd/drive for command_timeout_s the drive drops to 0 V; the demo driver
    plays a (shortened) profile through the topics and says when it is done."""
    sim, probe, _ = fast
    sim.set_parameters([Parameter("command_timeout_s", value=0.005)])
    # a drive left on by an earlier test times out first (when it does depends on the load)
    wait_for(lambda: sim.drive.amplitude_A_V == 0.0, 60, "an earlier drive's timeout")
    before = diagnostic_values(sim)
    probe.drive.publish(Float64MultiArray(data=RUN))
    # counted, not polled: the 5 ms timeout can pass between two polls of the drive
    wait_for(lambda: int(diagnostic_values(sim)["drive_accepted"]) == int(before["drive_accepted"]) + 1, 10,
             "the drive")
    wait_for(lambda: int(diagnostic_values(sim)["command_timeouts"]) == int(before["command_timeouts"]) + 1, 60,
             "the command timeout")
    assert sim.drive.amplitude_A_V == 0.0
    sim.set_parameters([Parameter("command_timeout_s", value=0.0)])

    start = sim.stepper.t_s
    profile = (Segment(start, "idle", (0.0, 0.0, 1.57, 121e3)), Segment(start + 0.005, "run", tuple(RUN), 1e-4),
               Segment(start + 0.015, "stop", (0.0, 0.0, 1.57, 121e3)))
    driver = ros.add(DemoDriver(sim.motion, profile=profile,
                                end_s=start + 0.02))
    wait_for(lambda: driver.done, 60, "the end of the profile")
    assert [label for label, _ in driver.speeds] == ["idle", "run", "stop"]
    assert abs(driver.speeds[1][1]) > abs(driver.speeds[0][1])
    assert sim.drive.amplitude_A_V == 0.0
    ros.remove(driver)


def test_parameters_refused_while_running_taken_while_paused(ros, fast):
    sim, probe, record = fast
    preload = sim.describe_parameter("spring.preload_N")
    assert preload.floating_point_range[0].from_value == 0.0 and preload.floating_point_range[0].to_value == 2000.0
    assert "preload" in preload.description
    assert sim.describe_parameter("contact.nodes_per_tooth").integer_range[0].to_value == 512
    request = SetParameters.Request(parameters=[Parameter("spring.preload_N", value=1.5).to_parameter_msg()])
    result = ros.call(probe.set_params, request).results[0]
    assert not result.successful and result.reason.startswith("spring.preload_N: taken only while paused")
    out_of_range = SetParameters.Request(parameters=[Parameter("limits.max_voltage_V", value=5e3).to_parameter_msg()])
    assert not ros.call(probe.set_params, out_of_range).results[0].successful
    limit = SetParameters.Request(parameters=[Parameter("limits.max_voltage_V", value=60.0).to_parameter_msg()])
    assert ros.call(probe.set_params, limit).results[0].successful
    assert sim._limits.max_voltage_V == 60.0

    assert ros.call(probe.pause, SetBool.Request(data=True)).success
    t_paused = sim.stepper.t_s
    assert ros.call(probe.set_params, request).results[0].successful
    assert sim.params.spring.preload_N == 1.5 and sim.stepper.t_s == t_paused
    ros.call(probe.step, Trigger.Request())
    assert sim.stepper.t_s == pytest.approx(t_paused + 1e-3, abs=2e-6)
    assert ros.call(probe.pause, SetBool.Request(data=False)).success
    wait_for(lambda: sim.stepper.t_s > t_paused + 0.005, 60, "the sim to resume")
    assert not ros.call(probe.step, Trigger.Request()).success

    sim.close()
    samples = read_samples(record)
    assert np.all(np.diff(samples.t_s) > 0), "the log's sample times must increase"
    assert len(samples) == sim.recorded_samples
    log = open_log(record)
    for topic in ("rotor/pose", "joint_states", "arm_tip/vibration"):
        assert log.count(f"/trum/{topic}") == sim.published_samples, topic


def test_bad_parameters_fail_at_start(ros):
    with pytest.raises(ParameterError, match="unknown parameter spring.prelaod_N.*did you mean spring.preload_N"):
        SimNode(node_name="bad1", parameter_overrides=TINY + [Parameter("spring.prelaod_N", value=1.0)])
    with pytest.raises(ParameterError, match="spring.preload_N"):
        SimNode(node_name="bad2", parameter_overrides=TINY + [Parameter("spring.preload_N", value=1e6)])
    with pytest.raises(ParameterError, match="timing"):
        SimNode(node_name="bad3", parameter_overrides=TINY + [Parameter("timing", value="sometimes")])


def _lockstep_run(ros, path) -> list[int]:
    sim = ros.add(SimNode(namespace="lockstep", parameter_overrides=TINY + [
        Parameter("timing", value="lockstep"), Parameter("record", value=str(path)),
        Parameter("record_samples", value=True)]))
    probe = Probe(ros, "lockstep_probe", ns="/lockstep")
    wait_for(lambda: probe.matched() and sim.count_subscribers("/clock") >= 1, 10, "discovery")
    sequence = [RUN] * 8 + [[50.0, 50.0, math.nan, 121e3]] + [[40.0, 50.0, 1.2, 120e3]] * 6 + [REVERSE] * 5
    for k, values in enumerate(sequence):
        if k == 10:
            probe.publish_load(-2e-4)
            wait_for(lambda: sim.load.torque_z_Nm == -2e-4, 10, "the load")
        probe.drive.publish(Float64MultiArray(data=values))
        wait_for(lambda: len(probe.clock) > k, 60, f"step {k + 1}")
    clock = list(probe.clock)
    ros.remove(probe.node)
    ros.remove(sim)
    return clock


def _logged(path) -> dict[str, list[tuple[int, bytes]]]:
    """Every message of a log but the diagnostics (wall-clock paced), by topic."""
    topics: dict[str, list[tuple[int, bytes]]] = {}
    for topic, stamp, data in open_log(path).raw_messages():
        if topic != "/diagnostics":
            topics.setdefault(topic, []).append((stamp, data))
    return topics


def test_lockstep_is_deterministic(ros, tmp_path):
    """One control period per cmd/drive; two runs log bit-identical messages."""
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    first = _lockstep_run(ros, tmp_path / "a" / "run.mcap")
    second = _lockstep_run(ros, tmp_path / "b" / "run.mcap")
    assert first == second and len(first) == 20
    assert np.allclose(np.diff(first), 1e6, atol=1e3), "one 1 ms control period per command"
    first_log, second_log = _logged(tmp_path / "a" / "run.mcap"), _logged(tmp_path / "b" / "run.mcap")
    assert first_log == second_log and len(first_log["/lockstep/samples"]) == 20
    samples = read_samples(tmp_path / "a" / "run.mcap", namespace="/lockstep")
    assert samples.t_s[-1] == pytest.approx(first[-1] * 1e-9, abs=1e-9)


def test_record_holds_every_published_topic(ros, tmp_path):
    """The sim's log holds what it publishes, message for message (lockstep: exact counts),
    the commands as received and as applied and its diagnostics; rosbags decodes them all.
    cmd/load, first received mid-recording, has its Schema and Channel before its message."""
    path = tmp_path / "topics.mcap"
    sim = ros.add(SimNode(namespace="rec", parameter_overrides=TINY + [
        Parameter("timing", value="lockstep"), Parameter("record", value=str(path))]))
    probe = Probe(ros, "rec_probe", ns="/rec")
    wait_for(lambda: probe.matched(), 10, "discovery")
    steps = 30
    for k in range(steps):
        if k == 15:
            probe.publish_load(-2e-4)
            wait_for(lambda: sim.load.torque_z_Nm == -2e-4, 10, "the load")
        probe.drive.publish(Float64MultiArray(data=RUN))
        wait_for(lambda: sim.stepper.t_s > (k + 0.5) * 1e-3, 60, f"step {k + 1}")
    wait_for(lambda: int(diagnostic_values(sim)["record_messages"]) > 0, 10, "the writer")
    time.sleep(1.0)  # a diagnostics period or two
    published = sim.published_samples
    ros.remove(probe.node)
    ros.remove(sim)
    expected = {f"/rec/{topic}": published for topic in (
        "rotor/pose", "rotor/twist", "joint_states", "arm_tip/position", "arm_tip/vibration")}
    expected.update({"/rec/arm_tip/waveform": steps, "/clock": steps, "/rec/cmd/drive": steps,
                     "/rec/cmd/load": 1, "/rec/applied/load": 2, "/rec/applied/drive": 1})  # (no load, then the brake)
    with AnyReader([path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert {topic: counts.get(topic) for topic in expected} == expected
        assert counts["/diagnostics"] >= 1
        assert "/rec/samples" not in counts  # record_samples is off
        decoded: dict[str, list] = {}
        for connection, stamp, raw in reader.messages():
            decoded.setdefault(connection.topic, []).append((stamp, reader.deserialize(raw, connection.msgtype)))
    assert published >= steps
    assert all(m.name == ["trum_arm_joint"] for _, m in decoded["/rec/joint_states"])
    stamps = [stamp for stamp, _ in decoded["/rec/rotor/pose"]]
    assert stamps == [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                      for _, m in decoded["/rec/rotor/pose"]], "log time = header stamp"
    assert [stamp for stamp, _ in decoded["/clock"]] == [1_000_000 * (k + 1) for k in range(steps)]
    waveform = decoded["/rec/arm_tip/waveform"][-1][1]
    assert [d.label for d in waveform.layout.dim] == ["samples", "xyz"] and waveform.layout.data_offset == 3
    assert decoded["/rec/cmd/load"][0][1].wrench.torque.z == -2e-4
    assert decoded["/rec/applied/load"][-1][1].wrench.torque.z == -2e-4
    assert list(decoded["/rec/applied/drive"][-1][1].data) == RUN
    assert any(status.name.startswith("trum_ros sim") for _, m in decoded["/diagnostics"] for status in m.status)
    log = open_log(path)
    assert "offered_qos_profiles" in log.channel_metadata("/rec/rotor/pose")
    assert log.metadata()["trum_ros"]["timing"] == "lockstep"
    assert_channels_precede_messages(path)
    channel_at, _, first_message = first_records(path)
    assert channel_at["/rec/cmd/load"] > first_message["/rec/rotor/pose"], "cmd/load came mid-recording"


def test_node_parameters_declared_from_their_dataclasses(ros):
    """``limits.*`` carry CommandLimits' declarations (default, range, meaning, source), the
    settings their choices; an empty frequency band is refused."""
    sim = SimNode(node_name="declared", parameter_overrides=TINY + [Parameter("timing", value="lockstep")])
    try:
        for f in dataclasses.fields(CommandLimits):
            spec, desc = spec_of(f), sim.describe_parameter(f"limits.{f.name}")
            assert sim.get_parameter(f"limits.{f.name}").value == getattr(CommandLimits(), f.name)
            assert (desc.floating_point_range[0].from_value, desc.floating_point_range[0].to_value) == (spec.lo, spec.hi)
            assert spec.description in desc.description and spec.source in desc.description
        assert sim.describe_parameter("timing").additional_constraints == "one of realtime, fast, lockstep"
        result = sim.set_parameters([Parameter("limits.min_frequency_Hz", value=2e5)])[0]
        assert not result.successful and "must be below limits.max_frequency_Hz" in result.reason
    finally:
        sim.destroy_node()


def test_parameter_table_lists_every_node_parameter():
    """docs/ros_nodes.md's parameter table names every node parameter with its default."""
    text = (Path(__file__).parents[1] / "docs" / "ros_nodes.md").read_text()
    section = text[text.index("**Parameters.**"):text.index("**Bad commands**")]
    rows = dict(re.findall(r"^\| `([\w.]+)` \| ([^|]+?) \|", section, re.MULTILINE))
    fields = declarations()
    assert list(rows) == list(fields)
    for name, f in fields.items():
        default = default_of(f)
        if isinstance(default, bool):
            assert rows[name] == f"`{str(default).lower()}`", name
        elif isinstance(default, str):
            assert rows[name] == (f"`{default}`" if default else '`""`'), name
        elif isinstance(default, list):
            assert rows[name] == f"`{default}`", name
        else:
            assert float(rows[name]) == default, name
