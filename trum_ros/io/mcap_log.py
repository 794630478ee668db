"""Writing and reading ROS 2 MCAP logs (rosbag2 ``ros2`` profile) without rclpy.

:class:`Ros2McapWriter` writes what the rosbag2 MCAP storage plugin of ROS 2 Jazzy writes,
so ``ros2 bag play``/``ros2 bag info``, Foxglove and the ``rosbags`` library read the logs:

* MCAP header profile ``ros2``, library ``trum_ros <version>``;
* one schema per message type, named ``pkg/msg/Type`` with encoding ``ros2msg`` and the
  complete definition of :func:`~trum_ros.io.ros2_messages.schema_text` as data;
* one channel per topic with message encoding ``cdr`` and the channel metadata
  ``offered_qos_profiles`` (the YAML list :func:`offered_qos_profiles`) and
  ``topic_type_hash`` (the RIHS01 hash);
* zstd- or lz4-compressed chunks with message indexes, chunk indexes, statistics and the
  summary (the ``mcap`` writer's defaults);
* on :meth:`~Ros2McapWriter.close`, the metadata record ``rosbag2`` whose
  ``serialized_metadata`` is the bag information rosbag2 writes (format version 9).

A chunk reaches the file as soon as it is full or :meth:`~Ros2McapWriter.flush` is called,
so a log whose writer never closed it (the process was killed) stays readable up to its last
complete chunk; :func:`open_log` reads such a log by scanning it, and
:func:`trum_ros.io.recover.recover` rewrites it as a finished, indexed log.
"""

from __future__ import annotations

import io
import json
import os
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from mcap_ros2.decoder import DecoderFactory

from trum_ros import __version__
from trum_ros.io.ros2_messages import TYPE_HASHES, full_name, schema_text

PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
LIBRARY = f"trum_ros {__version__}"
ROS_DISTRO = "jazzy"
BAG_INFO_VERSION = 9
"""rosbag2 metadata format version of ROS 2 Jazzy (QoS policies as strings)."""

MAGIC = b"\x89MCAP0\r\n"
"""The bytes an MCAP file starts and ends with."""
_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}
_RELIABILITY = ("reliable", "best_effort")
_DURABILITY = ("volatile", "transient_local")
# RMW_DURATION_INFINITE, the deadline/lifespan/lease an rmw reports for an unset policy.
_INFINITE = "\n    sec: 9223372036\n    nsec: 854775807"

PathLike = str | os.PathLike[str]


def offered_qos_profiles(
    depth: int = 10, reliability: str = "reliable", durability: str = "volatile",
) -> str:
    """Return one publisher's offered QoS as rosbag2 Jazzy serialises it.

    Parameters
    ----------
    depth : int, optional
        History depth (``keep_last``).
    reliability : {'reliable', 'best_effort'}, optional
        Reliability policy.
    durability : {'volatile', 'transient_local'}, optional
        Durability policy.

    Returns
    -------
    str
        A YAML list with one mapping (history, depth, reliability, durability, deadline,
        lifespan, liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions),
        laid out as yaml-cpp dumps it.
    """
    if reliability not in _RELIABILITY:
        raise ValueError(f"reliability must be one of {_RELIABILITY}, got {reliability!r}")
    if durability not in _DURABILITY:
        raise ValueError(f"durability must be one of {_DURABILITY}, got {durability!r}")
    if int(depth) < 1:
        raise ValueError(f"depth must be positive, got {depth}")
    return (
        "- history: keep_last\n"
        f"  depth: {int(depth)}\n"
        f"  reliability: {reliability}\n"
        f"  durability: {durability}\n"
        f"  deadline:{_INFINITE}\n"
        f"  lifespan:{_INFINITE}\n"
        "  liveliness: automatic\n"
        f"  liveliness_lease_duration:{_INFINITE}\n"
        "  avoid_ros_namespace_conventions: false"
    )


def _check_str_mapping(data: Mapping[str, str], what: str) -> dict[str, str]:
    for key, value in data.items():
        if not isinstance(key, str) or not isinstance(value, str):
            raise TypeError(f"{what} must map str to str, got {key!r}: {value!r}")
    return dict(data)


#: chunk size of the live recorders (the sim's and ``record``): the writer keeps one chunk
#: index (≈ 0.6 kB) per chunk in memory until it closes the log, and at 1 MiB the sim's
#: waveform topic filled a chunk ≈ 12 times a second, 2.5 % more resident memory in 10 minutes;
#: at 8 MiB the one-second flush ends most chunks (a chunk per wall second).
LIVE_CHUNK_BYTES = 8 << 20


class Ros2McapWriter:
    """Writer of a rosbag2-compatible MCAP log.

    Parameters
    ----------
    path : str or os.PathLike
        File to create (conventionally ``*.mcap``); an existing file is replaced.
    chunk_size : int, optional
        Uncompressed chunk size in bytes at which a chunk is compressed and written.
    compression : {'zstd', 'lz4', 'none'}, optional
        Chunk compression.

    Examples
    --------
    >>> with Ros2McapWriter("run.mcap") as log:  # doctest: +SKIP
    ...     clock = log.add_channel("/clock", "rosgraph_msgs/msg/Clock")
    ...     log.write(clock, 1_000, encode_clock(1_000))
    """

    def __init__(
        self, path: PathLike, *, chunk_size: int = 1 << 20, compression: str = "zstd",
    ) -> None:
        if compression not in _COMPRESSION:
            raise ValueError(f"compression must be one of {tuple(_COMPRESSION)}")
        self._path = os.fspath(path)
        self._file = open(self._path, "wb")
        self._writer = Writer(
            self._file, chunk_size=chunk_size, compression=_COMPRESSION[compression])
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, tuple[int, str, str]] = {}
        self._counts: dict[int, int] = {}
        self._start_ns = 2**64 - 1
        self._end_ns = 0
        self._closed = False

    def __enter__(self) -> Ros2McapWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def add_channel(
        self, topic: str, msgtype: str, qos_depth: int = 10, reliability: str = "reliable",
        *, durability: str = "volatile", schema: str | None = None, type_hash: str | None = None,
        offered_qos: str | None = None,
    ) -> int:
        """Register a topic; its type's schema is registered on first use.

        Parameters
        ----------
        topic : str
            Absolute topic name.
        msgtype : str
            ``pkg/msg/Type`` (or ``pkg/Type``) with an embedded definition.
        qos_depth : int, optional
            Offered history depth.
        reliability : {'reliable', 'best_effort'}, optional
            Offered reliability.
        durability : {'volatile', 'transient_local'}, optional
            Offered durability.
        schema : str, optional
            The type's complete ``ros2msg`` definition, for a type without an embedded one
            (as :func:`~trum_ros.io.ros2_messages.schema_text` lays it out).
        type_hash : str, optional
            Its ``RIHS01_...`` type hash (with ``schema``).
        offered_qos : str, optional
            The ``offered_qos_profiles`` text as another log holds it, in place of the one
            made of ``qos_depth``, ``reliability`` and ``durability``.

        Returns
        -------
        int
            Channel id for :meth:`write`.
        """
        if topic in self._topics:
            raise ValueError(f"topic {topic!r} is already registered")
        msgtype = full_name(msgtype)
        qos = offered_qos_profiles(qos_depth, reliability, durability) if offered_qos is None else offered_qos
        type_hash = TYPE_HASHES[msgtype] if schema is None else (type_hash or "")
        if msgtype not in self._schemas:
            self._schemas[msgtype] = self._writer.register_schema(
                msgtype, SCHEMA_ENCODING, (schema_text(msgtype) if schema is None else schema).encode())
        channel_id = self._writer.register_channel(
            topic, MESSAGE_ENCODING, self._schemas[msgtype],
            {"offered_qos_profiles": qos, "topic_type_hash": type_hash})
        self._topics[topic] = (channel_id, msgtype, qos, type_hash)
        self._counts[channel_id] = 0
        return channel_id

    def write(
        self, channel_id: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None,
    ) -> None:
        """Append one serialised message.

        Parameters
        ----------
        channel_id : int
            Id returned by :meth:`add_channel`.
        log_time_ns : int
            Receive (log) time in nanoseconds, >= 0.
        data : bytes
            CDR message, encapsulation header included.
        publish_time_ns : int, optional
            Publish time in nanoseconds; defaults to the log time.
        """
        try:
            self._counts[channel_id] += 1
        except KeyError:
            raise ValueError(f"unknown channel id {channel_id}") from None
        self._writer.add_message(
            channel_id, log_time_ns, data,
            log_time_ns if publish_time_ns is None else publish_time_ns)
        if log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        if log_time_ns > self._end_ns:
            self._end_ns = log_time_ns

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """Write a metadata record (indexed in the summary).

        Parameters
        ----------
        name : str
            Record name.
        data : mapping of str to str
            Its entries.
        """
        self._writer.add_metadata(name, _check_str_mapping(data, "metadata"))

    def flush(self) -> None:
        """Finish the chunk in progress and hand the file's data to the operating system.

        Between two flushes a chunk stays in memory until it fills (``chunk_size``); it is
        all a killed process loses.
        """
        self._writer.flush()

    def close(self) -> None:
        """Write the ``rosbag2`` metadata, the indexes and the summary; close the file.

        Calling it again does nothing.
        """
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.add_metadata("rosbag2", {"serialized_metadata": self._bag_info()})
            self._writer.finish()
        finally:
            self._file.close()

    def _bag_info(self) -> str:
        """The rosbag2 ``BagMetadata`` YAML (JSON-quoted scalars are valid YAML)."""
        count = sum(self._counts.values())
        start = self._start_ns if count else 0
        duration = self._end_ns - start if count else 0
        name = json.dumps(os.path.basename(self._path))
        lines = [
            f"version: {BAG_INFO_VERSION}",
            "storage_identifier: mcap",
            f"duration:\n  nanoseconds: {duration}",
            f"starting_time:\n  nanoseconds_since_epoch: {start}",
            f"message_count: {count}",
            "topics_with_message_count:" + ("" if self._topics else " []"),
        ]
        for topic, (channel_id, msgtype, qos, type_hash) in self._topics.items():
            lines += [
                f"  - topic_metadata:\n      name: {json.dumps(topic)}",
                f"      type: {msgtype}",
                f"      serialization_format: {MESSAGE_ENCODING}",
                f"      offered_qos_profiles: {json.dumps(qos)}",
                f"      type_description_hash: {type_hash}",
                f"    message_count: {self._counts[channel_id]}",
            ]
        lines += [
            'compression_format: ""',
            'compression_mode: ""',
            f"relative_file_paths:\n  - {name}",
            f"files:\n  - path: {name}",
            f"    starting_time:\n      nanoseconds_since_epoch: {start}",
            f"    duration:\n      nanoseconds: {duration}",
            f"    message_count: {count}",
            "custom_data: {}",
            f"ros_distro: {ROS_DISTRO}",
        ]
        return "\n".join(lines)


class Prefix(io.RawIOBase):
    """Read-only view of the first ``end`` bytes of a binary file."""

    def __init__(self, raw: io.BufferedReader, end: int) -> None:
        super().__init__()
        self._raw = raw
        self._end = end

    def readable(self) -> bool:
        return True

    def readinto(self, buffer: Any) -> int:
        size = max(0, min(len(buffer), self._end - self._raw.tell()))
        data = self._raw.read(size)
        buffer[:len(data)] = data
        return len(data)


def is_finished(stream: io.BufferedReader) -> bool:
    """Whether the file ends with the MCAP magic, i.e. its writer finished it."""
    size = stream.seek(0, io.SEEK_END)
    if size < 2 * len(MAGIC):
        return False
    stream.seek(size - len(MAGIC))
    return stream.read(len(MAGIC)) == MAGIC


def complete_length(stream: io.BufferedReader) -> int:
    """Length of the prefix made of the magic and complete top-level records."""
    size = stream.seek(0, io.SEEK_END)
    end = len(MAGIC)
    while end + 9 <= size:
        stream.seek(end + 1)
        record_end = end + 9 + int.from_bytes(stream.read(8), "little")
        if record_end > size:
            break
        end = record_end
    return end


class LogReader:
    """Reader of an MCAP log, finished or cut short.

    A finished log is read through its summary and indexes; a log without a summary (its
    writer was killed) is scanned up to its last complete record. Messages are decoded with
    ``mcap_ros2``'s dynamic decoder from the schemas stored in the file.

    Parameters
    ----------
    path : str or os.PathLike
        MCAP file.
    """

    def __init__(self, path: PathLike) -> None:
        self._path = os.fspath(path)
        self._decoders = DecoderFactory()
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._counts: dict[int, int] = {}
        self._metadata: dict[str, dict[str, str]] = {}
        with open(self._path, "rb") as stream:
            self._indexed = is_finished(stream) and self._read_summary(stream)
        if not self._indexed:
            self._scan()

    @property
    def indexed(self) -> bool:
        """Whether the log was read through its summary (False: it was scanned)."""
        return self._indexed

    def _read_summary(self, stream: io.BufferedReader) -> bool:
        stream.seek(0)
        reader = make_reader(stream)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            return False
        self._schemas = dict(summary.schemas)
        self._channels = dict(summary.channels)
        self._counts = dict(summary.statistics.channel_message_counts)
        for record in reader.iter_metadata():
            self._metadata.setdefault(record.name, {}).update(record.metadata)
        return True

    def _records(self) -> Iterator[Any]:
        with open(self._path, "rb") as stream:
            source = stream if self._indexed else Prefix(stream, complete_length(stream))
            stream.seek(0)
            try:
                yield from StreamReader(source).records
            except EndOfFile:
                return

    def _scan(self) -> None:
        for record in self._records():
            if isinstance(record, Message):
                self._counts[record.channel_id] = self._counts.get(record.channel_id, 0) + 1
            elif isinstance(record, Schema):
                self._schemas[record.id] = record
            elif isinstance(record, Channel):
                self._channels[record.id] = record
            elif isinstance(record, Metadata):
                self._metadata.setdefault(record.name, {}).update(record.metadata)

    def topics(self) -> dict[str, str]:
        """Return the message type of every topic.

        Returns
        -------
        dict of str to str
            Topic name -> ``pkg/msg/Type`` (empty where a channel has no schema).
        """
        return {channel.topic: self._msgtype(channel) for channel in self._channels.values()}

    def _msgtype(self, channel: Channel) -> str:
        schema = self._schemas.get(channel.schema_id)
        return schema.name if schema is not None else ""

    def channel_metadata(self, topic: str) -> dict[str, str]:
        """Return a topic's channel metadata (``offered_qos_profiles``, ...; empty if unknown)."""
        for channel in self._channels.values():
            if channel.topic == topic:
                return dict(channel.metadata)
        return {}

    def count(self, topic: str) -> int:
        """Return the number of messages on a topic (0 for an unknown topic)."""
        return sum(self._counts.get(channel.id, 0)
                   for channel in self._channels.values() if channel.topic == topic)

    def metadata(self) -> dict[str, dict[str, str]]:
        """Return the metadata records, by name (entries of same-named records merged)."""
        return {name: dict(entries) for name, entries in self._metadata.items()}

    def raw_messages(
        self, topics: Iterable[str] | None = None, *, log_time_order: bool = True,
    ) -> Iterator[tuple[str, int, bytes]]:
        """Yield the serialised messages.

        Parameters
        ----------
        topics : iterable of str, optional
            Topics to read; all when None.
        log_time_order : bool, optional
            Order by log time (indexed logs only); otherwise, and for scanned logs, file order.

        Yields
        ------
        tuple of (str, int, bytes)
            Topic, log time in nanoseconds and CDR data.
        """
        for channel, message in self._iter(topics, log_time_order):
            yield channel.topic, message.log_time, message.data

    def messages(
        self, topics: Iterable[str] | None = None, *, log_time_order: bool = True,
    ) -> Iterator[tuple[str, int, Any]]:
        """Yield the decoded messages.

        Parameters
        ----------
        topics : iterable of str, optional
            Topics to read; all when None.
        log_time_order : bool, optional
            As for :meth:`raw_messages`.

        Yields
        ------
        tuple of (str, int, object)
            Topic, log time in nanoseconds and the message (attributes named as its fields).
        """
        decoders: dict[int, Any] = {}
        for channel, message in self._iter(topics, log_time_order):
            decoder = decoders.get(channel.id)
            if decoder is None:
                decoder = self._decoders.decoder_for(
                    channel.message_encoding, self._schemas.get(channel.schema_id))
                if decoder is None:
                    raise ValueError(f"cannot decode topic {channel.topic!r}")
                decoders[channel.id] = decoder
            yield channel.topic, message.log_time, decoder(message.data)

    def _iter(
        self, topics: Iterable[str] | None, log_time_order: bool,
    ) -> Iterator[tuple[Channel, Message]]:
        wanted = None if topics is None else set(topics)
        if self._indexed:
            with open(self._path, "rb") as stream:
                for _, channel, message in make_reader(stream).iter_messages(
                        wanted, log_time_order=log_time_order):
                    yield channel, message
            return
        for record in self._records():
            if isinstance(record, Message):
                channel = self._channels[record.channel_id]
                if wanted is None or channel.topic in wanted:
                    yield channel, record


def open_log(path: PathLike) -> LogReader:
    """Open an MCAP log for reading.

    Parameters
    ----------
    path : str or os.PathLike
        MCAP file, finished or cut short.

    Returns
    -------
    LogReader
        Its reader.
    """
    return LogReader(path)
