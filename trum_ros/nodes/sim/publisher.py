"""What the sim node publishes of each control period: the state topics at the publish
rate, the batched arm-tip waveform, and ``/clock`` in the sim-time timings; with a
recorder, the same CDR bytes go to the log, logged at their stamps."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from geometry_msgs.msg import PointStamped, PoseStamped, TwistStamped, Vector3Stamped
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from trum_ros.io.ros2_messages import (encode_clock, encode_float64_multi_array, joint_state_template,
                                       stamped_template)
from trum_ros.io.trajectory_log import ARM_JOINT, ARM_TIP_FRAME, STATOR_FRAME
from trum_ros.model.trajectory import Trajectory
from trum_ros.nodes.sim.pacing import sim_ns
from trum_ros.nodes.sim.recorder import Recorder

# Live state topics: (suffix, message class, template, columns taken from a trajectory).
STATE_TOPICS = (
    ("rotor/pose", PoseStamped, stamped_template("geometry_msgs/msg/PoseStamped", STATOR_FRAME),
     lambda tr, rows: np.hstack([tr.position_m[rows], tr.quaternion_xyzw[rows]])),
    ("rotor/twist", TwistStamped, stamped_template("geometry_msgs/msg/TwistStamped", STATOR_FRAME),
     lambda tr, rows: np.hstack([tr.velocity_m_s[rows], tr.angular_velocity_rad_s[rows]])),
    ("joint_states", JointState, joint_state_template([ARM_JOINT]),
     lambda tr, rows: np.column_stack([tr.theta_z_rad[rows], tr.angular_velocity_rad_s[rows, 2],
                                       tr.motor_torque_Nm[rows]])),
    ("arm_tip/position", PointStamped, stamped_template("geometry_msgs/msg/PointStamped", STATOR_FRAME),
     lambda tr, rows: tr.arm_tip_position_m[rows]),
    ("arm_tip/vibration", Vector3Stamped, stamped_template("geometry_msgs/msg/Vector3Stamped", ARM_TIP_FRAME),
     lambda tr, rows: tr.arm_tip_vibration_m[rows]),
    ("arm_tip/quasi_static", Vector3Stamped, stamped_template("geometry_msgs/msg/Vector3Stamped", ARM_TIP_FRAME),
     lambda tr, rows: tr.arm_tip_quasi_static_m[rows]),
)


#: arm_tip/waveform carries the vibration rounded to this: the model's own rounding noise
#: (≈ 1e-19 m on the perfect motor, the difference of the tip's deviation and its
#: quasi-static part) made the log incompressible (8 MB per simulated second instead of
#: 0.05); 1 fm is a millionth of the nanometre vibrations the studies read
WAVEFORM_RESOLUTION_M = 1e-15


class StatePublisher:
    """The node's output topics, fed one control period at a time.

    Parameters
    ----------
    node : rclpy.node.Node
        The node that owns the publishers.
    clock : bool
        Publish ``/clock`` (the sim-time timings).
    start_s : float
        Sim time of the first sample to publish.
    recorder : Recorder, optional
        Where every message published goes too.
    """

    def __init__(self, node: Node, clock: bool, start_s: float, recorder: Recorder | None = None) -> None:
        qos = QoSProfile(depth=10)
        self._recorder = recorder
        self._state_pubs = [(node.create_publisher(cls, suffix, qos), template, columns)
                            for suffix, cls, template, columns in STATE_TOPICS]
        self._waveform_pub = node.create_publisher(Float64MultiArray, "arm_tip/waveform", qos)
        self._clock_pub = node.create_publisher(Clock, "/clock", qos) if clock else None
        self._keys: dict[Publisher, int] = {}  # publisher -> its recorder key
        if recorder is not None:
            for publisher in [p for p, _, _ in self._state_pubs] + [self._waveform_pub, self._clock_pub]:
                if publisher is not None:
                    self._keys[publisher] = recorder.key(publisher.topic_name, message_type(publisher.msg_type),
                                                         qos.depth)
        self._next_s = start_s
        self.published = 0
        """State samples published (each on every state topic)."""

    def publish(self, traj: Trajectory, stamps: Callable[[np.ndarray], np.ndarray], rate_Hz: float,
                decimation: int, sample_period_s: float) -> None:
        """Publish one control period.

        Parameters
        ----------
        traj : Trajectory
            The period's model samples.
        stamps : callable
            ROS stamps (ns) of sim times.
        rate_Hz : float
            State topics: the sample at (or just after) each multiple of ``1 / rate_Hz``.
        decimation : int
            The waveform carries every ``decimation``-th sample.
        sample_period_s : float
            The model's sample period (the waveform's ``dt`` when the period holds one sample).
        """
        t = traj.t_s
        sent: list[tuple[Publisher, int, bytes]] = []  # (publisher, stamp ns, CDR data)
        step = 1.0 / rate_Hz
        if self._next_s < t[0] - step:
            self._next_s = float(t[0])
        instants = np.arange(self._next_s, t[-1] + 1e-12, step)
        if instants.size:
            self._next_s = float(instants[-1] + step)
            rows = np.unique(np.minimum(np.searchsorted(t, instants - 1e-12), len(t) - 1))
            row_stamps = stamps(t[rows])
            for publisher, template, columns in self._state_pubs:
                for data, stamp in zip(template.encode_many(columns(traj, rows), row_stamps), row_stamps):
                    sent.append((publisher, int(stamp), data))
            self.published += len(rows)
        tip = np.round(traj.arm_tip_vibration_m[::decimation] / WAVEFORM_RESOLUTION_M) * WAVEFORM_RESOLUTION_M
        period = float(t[decimation] - t[0]) if len(t) > decimation else sample_period_s * decimation
        first_ns = int(stamps(t[:1])[0])
        sec, nanosec = divmod(first_ns, 1_000_000_000)
        sent.append((self._waveform_pub, first_ns, encode_float64_multi_array(
            np.concatenate([[sec, nanosec, period], tip.ravel()]),
            [("samples", len(tip), 3 * len(tip)), ("xyz", 3, 3)], data_offset=3)))
        if self._clock_pub is not None:
            end_ns = sim_ns(t[-1])
            sent.append((self._clock_pub, end_ns, encode_clock(end_ns)))
        for publisher, _, data in sent:
            publisher.publish(data)
        if self._recorder is not None:
            self._recorder.put([(self._keys[publisher], stamp, data) for publisher, stamp, data in sent])


def message_type(cls: type) -> str:
    """``pkg/msg/Type`` of an rclpy message class."""
    return f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"
