"""Batch CDR encoding of messages whose layout is fixed.

A :class:`CdrTemplate` holds a message whose frame id, joint names or array sizes do not
change: its constant bytes are built once and only the stamp and the ``float64`` fields
change, so :meth:`CdrTemplate.encode_many` builds thousands of messages in a few numpy
operations and :meth:`CdrTemplate.decode_many` reads them back the same way.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from trum_ros.io.ros2_messages.cdr import (
    NS_PER_S,
    CdrReader,
    CdrWriter,
    Dimension,
    split_stamp,
    write_float64_multi_array,
    write_joint_state,
    write_stamped,
)
from trum_ros.io.ros2_messages.schemas import (
    FLOAT64_MULTI_ARRAY,
    JOINT_STATE,
    STAMPED_FLOAT64_COUNTS,
    full_name,
)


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
            A type of :data:`~trum_ros.io.ros2_messages.schemas.STAMPED_FLOAT64_COUNTS`,
            ``sensor_msgs/msg/JointState`` or ``std_msgs/msg/Float64MultiArray``.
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
        reader = CdrReader(data)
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
        return cls(reader.finish(), tuple(reader.blocks), tuple(reader.strings),
                   stamped=msgtype != FLOAT64_MULTI_ARRAY)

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
            struct.pack_into("<iI", message, 4, *split_stamp(stamp_ns))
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
    sec, nanosec = np.divmod(stamps_ns, NS_PER_S)
    if sec.size and (sec.min() < -(2**31) or sec.max() >= 2**31):
        raise ValueError("stamps do not fit builtin_interfaces/Time")
    rows[:, 4:8].view("<i4")[:, 0] = sec
    rows[:, 8:12].view("<u4")[:, 0] = nanosec


def _from_writer(writer: CdrWriter, stamped: bool) -> CdrTemplate:
    return CdrTemplate(writer.getvalue(), tuple(writer.blocks), tuple(writer.strings), stamped)


def stamped_template(msgtype: str, frame_id: str) -> CdrTemplate:
    """Return the template of a header-plus-``float64`` message type.

    Parameters
    ----------
    msgtype : str
        One of :data:`~trum_ros.io.ros2_messages.schemas.STAMPED_FLOAT64_COUNTS`.
    frame_id : str
        Header frame shared by all messages.

    Returns
    -------
    CdrTemplate
        Stamped template; values in field order (e.g. PoseStamped: x, y, z, qx, qy, qz, qw).
    """
    writer = CdrWriter()
    write_stamped(writer, 0, frame_id, np.zeros(STAMPED_FLOAT64_COUNTS[full_name(msgtype)]))
    return _from_writer(writer, stamped=True)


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
    writer = CdrWriter()
    write_joint_state(writer, 0, frame_id, names, (zeros, zeros, zeros))
    return _from_writer(writer, stamped=True)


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
    writer = CdrWriter()
    write_float64_multi_array(writer, np.zeros(size), dims, data_offset)
    return _from_writer(writer, stamped=False)
