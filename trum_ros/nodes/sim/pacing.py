"""Real-time pacing: sim time mapped onto the wall clock and onto ROS time stamps."""

from __future__ import annotations

import threading
import time

import numpy as np


def sim_ns(t_s: float) -> int:
    """Sim time in integer nanoseconds (the stamp in ``fast`` and ``lockstep``)."""
    return int(round(t_s * 1e9))


class Pacing:
    """The wall-clock origin of a realtime run: where sim time stands on the wall clock
    (``time.perf_counter``) and on the node's ROS clock.

    Without an origin (``fast``, ``lockstep``, or paused) the stamps are the sim time itself.
    """

    def __init__(self) -> None:
        self.origin: tuple[float, float, int] | None = None
        """(wall s, sim s, ROS ns) of one instant, or None."""

    def start(self, sim_s: float, ros_ns: int) -> None:
        """Put sim time ``sim_s`` at the wall clock's now and at ROS time ``ros_ns``."""
        self.origin = (time.perf_counter(), sim_s, ros_ns)

    def stop(self) -> None:
        """Forget the origin (paused: the wall clock runs on without the model)."""
        self.origin = None

    def wait(self, sim_end_s: float, max_lag_s: float, stop: threading.Event) -> float:
        """Sleep until the wall clock reaches ``sim_end_s`` (or ``stop`` is set); when the model
        lags by more than ``max_lag_s``, move the origin on by the lag instead.

        Returns
        -------
        float
            The lag given up (an overrun), s; 0 when on time or within ``max_lag_s``.
        """
        wall0, sim0, ros0 = self.origin
        lag = time.perf_counter() - (wall0 + sim_end_s - sim0)
        if lag < 0:
            stop.wait(-lag)
            return 0.0
        if lag > max_lag_s:
            self.origin = (wall0 + lag, sim0, ros0 + int(lag * 1e9))
            return lag
        return 0.0

    def stamps(self, t_s: np.ndarray) -> np.ndarray:
        """ROS stamps (ns) of the sim times ``t_s``."""
        if self.origin is not None:
            _, sim0, ros0 = self.origin
            return ros0 + np.rint((t_s - sim0) * 1e9).astype(np.int64)
        return np.rint(t_s * 1e9).astype(np.int64)
