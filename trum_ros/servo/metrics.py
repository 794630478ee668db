"""Seek and track-following metrics of a servo run, as HDD servo benchmarks report them.

* **seek**: time from the seek command until the PES enters a band around the target track
  and stays there (±10 % of a track for a write, ±15 % for a read), and the overshoot past
  the target in the direction of the seek.
* **track following**: the PES 3σ over the spindle revolutions, split as in the IEEJ/NSS HDD
  servo benchmark into the repeatable part (RPE: the PES averaged over the revolutions at
  each servo sector) and the non-repeatable part (NRPE: what is left), on the raw samples
  (:mod:`trum_ros.servo.pes_metric`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from trum_ros.servo.pes_metric import FollowingMetrics, pes_metrics, sectors_of_times

#: settle bands (fraction of a track): write and read
WRITE_BAND_TRACK = 0.10
READ_BAND_TRACK = 0.15


@dataclass
class SeekMetrics:
    """One seek.

    Attributes
    ----------
    start_s : time of the first sample with the new target.
    distance_track : target minus the previous target.
    settle_write_s : time to enter ±10 % of a track and stay until the next seek (NaN: never).
    settle_read_s : the same for ±15 %.
    overshoot_track : largest excursion past the target in the seek's direction (≥ 0).
    overshoot_percent : the same in % of the seek length.
    final_pes_track : PES at the last sample before the next seek.
    """

    start_s: float
    distance_track: float
    settle_write_s: float
    settle_read_s: float
    overshoot_track: float
    overshoot_percent: float
    final_pes_track: float


def settle_time(t_s: np.ndarray, pes_track: np.ndarray, band_track: float) -> float:
    """Time from ``t_s[0]`` until ``|pes|`` is within ``band_track`` for good (NaN: not at the end).

    Parameters
    ----------
    t_s, pes_track : samples of one seek, from its command to the next seek.
    band_track : half width of the band.
    """
    outside = np.flatnonzero(np.abs(pes_track) > band_track)
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if last + 1 >= t_s.size:
        return math.nan
    return float(t_s[last + 1] - t_s[0])


def seek_metrics(t_s: np.ndarray, pes_track: np.ndarray, target_track: np.ndarray) -> list[SeekMetrics]:
    """Metrics of every seek of a run: a seek starts where the target changes.

    Parameters
    ----------
    t_s, pes_track, target_track : servo samples (PES = head − target, tracks).
    """
    changes = np.flatnonzero(np.diff(target_track) != 0) + 1
    bounds = list(changes) + [t_s.size]
    out = []
    for k0, k1 in zip(bounds[:-1], bounds[1:]):
        distance = float(target_track[k0] - target_track[k0 - 1])
        t, pes = t_s[k0:k1], pes_track[k0:k1]
        over = max(0.0, float(np.max(pes * math.copysign(1.0, distance))))
        out.append(SeekMetrics(float(t[0]), distance, settle_time(t, pes, WRITE_BAND_TRACK),
                               settle_time(t, pes, READ_BAND_TRACK), over, 100.0 * over / abs(distance),
                               float(pes[-1])))
    return out


#: the settle bands in :class:`SeekMetrics`'s order
_BANDS = (WRITE_BAND_TRACK, READ_BAND_TRACK)


@dataclass
class _OpenSeek:
    """A seek whose samples are still coming: per band the time it settles from, if no
    sample after the last one outside comes yet (``pending``) not at all."""

    start_s: float
    distance_track: float
    settled_from_s: list[float]
    pending: list[bool]
    overshoot_track: float = 0.0
    final_pes_track: float = math.nan


class SeekTracker:
    """:func:`seek_metrics` for samples that come a chunk at a time, in constant memory: a
    seek's figures are complete when the next seek starts (its settling is the last entry
    into the band before it).

    Parameters
    ----------
    target_track : the target before the first sample (a first sample with another target
        is a seek).
    """

    def __init__(self, target_track: float = 0.0) -> None:
        self._target = float(target_track)
        self._seek: _OpenSeek | None = None

    def add(self, t_s: np.ndarray, pes_track: np.ndarray, target_track: np.ndarray) -> list[SeekMetrics]:
        """Take the next samples; returns the seeks that a target change among them ends."""
        starts = {int(k) for k in np.flatnonzero(np.diff(np.concatenate([[self._target], target_track])))}
        edges = sorted({0, t_s.size} | starts)
        done = []
        for k0, k1 in zip(edges[:-1], edges[1:]):
            if k0 in starts:
                if self._seek is not None:
                    done.append(self._metrics())
                start = float(t_s[k0])
                self._seek = _OpenSeek(start, float(target_track[k0] - self._target), [start, start], [False, False])
            if self._seek is not None:
                self._extend(t_s[k0:k1], pes_track[k0:k1])
            self._target = float(target_track[k1 - 1])
        return done

    def _extend(self, t_s: np.ndarray, pes_track: np.ndarray) -> None:
        seek = self._seek
        for i, band in enumerate(_BANDS):
            outside = np.flatnonzero(np.abs(pes_track) > band)
            if outside.size:
                last = int(outside[-1])
                seek.pending[i] = last + 1 >= t_s.size
                if not seek.pending[i]:
                    seek.settled_from_s[i] = float(t_s[last + 1])
            elif seek.pending[i]:
                seek.settled_from_s[i], seek.pending[i] = float(t_s[0]), False
        seek.overshoot_track = max(seek.overshoot_track,
                                   float(np.max(pes_track * math.copysign(1.0, seek.distance_track))))
        seek.final_pes_track = float(pes_track[-1])

    def _metrics(self) -> SeekMetrics:
        seek = self._seek
        write, read = (math.nan if pending else settled - seek.start_s
                       for settled, pending in zip(seek.settled_from_s, seek.pending))
        return SeekMetrics(seek.start_s, seek.distance_track, write, read, seek.overshoot_track,
                           100.0 * seek.overshoot_track / abs(seek.distance_track), seek.final_pes_track)


def following_metrics(t_s: np.ndarray, pes_track: np.ndarray, revolution_s: float,
                      samples_per_revolution: int) -> FollowingMetrics:
    """The NSS figures (:func:`~trum_ros.servo.pes_metric.pes_metrics`) of samples at times
    ``t_s``: each raw sample counts at its nearest of ``samples_per_revolution`` spindle
    angles (the servo rate need not be a whole multiple of the spindle's).

    Parameters
    ----------
    t_s, pes_track : track-following samples (one target).
    revolution_s : spindle period.
    samples_per_revolution : spindle angles (sectors) per revolution.

    Raises
    ------
    ValueError
        Fewer than two whole revolutions.
    """
    return pes_metrics(pes_track, sectors_of_times(t_s, revolution_s, samples_per_revolution),
                       samples_per_revolution)


def realtime_timing(received: np.ndarray, period_s: float) -> dict[str, float]:
    """How a realtime run's samples came: their spacing and the delivery latency.

    Parameters
    ----------
    received : (n, 2) stamp and time of receipt (both on the ROS clock, s) of each sample.
    period_s : the servo period.

    Returns
    -------
    samples; interval_mean_s and interval_max_s between sample stamps; late_samples,
    the intervals above 1.5 periods (a period the servo missed); latency_median_s,
    latency_p99_s and latency_max_s, receipt minus stamp.
    """
    if len(received) < 2:
        raise ValueError(f"realtime timing needs two samples or more; got {len(received)}")
    interval = np.diff(received[:, 0])
    latency = received[:, 1] - received[:, 0]
    return {"samples": int(len(received)), "interval_mean_s": float(interval.mean()),
            "interval_max_s": float(interval.max()), "late_samples": int(np.sum(interval > 1.5 * period_s)),
            "latency_median_s": float(np.median(latency)), "latency_p99_s": float(np.percentile(latency, 99)),
            "latency_max_s": float(latency.max())}


def metrics_dict(seeks: list[SeekMetrics], following: FollowingMetrics | None,
                 realtime: dict[str, float] | None = None) -> dict:
    """Plain mapping of all metrics (for JSON, diagnostics and the report); ``realtime``
    (:func:`realtime_timing`) only for a realtime run."""
    out = {"seeks": [asdict(s) for s in seeks], "following": asdict(following) if following else None}
    if realtime is not None:
        out["realtime"] = realtime
    return out


def format_metrics(metrics: dict) -> str:
    """The metrics as a text table (what ``trum servo`` prints)."""
    def ms(value: float) -> str:
        return "not settled" if math.isnan(value) else f"{value * 1e3:.3f} ms"

    lines = [f"{'seek':>8}  {'settle ±10 % (write)':>20}  {'settle ±15 % (read)':>20}  {'overshoot':>18}"]
    for s in metrics["seeks"]:
        lines.append(f"{s['distance_track']:>+8g}  {ms(s['settle_write_s']):>20}  {ms(s['settle_read_s']):>20}  "
                     f"{s['overshoot_track']:>7.3f} tr ({s['overshoot_percent']:5.1f} %)")
    f = metrics["following"]
    if f:
        lines.append(f"track following over {f['revolutions']} revolutions: PES 3σ {f['pes_3sigma_track']:.4f} track "
                     f"(RRO {f['rro_3sigma_track']:.4f}, NRRO {f['nrro_3sigma_track']:.4f}), RPEpp "
                     f"{f['rpe_pp_track']:.4f}, mean {f['pes_mean_track']:+.4f}, max |PES| {f['pes_max_track']:.4f}"
                     + ("" if f["rro_significant"] else "; the RRO is not above the NRRO's average (no repeatable "
                        "content)"))
    r = metrics.get("realtime")
    if r:
        lines.append(f"realtime: {r['samples']} samples, interval mean {r['interval_mean_s'] * 1e3:.3f} ms, max "
                     f"{r['interval_max_s'] * 1e3:.3f} ms ({r['late_samples']} late); latency median "
                     f"{r['latency_median_s'] * 1e3:.3f} ms, p99 {r['latency_p99_s'] * 1e3:.3f} ms, max "
                     f"{r['latency_max_s'] * 1e3:.3f} ms")
    return "\n".join(lines)
