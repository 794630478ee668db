"""The sim node's log: what it publishes, the commands it receives and applies, and (an
option) every model sample, as a rosbag2 MCAP log written off the model's thread."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from pathlib import Path

from trum_ros.io.background_writer import BackgroundWriter
from trum_ros.io.mcap_log import LIVE_CHUNK_BYTES, Ros2McapWriter
from trum_ros.io.ros2_messages import FLOAT64_MULTI_ARRAY, encode_float64_multi_array, encode_wrench_stamped
from trum_ros.io.sample_log import METADATA_NAME, SAMPLES_TOPIC, SampleEncoder
from trum_ros.io.trajectory_log import STATOR_FRAME
from trum_ros.model.api import DriveCommand, LoadCommand
from trum_ros.model.trajectory import Trajectory

WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
MAX_BACKLOG = 2000
"""Queued writes (a control period's messages are one) at which the model waits for the
writer: 2 s of 1 ms periods, ~30 MB with the waveform (a bound on memory; at real time the
backlog stays below ~30)."""
MAX_SAMPLE_BACKLOG = 256
"""The same with every model sample (~170 kB a period of the averaged model)."""


class Recorder:
    """The node's messages, queued to a :class:`~trum_ros.io.background_writer.BackgroundWriter`
    (lossless: a full queue makes the caller wait, it never drops).

    Topics are registered on first use, from whichever thread; log times are the messages'
    stamps (ROS time in ``realtime``, sim time otherwise).

    Parameters
    ----------
    path : Path
        The MCAP file (its folder is made).
    namespace : str
        The node's namespace (relative topics lie below it).
    metadata : dict of str to str
        What the log says of its run (config, model, timing, parameters).
    samples : bool, optional
        Also log every model sample on ``samples`` (lz4 chunks then: the sample rate
        is what the writer must keep up with; zstd otherwise: smaller files).
    """

    def __init__(self, path: Path, namespace: str, metadata: dict[str, str], *, samples: bool = False) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self._namespace = namespace.rstrip("/")
        self._writer = BackgroundWriter(Ros2McapWriter(path, chunk_size=LIVE_CHUNK_BYTES,
                                                       compression="lz4" if samples else "zstd"),
                                        max_backlog=MAX_SAMPLE_BACKLOG if samples else MAX_BACKLOG,
                                        name="trum-record")
        self._keys: dict[str, int] = {}
        self._lock = threading.Lock()  # the model thread and the executor register topics
        self._encoder = SampleEncoder() if samples else None
        if self._encoder is not None:
            metadata = {**metadata, "columns": ",".join(self._encoder.columns)}
            self._samples_key = self.key(SAMPLES_TOPIC, FLOAT64_MULTI_ARRAY, qos_depth=100)
        self._writer.add_metadata(METADATA_NAME, metadata)

    @property
    def written(self) -> int:
        """Messages written."""
        return self._writer.written

    @property
    def backlog(self) -> int:
        """Writes queued, not yet done."""
        return self._writer.backlog

    @property
    def cpu_s(self) -> float:
        """CPU time of the writer thread, s."""
        return self._writer.cpu_s

    @property
    def error(self) -> BaseException | None:
        """The writer's first failure, or None."""
        return self._writer.error

    def key(self, topic: str, msgtype: str, qos_depth: int = 10) -> int:
        """The key of a topic (absolute, or relative to the namespace), registered on first use."""
        name = topic if topic.startswith("/") else f"{self._namespace}/{topic}"
        with self._lock:
            key = self._keys.get(name)
            if key is None:
                key = self._keys[name] = self._writer.add_channel(name, msgtype, qos_depth=qos_depth)
        return key

    def put(self, messages: list[tuple[int, int, bytes]]) -> None:
        """Queue messages ``(key, log time ns, CDR data)``."""
        self._writer.write_many(messages)

    def put_message(self, topic: str, msgtype: str, stamp_ns: int, data: bytes) -> None:
        """Queue one message on ``topic``."""
        self._writer.write(self.key(topic, msgtype), stamp_ns, data)

    def put_samples(self, traj: Trajectory, offset_ns: int = 0) -> None:
        """Queue one control period's samples (with ``samples``; encoded on the writer thread),
        logged at their sim time plus ``offset_ns``."""
        if self._encoder is not None:
            self._writer.write_many(self._sample_messages(traj, offset_ns))

    def _sample_messages(self, traj: Trajectory, offset_ns: int) -> Iterator[tuple[int, int, bytes]]:
        for stamp, data in self._encoder.messages(traj):
            yield self._samples_key, stamp + offset_ns, data

    def put_drive(self, stamp_ns: int, drive: DriveCommand) -> None:
        """Queue the drive that took effect at ``stamp_ns`` (on ``applied/drive``)."""
        self.put_message("applied/drive", FLOAT64_MULTI_ARRAY, stamp_ns,
                         encode_float64_multi_array(drive.values(), [("command", 4, 4)]))

    def put_load(self, stamp_ns: int, load: LoadCommand) -> None:
        """Queue the load that took effect at ``stamp_ns`` (on ``applied/load``)."""
        self.put_message("applied/load", WRENCH_STAMPED, stamp_ns, encode_wrench_stamped(
            stamp_ns, STATOR_FRAME, [load.force_x_N, load.force_y_N, 0.0],
            [load.bias_x_Nm, load.bias_y_Nm, load.torque_z_Nm]))

    def close(self) -> None:
        """Write what is queued and finish the file."""
        self._writer.close()
