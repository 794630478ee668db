"""A :class:`~trum_ros.model.trajectory.Trajectory` as a ROS 2 MCAP log, and back.

Topics (``{ns}`` is the namespace, ``/trum`` by default), logged at the sample times
(log time = header stamp = ``t_s`` in ns; sim time, so 0 is the start of the simulation):

==========================  ===============================  ==================================
topic                       type                             content
==========================  ===============================  ==================================
``{ns}/rotor/pose``         geometry_msgs/PoseStamped        ``position_m``, ``quaternion_xyzw``
                                                             (frame ``trum_stator``)
``{ns}/rotor/twist``        geometry_msgs/TwistStamped       linear ``velocity_m_s``, angular
                                                             ``angular_velocity_rad_s``
                                                             (frame ``trum_stator``)
``{ns}/joint_states``       sensor_msgs/JointState           joint ``trum_arm_joint``: position
                                                             ``theta_z_rad``, velocity
                                                             ``angular_velocity_rad_s[:, 2]``,
                                                             effort ``motor_torque_Nm``
``{ns}/arm_tip/position``   geometry_msgs/PointStamped       ``arm_tip_position_m``
                                                             (frame ``trum_stator``)
``{ns}/arm_tip/vibration``  geometry_msgs/Vector3Stamped     ``arm_tip_vibration_m``
                                                             (frame ``trum_arm_tip``)
``{ns}/arm_tip/quasi_static``  geometry_msgs/Vector3Stamped  ``arm_tip_quasi_static_m``
                                                             (frame ``trum_arm_tip``)
``{ns}/stator/modal``       std_msgs/Float64MultiArray       [xi_A, xi_B, dxi_A, dxi_B];
                                                             dim ("modal", 4, 4)
``{ns}/electrical``         std_msgs/Float64MultiArray       [V_A, V_B, I_A, I_B, P_in, P_out,
                                                             drive_frequency_Hz];
                                                             dim ("channels", 7, 7)
``{ns}/contact``            std_msgs/Float64MultiArray       [contact_fraction, Fx, Fy, Fz,
                                                             Mx, My, Mz]; dim ("channels", 7, 7)
``{ns}/arm_tip/waveform``   std_msgs/Float64MultiArray       optional, see below
==========================  ===============================  ==================================

In the electrical array V is ``voltage_V``, I ``current_A``, P_in ``input_power_W`` and P_out
``output_power_W``; in the contact array F is ``contact_force_N`` and M
``contact_moment_Nm``. All topics but the waveform carry every ``decimate``-th sample.

The waveform topic (``waveform_batch > 0``) carries ``arm_tip_vibration_m`` at the full
sample rate: one message per ``waveform_batch`` consecutive samples (the last one may hold
fewer), data ``[x0, y0, z0, x1, y1, z1, ...]`` with layout dims
``[("samples", n, 3 n), ("xyz", 3, 3)]`` and ``data_offset`` 0. Float64MultiArray has no
header: the message's log time is the time of its first sample, and sample ``k`` of a
message lies ``k * waveform_sample_period_s`` later (see the metadata).

The MCAP metadata record ``trum_ros`` holds the caller's entries plus ``sample_rate_Hz``
(full-rate samples), ``waveform_sample_period_s``, ``decimate`` and ``waveform_batch``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from trum_ros.io.mcap_log import PathLike, Ros2McapWriter
from trum_ros.io.ros2_messages import (
    FLOAT64_MULTI_ARRAY,
    JOINT_STATE,
    CdrTemplate,
    encode_float64_multi_array,
    float64_multi_array_template,
    joint_state_template,
    stamped_template,
)
from trum_ros.model.trajectory import Trajectory

STATOR_FRAME = "trum_stator"
ARM_TIP_FRAME = "trum_arm_tip"
ARM_JOINT = "trum_arm_joint"
METADATA_NAME = "trum_ros"
WAVEFORM_TOPIC = "arm_tip/waveform"

_BLOCK = 8192
"""Samples encoded at a time (bounds the memory of the encoded messages)."""


@dataclass(frozen=True)
class _Field:
    """Columns a topic takes from a trajectory field: all of them, or one (``column``)."""

    name: str
    width: int
    column: int | None = None


@dataclass(frozen=True)
class LoggedTopic:
    """One logged topic: name below the namespace, type, fields and constant layout."""

    suffix: str
    msgtype: str
    fields: tuple[_Field, ...]
    frame_id: str = ""
    label: str = ""

    @property
    def width(self) -> int:
        return sum(field.width for field in self.fields)

    def template(self) -> CdrTemplate:
        if self.msgtype == JOINT_STATE:
            return joint_state_template([ARM_JOINT])
        if self.msgtype == FLOAT64_MULTI_ARRAY:
            return float64_multi_array_template(
                self.width, [(self.label, self.width, self.width)])
        return stamped_template(self.msgtype, self.frame_id)


#: The logged topics, in table order.
TOPICS = (
    LoggedTopic("rotor/pose", "geometry_msgs/msg/PoseStamped",
           (_Field("position_m", 3), _Field("quaternion_xyzw", 4)), STATOR_FRAME),
    LoggedTopic("rotor/twist", "geometry_msgs/msg/TwistStamped",
           (_Field("velocity_m_s", 3), _Field("angular_velocity_rad_s", 3)), STATOR_FRAME),
    LoggedTopic(
        "joint_states", JOINT_STATE,
        (_Field("theta_z_rad", 1), _Field("angular_velocity_rad_s", 1, column=2),
         _Field("motor_torque_Nm", 1))),
    LoggedTopic("arm_tip/position", "geometry_msgs/msg/PointStamped",
           (_Field("arm_tip_position_m", 3),), STATOR_FRAME),
    LoggedTopic("arm_tip/vibration", "geometry_msgs/msg/Vector3Stamped",
           (_Field("arm_tip_vibration_m", 3),), ARM_TIP_FRAME),
    LoggedTopic("arm_tip/quasi_static", "geometry_msgs/msg/Vector3Stamped",
           (_Field("arm_tip_quasi_static_m", 3),), ARM_TIP_FRAME),
    LoggedTopic("stator/modal", FLOAT64_MULTI_ARRAY,
           (_Field("modal_m", 2), _Field("modal_velocity_m_s", 2)), label="modal"),
    LoggedTopic(
        "electrical", FLOAT64_MULTI_ARRAY,
        (_Field("voltage_V", 2), _Field("current_A", 2), _Field("input_power_W", 1),
         _Field("output_power_W", 1), _Field("drive_frequency_Hz", 1)), label="channels"),
    LoggedTopic(
        "contact", FLOAT64_MULTI_ARRAY,
        (_Field("contact_fraction", 1), _Field("contact_force_N", 3),
         _Field("contact_moment_Nm", 3)), label="channels"),
)

_WIDTHS = {field.name: field.width for topic in TOPICS for field in topic.fields
           if field.column is None}
"""Columns of every logged trajectory field (1: an (n,) array)."""


def _topic_name(namespace: str, suffix: str) -> str:
    return f"{namespace.rstrip('/')}/{suffix}"


def _checked_fields(traj: Trajectory) -> dict[str, np.ndarray]:
    """The logged fields as float arrays, after checking shapes and finiteness."""
    count = len(traj)
    arrays = {}
    for name, width in {"t_s": 1, **_WIDTHS}.items():
        array = np.asarray(getattr(traj, name), dtype=np.float64)
        expected = (count,) if width == 1 else (count, width)
        if array.shape != expected:
            raise ValueError(f"Trajectory field {name!r} has shape {array.shape}, "
                             f"expected {expected}")
        if not np.isfinite(array).all():
            raise ValueError(f"Trajectory field {name!r} has non-finite values")
        arrays[name] = array
    if count and arrays["t_s"].min() < 0.0:
        raise ValueError("Trajectory field 't_s' has negative times")
    return arrays


def _columns(arrays: dict[str, np.ndarray], topic: LoggedTopic, rows: np.ndarray) -> np.ndarray:
    parts = []
    for field in topic.fields:
        array = arrays[field.name][rows]
        if field.column is not None:
            array = array[:, field.column]
        parts.append(array.reshape(len(rows), field.width))
    return np.concatenate(parts, axis=1)


def _run_metadata(
    metadata: Mapping[str, str] | None, t_s: np.ndarray, decimate: int, waveform_batch: int,
) -> dict[str, str]:
    """The ``trum_ros`` metadata entries; sampling figures are those of the full rate."""
    entries = dict(metadata or {})
    if not all(isinstance(key, str) and isinstance(value, str) for key, value in entries.items()):
        raise TypeError("metadata must map str to str")
    span = float(t_s[-1] - t_s[0]) if t_s.size >= 2 else 0.0
    entries.update(
        sample_rate_Hz=repr((t_s.size - 1) / span if span > 0.0 else float("nan")),
        waveform_sample_period_s=repr(span / (t_s.size - 1) if span > 0.0 else float("nan")),
        decimate=str(decimate),
        waveform_batch=str(waveform_batch),
    )
    return entries


def _waveform_messages(
    vibration: np.ndarray, times_ns: np.ndarray, batch: int,
) -> list[tuple[int, int, bytes]]:
    """(first sample index, log time, data) of each waveform message."""
    full = len(vibration) // batch
    template = float64_multi_array_template(
        3 * batch, [("samples", batch, 3 * batch), ("xyz", 3, 3)])
    datas = template.encode_many(vibration[:full * batch].reshape(full, 3 * batch))
    rest = vibration[full * batch:]
    if len(rest):
        datas.append(encode_float64_multi_array(
            rest, [("samples", len(rest), 3 * len(rest)), ("xyz", 3, 3)]))
    starts = range(0, len(vibration), batch)
    return [(start, int(times_ns[start]), data) for start, data in zip(starts, datas)]


def _write_samples(
    writer: Ros2McapWriter, channels: list[tuple[int, LoggedTopic, CdrTemplate]],
    arrays: dict[str, np.ndarray], times_ns: np.ndarray, rows: np.ndarray,
    waveform: tuple[int, list[tuple[int, int, bytes]]] | None,
) -> None:
    """Write the decimated samples and the waveform messages, in time order."""
    write = writer.write
    waveform_channel, waves = waveform if waveform else (0, [])
    pending = 0
    for begin in range(0, len(rows), _BLOCK):
        block = rows[begin:begin + _BLOCK]
        stamps = times_ns[block]
        encoded = [(channel, template.encode_many(_columns(arrays, topic, block), stamps))
                   for channel, topic, template in channels]
        for k, (sample, stamp) in enumerate(zip(block.tolist(), stamps.tolist())):
            while pending < len(waves) and waves[pending][0] <= sample:
                write(waveform_channel, waves[pending][1], waves[pending][2])
                pending += 1
            for channel, datas in encoded:
                write(channel, stamp, datas[k])
    for _, stamp, data in waves[pending:]:
        write(waveform_channel, stamp, data)


def write_trajectory(
    path: PathLike, traj: Trajectory, *, namespace: str = "/trum", decimate: int = 1,
    waveform_batch: int = 0, metadata: Mapping[str, str] | None = None,
) -> None:
    """Write a trajectory as a ROS 2 MCAP log (topics in the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
        Log file to create (``*.mcap``).
    traj : Trajectory
        Samples to log; ``tilt_rad`` is not logged (it follows from the quaternion).
    namespace : str, optional
        Topic namespace.
    decimate : int, optional
        Log every ``decimate``-th sample (all topics but the waveform).
    waveform_batch : int, optional
        Samples per ``{ns}/arm_tip/waveform`` message; 0 writes no waveform topic.
    metadata : mapping of str to str, optional
        Extra entries of the ``trum_ros`` metadata record (config, model, ...).

    Raises
    ------
    ValueError
        If a logged field has the wrong shape or a non-finite value (the message names the
        field), a time is negative, or ``decimate``/``waveform_batch`` is out of range;
        nothing is written then.
    TypeError
        If ``metadata`` does not map str to str.
    """
    if decimate < 1:
        raise ValueError(f"decimate must be >= 1, got {decimate}")
    if waveform_batch < 0:
        raise ValueError(f"waveform_batch must be >= 0, got {waveform_batch}")
    arrays = _checked_fields(traj)
    times_ns = np.rint(arrays["t_s"] * 1e9).astype(np.int64)
    entries = _run_metadata(metadata, arrays["t_s"], decimate, waveform_batch)
    with Ros2McapWriter(path) as writer:
        writer.add_metadata(METADATA_NAME, entries)
        channels = [(writer.add_channel(_topic_name(namespace, topic.suffix), topic.msgtype),
                     topic, topic.template()) for topic in TOPICS]
        waveform = None
        if waveform_batch:
            waveform = (
                writer.add_channel(_topic_name(namespace, WAVEFORM_TOPIC), FLOAT64_MULTI_ARRAY),
                _waveform_messages(arrays["arm_tip_vibration_m"], times_ns, waveform_batch))
        _write_samples(writer, channels, arrays, times_ns, np.arange(0, len(traj), decimate),
                       waveform)


def tilt_from_quaternion(quaternion_xyzw: np.ndarray) -> np.ndarray:
    """Tilt angles of orientations in the ``R = Rx(a) Ry(b) Rz(c)`` parametrisation.

    Parameters
    ----------
    quaternion_xyzw : numpy.ndarray, shape (n, 4)
        Orientations (normalised here).

    Returns
    -------
    numpy.ndarray, shape (n, 2)
        (a, b): tilt about x and about y, in rad.
    """
    x, y, z, w = (quaternion_xyzw / np.linalg.norm(quaternion_xyzw, axis=1)[:, None]).T
    r02 = 2.0 * (x * z + w * y)
    r12 = 2.0 * (y * z - w * x)
    r22 = 1.0 - 2.0 * (x * x + y * y)
    return np.column_stack([np.arctan2(-r12, r22), np.arctan2(r02, np.hypot(r12, r22))])


def read_trajectory(path: PathLike, namespace: str = "/trum") -> Trajectory:
    """Rebuild a trajectory from a log written by :func:`write_trajectory`.

    Parameters
    ----------
    path : str or os.PathLike
        Log file (a log cut short is read up to its last complete chunk).
    namespace : str, optional
        Topic namespace.

    Returns
    -------
    Trajectory
        The logged (decimated) samples present on every topic; ``tilt_rad`` is recomputed
        from the quaternion and ``t_s`` from the log times.

    Raises
    ------
    ValueError
        If a topic is missing or its messages do not have the layout written (see
        :func:`~trum_ros.io.published_log.read_log_record`, which reads any subset).
    """
    from trum_ros.io.published_log import read_log_record  # (it reads the topics of this module)

    record = read_log_record(path, namespace)
    traj = record.trajectory()
    if traj is None:
        absent = [name for name in (_topic_name(namespace, topic.suffix) for topic in TOPICS)
                  if all(s.source != name for s in record.series)]
        raise ValueError(f"log has no topic {', '.join(absent)}" + "".join(f"; {note}" for note in record.notes))
    return traj


def read_waveform(path: PathLike, namespace: str = "/trum") -> tuple[np.ndarray, np.ndarray]:
    """Read the full-rate arm-tip vibration of ``{ns}/arm_tip/waveform``.

    Parameters
    ----------
    path : str or os.PathLike
        Log file written with ``waveform_batch > 0`` (or by the sim node).
    namespace : str, optional
        Topic namespace.

    Returns
    -------
    t_s : numpy.ndarray, shape (m,)
        Sample times.
    vibration_m : numpy.ndarray, shape (m, 3)
        ``arm_tip_vibration_m`` at those times.

    Raises
    ------
    ValueError
        The log has no readable waveform topic.
    """
    from trum_ros.io.published_log import TIP_COLUMNS, read_log_record

    record = read_log_record(path, namespace)
    if record.waveform is None:
        raise ValueError(f"log has no topic {_topic_name(namespace, WAVEFORM_TOPIC)}"
                         + "".join(f"; {note}" for note in record.notes))
    return record.waveform.t_s, np.column_stack([record.waveform.columns[c] for c in TIP_COLUMNS])
