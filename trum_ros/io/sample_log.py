"""Lossless, streaming MCAP log of every model sample (the ``sim`` node's ``record_samples``).

A model chunk of ~1000 samples at ~1.09 MHz is far too many messages for one message per
sample, so :class:`SampleLogWriter` writes each chunk :meth:`~SampleLogWriter.append`-ed to
it as one ``std_msgs/msg/Float64MultiArray`` on ``{ns}/samples``:

* data: the samples row by row, ``[row0 col0, row0 col1, ..., row1 col0, ...]``, every
  :class:`~trum_ros.model.trajectory.Trajectory` field bit for bit (float64), the sample
  time ``t_s`` first (the columns of :func:`sample_columns`);
* layout: dims ``[("samples", n, n * w), (<column names joined by ','>, w, w)]``,
  ``data_offset`` 0, so the message describes its own columns;
* log and publish time: the time of the message's first sample, in ns (sim time).

:class:`SampleEncoder` makes these messages (the ``sim`` node's recorder writes them into its
log of published topics); :class:`SampleLogWriter` writes them to a file of its own, other
messages on their own topics through :meth:`~SampleLogWriter.write`. Chunks are written as
they fill, so memory stays bounded and a killed process leaves a log readable up to its
last complete chunk (:func:`~trum_ros.io.mcap_log.open_log` reads it).
:func:`read_samples` rebuilds the trajectory.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields

import numpy as np

from trum_ros.io.mcap_log import PathLike, Ros2McapWriter, open_log
from trum_ros.io.ros2_messages import FLOAT64_MULTI_ARRAY, CdrTemplate, encode_float64_multi_array
from trum_ros.model.trajectory import Trajectory

SAMPLES_TOPIC = "samples"
METADATA_NAME = "trum_ros"
MAX_BATCH = 4096
"""Most samples per ``samples`` message (bounds the message size to ~1.4 MB)."""


def _field_widths() -> list[tuple[str, int]]:
    """(field name, columns) of every trajectory field, in declaration order."""
    return [(f.name, _WIDTHS.get(f.name, 1)) for f in fields(Trajectory)]


_WIDTHS = {  # the shapes of the Trajectory docstring; any other field is (n,)
    "modal_m": 2, "modal_velocity_m_s": 2, "position_m": 3, "velocity_m_s": 3,
    "quaternion_xyzw": 4, "tilt_rad": 2, "angular_velocity_rad_s": 3,
    "arm_tip_position_m": 3, "arm_tip_vibration_m": 3, "arm_tip_quasi_static_m": 3, "voltage_V": 2, "current_A": 2,
    "contact_force_N": 3, "contact_moment_Nm": 3,
}


def sample_columns() -> list[str]:
    """Names of the columns of a ``samples`` message: ``t_s``, ``modal_m[0]``, ...

    Returns
    -------
    list of str
        One name per column; a field of width w > 1 gives ``name[0]`` ... ``name[w-1]``.
    """
    names = []
    for name, width in _field_widths():
        names += [name] if width == 1 else [f"{name}[{k}]" for k in range(width)]
    return names


def trajectory_rows(traj: Trajectory) -> np.ndarray:
    """The samples of ``traj`` as an (n, w) float64 array in :func:`sample_columns` order."""
    count = len(traj)
    parts = [np.asarray(getattr(traj, name), dtype=np.float64).reshape(count, width)
             for name, width in _field_widths()]
    return np.concatenate(parts, axis=1)


def rows_trajectory(rows: np.ndarray) -> Trajectory:
    """Inverse of :func:`trajectory_rows`."""
    values, column = {}, 0
    for name, width in _field_widths():
        part = rows[:, column:column + width]
        values[name] = part[:, 0].copy() if width == 1 else part.copy()
        column += width
    return Trajectory(**values)


class SampleEncoder:
    """The ``samples`` messages of trajectory chunks (their CDR layouts cached).

    The columns are :func:`sample_columns`.
    """

    def __init__(self) -> None:
        self.columns = sample_columns()
        self._label = ",".join(self.columns)
        self._templates: dict[int, CdrTemplate] = {}

    def messages(self, traj: Trajectory) -> list[tuple[int, bytes]]:
        """The messages of every sample of a chunk (one per :data:`MAX_BATCH` samples).

        Returns
        -------
        list of (int, bytes)
            Log time (the first sample's time, ns) and CDR data of each message.
        """
        rows = trajectory_rows(traj)
        width = len(self.columns)
        out = []
        for begin in range(0, len(rows), MAX_BATCH):
            block = rows[begin:begin + MAX_BATCH]
            count = len(block)
            template = self._templates.get(count)
            if template is None:
                dims = [("samples", count, count * width), (self._label, width, width)]
                data = encode_float64_multi_array(block, dims)
                if count in (MAX_BATCH, len(rows)):
                    self._templates[count] = CdrTemplate.from_message(FLOAT64_MULTI_ARRAY, data)
            else:
                data = template.encode_many(block.reshape(1, -1))[0]
            out.append((int(round(block[0, 0] * 1e9)), data))
        return out


class SampleLogWriter:
    """Streaming writer of the lossless sample log.

    Parameters
    ----------
    path : str or os.PathLike
        Log file to create.
    namespace : str, optional
        Topic namespace.
    metadata : mapping of str to str, optional
        Entries of the ``trum_ros`` metadata record (config, model, parameters ...);
        ``columns`` is added.
    compression : {'zstd', 'lz4', 'none'}, optional
        Chunk compression.
    """

    def __init__(self, path: PathLike, *, namespace: str = "/trum",
                 metadata: Mapping[str, str] | None = None, compression: str = "zstd") -> None:
        self._namespace = namespace.rstrip("/")
        self._encoder = SampleEncoder()
        self._log = Ros2McapWriter(path, compression=compression)
        self._log.add_metadata(METADATA_NAME, {**dict(metadata or {}),
                                               "columns": ",".join(self._encoder.columns)})
        self._samples = self._log.add_channel(
            f"{self._namespace}/{SAMPLES_TOPIC}", FLOAT64_MULTI_ARRAY, qos_depth=100)
        self._channels: dict[str, int] = {}
        self.sample_count = 0
        self.message_count = 0

    def __enter__(self) -> SampleLogWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def append(self, traj: Trajectory) -> None:
        """Write every sample of a chunk (one message per :data:`MAX_BATCH` samples)."""
        for stamp, data in self._encoder.messages(traj):
            self._log.write(self._samples, stamp, data)
            self.message_count += 1
        self.sample_count += len(traj)

    def write(self, topic: str, msgtype: str, stamp_ns: int, data: bytes) -> None:
        """Write one serialised message on a further topic (registered on first use).

        Parameters
        ----------
        topic : str
            Topic below the namespace (``cmd/drive``) or absolute (``/diagnostics``).
        msgtype : str
            ``pkg/msg/Type`` with an embedded definition.
        stamp_ns : int
            Log time (sim time) in ns.
        data : bytes
            The CDR message.
        """
        name = topic if topic.startswith("/") else f"{self._namespace}/{topic}"
        channel = self._channels.get(name)
        if channel is None:
            channel = self._channels[name] = self._log.add_channel(name, msgtype, qos_depth=100)
        self._log.write(channel, stamp_ns, data)
        self.message_count += 1

    def close(self) -> None:
        """Finish the file (indexes, summary); calling it again does nothing."""
        self._log.close()


def read_samples(path: PathLike, namespace: str = "/trum") -> Trajectory:
    """Read back every sample of a log written by :class:`SampleLogWriter`.

    Parameters
    ----------
    path : str or os.PathLike
        Log file (one cut short is read up to its last complete chunk).
    namespace : str, optional
        Topic namespace.

    Returns
    -------
    Trajectory
        The samples in time order, bit for bit as appended.

    Raises
    ------
    ValueError
        If the log has no samples topic or its columns are not this version's.
    """
    topic = f"{namespace.rstrip('/')}/{SAMPLES_TOPIC}"
    log = open_log(path)
    if log.topics().get(topic) != FLOAT64_MULTI_ARRAY:
        raise ValueError(f"log has no topic {topic} of type {FLOAT64_MULTI_ARRAY}")
    columns = sample_columns()
    blocks = []
    for _, _, data in log.raw_messages([topic]):
        template = CdrTemplate.from_message(FLOAT64_MULTI_ARRAY, data)
        if template.strings[-1] != ",".join(columns):
            raise ValueError(f"{topic} columns differ from this version's: {template.strings[-1]!r}")
        blocks.append(template.decode_many([data]).reshape(-1, len(columns)))
    rows = np.concatenate(blocks) if blocks else np.empty((0, len(columns)))
    return rows_trajectory(rows[np.argsort(rows[:, 0], kind="stable")])
