"""Recovery of an MCAP log whose writer was killed: a finished, indexed log again.

A killed writer leaves the magic, the header and the complete chunks, but no summary, no
indexes and no rosbag2 metadata record: the stream readers read it, ``rosbags`` and
``mcap.reader.make_reader`` do not. :func:`recover` reads every complete record with the
stream reader (up to the first incomplete or corrupt one) and writes the schemas, channels
(their QoS and type hashes as they were), metadata records and messages, in file order,
through :class:`~trum_ros.io.mcap_log.Ros2McapWriter`, which finishes the file with indexes,
summary and the ``rosbag2`` metadata. A finished log is rewritten too: the same records,
newly chunked (an identical-content rewrite).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from trum_ros.io.mcap_log import MAGIC, PathLike, Prefix, Ros2McapWriter, complete_length, is_finished

BAG_METADATA = "rosbag2"
"""The metadata record the writer makes anew (a recovered copy of the old one would be stale)."""


class NotMcapError(ValueError):
    """The file does not start with the MCAP magic."""


@dataclass(frozen=True)
class Recovered:
    """What :func:`recover` wrote.

    Attributes
    ----------
    path : Path
        The finished log.
    messages : int
        Messages in it.
    topics : int
        Topics (channels) in it.
    dropped_bytes : int
        Bytes of a cut-short input after its last complete record (an unfinished chunk).
    """

    path: Path
    messages: int
    topics: int
    dropped_bytes: int


def _records(path: Path, end: int) -> Iterator[Any]:
    """The records of the first ``end`` bytes, up to the first incomplete or corrupt one."""
    with open(path, "rb") as stream:
        try:
            yield from StreamReader(Prefix(stream, end)).records
        except (McapError, ValueError):  # (a struct or a decompression error, a bad CRC)
            return


def recover(path: PathLike, out: PathLike | None = None) -> Recovered:
    """Rewrite an MCAP log, finished or cut short, as a finished, indexed rosbag2 log.

    Parameters
    ----------
    path : str or os.PathLike
        The log.
    out : str or os.PathLike, optional
        Where to write (default: ``path`` itself, replaced once the new file is complete).

    Returns
    -------
    Recovered
        What was written.

    Raises
    ------
    NotMcapError
        ``path`` is not an MCAP file.
    OSError
        It cannot be read, or ``out`` cannot be written.
    """
    path = Path(path)
    target = Path(out) if out is not None else path
    with open(path, "rb") as stream:
        if stream.read(len(MAGIC)) != MAGIC:
            raise NotMcapError(f"{path} is not an MCAP file")
        finished = is_finished(stream)
        size = stream.seek(0, os.SEEK_END)
        end = complete_length(stream)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    for record in _records(path, end):  # first pass: every schema and channel, wherever they lie
        if isinstance(record, Schema):
            schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            channels.setdefault(record.id, record)
    temporary = target.with_name(target.name + ".recovering")
    messages = 0
    try:
        with Ros2McapWriter(temporary) as log:
            ids = {}
            for channel in channels.values():
                schema = schemas.get(channel.schema_id)
                if schema is None:  # not a ROS 2 channel: nothing to read it with
                    continue
                ids[channel.id] = log.add_channel(
                    channel.topic, schema.name, schema=schema.data.decode(),
                    type_hash=channel.metadata.get("topic_type_hash", ""),
                    offered_qos=channel.metadata.get("offered_qos_profiles", ""))
            for record in _records(path, end):
                if isinstance(record, Message) and record.channel_id in ids:
                    log.write(ids[record.channel_id], record.log_time, record.data, record.publish_time)
                    messages += 1
                elif isinstance(record, Metadata) and record.name != BAG_METADATA:
                    log.add_metadata(record.name, record.metadata)
        os.replace(temporary, target)
    finally:
        if temporary.exists():
            temporary.unlink()
    return Recovered(target, messages, len(ids), 0 if finished else size - end)
