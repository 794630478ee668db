"""The sim node with a controller in its own loop (parameter ``controller``): lockstep gives
the in-process loop's PES; the controller is set at start only; a name that does not
resolve stops the start."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("rclpy")

from node_helpers import Ros, diagnostic_values, wait_for  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray  # noqa: E402

from trum_ros.model.params import ParameterError, load_params  # noqa: E402
from trum_ros.nodes.sim import SimNode  # noqa: E402
from trum_ros.nodes.sim.inloop import SAMPLE_FIELDS, SEEK_FIELDS  # noqa: E402
from trum_ros.servo.benchmark_run import BenchmarkSetup, make_actuator  # noqa: E402
from trum_ros.servo.disturbances import DisturbanceStream, NssDisturbanceParams  # noqa: E402
from trum_ros.servo.metrics import seek_metrics  # noqa: E402
from trum_ros.servo.plugins import ControllerContext, load_controller, sensed_servo_params  # noqa: E402
from trum_ros.servo.sectors import SectorTiming  # noqa: E402
from trum_ros.servo.streaming import StreamingServo  # noqa: E402

TIMING = SectorTiming()
CHUNK = 26  # samples per control period
TARGETS = [0.0, 0.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 6.0]


def test_lockstep_in_loop_controller_gives_the_in_process_pes(ros: Ros):
    sim = ros.add(SimNode(namespace="inloop", parameter_overrides=[
        Parameter("timing", value="lockstep"), Parameter("controller", value="trum-pi"),
        Parameter("control_period_s", value=CHUNK * TIMING.sample_period_s)]))
    probe = ros.add(rclpy_node("inloop_probe"))
    rows, joints, seeks = [], [], []
    probe.create_subscription(Float64MultiArray, "/inloop/servo/samples",
                              lambda m: rows.append(np.reshape(m.data, (-1, len(SAMPLE_FIELDS)))), 100)
    probe.create_subscription(JointState, "/inloop/joint_states", joints.append, 100)
    probe.create_subscription(Float64MultiArray, "/inloop/servo/seeks",
                              lambda m: seeks.append(np.reshape(m.data, (-1, len(SEEK_FIELDS)))), 100)
    target = probe.create_publisher(Float64, "/inloop/servo/target", 100)
    wait_for(lambda: target.get_subscription_count() > 0 and sim.count_publishers("/inloop/servo/target") > 0,
             10.0, "the sim's servo/target subscription")
    wait_for(lambda: probe.count_publishers("/inloop/servo/samples") > 0, 10.0, "servo/samples")
    for k, track in enumerate(TARGETS):
        target.publish(Float64(data=track))
        wait_for(lambda: len(rows) > k, 60.0, f"servo/samples of period {k}")
    got = np.concatenate(rows)

    params = load_params(None)
    context = ControllerContext(TIMING, sensed_servo_params(), params.drive.frequency_Hz)
    servo = StreamingServo(make_actuator(BenchmarkSetup(plant="trum", motor=params)),
                           load_controller("trum-pi", context), TIMING,
                           DisturbanceStream(NssDisturbanceParams(), TIMING, seed=1))
    expected = []
    for track in TARGETS:
        servo.set_target(track)
        expected.append(servo.run(CHUNK))
    pes = np.concatenate([r.pes_track for r in expected])
    assert got.shape == (len(TARGETS) * CHUNK, len(SAMPLE_FIELDS))
    np.testing.assert_allclose(got[:, 2], pes, rtol=0, atol=1e-12 * np.abs(pes).max())
    np.testing.assert_array_equal(got[:, 1], np.repeat(TARGETS, CHUNK))
    # the samples' instants: sample k at Ts/2 + k·Ts (the actuator's reset holds it at rest for Ts/2)
    np.testing.assert_allclose(got[:, 0], TIMING.sample_period_s * (0.5 + np.arange(got.shape[0])), rtol=1e-12)
    assert np.ptp(got[:, 1] + got[:, 3]) > 2.0  # the head moved towards track 5
    # the seek to track 5 is complete when the one to 6 starts: its figures as from the whole run
    wait_for(lambda: len(seeks) == 1, 10.0, "servo/seeks")
    true_error = np.concatenate([r.true_error_track for r in expected])
    whole = seek_metrics(got[:, 0], true_error, got[:, 1])
    assert [s.distance_track for s in whole] == [5.0, 1.0]
    np.testing.assert_allclose(seeks[0], [dataclasses.astuple(whole[0])], rtol=1e-9, atol=1e-12)
    assert 0.0 < whole[0].settle_write_s < 8 * CHUNK * TIMING.sample_period_s  # settled before the next seek
    # the state topics at 1 kHz: one state a period, but for the periods (0.985 ms) no 1 ms instant falls in
    wait_for(lambda: len(joints) >= len(TARGETS) - 1, 10.0, "joint_states")
    values = diagnostic_values(sim)
    assert values["servo_controller"] == "trum-pi" and values["servo_samples"] == str(len(TARGETS) * CHUNK)
    assert float(values["servo_pes_3sigma_track"]) > 0.0
    assert values["servo_seeks_done"] == "1" and values["servo_last_seek_track"] == "5"

    refused = sim.set_parameters([Parameter("controller", value="ptos")])[0]
    assert not refused.successful
    ros.remove(probe)
    ros.remove(sim)


def test_a_controller_that_does_not_resolve_stops_the_start(ros: Ros):
    with pytest.raises(ParameterError, match="no_such_module"):
        SimNode(namespace="inloop_bad", parameter_overrides=[
            Parameter("timing", value="lockstep"), Parameter("controller", value="no_such_module:law")])


def rclpy_node(name: str):
    import rclpy

    return rclpy.create_node(name)
