"""The demo drive profile of ``trum sim``: a node that commands the sim through its topics.

The profile runs on the sim's own time (so a model slower than real time plays the same
profile, only later): idle, start, steady run, a brake step, brake off, reverse, stop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray


@dataclass(frozen=True)
class Segment:
    """From ``start_s`` of sim time on: this drive and a brake of ``brake_Nm`` against the
    spin in force at the segment's start."""

    start_s: float
    label: str
    drive: tuple[float, float, float, float]
    brake_Nm: float = 0.0


_RUN = (50.0, 50.0, math.pi / 2, 121e3)
_REVERSE = (50.0, 50.0, -math.pi / 2, 121e3)
_STOP = (0.0, 0.0, math.pi / 2, 121e3)

DEMO_PROFILE = (
    Segment(0.0, "idle", _STOP),
    Segment(0.5, "start", _RUN),
    Segment(3.0, "brake 0.5 mN·m", _RUN, 0.5e-3),
    Segment(5.0, "brake off", _RUN),
    Segment(6.0, "reverse", _REVERSE),
    Segment(8.5, "stop", _STOP),
)
DEMO_END_S = 10.0


class DemoDriver(Node):
    """Publishes ``cmd/drive`` and ``cmd/load`` along a profile, on the sim's clock.

    Parameters
    ----------
    sim_time : callable
        Returns the sim time (s) and the rotor speed ωz (rad/s) now.
    namespace : str
        Namespace of the sim's command topics.
    profile, end_s : optional
        Segments (by start time) and the sim time at which the profile is done.
    """

    def __init__(self, sim_time: Callable[[], tuple[float, float]], *, namespace: str = "trum",
                 profile: tuple[Segment, ...] = DEMO_PROFILE, end_s: float = DEMO_END_S) -> None:
        super().__init__("demo_driver", namespace=namespace)
        self._sim_time = sim_time
        self.profile, self.end_s = profile, end_s
        self._drive = self.create_publisher(Float64MultiArray, "cmd/drive", 10)
        self._load = self.create_publisher(WrenchStamped, "cmd/load", 10)
        self.index = -1
        self.done = False
        self.speeds: list[tuple[str, float]] = []
        """(segment label, ωz at the segment's end) of every segment played."""
        self.create_timer(0.005, self._tick)

    def _tick(self) -> None:
        t_s, omega = self._sim_time()
        if self.done:
            return
        upcoming = self.index + 1
        if t_s >= self.end_s:
            self.speeds.append((self.profile[self.index].label, omega))
            self.done = True
            return
        if upcoming < len(self.profile) and t_s >= self.profile[upcoming].start_s:
            if self.index >= 0:
                self.speeds.append((self.profile[self.index].label, omega))
            self.index = upcoming
            segment = self.profile[upcoming]
            self._drive.publish(Float64MultiArray(data=list(segment.drive)))
            load = WrenchStamped()
            load.header.frame_id = "trum_stator"
            load.header.stamp = self.get_clock().now().to_msg()
            load.wrench.torque.z = -math.copysign(segment.brake_Nm, omega) if segment.brake_Nm else 0.0
            self._load.publish(load)
            self.get_logger().info(f"t = {t_s:.3f} s: {segment.label}")
