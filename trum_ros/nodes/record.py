"""The ``record`` node: chosen topics, as raw CDR, into a rosbag2-compatible MCAP log.

Topics are discovered every ``discovery_period_s``; a topic is recorded when its name equals
an entry of ``topics`` or lies below one (``/trum`` takes ``/trum/rotor/pose``). Each is
subscribed raw (no deserialisation) with a QoS every publisher matches (reliable only if all
publishers are, transient-local only if all are) and written by
:class:`~trum_ros.io.mcap_log.Ros2McapWriter` through a
:class:`~trum_ros.io.background_writer.BackgroundWriter` (registrations and messages in the
order they came, on its thread): ros2 profile, ``ros2msg`` schemas with their dependencies
(the ROS 2 Jazzy type store, else the ``.msg`` files of the installed packages), the
publishers' QoS in ``offered_qos_profiles``, chunked and indexed. The log time is the receive
time on the node's clock (sim time with ``use_sim_time``), the publish time the publisher's
source timestamp. SIGINT or SIGTERM finishes the file; a chunk reaches the file at least
every second, so a killed process loses about a second (``trum log recover`` makes such a
file a finished, indexed log again).
"""

from __future__ import annotations

import importlib
import sys
from dataclasses import dataclass
from pathlib import Path

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from trum_ros.io.background_writer import BackgroundWriter
from trum_ros.io.mcap_log import LIVE_CHUNK_BYTES, Ros2McapWriter
from trum_ros.io.ros2_messages import full_name, register_missing, schema_text
from trum_ros.model.parameter import param
from trum_ros.nodes.parameters import declare_fields


@dataclass(frozen=True)
class RecordSettings:
    """The ``record`` node's parameters (read at start)."""

    output: str = param("trum_record.mcap", read_only=True, description="MCAP file to write",
                        source="a file in the working folder, named after the node")
    topics: list[str] = param(["/trum", "/diagnostics", "/clock"], read_only=True,
                              description="topics to record: names, or prefixes that take every topic below them",
                              source="the sim's topics (below /trum), its diagnostics and its clock")
    discovery_period_s: float = param(0.5, 1e-3, 60.0, read_only=True,
                                      description="how often new topics are looked for",
                                      source="assumed: a new topic's first half second at most is missed")

def _installed_definition(msgtype: str) -> str:
    """The ``.msg`` text of a type: from the ament index, else ``<sys.prefix>/share`` (the
    layout of ROS 2 installed by pip)."""
    from ament_index_python.packages import get_package_share_directory

    package, _, name = full_name(msgtype).split("/")
    try:
        share = Path(get_package_share_directory(package))
    except (LookupError, OSError):  # not in the index, or no AMENT_PREFIX_PATH at all
        share = Path(sys.prefix) / "share" / package
    return (share / "msg" / f"{name}.msg").read_text()


def message_schema(msgtype: str) -> str:
    """The ``ros2msg`` schema of a type, laid out as rosbag2 does: from the ROS 2 Jazzy type
    store, or, for a type it lacks (a message package of one's own), from the ``.msg`` files
    of the installed packages.

    Raises
    ------
    OSError, LookupError
        The type is not in the type store and has no installed ``.msg`` file.
    ValueError
        An installed ``.msg`` file does not parse.
    """
    register_missing(msgtype, _installed_definition)
    return schema_text(msgtype)


def message_class(msgtype: str) -> type:
    """The rclpy message class of ``pkg/msg/Type``."""
    package, _, name = full_name(msgtype).split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def wanted(topic: str, patterns: list[str]) -> bool:
    """Whether ``topic`` equals an entry of ``patterns`` or lies below one."""
    return any(topic == p.rstrip("/") or topic.startswith(p.rstrip("/") + "/") for p in patterns)


class RecordNode(Node):
    """Records topics into an MCAP log (see the module docstring).

    Parameters
    ----------
    parameter_overrides : list of rclpy.parameter.Parameter, optional
        Values of the :class:`RecordSettings`.
    """

    def __init__(self, *, node_name: str = "record", parameter_overrides=None) -> None:
        super().__init__(node_name, parameter_overrides=parameter_overrides)
        settings = RecordSettings(**declare_fields(self, RecordSettings))
        self.output = Path(settings.output)
        self.patterns = list(settings.topics)
        self.output.parent.mkdir(parents=True, exist_ok=True)
        self._writer = BackgroundWriter(Ros2McapWriter(self.output, chunk_size=LIVE_CHUNK_BYTES), name="trum-record")
        self._subs: dict[str, tuple[int, object]] = {}
        self.counts: dict[str, int] = {}
        self._skipped: set[str] = set()
        self._closed = False
        self.create_timer(settings.discovery_period_s, self.discover)
        self.discover()
        self.get_logger().info(f"recording {', '.join(self.patterns)} to {self.output}")

    def discover(self) -> None:
        """Subscribe to every new matching topic."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subs or topic in self._skipped or not wanted(topic, self.patterns):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            msgtype = types[0]
            try:
                schema = message_schema(msgtype)
                cls = message_class(msgtype)
            except (OSError, LookupError, AttributeError, ImportError, ValueError) as exc:
                self._skipped.add(topic)
                self.get_logger().warning(f"not recording {topic}: no definition of {msgtype} ({exc})")
                continue
            reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
            latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
            qos = QoSProfile(depth=1000,
                             reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
            channel = self._writer.add_channel(
                topic, msgtype, qos_depth=10, reliability="reliable" if reliable else "best_effort",
                durability="transient_local" if latched else "volatile",
                schema=schema, type_hash=str(publishers[0].topic_type_hash))
            self.counts[topic] = 0
            subscription = self.create_subscription(
                cls, topic,
                lambda data, info, topic=topic, channel=channel: self._on_message(topic, channel, data, info),
                qos, raw=True)
            self._subs[topic] = (channel, subscription)
            self.get_logger().info(f"recording {topic} ({msgtype})")

    def _on_message(self, topic: str, channel: int, data: bytes, info: dict) -> None:
        self.counts[topic] += 1
        received = self.get_clock().now().nanoseconds
        self._writer.write(channel, received, data, info.get("source_timestamp") or received)

    def close(self) -> None:
        """Write what is queued and finish the log (idempotent)."""
        if self._closed:
            return
        self._closed = True
        self._writer.close()
        if self.context.ok():  # (after SIGINT/SIGTERM the context is gone, and /rosout with it)
            total = sum(self.counts.values())
            self.get_logger().info(f"wrote {total} messages on {len(self.counts)} topics to {self.output}")
            if self._writer.error is not None:
                self.get_logger().error(f"writing {self.output} failed: {self._writer.error}")

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()
