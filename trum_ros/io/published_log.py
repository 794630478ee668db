"""What any rosbag2 MCAP log holds of a run, read into a partial record.

A log may hold any subset of: the topics of ``trum simulate``
(:mod:`trum_ros.io.trajectory_log`), the lossless ``{ns}/samples`` of the sim node
(:mod:`trum_ros.io.sample_log`), and the state topics as the sim node publishes them
(pose, twist, joint states, arm tip, the batched ``arm_tip/waveform``), written by
``trum simulate``, the sim node, the ``record`` node or ``ros2 bag record``.
:func:`read_log_record` reads what is there into a :class:`LogRecord`: one
:class:`Series` of columns per topic, on that topic's own times (header stamps where the
message has a header, else log times), named as :func:`~trum_ros.io.sample_log.sample_columns`
names a trajectory's columns (``position_m[0]``, ``theta_z_rad``, ...). Nothing is
interpolated; a topic that does not decode is left out with a note.

The waveform comes in two layouts, told apart by ``layout.data_offset``: 0 (``trum
simulate``: ``[x0, y0, z0, x1, ...]``, the sample period in the ``trum_ros`` metadata) and 3
(the sim node: ``[sec, nanosec, period_s, x0, y0, z0, ...]``).
"""

from __future__ import annotations

import struct
from functools import reduce
from dataclasses import dataclass

import numpy as np

from trum_ros.io.mcap_log import LogReader, PathLike, open_log
from trum_ros.io.ros2_messages import FLOAT64_MULTI_ARRAY, JOINT_STATE, CdrTemplate
from trum_ros.io.ros2_messages.cdr import CdrReader
from trum_ros.io.sample_log import SAMPLES_TOPIC, read_samples, rows_trajectory, sample_columns, trajectory_rows
from trum_ros.io.trajectory_log import (ARM_JOINT, METADATA_NAME, TOPICS, WAVEFORM_TOPIC, LoggedTopic,
                                       tilt_from_quaternion)
from trum_ros.model.trajectory import Trajectory

DRIVE_COMMAND_TOPIC = "cmd/drive"
#: Topics below a namespace that this reader understands: suffix -> type.
KNOWN_TOPICS = {**{topic.suffix: topic.msgtype for topic in TOPICS},
                WAVEFORM_TOPIC: FLOAT64_MULTI_ARRAY, SAMPLES_TOPIC: FLOAT64_MULTI_ARRAY}
#: Stamps below this (~11.6 days) are of a sim-time clock, kept as they are; larger ones are
#: of the wall clock, and the record's times are taken from a whole second before the first.
SIM_CLOCK_LIMIT_NS = 10**15
TIP_COLUMNS = ("arm_tip_vibration_m[0]", "arm_tip_vibration_m[1]", "arm_tip_vibration_m[2]")


class LogContentError(ValueError):
    """The log holds nothing this reader understands, or its namespace is ambiguous."""


@dataclass(frozen=True)
class Series:
    """Samples of one topic: times and named columns.

    Attributes
    ----------
    source : the topic they came from.
    t_s : (n,) sample times, sorted (header stamps, else log times).
    columns : column name -> (n,) values.
    """

    source: str
    t_s: np.ndarray
    columns: dict[str, np.ndarray]

    def __len__(self) -> int:
        return int(self.t_s.size)

    def window(self, start_s: float, stop_s: float) -> Series:
        """The samples with ``start_s <= t < stop_s``."""
        keep = (self.t_s >= start_s) & (self.t_s < stop_s)
        return Series(self.source, self.t_s[keep], {name: v[keep] for name, v in self.columns.items()})

    @property
    def sample_rate_Hz(self) -> float:
        """Mean sample rate (NaN below two samples)."""
        span = float(self.t_s[-1] - self.t_s[0]) if len(self) > 1 else 0.0
        return (len(self) - 1) / span if span > 0 else float("nan")


@dataclass(frozen=True)
class LogRecord:
    """What a log holds of a run.

    Attributes
    ----------
    path : the log file.
    namespace : the namespace its topics were read below.
    topics : every topic of the log -> its type.
    series : one per topic read, best first (the full-rate samples, then the topics of
        ``trum simulate``'s table order).
    waveform : the full-rate arm-tip vibration (columns :data:`TIP_COLUMNS`), or None.
    drive_commands_Hz : drive frequencies of the ``cmd/drive`` messages, in log order.
    notes : one line per topic that was there but could not be read, and why.
    time_origin_s : the stamp (s since the epoch) the series' times count from when the log
        is stamped by the wall clock; 0 for sim time.
    """

    path: str
    namespace: str
    topics: dict[str, str]
    series: tuple[Series, ...]
    waveform: Series | None
    drive_commands_Hz: np.ndarray
    notes: tuple[str, ...]
    time_origin_s: float = 0.0

    def source(self, column: str) -> Series | None:
        """The best series holding samples of ``column``, or None."""
        return next((s for s in self.series if column in s.columns and len(s)), None)

    def topic(self, suffix: str) -> str:
        """The full name of a topic below the namespace."""
        return topic_name(self.namespace, suffix)

    def trajectory(self) -> Trajectory | None:
        """Every trajectory field at the times all their sources share, or None when a field
        is missing (what :func:`~trum_ros.io.trajectory_log.read_trajectory` gives of a log of
        ``trum simulate``)."""
        names = [c for c in sample_columns() if c != "t_s"]
        sources = {c: self.source(c) for c in names}
        if any(s is None for s in sources.values()):
            return None
        used = list({id(s): s for s in sources.values()}.values())
        common = reduce(np.intersect1d, [s.t_s for s in used])
        rows = [common]
        for c in names:
            s = sources[c]
            rows.append(s.columns[c][np.searchsorted(s.t_s, common)])
        return rows_trajectory(np.column_stack(rows))


def topic_name(namespace: str, suffix: str) -> str:
    return f"{namespace.rstrip('/')}/{suffix}"


def trajectory_series(traj: Trajectory, source: str) -> Series:
    """Every column of a trajectory as a series."""
    rows = trajectory_rows(traj)
    names = sample_columns()
    return Series(source, rows[:, 0], {name: rows[:, k] for k, name in enumerate(names) if k})


def trajectory_column(traj: Trajectory, column: str) -> np.ndarray:
    """One column (``name`` or ``name[k]``) of a trajectory."""
    name, _, index = column.partition("[")
    values = getattr(traj, name)
    return values[:, int(index[:-1])] if index else values


def namespaces(topics: dict[str, str]) -> list[str]:
    """The namespaces below which a log holds a known topic of its type, sorted."""
    found = set()
    for topic, msgtype in topics.items():
        for suffix, known in KNOWN_TOPICS.items():
            if topic.endswith("/" + suffix) and msgtype == known:
                found.add(topic[:-len(suffix) - 1] or "/")
    return sorted(found)


def choose_namespace(topics: dict[str, str], namespace: str | None, path: PathLike) -> str:
    """``namespace`` when given; else ``/trum`` if the log has it, else the only namespace.

    Raises
    ------
    LogContentError
        No known topic in the log (or none below a given namespace), or several namespaces
        and none given.
    """
    found = namespaces(topics)
    if namespace is not None:
        if (namespace.rstrip("/") or "/") in found:
            return namespace
        where = f"; it has them below {', '.join(found)}" if found else ""
        raise LogContentError(f"{path} has no topic of the run below {namespace}{where}")
    if not found:
        listed = ", ".join(f"{t} ({m})" for t, m in sorted(topics.items())) or "no topics"
        known = ", ".join(f"NS/{s}" for s in KNOWN_TOPICS)
        raise LogContentError(f"{path} holds nothing to analyse: {listed}; analysable are {known}")
    if "/trum" in found:
        return "/trum"
    if len(found) > 1:
        raise LogContentError(f"{path} has the run's topics below several namespaces ({', '.join(found)}): "
                              "pick one with --namespace")
    return found[0]


def _header_stamps_ns(datas: list[bytes]) -> np.ndarray:
    """The header stamps (ns) of stamped CDR messages."""
    pairs = np.array([struct.unpack_from("<iI", data, 4) for data in datas], dtype=np.int64).reshape(-1, 2)
    return pairs[:, 0] * 1_000_000_000 + pairs[:, 1]


def _decode_runs(msgtype: str, datas: list[bytes]) -> list[tuple[int, int, CdrTemplate, np.ndarray]]:
    """Decode messages run by run of equal length: (begin, end, template, values) per run."""
    runs = []
    begin = 0
    while begin < len(datas):
        end = begin
        while end < len(datas) and len(datas[end]) == len(datas[begin]):
            end += 1
        template = CdrTemplate.from_message(msgtype, datas[begin])
        runs.append((begin, end, template, template.decode_many(datas[begin:end])))
        begin = end
    return runs


def _joint_sequences(data: bytes) -> tuple[list[str], list[int]]:
    """Joint names and the lengths of position, velocity and effort of a JointState."""
    reader = CdrReader(data)
    reader.header()
    for _ in range(reader.uint32()):
        reader.string()
    counts = []
    for _ in range(3):
        count = reader.uint32()
        counts.append(count)
        reader.float64s(count)
    return reader.strings[1:], counts


def _arm_joint(names: list[str]) -> int | None:
    """Index of the arm joint: ``trum_arm_joint``, a prefixed one, or the only joint."""
    for k, name in enumerate(names):
        if name == ARM_JOINT or name.endswith("/" + ARM_JOINT) or name.endswith("_" + ARM_JOINT):
            return k
    return 0 if len(names) == 1 else None


def _joint_values(datas: list[bytes]) -> np.ndarray:
    """(n, 3) position, velocity and effort of the arm joint (NaN where a message lacks one)."""
    out = np.full((len(datas), 3), np.nan)
    for begin, end, template, values in _decode_runs(JOINT_STATE, datas):
        names, counts = _joint_sequences(datas[begin])
        joint = _arm_joint(names)
        if joint is None:
            raise ValueError(f"no joint {ARM_JOINT} among {names}")
        column = 0
        for k, count in enumerate(counts):
            if count == len(names):
                out[begin:end, k] = values[:, column + joint]
            column += count
    return out


def _multi_array_offset(data: bytes) -> int:
    """``layout.data_offset`` of a Float64MultiArray."""
    reader = CdrReader(data)
    for _ in range(reader.uint32()):
        reader.string()
        reader.skip(8, 4)
    return reader.uint32()


def _topic_series(name: str, topic: LoggedTopic, stamps: np.ndarray, datas: list[bytes], origin_ns: int) -> Series:
    """The columns a ``trum simulate`` topic carries (its fields of the trajectory), at its
    header stamps (its log times for a type without header) less ``origin_ns``."""
    if topic.msgtype == JOINT_STATE:
        values = _joint_values(datas)
    else:
        runs = _decode_runs(topic.msgtype, datas)
        if any(v.shape[1] != topic.width for *_, v in runs):
            raise ValueError(f"messages do not carry {topic.width} values")
        values = np.concatenate([v for *_, v in runs])
    if topic.msgtype != FLOAT64_MULTI_ARRAY:
        stamps = _header_stamps_ns(datas)
    columns, at = {}, 0
    for field in topic.fields:
        if field.width == 1:
            columns[field.name if field.column is None else f"{field.name}[{field.column}]"] = values[:, at]
        else:
            columns.update({f"{field.name}[{k}]": values[:, at + k] for k in range(field.width)})
        at += field.width
    if "quaternion_xyzw[0]" in columns:
        tilt = tilt_from_quaternion(np.column_stack([columns[f"quaternion_xyzw[{k}]"] for k in range(4)]))
        columns.update({"tilt_rad[0]": tilt[:, 0], "tilt_rad[1]": tilt[:, 1]})
    # (a JointState may leave velocity or effort empty: such a column is dropped)
    order = np.argsort(stamps, kind="stable")
    keep = {k: v[order] for k, v in columns.items() if np.isfinite(v).any()}
    if not keep:
        raise ValueError("no message carries the values")
    finite = np.all(np.isfinite(np.column_stack(list(keep.values()))), axis=1)
    return Series(name, (stamps[order][finite] - origin_ns) * 1e-9, {k: v[finite] for k, v in keep.items()})


def _waveform_first_ns(block: np.ndarray) -> np.ndarray:
    """Stamps (ns) of the first samples of sim-node waveform messages ([sec, nanosec, ...])."""
    return block[:, 0].astype(np.int64) * 1_000_000_000 + block[:, 1].astype(np.int64)


def _waveform_series(name: str, stamps: np.ndarray, datas: list[bytes], period_s: float | None,
                     origin_ns: int) -> Series:
    """The full-rate arm-tip vibration of the waveform messages (either layout), at times
    less ``origin_ns``."""
    times, values = [], []
    for begin, end, _, block in _decode_runs(FLOAT64_MULTI_ARRAY, datas):
        offset = _multi_array_offset(datas[begin])
        if offset == 3:  # the sim node: [sec, nanosec, period, xyz ...]
            first = (_waveform_first_ns(block) - origin_ns) * 1e-9
            period = block[:, 2]
        elif offset == 0:
            if period_s is None:
                raise ValueError(f"its layout (data_offset 0) needs waveform_sample_period_s in the "
                                 f"{METADATA_NAME} metadata")
            first = (stamps[begin:end] - origin_ns) * 1e-9
            period = np.full(end - begin, period_s)
        else:
            raise ValueError(f"unknown layout (data_offset {offset})")
        xyz = block[:, offset:]
        if xyz.shape[1] % 3:
            raise ValueError("messages do not hold xyz triples")
        count = xyz.shape[1] // 3
        times.append((first[:, None] + np.arange(count)[None, :] * period[:, None]).ravel())
        values.append(xyz.reshape(-1, 3))
    t = np.concatenate(times)
    vib = np.concatenate(values)
    order = np.argsort(t, kind="stable")
    return Series(name, t[order], {c: vib[order, k] for k, c in enumerate(TIP_COLUMNS)})


def _time_origin_ns(raw: dict[str, tuple[np.ndarray, list[bytes]]], types: dict[str, str],
                    waveform_name: str) -> int:
    """0 for stamps of a sim-time clock; else the earliest first stamp of the topics, in whole
    seconds (float64 seconds since 1970 would round the waveform's sub-µs sample times)."""
    firsts = []
    for name, (stamps, datas) in raw.items():
        if not datas:
            continue
        if types[name] != FLOAT64_MULTI_ARRAY:
            firsts.append(int(_header_stamps_ns(datas[:1])[0]))
        elif name == waveform_name and _multi_array_offset(datas[0]) == 3:
            values = CdrTemplate.from_message(FLOAT64_MULTI_ARRAY, datas[0]).decode_many(datas[:1])
            firsts.append(int(_waveform_first_ns(values)[0]))
        else:
            firsts.append(int(stamps[0]))
    first = min(firsts, default=0)
    return 0 if first < SIM_CLOCK_LIMIT_NS else first - first % 1_000_000_000


def _raw(log: LogReader, names: list[str]) -> dict[str, tuple[np.ndarray, list[bytes]]]:
    """Log times (ns) and data of the messages of ``names``, in log-time order per topic."""
    raw: dict[str, tuple[list[int], list[bytes]]] = {name: ([], []) for name in names}
    for name, stamp, data in log.raw_messages(names, log_time_order=False):
        raw[name][0].append(stamp)
        raw[name][1].append(data)
    out = {}
    for name, (stamps, datas) in raw.items():
        times = np.asarray(stamps, dtype=np.int64)
        order = np.argsort(times, kind="stable")
        out[name] = (times[order], [datas[k] for k in order])
    return out


def read_log_record(path: PathLike, namespace: str | None = None) -> LogRecord:
    """Read what a log holds of a run (see the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        MCAP log, finished or cut short (read up to its last complete chunk).
    namespace : str, optional
        Namespace of the topics; default ``/trum``, or the only one the log has.

    Returns
    -------
    LogRecord
        Its series; a known topic of the wrong type or layout is left out with a note.

    Raises
    ------
    LogContentError
        The log holds no known topic, or several namespaces and none was given.
    mcap.exceptions.McapError
        The file is no MCAP log.
    """
    log = open_log(path)
    topics = log.topics()
    notes: list[str] = []
    chosen = choose_namespace(topics, namespace, path)
    if namespace is None and chosen != "/trum":
        notes.append(f"{path}: no topics below /trum; read those below {chosen}")
    namespace = chosen
    expected = {topic_name(namespace, t.suffix): t for t in TOPICS}
    waveform_name = topic_name(namespace, WAVEFORM_TOPIC)
    drive_name = topic_name(namespace, DRIVE_COMMAND_TOPIC)
    types = {**{name: t.msgtype for name, t in expected.items()},
             waveform_name: FLOAT64_MULTI_ARRAY, drive_name: FLOAT64_MULTI_ARRAY}
    present = []
    for name, msgtype in types.items():
        if name in topics and topics[name] != msgtype:
            notes.append(f"{name} is {topics[name] or 'of no schema'}, not {msgtype}: not read")
        elif name in topics and log.count(name):
            present.append(name)
    raw = _raw(log, present)
    try:
        origin_ns = _time_origin_ns(raw, types, waveform_name)
    except (ValueError, struct.error):  # (the topic's own reading names what is wrong with it)
        origin_ns = 0
    series: list[Series] = []
    samples_name = topic_name(namespace, SAMPLES_TOPIC)
    if samples_name in topics:
        try:
            series.append(trajectory_series(read_samples(path, namespace), samples_name))
        except ValueError as exc:
            notes.append(f"{samples_name} not read: {exc}")
    waveform = None
    commands = np.empty(0)
    metadata = log.metadata().get(METADATA_NAME, {})
    for name in present:
        stamps, datas = raw[name]
        try:
            if name == waveform_name:
                period = metadata.get("waveform_sample_period_s")
                waveform = _waveform_series(name, stamps, datas, None if period is None else float(period),
                                            origin_ns)
            elif name == drive_name:
                runs = _decode_runs(FLOAT64_MULTI_ARRAY, datas)
                commands = np.concatenate([v[:, 3] for *_, v in runs if v.shape[1] == 4] or [np.empty(0)])
            else:
                series.append(_topic_series(name, expected[name], stamps, datas, origin_ns))
        except (ValueError, struct.error) as exc:
            notes.append(f"{name} not read: {exc}")
    if origin_ns:
        notes.append(f"{path}: wall-clock stamps; times are counted from {origin_ns // 1_000_000_000} s "
                     "since the epoch")
    return LogRecord(str(path), namespace, topics, tuple(series), waveform, commands, tuple(notes), origin_ns * 1e-9)


def providers(namespace: str, column: str) -> list[str]:
    """The topics that carry a column (the samples topic carries every one)."""
    names = [topic_name(namespace, t.suffix) for t in TOPICS
             if any(column.partition("[")[0] == f.name for f in t.fields)]
    if column.startswith("tilt_rad"):
        names.append(topic_name(namespace, "rotor/pose"))
    if column in TIP_COLUMNS:
        names.append(topic_name(namespace, WAVEFORM_TOPIC))
    return names + [topic_name(namespace, SAMPLES_TOPIC)]

