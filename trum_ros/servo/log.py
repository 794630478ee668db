"""The servo's record as an MCAP log (rosbag2 profile): the PES topic and the metrics."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from trum_ros.io.mcap_log import Ros2McapWriter
from trum_ros.io.ros2_messages import FLOAT64_MULTI_ARRAY, encode_float64_multi_array

#: columns of the ``servo/pes`` Float64MultiArray
PES_FIELDS = ("t_s", "pes_track", "target_track", "head_track", "effort", "hold")


def pes_values(t_s: float, pes: float, target: float, head: float, effort: float, hold: bool) -> list[float]:
    """One ``servo/pes`` message's data, in the order of :data:`PES_FIELDS`."""
    return [t_s, pes, target, head, effort, 1.0 if hold else 0.0]


def encode_pes(values: list[float]) -> bytes:
    """CDR of one ``servo/pes`` message."""
    return encode_float64_multi_array(values, [("pes", len(PES_FIELDS), len(PES_FIELDS))])


def write_servo_log(path: str | Path, arrays: dict[str, np.ndarray], metrics: dict,
                    namespace: str = "/trum", metadata: dict[str, str] | None = None) -> None:
    """Write every servo sample as ``{namespace}/servo/pes`` and the metrics as metadata.

    Parameters
    ----------
    path : MCAP file to write.
    arrays : :meth:`trum_ros.servo.loop.ServoRecord.arrays`.
    metrics : :func:`trum_ros.servo.metrics.metrics_dict`.
    namespace : topic namespace.
    metadata : further entries of the ``servo`` metadata record.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with Ros2McapWriter(path) as log:
        channel = log.add_channel(f"{namespace.rstrip('/')}/servo/pes", FLOAT64_MULTI_ARRAY)
        for row in zip(*(arrays[name] for name in PES_FIELDS[:-1]), arrays["hold"]):
            log.write(channel, int(round(row[0] * 1e9)), encode_pes(pes_values(*row)))
        log.add_metadata("servo", {"metrics": json.dumps(metrics), **(metadata or {})})
