"""The sim node's own log: every model sample and the commands as applied, losslessly."""

from __future__ import annotations

import queue
import threading
from pathlib import Path

from trum_ros.io.ros2_messages import FLOAT64_MULTI_ARRAY, encode_float64_multi_array, encode_wrench_stamped
from trum_ros.io.sample_log import SampleLogWriter
from trum_ros.io.trajectory_log import STATOR_FRAME
from trum_ros.model.api import DriveCommand, LoadCommand
from trum_ros.model.trajectory import Trajectory


class Recorder:
    """Writes chunks to a :class:`SampleLogWriter` on a thread of its own (lossless: a full
    queue makes the simulation wait, it never drops a chunk).

    Parameters
    ----------
    path : Path
        The MCAP file (its folder is made).
    namespace : str
        The node's namespace (the log's topics lie below it).
    metadata : dict of str to str
        What the log says of its run (config, model, timing, parameters).
    """

    def __init__(self, path: Path, namespace: str, metadata: dict[str, str]) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        self.path = path
        self.writer = SampleLogWriter(path, namespace=namespace, metadata=metadata, compression="lz4")
        self._queue: queue.Queue = queue.Queue(maxsize=256)
        self.error: BaseException | None = None
        """The writer's first failure, or None."""
        self._thread = threading.Thread(target=self._run, name="trum-record", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while True:
            item = self._queue.get()
            if item is None:
                return
            try:
                if isinstance(item, Trajectory):
                    self.writer.append(item)
                else:
                    self.writer.write(*item)
            except BaseException as exc:  # reported in diagnostics; the sim keeps running
                self.error = exc

    @property
    def backlog(self) -> int:
        """Chunks queued, not yet written."""
        return self._queue.qsize()

    def put_samples(self, traj: Trajectory) -> None:
        """Queue one control period's samples."""
        self._queue.put(traj)

    def put_drive(self, stamp_ns: int, drive: DriveCommand) -> None:
        """Queue the drive that took effect at sim time ``stamp_ns``."""
        self._queue.put(("cmd/drive", FLOAT64_MULTI_ARRAY, stamp_ns,
                         encode_float64_multi_array(drive.values(), [("command", 4, 4)])))

    def put_load(self, stamp_ns: int, load: LoadCommand) -> None:
        """Queue the load that took effect at sim time ``stamp_ns``."""
        self._queue.put(("cmd/load", "geometry_msgs/msg/WrenchStamped", stamp_ns, encode_wrench_stamped(
            stamp_ns, STATOR_FRAME, [load.force_x_N, load.force_y_N, 0.0],
            [load.bias_x_Nm, load.bias_y_Nm, load.torque_z_Nm])))

    def close(self) -> None:
        """Write what is queued and finish the file."""
        self._queue.put(None)
        self._thread.join()
        self.writer.close()
