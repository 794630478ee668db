"""The ``replay`` node: publishes an MCAP log's messages with their original timing.

Every topic of the log (or those named in ``topics``) gets a publisher of its type with the
QoS the log's ``offered_qos_profiles`` gives; messages go out raw (as recorded) on a thread
of their own, at ``log time / rate`` after the start, the last ~0.5 ms waited out by
spinning so that the error stays well below a millisecond. ``loop`` starts over at the end;
``clock_rate_Hz > 0`` publishes ``/clock`` with the log's time at that rate (and the log's
own ``/clock`` is then not replayed). ``ros2 bag play`` reads the same files.
"""

from __future__ import annotations

import queue
import threading
import time
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import yaml
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from trum_ros.io.mcap_log import open_log
from trum_ros.io.ros2_messages import encode_clock
from trum_ros.model.parameter import param
from trum_ros.nodes.parameters import declare_fields
from trum_ros.nodes.record import message_class, wanted

_SPIN_S = 2e-4
"""The last part of each wait is spun, not slept (sleep overshoots by up to ~0.1 ms)."""


@dataclass(frozen=True)
class ReplaySettings:
    """The ``replay`` node's parameters (read at start)."""

    log: str = param("", read_only=True, description="MCAP log to replay",
                     source="none: a log must be given (parameter log, or `replay FILE.mcap`)")
    rate: float = param(1.0, 1e-3, 1e3, unit="1", read_only=True, description="speed factor (2: twice as fast)",
                        source="the log's own timing")
    loop: bool = param(False, read_only=True, description="start over at the end", source="once through")
    clock_rate_Hz: float = param(0.0, 0.0, 1e4, read_only=True,
                                 description="publish /clock at this rate (0: no clock)",
                                 source="no clock of its own: the log's /clock, if it has one, is replayed")
    topics: list[str] = param([""], read_only=True,
                              description="topics to replay: names or prefixes (empty: all)",
                              source="every topic of the log (one empty name, not none: ROS gives an empty "
                                     "array no type)")
    delay_s: float = param(0.0, 0.0, 3600.0, read_only=True,
                           description="wait before the first message (discovery)", source="none: start at once")


def _qos(offered: str) -> QoSProfile:
    """The QoS of the first profile of an ``offered_qos_profiles`` YAML list."""
    profiles = yaml.safe_load(offered or "") or [{}]
    first = profiles[0] if isinstance(profiles, list) and profiles else {}
    reliable = str(first.get("reliability", "reliable")) != "best_effort"
    latched = str(first.get("durability", "volatile")) == "transient_local"
    depth = first.get("depth", 10)
    return QoSProfile(depth=depth if isinstance(depth, int) and depth > 0 else 10,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class ReplayNode(Node):
    """Replays a log (see the module docstring).

    Parameters
    ----------
    parameter_overrides : list of rclpy.parameter.Parameter, optional
        Values of the :class:`ReplaySettings`.
    start : bool, optional
        Start replaying at once (else call :meth:`start`).
    """

    def __init__(self, *, node_name: str = "replay", parameter_overrides=None, start: bool = True) -> None:
        super().__init__(node_name, parameter_overrides=parameter_overrides)
        try:
            self._setup()
        except BaseException:
            super().destroy_node()
            raise
        if start:
            self.start()

    def _setup(self) -> None:
        settings = ReplaySettings(**declare_fields(self, ReplaySettings))
        self.path = settings.log
        self.rate = settings.rate
        self.loop = settings.loop
        self.clock_rate_Hz = settings.clock_rate_Hz
        patterns = list(settings.topics)
        self.delay_s = settings.delay_s
        if not self.path:
            raise ValueError("replay needs a log: parameter log (or `replay FILE.mcap`)")
        self._log = open_log(self.path)
        patterns = [p for p in patterns if p]
        topics = {t: m for t, m in self._log.topics().items()
                  if (not patterns or wanted(t, patterns)) and not (self.clock_rate_Hz > 0 and t == "/clock")}
        self._topic_pubs = {}
        for topic, msgtype in topics.items():
            try:
                cls = message_class(msgtype)
            except (ImportError, AttributeError, ValueError) as exc:
                self.get_logger().warning(f"not replaying {topic}: type {msgtype} is not installed ({exc})")
                continue
            qos = _qos(self._log.channel_metadata(topic).get("offered_qos_profiles", ""))
            self._topic_pubs[topic] = self.create_publisher(cls, topic, qos)
        self._clock_pub = self.create_publisher(Clock, "/clock", 10) if self.clock_rate_Hz > 0 else None
        self.errors_s: deque[float] = deque(maxlen=100_000)
        """Publish time minus scheduled time of the (last 100,000) messages, s."""
        self.published = 0
        self.done = threading.Event()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="trum-replay", daemon=True)
        self.get_logger().info(f"replaying {len(self._topic_pubs)} topics of {self.path} at rate {self.rate:g}"
                               + (", looping" if self.loop else ""))

    def start(self) -> None:
        """Start the replay thread."""
        self._thread.start()

    def _wait_until(self, deadline: float, log_t0: int, wall_t0: float, next_clock: list[float]) -> bool:
        """Wait for ``deadline`` (perf_counter), publishing /clock meanwhile; False if stopped."""
        while True:
            now = time.perf_counter()
            if self._clock_pub is not None and next_clock[0] <= min(now, deadline):
                stamp = log_t0 + int((next_clock[0] - wall_t0) * self.rate * 1e9)
                self._clock_pub.publish(encode_clock(max(stamp, 0)))
                next_clock[0] += 1.0 / self.clock_rate_Hz
                continue
            wake = deadline if self._clock_pub is None else min(deadline, next_clock[0])
            if now >= deadline:
                return not self._stop.is_set()
            if wake - now > _SPIN_S:
                if self._stop.wait(wake - now - _SPIN_S):
                    return False

    def _prefetch(self) -> Iterator[tuple[str, int, bytes]]:
        """The log's messages in log-time order, read (and decompressed) ahead on a thread of
        their own so that reading a chunk never delays a message."""
        ahead: queue.Queue = queue.Queue(maxsize=4096)

        def fill() -> None:
            for item in self._log.raw_messages(self._topic_pubs):
                while not self._stop.is_set():
                    try:
                        ahead.put(item, timeout=0.1)
                        break
                    except queue.Full:
                        continue
                else:
                    return
            ahead.put(None)

        threading.Thread(target=fill, name="trum-replay-read", daemon=True).start()
        while True:
            try:  # (not a plain get: once stopped, the reader may end without its None)
                item = ahead.get(timeout=0.1)
            except queue.Empty:
                if self._stop.is_set():
                    return
                continue
            if item is None:
                return
            yield item

    def _run(self) -> None:
        if self._stop.wait(self.delay_s):
            return
        while True:
            log_t0 = None
            for topic, stamp, data in self._prefetch():
                if log_t0 is None:
                    log_t0, wall_t0 = stamp, time.perf_counter()
                    next_clock = [wall_t0]
                deadline = wall_t0 + (stamp - log_t0) * 1e-9 / self.rate
                if not self._wait_until(deadline, log_t0, wall_t0, next_clock):
                    return
                self._topic_pubs[topic].publish(data)
                self.errors_s.append(time.perf_counter() - deadline)
                self.published += 1
            if not self.loop or log_t0 is None or self._stop.is_set():
                break
        self.done.set()
        errors = np.abs(self.errors_s) * 1e3 if self.errors_s else np.zeros(1)
        self.get_logger().info(f"replayed {self.published} messages; timing error p50 {np.percentile(errors, 50):.3f} "
                               f"ms, p99 {np.percentile(errors, 99):.3f} ms, max {errors.max():.3f} ms")

    def close(self) -> None:
        """Stop replaying (idempotent)."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join()

    def destroy_node(self) -> None:
        self.close()
        super().destroy_node()
