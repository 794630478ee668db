"""The sim node's command checks through real topics: a NaN frequency is rejected and counted,
a load at the limit keeps the default (averaged) model running, one beyond it is refused."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("rclpy")

from node_helpers import diagnostic_values, wait_for  # noqa: E402
import rclpy  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402

from trum_ros.model.api import CommandLimits, DriveCommand, LoadCapacity  # noqa: E402
from trum_ros.model.averaged import AveragedStepper  # noqa: E402
from trum_ros.model.params import load_params  # noqa: E402
from trum_ros.nodes.demo import demo_profile  # noqa: E402
from trum_ros.nodes.sim import SimNode  # noqa: E402

RUN = [50.0, 50.0, math.pi / 2, 121e3]


@pytest.fixture(scope="module")
def sim_and_probe(ros):
    """The default sim (averaged model) in fast timing, a probe publishing commands and
    collecting joint speeds."""
    sim = ros.add(SimNode(node_name="sim", parameter_overrides=[Parameter("timing", value="fast")]))
    probe = ros.add(rclpy.create_node("command_probe"))
    drive = probe.create_publisher(Float64MultiArray, "/trum/cmd/drive", 10)
    load = probe.create_publisher(WrenchStamped, "/trum/cmd/load", 10)
    speeds: list[tuple[float, float]] = []
    probe.create_subscription(JointState, "/trum/joint_states", lambda m: speeds.append(
        (m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.velocity[0])), 100)
    wait_for(lambda: drive.get_subscription_count() >= 1 and load.get_subscription_count() >= 1
             and sim.count_subscribers("/trum/joint_states") >= 1, 10, "discovery")
    yield sim, drive, load, speeds
    ros.remove(probe)
    ros.remove(sim)


def wrench(torque_z: float) -> WrenchStamped:
    msg = WrenchStamped()
    msg.wrench.torque.z = torque_z
    return msg


def test_nan_frequency_rejected_and_counted(sim_and_probe):
    sim, drive, _, _ = sim_and_probe
    drive.publish(Float64MultiArray(data=RUN))
    wait_for(lambda: sim.drive.values() == RUN, 10, "a valid drive")
    before = diagnostic_values(sim)
    drive.publish(Float64MultiArray(data=RUN[:3] + [math.nan]))
    wait_for(lambda: int(diagnostic_values(sim)["drive_received"]) > int(before["drive_received"]), 10,
             "the NaN-frequency drive")
    after = diagnostic_values(sim)
    assert int(after["rejected_non_finite"]) == int(before["rejected_non_finite"]) + 1
    assert after["drive_accepted"] == before["drive_accepted"]
    assert sim.drive.values() == RUN


@pytest.mark.parametrize("sign", (1.0, -1.0))
def test_limit_torque_keeps_the_model_running(sim_and_probe, sign):
    """The largest accepted torque.z, against the drive's spin and with it, for 0.3 s of sim
    time: the node keeps publishing finite speeds and reports no stopped model; 1 % more is
    refused."""
    sim, drive, load, speeds = sim_and_probe
    limit = CommandLimits().max_friction_share * LoadCapacity.of_params(sim.params).torque_z_Nm
    drive.publish(Float64MultiArray(data=RUN))
    before = diagnostic_values(sim)
    load.publish(wrench(sign * 1.01 * limit))
    wait_for(lambda: int(diagnostic_values(sim)["rejected_friction"]) > int(before["rejected_friction"]), 10,
             "the load beyond the limit")
    load.publish(wrench(sign * limit))
    wait_for(lambda: sim.load.torque_z_Nm == sign * limit, 10, "the limit load")
    end = sim.stepper.t_s + 0.3
    wait_for(lambda: speeds and speeds[-1][0] >= end, 120, f"sim time {end:.3f} s")
    assert not sim.diverged
    assert "model stopped" not in sim.diagnostics().message
    assert all(math.isfinite(w) and abs(w) < 1e3 for _, w in speeds[-100:])
    load.publish(wrench(0.0))
    wait_for(lambda: sim.load.torque_z_Nm == 0.0, 10, "the load off")


def test_demo_labels_name_the_direction_the_rotor_turns():
    """The demo's segments say which way the rotor turns seen from +z (REP-103), and it does:
    +90° clockwise (ωz < 0), −90° counter-clockwise."""
    params = load_params(None)
    labels = {segment.label: segment.drive for segment in demo_profile(params.drive)}
    assert labels["start clockwise (+90°)"][2] == pytest.approx(math.pi / 2)
    assert labels["counter-clockwise (-90°)"][2] == pytest.approx(-math.pi / 2)
    stepper = AveragedStepper(params)
    for drive, sign in ((labels["start clockwise (+90°)"], -1.0), (labels["counter-clockwise (-90°)"], 1.0)):
        stepper.reset()
        stepper.set_drive(DriveCommand(*drive))
        assert sign * stepper.advance(0.05).angular_velocity_rad_s[-1, 2] > 10.0


def test_a_load_the_new_limits_do_not_allow_is_dropped(sim_and_probe):
    """Lowering limits.max_friction_share (or rebuilding a weaker motor) drops a load in
    force that the new limits would reject, instead of running the rotor away."""
    sim, _, load, _ = sim_and_probe
    torque = 0.4 * LoadCapacity.of_params(sim.params).torque_z_Nm
    load.publish(wrench(torque))
    wait_for(lambda: sim.load.torque_z_Nm == torque, 10, "the load")
    try:
        assert sim.set_parameters([Parameter("limits.max_friction_share", value=0.5)])[0].successful
        assert sim.load.torque_z_Nm == torque
        assert sim.set_parameters([Parameter("limits.max_friction_share", value=0.2)])[0].successful
        assert sim.load.torque_z_Nm == 0.0
    finally:
        sim.set_parameters([Parameter("limits.max_friction_share", value=CommandLimits().max_friction_share)])
