"""How fast the sim node runs an in-loop controller in realtime (``trum bench servo``)."""

from __future__ import annotations

import time

import numpy as np


def inloop_realtime_speed(seconds: float, controller: str = "trum-pi", window_s: float = 0.1,
                          warm_up_s: float = 0.5) -> dict[str, float]:
    """A realtime sim node with ``controller`` in its loop (track following with the NSS
    disturbances), watched for ``seconds`` of wall time after ``warm_up_s``: sim seconds
    per wall second overall (``rtf_mean``) and the 1st percentile over ``window_s`` windows
    (``rtf_p1``)."""
    import rclpy
    from rclpy.parameter import Parameter

    from trum_ros.nodes.sim import SimNode

    rclpy.init()
    node = SimNode(namespace="trum_bench", parameter_overrides=[Parameter("controller", value=controller)])
    try:
        time.sleep(warm_up_s)
        marks = []
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            marks.append((time.perf_counter(), node.stepper.t_s))
            time.sleep(window_s)
        marks.append((time.perf_counter(), node.stepper.t_s))
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    wall, sim = np.array(marks).T
    windows = np.diff(sim) / np.diff(wall)
    return {"wall_s": float(wall[-1] - wall[0]), "simulated_s": float(sim[-1] - sim[0]),
            "rtf_mean": float((sim[-1] - sim[0]) / (wall[-1] - wall[0])), "rtf_p1": float(np.percentile(windows, 1))}
