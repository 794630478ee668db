"""XCDR1 little-endian (``CDR_LE``) writing and reading, and one encoder per message type.

A message is the 4-byte encapsulation header ``00 01 00 00``, then the fields in
declaration order, each primitive aligned to its own size counted from the end of that
header; a string is a ``uint32`` length including the terminating NUL, the bytes and the
NUL; a sequence is a ``uint32`` element count followed by the elements (an empty sequence
adds no alignment padding); nothing pads the end.

The ``encode_*`` functions build one message from plain Python values.
:class:`CdrWriter` and :class:`CdrReader` also record where the ``float64`` runs and the
strings of a message lie, from which :mod:`~trum_ros.io.ros2_messages.template` builds its
batch templates.
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

ENCAPSULATION = b"\x00\x01\x00\x00"
"""XCDR1 little-endian encapsulation header (representation id ``CDR_LE``, options 0)."""

NS_PER_S = 1_000_000_000
_TIME = struct.Struct("<iI")
_UINT32 = struct.Struct("<I")

Dimension = tuple[str, int, int]
"""One ``std_msgs/MultiArrayDimension``: (label, size, stride)."""


def split_stamp(stamp_ns: int) -> tuple[int, int]:
    """Split nanoseconds into the ``sec`` and ``nanosec`` of a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    if not -(2**31) <= sec < 2**31:
        raise ValueError(f"stamp {stamp_ns} ns does not fit builtin_interfaces/Time")
    return sec, nanosec


def _float64(values: ArrayLike, name: str, count: int | None = None) -> np.ndarray:
    """Flatten values into little-endian ``float64``, checking their count where given."""
    array = np.ascontiguousarray(values, dtype="<f8").ravel()
    if count is not None and array.size != count:
        raise ValueError(f"{name} needs {count} values, got {array.size}")
    return array


class CdrWriter:
    """Appends CDR fields and remembers where the ``float64`` runs and strings went."""

    __slots__ = ("_buffer", "blocks", "strings")

    def __init__(self) -> None:
        self._buffer = bytearray(ENCAPSULATION)
        self.blocks: list[tuple[int, int]] = []
        self.strings: list[str] = []

    def _align(self, size: int) -> None:
        self._buffer += bytes(-(len(self._buffer) - 4) % size)

    def octet(self, value: int) -> None:
        self._buffer.append(value)

    def uint32(self, value: int) -> None:
        self._align(4)
        self._buffer += _UINT32.pack(value)

    def time(self, stamp_ns: int) -> None:
        self._align(4)
        self._buffer += _TIME.pack(*split_stamp(stamp_ns))

    def string(self, text: str) -> None:
        data = text.encode()
        self.uint32(len(data) + 1)
        self._buffer += data
        self._buffer.append(0)
        self.strings.append(text)

    def strings_seq(self, texts: Sequence[str]) -> None:
        self.uint32(len(texts))
        for text in texts:
            self.string(text)

    def float64s(self, values: np.ndarray) -> None:
        if values.size:
            self._align(8)
            self.blocks.append((len(self._buffer), values.size))
            self._buffer += values.tobytes()

    def float64_seq(self, values: np.ndarray) -> None:
        self.uint32(values.size)
        self.float64s(values)

    def header(self, stamp_ns: int, frame_id: str) -> None:
        self.time(stamp_ns)
        self.string(frame_id)

    def getvalue(self) -> bytes:
        return bytes(self._buffer)



class CdrReader:
    """Walks a CDR message, recording where its ``float64`` runs and strings are."""

    __slots__ = ("_data", "_pos", "blocks", "strings")

    def __init__(self, data: bytes) -> None:
        if data[:4] != ENCAPSULATION:
            raise ValueError("not an XCDR1 little-endian (CDR_LE) message")
        self._data = data
        self._pos = 4
        self.blocks: list[tuple[int, int]] = []
        self.strings: list[str] = []

    def _take(self, size: int, align: int) -> bytes:
        start = self._pos + (-(self._pos - 4) % align)
        self._pos = start + size
        if self._pos > len(self._data):
            raise ValueError("truncated CDR message")
        return self._data[start:self._pos]

    def uint32(self) -> int:
        return _UINT32.unpack(self._take(4, 4))[0]

    def skip(self, size: int, align: int) -> None:
        self._take(size, align)

    def string(self) -> None:
        self.strings.append(self._take(self.uint32(), 1)[:-1].decode())

    def float64s(self, count: int) -> None:
        if count:
            self._take(8 * count, 8)
            self.blocks.append((self._pos - 8 * count, count))

    def float64_seq(self) -> None:
        self.float64s(self.uint32())

    def header(self) -> None:
        self.skip(8, 4)
        self.string()

    def finish(self) -> bytes:
        """Return the whole message, checking that it has been read to its end."""
        if self._pos != len(self._data):
            raise ValueError("CDR message has trailing bytes")
        return bytes(self._data)


def write_stamped(writer: CdrWriter, stamp_ns: int, frame_id: str, values: np.ndarray) -> None:
    """Write a header and the ``float64`` fields of a header-plus-``float64`` message."""
    writer.header(stamp_ns, frame_id)
    writer.float64s(values)


def write_joint_state(
    writer: CdrWriter, stamp_ns: int, frame_id: str, names: Sequence[str],
    arrays: Sequence[np.ndarray],
) -> None:
    """Write a ``sensor_msgs/JointState``: header, names, then position, velocity, effort."""
    writer.header(stamp_ns, frame_id)
    writer.strings_seq(names)
    for array in arrays:
        writer.float64_seq(array)


def write_float64_multi_array(
    writer: CdrWriter, data: np.ndarray, dims: Sequence[Dimension], data_offset: int,
) -> None:
    """Write a ``std_msgs/Float64MultiArray``: layout dimensions, data offset, data."""
    writer.uint32(len(dims))
    for label, size, stride in dims:
        writer.string(label)
        writer.uint32(size)
        writer.uint32(stride)
    writer.uint32(data_offset)
    writer.float64_seq(data)


def _encode_stamped(stamp_ns: int, frame_id: str, *parts: tuple[str, ArrayLike, int]) -> bytes:
    writer = CdrWriter()
    values = np.concatenate([_float64(value, name, count) for name, value, count in parts])
    write_stamped(writer, stamp_ns, frame_id, values)
    return writer.getvalue()


def encode_pose_stamped(
    stamp_ns: int, frame_id: str, position: ArrayLike, quaternion_xyzw: ArrayLike,
) -> bytes:
    """Encode a ``geometry_msgs/msg/PoseStamped``.

    Parameters
    ----------
    stamp_ns : int
        Header stamp in nanoseconds.
    frame_id : str
        Header frame.
    position : array_like, shape (3,)
        Position x, y, z.
    quaternion_xyzw : array_like, shape (4,)
        Orientation x, y, z, w.

    Returns
    -------
    bytes
        The CDR message, encapsulation header included.
    """
    return _encode_stamped(
        stamp_ns, frame_id, ("position", position, 3), ("quaternion_xyzw", quaternion_xyzw, 4))


def encode_twist_stamped(
    stamp_ns: int, frame_id: str, linear: ArrayLike, angular: ArrayLike,
) -> bytes:
    """Encode a ``geometry_msgs/msg/TwistStamped``.

    Parameters
    ----------
    stamp_ns : int
        Header stamp in nanoseconds.
    frame_id : str
        Header frame.
    linear, angular : array_like, shape (3,)
        Linear and angular velocity.

    Returns
    -------
    bytes
        The CDR message.
    """
    return _encode_stamped(stamp_ns, frame_id, ("linear", linear, 3), ("angular", angular, 3))


def encode_point_stamped(stamp_ns: int, frame_id: str, point: ArrayLike) -> bytes:
    """Encode a ``geometry_msgs/msg/PointStamped``.

    Parameters
    ----------
    stamp_ns : int
        Header stamp in nanoseconds.
    frame_id : str
        Header frame.
    point : array_like, shape (3,)
        x, y, z.

    Returns
    -------
    bytes
        The CDR message.
    """
    return _encode_stamped(stamp_ns, frame_id, ("point", point, 3))


def encode_vector3_stamped(stamp_ns: int, frame_id: str, vector: ArrayLike) -> bytes:
    """Encode a ``geometry_msgs/msg/Vector3Stamped``.

    Parameters
    ----------
    stamp_ns : int
        Header stamp in nanoseconds.
    frame_id : str
        Header frame.
    vector : array_like, shape (3,)
        x, y, z.

    Returns
    -------
    bytes
        The CDR message.
    """
    return _encode_stamped(stamp_ns, frame_id, ("vector", vector, 3))


def encode_wrench_stamped(
    stamp_ns: int, frame_id: str, force: ArrayLike, torque: ArrayLike,
) -> bytes:
    """Encode a ``geometry_msgs/msg/WrenchStamped``.

    Parameters
    ----------
    stamp_ns : int
        Header stamp in nanoseconds.
    frame_id : str
        Header frame.
    force, torque : array_like, shape (3,)
        Force and torque.

    Returns
    -------
    bytes
        The CDR message.
    """
    return _encode_stamped(stamp_ns, frame_id, ("force", force, 3), ("torque", torque, 3))


def encode_joint_state(
    stamp_ns: int, names: Sequence[str], position: ArrayLike, velocity: ArrayLike,
    effort: ArrayLike, *, frame_id: str = "",
) -> bytes:
    """Encode a ``sensor_msgs/msg/JointState``.

    Parameters
    ----------
    stamp_ns : int
        Header stamp in nanoseconds.
    names : sequence of str
        Joint names.
    position, velocity, effort : array_like
        One value per joint each, or empty where not reported.
    frame_id : str, optional
        Header frame (empty by convention).

    Returns
    -------
    bytes
        The CDR message.
    """
    arrays = [_float64(position, "position"), _float64(velocity, "velocity"),
              _float64(effort, "effort")]
    writer = CdrWriter()
    write_joint_state(writer, stamp_ns, frame_id, names, arrays)
    return writer.getvalue()


def encode_float64_multi_array(
    data: ArrayLike, dims: Sequence[Dimension], data_offset: int = 0,
) -> bytes:
    """Encode a ``std_msgs/msg/Float64MultiArray``.

    Parameters
    ----------
    data : array_like
        Values, flattened in C order.
    dims : sequence of (str, int, int)
        Layout dimensions (label, size, stride), outermost first.
    data_offset : int, optional
        ``layout.data_offset``.

    Returns
    -------
    bytes
        The CDR message.
    """
    writer = CdrWriter()
    write_float64_multi_array(writer, _float64(data, "data"), dims, data_offset)
    return writer.getvalue()


def encode_clock(stamp_ns: int) -> bytes:
    """Encode a ``rosgraph_msgs/msg/Clock``.

    Parameters
    ----------
    stamp_ns : int
        Clock time in nanoseconds.

    Returns
    -------
    bytes
        The CDR message.
    """
    writer = CdrWriter()
    writer.time(stamp_ns)
    return writer.getvalue()


def encode_diagnostic_array(
    stamp_ns: int, statuses: Sequence[Mapping[str, object]], *, frame_id: str = "",
) -> bytes:
    """Encode a ``diagnostic_msgs/msg/DiagnosticArray``.

    Parameters
    ----------
    stamp_ns : int
        Header stamp in nanoseconds.
    statuses : sequence of mapping
        One ``DiagnosticStatus`` each, with keys ``level`` (int, 0 OK ... 3 STALE), ``name``
        (str) and optionally ``message``, ``hardware_id`` (str, default empty) and
        ``values`` (mapping str -> str, default empty).
    frame_id : str, optional
        Header frame.

    Returns
    -------
    bytes
        The CDR message.
    """
    writer = CdrWriter()
    writer.header(stamp_ns, frame_id)
    writer.uint32(len(statuses))
    for status in statuses:
        writer.octet(int(status["level"]))
        writer.string(str(status["name"]))
        writer.string(str(status.get("message", "")))
        writer.string(str(status.get("hardware_id", "")))
        values = status.get("values", {})
        writer.uint32(len(values))
        for key, value in values.items():
            writer.string(key)
            writer.string(value)
    return writer.getvalue()


