"""Every node parameter has a value, and what ``ros2 param dump`` writes (through the
parameter services) comes back through ``--params-file``; a refused parameter's reason
names what allows the change, and following it works."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")

from node_helpers import Ros, wait_for  # noqa: E402
import rclpy  # noqa: E402
from rcl_interfaces.msg import ParameterType  # noqa: E402
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters  # noqa: E402
from rclpy.parameter import Parameter, parameter_value_to_python  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from trum_ros.io.mcap_log import Ros2McapWriter  # noqa: E402
from trum_ros.io.ros2_messages import encode_pose_stamped  # noqa: E402
from trum_ros.nodes.record import RecordNode  # noqa: E402
from trum_ros.nodes.replay import ReplayNode  # noqa: E402
from trum_ros.nodes.servo import ServoNode  # noqa: E402
from trum_ros.nodes.sim import SimNode  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
LOCKSTEP = [Parameter("timing", value="lockstep")]


@pytest.fixture(scope="module")
def probe(ros):
    return ros.add(rclpy.create_node("parameter_probe"))


def dump(ros: Ros, probe, node: str) -> dict:
    """What ``ros2 param dump NODE`` writes, read the same way: list_parameters, then
    get_parameters of every name; dotted names nest (``spring: {preload_N: ...}``)."""
    lister = probe.create_client(ListParameters, f"{node}/list_parameters")
    getter = probe.create_client(GetParameters, f"{node}/get_parameters")
    try:
        names = sorted(ros.call(lister, ListParameters.Request()).result.names)
        values = ros.call(getter, GetParameters.Request(names=names)).values
    finally:
        probe.destroy_client(lister)
        probe.destroy_client(getter)
    assert len(values) == len(names), f"{node}: {len(values)} values for {len(names)} parameters"
    unset = [name for name, value in zip(names, values) if value.type == ParameterType.PARAMETER_NOT_SET]
    assert not unset, f"{node}: parameters without a value: {unset}"
    parameters: dict = {}
    for name, value in zip(names, values):
        *sections, key = name.split(".")
        nested = parameters
        for section in sections:
            nested = nested.setdefault(section, {})
        nested[key] = parameter_value_to_python(value)
    return {node: {"ros__parameters": parameters}}


def test_sim_parameters_round_trip_through_a_params_file(ros, probe, tmp_path):
    """Dump a sim with a changed value, start a sim executable from the file, dump it: the same."""
    sim = ros.add(SimNode(parameter_overrides=LOCKSTEP + [Parameter("spring.preload_N", value=1.5)]))
    first = dump(ros, probe, "/trum/sim")
    ros.remove(sim)
    values = first["/trum/sim"]["ros__parameters"]
    assert values["spring"]["preload_N"] == 1.5
    assert math.isnan(values["teeth"]["height_errors_m"][0])  # none, as ROS can carry it
    params_file = tmp_path / "sim.yaml"
    params_file.write_text(yaml.dump(first, default_flow_style=False))

    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    process = subprocess.Popen([sys.executable, "-m", "trum_ros.cli.ros_entry", "sim", "--no-status",
                                "--ros-args", "--params-file", str(params_file)], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        wait_for(lambda: "/trum/sim/get_parameters" in dict(probe.get_service_names_and_types())
                 or process.poll() is not None, 120, "the sim started from the params file")
        assert process.poll() is None, process.communicate()[0]
        second = dump(ros, probe, "/trum/sim")
    finally:
        process.send_signal(2)
        output = process.communicate(timeout=60)[0]
    assert process.returncode == 0, output
    assert yaml.dump(second) == yaml.dump(first)  # (NaN != NaN: compare the texts)


def test_explicit_height_errors_are_taken(ros, probe):
    """An explicit list and an empty one (as rcl parses `[]`) both reach the model."""
    errors = [1e-9 * k for k in range(36)]
    sim = ros.add(SimNode(parameter_overrides=LOCKSTEP + [Parameter("teeth.height_errors_m", value=errors)]))
    try:
        assert sim.params.teeth.height_errors_m == errors
        assert dump(ros, probe, "/trum/sim")["/trum/sim"]["ros__parameters"]["teeth"]["height_errors_m"] == errors
    finally:
        ros.remove(sim)
    # `-p teeth.height_errors_m:=[]` (rcl gives an empty list as a value that is not set)
    sim = ros.add(SimNode(parameter_overrides=LOCKSTEP + [Parameter("teeth.height_errors_m")]))
    try:
        assert sim.params.teeth.height_errors_m == []
        assert math.isnan(dump(ros, probe, "/trum/sim")["/trum/sim"]["ros__parameters"]["teeth"]["height_errors_m"][0])
    finally:
        ros.remove(sim)


def test_refusal_names_what_allows_the_change(ros, probe):
    sim = ros.add(SimNode(parameter_overrides=LOCKSTEP))
    set_params = probe.create_client(SetParameters, "/trum/sim/set_parameters")
    pause = probe.create_client(SetBool, "/trum/sim/pause")
    reset = probe.create_client(Trigger, "/trum/sim/reset")
    request = SetParameters.Request(parameters=[Parameter("spring.preload_N", value=1.5).to_parameter_msg()])
    try:
        refused = ros.call(set_params, request).results[0]
        assert not refused.successful
        assert 'ros2 service call /trum/sim/pause std_srvs/srv/SetBool "{data: true}"' in refused.reason
        assert "reset" not in refused.reason
        assert ros.call(reset, Trigger.Request()).success
        assert not ros.call(set_params, request).results[0].successful  # a reset does not allow it
        assert ros.call(pause, SetBool.Request(data=True)).success  # what the reason says
        assert ros.call(set_params, request).results[0].successful
        assert sim.params.spring.preload_N == 1.5
    finally:
        for client in (set_params, pause, reset):
            probe.destroy_client(client)
        ros.remove(sim)


def test_record_replay_servo_parameters_all_have_values(ros, probe, tmp_path):
    log = tmp_path / "in.mcap"
    with Ros2McapWriter(log) as writer:
        channel = writer.add_channel("/trum/rotor/pose", "geometry_msgs/msg/PoseStamped")
        writer.write(channel, 1_000_000_000, encode_pose_stamped(1_000_000_000, "trum_stator", [0, 0, 0], [0, 0, 0, 1]))
    nodes = [ros.add(RecordNode(parameter_overrides=[Parameter("output", value=str(tmp_path / "out.mcap"))])),
             ros.add(ReplayNode(parameter_overrides=[Parameter("log", value=str(log)), Parameter("delay_s", value=60.0)])),
             ros.add(ServoNode())]
    try:
        for node in nodes:
            name = node.get_fully_qualified_name()
            assert set(dump(ros, probe, name)[name]["ros__parameters"]) == set(node._parameters)
    finally:
        for node in nodes:
            ros.remove(node)
