"""ROS 2 message definitions and hand-written CDR encoders, without rclpy.

The MCAP logs of :mod:`trum_ros.io` follow the rosbag2 ``ros2`` profile, so this module
carries what rosbag2 takes from an installed ROS 2 (Jazzy): the exact ``.msg`` texts of the
message types the package logs (:data:`MSG_DEFINITIONS`), their type-description hashes
(:data:`TYPE_HASHES`) and :func:`schema_text`, which concatenates a definition with its
dependencies exactly as rosbag2's ``LocalMessageDefinitionSource`` does.

Messages are serialised as XCDR1 little endian (``CDR_LE``): the 4-byte encapsulation
header ``00 01 00 00``, then the fields in declaration order, each primitive aligned to its
own size counted from the end of that header; a string is a ``uint32`` length including the
terminating NUL, the bytes and the NUL; a sequence is a ``uint32`` element count followed by
the elements (an empty sequence adds no alignment padding); nothing pads the end.

Two ways of encoding are offered:

* ``encode_*`` functions build one message from plain Python values.
* :class:`CdrTemplate` handles messages whose layout is fixed (same frame id, joint names or
  array sizes): the constant bytes are built once and only the stamp and the ``float64``
  fields change, so :meth:`CdrTemplate.encode_many` builds thousands of messages in a few
  numpy operations and :meth:`CdrTemplate.decode_many` reads them back the same way.
"""

from __future__ import annotations

import re
import struct
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import ArrayLike

ENCAPSULATION = b"\x00\x01\x00\x00"
"""XCDR1 little-endian encapsulation header (representation id ``CDR_LE``, options 0)."""

_NS_PER_S = 1_000_000_000
_TIME = struct.Struct("<iI")
_UINT32 = struct.Struct("<I")
_SEPARATOR = "=" * 80

# rosbag2's MSG_FIELD_TYPE_REGEX and PRIMITIVE_TYPES (local_message_definition_source.cpp).
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string"})

MSG_DEFINITIONS: dict[str, str] = {
    "builtin_interfaces/msg/Time": (
        "# This message communicates ROS Time defined here:\n"
        "# https://design.ros2.org/articles/clock_and_time.html\n"
        "\n"
        "# The seconds component, valid over all int32 values.\n"
        "int32 sec\n"
        "\n"
        "# The nanoseconds component, valid in the range [0, 1e9), to be added to the "
        "seconds component. \n"
        "# e.g.\n"
        "# The time -1.7 seconds is represented as {sec: -2, nanosec: 3e8}\n"
        "# The time 1.7 seconds is represented as {sec: 1, nanosec: 7e8}\n"
        "uint32 nanosec\n"
    ),
    "std_msgs/msg/Header": (
        "# Standard metadata for higher-level stamped data types.\n"
        "# This is generally used to communicate timestamped data\n"
        "# in a particular coordinate frame.\n"
        "\n"
        "# Two-integer timestamp that is expressed as seconds and nanoseconds.\n"
        "builtin_interfaces/Time stamp\n"
        "\n"
        "# Transform frame with which this data is associated.\n"
        "string frame_id\n"
    ),
    "std_msgs/msg/MultiArrayDimension": (
        "# This was originally provided as an example message.\n"
        "# It is deprecated as of Foxy\n"
        "# It is recommended to create your own semantically meaningful message.\n"
        "# However if you would like to continue using this please use the equivalent "
        "in example_msgs.\n"
        "\n"
        "string label   # label of given dimension\n"
        "uint32 size    # size of given dimension (in type units)\n"
        "uint32 stride  # stride of given dimension\n"
    ),
    "std_msgs/msg/MultiArrayLayout": (
        "# This was originally provided as an example message.\n"
        "# It is deprecated as of Foxy\n"
        "# It is recommended to create your own semantically meaningful message.\n"
        "# However if you would like to continue using this please use the equivalent "
        "in example_msgs.\n"
        "\n"
        "# The multiarray declares a generic multi-dimensional array of a\n"
        "# particular data type.  Dimensions are ordered from outer most\n"
        "# to inner most.\n"
        "#\n"
        "# Accessors should ALWAYS be written in terms of dimension stride\n"
        "# and specified outer-most dimension first.\n"
        "#\n"
        "# multiarray(i,j,k) = data[data_offset + dim_stride[1]*i + dim_stride[2]*j + k]\n"
        "#\n"
        "# A standard, 3-channel 640x480 image with interleaved color channels\n"
        "# would be specified as:\n"
        "#\n"
        "# dim[0].label  = \"height\"\n"
        "# dim[0].size   = 480\n"
        "# dim[0].stride = 3*640*480 = 921600  (note dim[0] stride is just size of image)\n"
        "# dim[1].label  = \"width\"\n"
        "# dim[1].size   = 640\n"
        "# dim[1].stride = 3*640 = 1920\n"
        "# dim[2].label  = \"channel\"\n"
        "# dim[2].size   = 3\n"
        "# dim[2].stride = 3\n"
        "#\n"
        "# multiarray(i,j,k) refers to the ith row, jth column, and kth channel.\n"
        "\n"
        "MultiArrayDimension[] dim # Array of dimension properties\n"
        "uint32 data_offset        # padding bytes at front of data\n"
    ),
    "std_msgs/msg/Float64MultiArray": (
        "# This was originally provided as an example message.\n"
        "# It is deprecated as of Foxy\n"
        "# It is recommended to create your own semantically meaningful message.\n"
        "# However if you would like to continue using this please use the equivalent "
        "in example_msgs.\n"
        "\n"
        "# Please look at the MultiArrayLayout message definition for\n"
        "# documentation on all multiarrays.\n"
        "\n"
        "MultiArrayLayout  layout        # specification of data layout\n"
        "float64[]         data          # array of data\n"
    ),
    "geometry_msgs/msg/Point": (
        "# This contains the position of a point in free space\n"
        "float64 x\n"
        "float64 y\n"
        "float64 z\n"
    ),
    "geometry_msgs/msg/Quaternion": (
        "# This represents an orientation in free space in quaternion form.\n"
        "\n"
        "float64 x 0\n"
        "float64 y 0\n"
        "float64 z 0\n"
        "float64 w 1\n"
    ),
    "geometry_msgs/msg/Pose": (
        "# A representation of pose in free space, composed of position and orientation.\n"
        "\n"
        "Point position\n"
        "Quaternion orientation\n"
    ),
    "geometry_msgs/msg/PoseStamped": (
        "# A Pose with reference coordinate frame and timestamp\n"
        "\n"
        "std_msgs/Header header\n"
        "Pose pose\n"
    ),
    "geometry_msgs/msg/Vector3": (
        "# This represents a vector in free space.\n"
        "\n"
        "# This is semantically different than a point.\n"
        "# A vector is always anchored at the origin.\n"
        "# When a transform is applied to a vector, only the rotational component is applied.\n"
        "\n"
        "float64 x\n"
        "float64 y\n"
        "float64 z\n"
    ),
    "geometry_msgs/msg/Twist": (
        "# This expresses velocity in free space broken into its linear and angular parts.\n"
        "\n"
        "Vector3  linear\n"
        "Vector3  angular\n"
    ),
    "geometry_msgs/msg/TwistStamped": (
        "# A twist with reference coordinate frame and timestamp\n"
        "\n"
        "std_msgs/Header header\n"
        "Twist twist\n"
    ),
    "geometry_msgs/msg/PointStamped": (
        "# This represents a Point with reference coordinate frame and timestamp\n"
        "\n"
        "std_msgs/Header header\n"
        "Point point\n"
    ),
    "geometry_msgs/msg/Vector3Stamped": (
        "# This represents a Vector3 with reference coordinate frame and timestamp\n"
        "\n"
        "# Note that this follows vector semantics with it always anchored at the origin,\n"
        "# so the rotational elements of a transform are the only parts applied when "
        "transforming.\n"
        "\n"
        "std_msgs/Header header\n"
        "Vector3 vector\n"
    ),
    "geometry_msgs/msg/Wrench": (
        "# This represents force in free space, separated into its linear and angular parts.\n"
        "\n"
        "Vector3  force\n"
        "Vector3  torque\n"
    ),
    "geometry_msgs/msg/WrenchStamped": (
        "# A wrench with reference coordinate frame and timestamp\n"
        "\n"
        "std_msgs/Header header\n"
        "Wrench wrench\n"
    ),
    "sensor_msgs/msg/JointState": (
        "# This is a message that holds data to describe the state of a set of torque "
        "controlled joints.\n"
        "#\n"
        "# The state of each joint (revolute or prismatic) is defined by:\n"
        "#  * the position of the joint (rad or m),\n"
        "#  * the velocity of the joint (rad/s or m/s) and\n"
        "#  * the effort that is applied in the joint (Nm or N).\n"
        "#\n"
        "# Each joint is uniquely identified by its name\n"
        "# The header specifies the time at which the joint states were recorded. All "
        "the joint states\n"
        "# in one message have to be recorded at the same time.\n"
        "#\n"
        "# This message consists of a multiple arrays, one for each part of the joint state.\n"
        "# The goal is to make each of the fields optional. When e.g. your joints have no\n"
        "# effort associated with them, you can leave the effort array empty.\n"
        "#\n"
        "# All arrays in this message should have the same size, or be empty.\n"
        "# This is the only way to uniquely associate the joint name with the correct\n"
        "# states.\n"
        "\n"
        "std_msgs/Header header\n"
        "\n"
        "string[] name\n"
        "float64[] position\n"
        "float64[] velocity\n"
        "float64[] effort\n"
    ),
    "diagnostic_msgs/msg/KeyValue": (
        "# What to label this value when viewing.\n"
        "string key\n"
        "# A value to track over time.\n"
        "string value\n"
    ),
    "diagnostic_msgs/msg/DiagnosticStatus": (
        "# This message holds the status of an individual component of the robot.\n"
        "\n"
        "# Possible levels of operations.\n"
        "byte OK=0\n"
        "byte WARN=1\n"
        "byte ERROR=2\n"
        "byte STALE=3\n"
        "\n"
        "# Level of operation enumerated above.\n"
        "byte level\n"
        "# A description of the test/component reporting.\n"
        "string name\n"
        "# A description of the status.\n"
        "string message\n"
        "# A hardware unique string.\n"
        "string hardware_id\n"
        "# An array of values associated with the status.\n"
        "KeyValue[] values\n"
        "\n"
    ),
    "diagnostic_msgs/msg/DiagnosticArray": (
        "# This message is used to send diagnostic information about the state of the robot.\n"
        "std_msgs/Header header # for timestamp\n"
        "DiagnosticStatus[] status # an array of components being reported on\n"
    ),
    "rosgraph_msgs/msg/Clock": (
        "# This message communicates the current time.\n"
        "#\n"
        "# For more information, see https://design.ros2.org/articles/clock_and_time.html.\n"
        "builtin_interfaces/Time clock\n"
    ),
}
"""Exact ``.msg`` texts (ROS 2 Jazzy), by ``pkg/msg/Type``; rosbag2 stores them verbatim."""

TYPE_HASHES: dict[str, str] = {
    "builtin_interfaces/msg/Time":
        "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
    "std_msgs/msg/Header":
        "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01",
    "std_msgs/msg/MultiArrayDimension":
        "RIHS01_5e773a60a4c7fc8a54985f307c7837aa2994252a126c301957a24e31282c9cbe",
    "std_msgs/msg/MultiArrayLayout":
        "RIHS01_4c66e6f78e740ac103a94cf63259f968e48c617e7699e829b63c21a5cb50dac6",
    "std_msgs/msg/Float64MultiArray":
        "RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f",
    "geometry_msgs/msg/Point":
        "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881",
    "geometry_msgs/msg/Quaternion":
        "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684",
    "geometry_msgs/msg/Pose":
        "RIHS01_d501954e9476cea2996984e812054b68026ae0bfae789d9a10b23daf35cc90fa",
    "geometry_msgs/msg/PoseStamped":
        "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8",
    "geometry_msgs/msg/Vector3":
        "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d",
    "geometry_msgs/msg/Twist":
        "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a",
    "geometry_msgs/msg/TwistStamped":
        "RIHS01_5f0fcd4f81d5d06ad9b4c4c63e3ea51b82d6ae4d0558f1d475229b1121db6f64",
    "geometry_msgs/msg/PointStamped":
        "RIHS01_4c0296af86e01e562e9e0405d138a01537247580076c58ea38d7923ac1045897",
    "geometry_msgs/msg/Vector3Stamped":
        "RIHS01_d4829622288cbb443886e7ea94ea5671a3b1be6bab4ad04224432a65f7d7887a",
    "geometry_msgs/msg/Wrench":
        "RIHS01_018e8519d57c16adbe97c9fe1460ef21fec7e31bc541de3d653a35895677ce52",
    "geometry_msgs/msg/WrenchStamped":
        "RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77",
    "sensor_msgs/msg/JointState":
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
    "diagnostic_msgs/msg/KeyValue":
        "RIHS01_d68081eaa540288c5440753baecef0c4e16e81a5f78ad68902ded5100413bb42",
    "diagnostic_msgs/msg/DiagnosticStatus":
        "RIHS01_b0e3e692ea2d54a8af2f4ef1930e81556a2db55216b771f8a7d2724ed47bf0e4",
    "diagnostic_msgs/msg/DiagnosticArray":
        "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
    "rosgraph_msgs/msg/Clock":
        "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
}
"""RIHS01 type-description hashes (ROS 2 Jazzy), by ``pkg/msg/Type``."""

STAMPED_FLOAT64_COUNTS: dict[str, int] = {
    "geometry_msgs/msg/PoseStamped": 7,
    "geometry_msgs/msg/TwistStamped": 6,
    "geometry_msgs/msg/PointStamped": 3,
    "geometry_msgs/msg/Vector3Stamped": 3,
    "geometry_msgs/msg/WrenchStamped": 6,
}
"""Message types made of a ``std_msgs/Header`` and a fixed number of ``float64`` values."""

JOINT_STATE = "sensor_msgs/msg/JointState"
FLOAT64_MULTI_ARRAY = "std_msgs/msg/Float64MultiArray"

Dimension = tuple[str, int, int]
"""One ``std_msgs/MultiArrayDimension``: (label, size, stride)."""


def full_name(msgtype: str) -> str:
    """Return the ``pkg/msg/Type`` form of a message type name.

    Parameters
    ----------
    msgtype : str
        ``pkg/Type`` or ``pkg/msg/Type``.

    Returns
    -------
    str
        ``pkg/msg/Type``.

    Raises
    ------
    ValueError
        If the name has neither form.
    """
    parts = msgtype.split("/")
    if len(parts) == 2 and all(parts):
        return f"{parts[0]}/msg/{parts[1]}"
    if len(parts) == 3 and parts[1] == "msg" and parts[0] and parts[2]:
        return msgtype
    raise ValueError(f"not a ROS 2 message type name: {msgtype!r}")


def _definition(msgtype: str) -> str:
    try:
        return MSG_DEFINITIONS[full_name(msgtype)]
    except KeyError:
        raise KeyError(f"no embedded message definition for {msgtype!r}") from None


def _dependencies(msgtype: str) -> list[str]:
    """Non-primitive field types of a definition, as rosbag2 finds and orders them."""
    package = msgtype.split("/")[0]
    found = set()
    for name in _FIELD_TYPE.findall(_definition(msgtype)):
        if name not in _PRIMITIVES:
            found.add(name if "/" in name else f"{package}/{name}")
    return sorted(found)


@cache
def schema_text(msgtype: str) -> str:
    """Return the complete ``ros2msg`` definition of a message type, as rosbag2 stores it.

    The top-level ``.msg`` text comes first; every dependency not yet included follows,
    depth first in sorted order, after a newline, a line of 80 ``=`` and a line
    ``MSG: pkg/Type``.

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type`` or ``pkg/Type``; must be in :data:`MSG_DEFINITIONS`.

    Returns
    -------
    str
        The MCAP schema data (UTF-8 text).
    """
    seen: set[str] = set()

    def expand(name: str) -> str:
        text = _definition(name)
        for dependency in _dependencies(name):
            if dependency not in seen:
                seen.add(dependency)
                text += f"\n{_SEPARATOR}\nMSG: {dependency}\n" + expand(dependency)
        return text

    return expand(msgtype)


def _split_stamp(stamp_ns: int) -> tuple[int, int]:
    sec, nanosec = divmod(int(stamp_ns), _NS_PER_S)
    if not -(2**31) <= sec < 2**31:
        raise ValueError(f"stamp {stamp_ns} ns does not fit builtin_interfaces/Time")
    return sec, nanosec


def _float64(values: ArrayLike, name: str, count: int | None = None) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype="<f8").ravel()
    if count is not None and array.size != count:
        raise ValueError(f"{name} needs {count} values, got {array.size}")
    return array


class _CdrWriter:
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
        self._buffer += _TIME.pack(*_split_stamp(stamp_ns))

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

    def template(self, stamped: bool) -> CdrTemplate:
        return CdrTemplate(self.getvalue(), tuple(self.blocks), tuple(self.strings), stamped)


class _CdrReader:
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

    def template(self, stamped: bool) -> CdrTemplate:
        if self._pos != len(self._data):
            raise ValueError("CDR message has trailing bytes")
        return CdrTemplate(bytes(self._data), tuple(self.blocks), tuple(self.strings), stamped)


def _write_stamped(writer: _CdrWriter, stamp_ns: int, frame_id: str, values: np.ndarray) -> None:
    writer.header(stamp_ns, frame_id)
    writer.float64s(values)


def _write_joint_state(
    writer: _CdrWriter, stamp_ns: int, frame_id: str, names: Sequence[str],
    arrays: Sequence[np.ndarray],
) -> None:
    writer.header(stamp_ns, frame_id)
    writer.strings_seq(names)
    for array in arrays:
        writer.float64_seq(array)


def _write_float64_multi_array(
    writer: _CdrWriter, data: np.ndarray, dims: Sequence[Dimension], data_offset: int,
) -> None:
    writer.uint32(len(dims))
    for label, size, stride in dims:
        writer.string(label)
        writer.uint32(size)
        writer.uint32(stride)
    writer.uint32(data_offset)
    writer.float64_seq(data)


def _encode_stamped(stamp_ns: int, frame_id: str, *parts: tuple[str, ArrayLike, int]) -> bytes:
    writer = _CdrWriter()
    values = np.concatenate([_float64(value, name, count) for name, value, count in parts])
    _write_stamped(writer, stamp_ns, frame_id, values)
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
    writer = _CdrWriter()
    _write_joint_state(writer, stamp_ns, frame_id, names, arrays)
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
    writer = _CdrWriter()
    _write_float64_multi_array(writer, _float64(data, "data"), dims, data_offset)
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
    writer = _CdrWriter()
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
    writer = _CdrWriter()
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


@dataclass(frozen=True)
class CdrTemplate:
    """A CDR message layout in which only the stamp and the ``float64`` values vary.

    Attributes
    ----------
    data : bytes
        One complete message; its constant bytes are shared by every message encoded.
    blocks : tuple of (int, int)
        Byte offset and length (in values) of each run of ``float64`` values.
    strings : tuple of str
        The message's strings in order (frame id, joint names, dimension labels ...).
    stamped : bool
        Whether the message starts with a ``builtin_interfaces/Time`` (a header or a clock).
    """

    data: bytes
    blocks: tuple[tuple[int, int], ...]
    strings: tuple[str, ...]
    stamped: bool

    @property
    def width(self) -> int:
        """Number of ``float64`` values per message."""
        return sum(count for _, count in self.blocks)

    @classmethod
    def from_message(cls, msgtype: str, data: bytes) -> CdrTemplate:
        """Find the layout of one message.

        Parameters
        ----------
        msgtype : str
            A type of :data:`STAMPED_FLOAT64_COUNTS`, ``sensor_msgs/msg/JointState`` or
            ``std_msgs/msg/Float64MultiArray``.
        data : bytes
            The CDR message.

        Returns
        -------
        CdrTemplate
            Its layout.

        Raises
        ------
        ValueError
            If the message does not parse as that type or the type is not supported.
        """
        msgtype = full_name(msgtype)
        reader = _CdrReader(data)
        if msgtype in STAMPED_FLOAT64_COUNTS:
            reader.header()
            reader.float64s(STAMPED_FLOAT64_COUNTS[msgtype])
        elif msgtype == JOINT_STATE:
            reader.header()
            for _ in range(reader.uint32()):
                reader.string()
            for _ in range(3):
                reader.float64_seq()
        elif msgtype == FLOAT64_MULTI_ARRAY:
            for _ in range(reader.uint32()):
                reader.string()
                reader.skip(8, 4)
            reader.skip(4, 4)
            reader.float64_seq()
        else:
            raise ValueError(f"no template layout for {msgtype}")
        return reader.template(stamped=msgtype != FLOAT64_MULTI_ARRAY)

    def encode_many(self, values: ArrayLike, stamps_ns: ArrayLike | None = None) -> list[bytes]:
        """Encode one message per row of values.

        Parameters
        ----------
        values : array_like, shape (n, width)
            The ``float64`` values of each message, blocks concatenated in order.
        stamps_ns : array_like of int, shape (n,), optional
            Stamps in nanoseconds; required when :attr:`stamped`, ignored otherwise.

        Returns
        -------
        list of bytes
            The n messages.
        """
        values = np.asarray(values, dtype=np.float64)
        count = values.shape[0]
        if values.shape != (count, self.width):
            raise ValueError(f"values must have shape (n, {self.width}), got {values.shape}")
        if count == 1:
            return [self._encode_one(values[0], None if stamps_ns is None else int(np.asarray(stamps_ns)[0]))]
        rows = np.tile(np.frombuffer(self.data, np.uint8), (count, 1))
        if self.stamped:
            if stamps_ns is None:
                raise ValueError("a stamped template needs stamps_ns")
            _put_stamps(rows, np.asarray(stamps_ns, dtype=np.int64))
        column = 0
        for offset, size in self.blocks:
            rows[:, offset:offset + 8 * size].view("<f8")[:] = values[:, column:column + size]
            column += size
        flat = rows.tobytes()
        length = len(self.data)
        return [flat[start:start + length] for start in range(0, len(flat), length)]

    def _encode_one(self, values: np.ndarray, stamp_ns: int | None) -> bytes:
        """:meth:`encode_many` of one message, without its array set-up (the sim node
        publishes one message per topic and control period)."""
        message = bytearray(self.data)
        if self.stamped:
            if stamp_ns is None:
                raise ValueError("a stamped template needs stamps_ns")
            sec, nanosec = divmod(stamp_ns, _NS_PER_S)
            if not -(2**31) <= sec < 2**31:
                raise ValueError("stamps do not fit builtin_interfaces/Time")
            struct.pack_into("<iI", message, 4, sec, nanosec)
        column = 0
        for offset, size in self.blocks:
            message[offset:offset + 8 * size] = values[column:column + size].astype("<f8").tobytes()
            column += size
        return bytes(message)

    def decode_many(self, messages: Sequence[bytes]) -> np.ndarray:
        """Read the ``float64`` values of messages that share this layout.

        Parameters
        ----------
        messages : sequence of bytes
            CDR messages.

        Returns
        -------
        numpy.ndarray, shape (n, width)
            Their values, blocks concatenated in order.

        Raises
        ------
        ValueError
            If a message differs from the template anywhere but in the stamp and values.
        """
        length = len(self.data)
        if any(len(message) != length for message in messages):
            raise ValueError("messages differ in length from the template")
        rows = np.frombuffer(b"".join(messages), np.uint8).reshape(len(messages), length)
        fixed = np.ones(length, dtype=bool)
        if self.stamped:
            fixed[4:12] = False
        for offset, size in self.blocks:
            fixed[offset:offset + 8 * size] = False
        if not (rows[:, fixed] == np.frombuffer(self.data, np.uint8)[fixed]).all():
            raise ValueError("messages do not share the template's layout")
        columns = [rows[:, offset:offset + 8 * size].view("<f8") for offset, size in self.blocks]
        return np.concatenate(columns, axis=1) if columns else np.empty((len(messages), 0))


def _put_stamps(rows: np.ndarray, stamps_ns: np.ndarray) -> None:
    if stamps_ns.shape != rows.shape[:1]:
        raise ValueError(f"stamps_ns must have shape ({rows.shape[0]},), got {stamps_ns.shape}")
    sec, nanosec = np.divmod(stamps_ns, _NS_PER_S)
    if sec.size and (sec.min() < -(2**31) or sec.max() >= 2**31):
        raise ValueError("stamps do not fit builtin_interfaces/Time")
    rows[:, 4:8].view("<i4")[:, 0] = sec
    rows[:, 8:12].view("<u4")[:, 0] = nanosec


def stamped_template(msgtype: str, frame_id: str) -> CdrTemplate:
    """Return the template of a header-plus-``float64`` message type.

    Parameters
    ----------
    msgtype : str
        One of :data:`STAMPED_FLOAT64_COUNTS`.
    frame_id : str
        Header frame shared by all messages.

    Returns
    -------
    CdrTemplate
        Stamped template; values in field order (e.g. PoseStamped: x, y, z, qx, qy, qz, qw).
    """
    writer = _CdrWriter()
    _write_stamped(writer, 0, frame_id, np.zeros(STAMPED_FLOAT64_COUNTS[full_name(msgtype)]))
    return writer.template(stamped=True)


def joint_state_template(names: Sequence[str], *, frame_id: str = "") -> CdrTemplate:
    """Return the template of ``sensor_msgs/msg/JointState`` messages for fixed joints.

    Parameters
    ----------
    names : sequence of str
        Joint names; position, velocity and effort each carry one value per joint.
    frame_id : str, optional
        Header frame.

    Returns
    -------
    CdrTemplate
        Stamped template; values are all positions, then velocities, then efforts.
    """
    zeros = np.zeros(len(names))
    writer = _CdrWriter()
    _write_joint_state(writer, 0, frame_id, names, (zeros, zeros, zeros))
    return writer.template(stamped=True)


def float64_multi_array_template(
    size: int, dims: Sequence[Dimension], data_offset: int = 0,
) -> CdrTemplate:
    """Return the template of ``std_msgs/msg/Float64MultiArray`` messages of fixed layout.

    Parameters
    ----------
    size : int
        Number of data values per message.
    dims : sequence of (str, int, int)
        Layout dimensions (label, size, stride).
    data_offset : int, optional
        ``layout.data_offset``.

    Returns
    -------
    CdrTemplate
        Unstamped template.
    """
    writer = _CdrWriter()
    _write_float64_multi_array(writer, np.zeros(size), dims, data_offset)
    return writer.template(stamped=False)
