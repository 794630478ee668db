"""The demo drive profile of ``trum sim``: a node that commands the sim through its topics.

The profile runs on the sim's own time (so a model slower than real time plays the same
profile, only later): idle, start, steady run, a brake step, brake off, the other way, stop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from std_msgs.msg import Float64MultiArray

from trum_ros.model.api import DriveCommand
from trum_ros.model.params import DriveParams


@dataclass(frozen=True)
class Segment:
    """From ``start_s`` of sim time on: this drive and a brake of ``brake_Nm`` against the
    spin in force at the segment's start."""

    start_s: float
    label: str
    drive: tuple[float, float, float, float]
    brake_Nm: float = 0.0


def turning(phase_rad: float) -> str:
    """Which way a drive of phase φ (B relative to A) turns the rotor, seen from +z (REP-103:
    +z out of the stator face): φ > 0 clockwise (ωz < 0), φ < 0 counter-clockwise, as
    measured on every packaged config (+90°: ωz ≈ −128 rad/s on the default motor)."""
    way = "clockwise" if phase_rad > 0 else "counter-clockwise" if phase_rad < 0 else "standing wave"
    return f"{way} ({math.degrees(phase_rad):+.0f}°)"


def demo_profile(drive: DriveParams) -> tuple[Segment, ...]:
    """The demo's segments for a motor's config: it runs at the config's drive (amplitudes,
    phase and frequency), then the other way with the phase negated, and stops at 0 V."""
    run = (drive.amplitude_A_V, drive.amplitude_B_V, drive.phase_rad, drive.frequency_Hz)
    other_way = (drive.amplitude_A_V, drive.amplitude_B_V, -drive.phase_rad, drive.frequency_Hz)
    stop = tuple(DriveCommand.off(drive.frequency_Hz, drive.phase_rad).values())
    return (
        Segment(0.0, "idle", stop),
        Segment(0.5, f"start {turning(drive.phase_rad)}", run),
        Segment(3.0, "brake 0.5 mN·m", run, 0.5e-3),
        Segment(5.0, "brake off", run),
        Segment(6.0, turning(-drive.phase_rad), other_way),
        Segment(8.5, "stop", stop),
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
    profile : tuple of Segment
        Segments by start time (:func:`demo_profile` of the sim's config).
    end_s : float, optional
        The sim time at which the profile is done.
    """

    def __init__(self, sim_time: Callable[[], tuple[float, float]], *, profile: tuple[Segment, ...],
                 namespace: str = "trum", end_s: float = DEMO_END_S) -> None:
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
