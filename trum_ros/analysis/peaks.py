"""Spectral peak tables of a trajectory in the form of thesis Tables 6.2–6.5.

Each channel (rotor θx, θy, θz, x, y, z and the arm tip's x, y, z vibration) gets its
largest line in the rippling band (100–3000 Hz), its line at the drive frequency (a
Hann-weighted least-squares fit, so a line far below the rippling stays measurable) and
its strongest other spectral peaks. Angles are reported in µrad, lengths in nm.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import detrend, find_peaks

from trum_ros.analysis.spectrum import RIPPLE_BAND_HZ, Peak, amplitude_spectrum, line_amplitude, peak_in_band
from trum_ros.io.published_log import trajectory_column
from trum_ros.model.trajectory import Trajectory

#: Lowest frequency of the "other peaks" search: below it a record of a few tens of ms
#: holds only the settling drift.
OTHER_PEAKS_MIN_HZ = 20.0
#: Other peaks below this fraction of the channel's largest spectral line are rounding noise.
OTHER_PEAKS_FLOOR = 1e-6


@dataclass(frozen=True)
class Channel:
    """One analysed signal: name, display unit, unit scale, the trajectory column it is
    (``name[k]`` as :func:`~trum_ros.io.sample_log.sample_columns` names it) and what is
    taken of that column (the column itself, or θz less its mean spin)."""

    name: str
    group: str
    unit: str
    scale: float
    column: str
    prepare: Callable[[np.ndarray], np.ndarray] = lambda values: values

    def extract(self, traj: Trajectory) -> np.ndarray:
        """The channel's signal (SI units) of a trajectory."""
        return self.prepare(trajectory_column(traj, self.column))


def _detrended_theta_z(theta_z_rad: np.ndarray) -> np.ndarray:
    """θz less its quadratic fit over the sample index: the rotation's vibration about the
    mean spin and its mean acceleration (a rotor still settling to its no-load speed).
    (The index, not ``t_s``: a log's stamps are rounded to whole ns, which against a spin
    of 100 rad/s would read as 0.05 µrad of jitter.)"""
    k = np.linspace(-1.0, 1.0, theta_z_rad.size)
    return theta_z_rad - np.polyval(np.polyfit(k, theta_z_rad, 2), k)


#: Rotor DOFs (stator frame; θx, θy the tilt angles) and arm-tip vibration axes
#: (``trum_arm_tip``: x across tracks, y along the arm, z axial).
CHANNELS: tuple[Channel, ...] = (
    Channel("theta_x", "rotor", "µrad", 1e6, "tilt_rad[0]"),
    Channel("theta_y", "rotor", "µrad", 1e6, "tilt_rad[1]"),
    Channel("theta_z", "rotor", "µrad", 1e6, "theta_z_rad", _detrended_theta_z),
    Channel("x", "rotor", "nm", 1e9, "position_m[0]"),
    Channel("y", "rotor", "nm", 1e9, "position_m[1]"),
    Channel("z", "rotor", "nm", 1e9, "position_m[2]"),
    Channel("tip_x", "arm tip", "nm", 1e9, "arm_tip_vibration_m[0]"),
    Channel("tip_y", "arm tip", "nm", 1e9, "arm_tip_vibration_m[1]"),
    Channel("tip_z", "arm tip", "nm", 1e9, "arm_tip_vibration_m[2]"),
)

CHANNEL_BY_NAME = {c.name: c for c in CHANNELS}


@dataclass
class ChannelPeaks:
    """Peaks of one channel, amplitudes in the channel's display unit.

    Attributes
    ----------
    channel : channel name.
    unit : display unit of the amplitudes.
    ripple : largest line in the rippling band.
    drive : amplitude of the line at the drive frequency (NaN when above Nyquist).
    others : strongest other peaks, largest first (outside the rippling band and away
        from the drive line).
    ripple_at_edge : the band's maximum sits at its edge: leakage from a line outside
        the band or from a drift, not a rippling line (see :func:`at_band_edge`).
    """

    channel: str
    unit: str
    ripple: Peak
    drive: float
    others: list[Peak] = field(default_factory=list)
    ripple_at_edge: bool = False


def at_band_edge(peak: Peak, sample_rate_Hz: float, samples: int, band_Hz: tuple[float, float] = RIPPLE_BAND_HZ) -> bool:
    """Whether ``peak`` (from :func:`peak_in_band`) lies within two bins of a band edge."""
    df = sample_rate_Hz / samples
    return bool(peak.frequency_Hz <= band_Hz[0] + 2 * df or peak.frequency_Hz >= band_Hz[1] - 2 * df)


def spectral_peaks(signal: np.ndarray, sample_rate_Hz: float, count: int, min_Hz: float = OTHER_PEAKS_MIN_HZ,
                   exclude_Hz: tuple[tuple[float, float], ...] = ()) -> list[Peak]:
    """The ``count`` largest local maxima of the amplitude spectrum above ``min_Hz``.

    Parameters
    ----------
    signal : uniformly sampled record.
    sample_rate_Hz : its sample rate.
    count : how many peaks to return (fewer when the spectrum holds fewer).
    min_Hz : lowest frequency searched.
    (Peaks below :data:`OTHER_PEAKS_FLOOR` times the largest line are left out.)
    exclude_Hz : frequency bands whose peaks are skipped.

    Returns
    -------
    list of Peak, largest first; each refined by :func:`peak_in_band` around its bin.
    """
    freq, spec = amplitude_spectrum(signal, sample_rate_Hz)
    if np.count_nonzero(freq >= min_Hz) < 3:
        return []
    df = freq[1] - freq[0]
    index, _ = find_peaks(spec, distance=3, height=OTHER_PEAKS_FLOOR * spec[freq >= min_Hz].max())
    keep = [k for k in index if freq[k] >= min_Hz and not any(lo <= freq[k] <= hi for lo, hi in exclude_Hz)]
    keep.sort(key=lambda k: -spec[k])
    return [peak_in_band(signal, sample_rate_Hz, (freq[k] - 1.5 * df, freq[k] + 1.5 * df)) for k in keep[:count]]


def signal_peaks(channel: Channel, values: np.ndarray, sample_rate_Hz: float, drive_frequency_Hz: float | None,
                 others: int = 4) -> ChannelPeaks:
    """Peak summary of one channel from its column's uniformly sampled ``values`` (SI units),
    linearly detrended first so a settling drift does not leak into the rippling band.
    Without a drive frequency, or with it above Nyquist, the drive line is NaN."""
    x = detrend(channel.scale * channel.prepare(values))
    fs = sample_rate_Hz
    ripple = peak_in_band(x, fs, RIPPLE_BAND_HZ)
    shown = drive_frequency_Hz is not None and drive_frequency_Hz < 0.5 * fs
    drive = line_amplitude(x, fs, drive_frequency_Hz) if shown else math.nan
    exclude: tuple[tuple[float, float], ...] = (RIPPLE_BAND_HZ,)
    if drive_frequency_Hz is not None:
        resolution = 4.0 * fs / x.size
        exclude += ((drive_frequency_Hz - resolution, drive_frequency_Hz + resolution),)
    return ChannelPeaks(channel.name, channel.unit, ripple, drive, spectral_peaks(x, fs, others, exclude_Hz=exclude),
                        at_band_edge(ripple, fs, x.size))


def channel_peaks(traj: Trajectory, channel: Channel, drive_frequency_Hz: float | None,
                  others: int = 4) -> ChannelPeaks:
    """Peak summary of one channel of ``traj``; see :func:`signal_peaks`."""
    return signal_peaks(channel, trajectory_column(traj, channel.column), traj.sample_rate_Hz, drive_frequency_Hz,
                        others)


def peak_table(traj: Trajectory, drive_frequency_Hz: float | None = None, others: int = 4) -> list[ChannelPeaks]:
    """Peak summaries of every channel in :data:`CHANNELS` of an in-memory trajectory (a log's
    channels, each from the topic that carries it: :mod:`~trum_ros.analysis.log_analysis`).

    Parameters
    ----------
    traj : the record to analyse (a window of a run).
    drive_frequency_Hz : the drive line's frequency (default: the median of ``traj``'s).
    others : other peaks listed per channel.
    """
    f_drive = float(np.median(traj.drive_frequency_Hz)) if drive_frequency_Hz is None else drive_frequency_Hz
    return [channel_peaks(traj, channel, f_drive, others) for channel in CHANNELS]


def _amount(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{value:.4g}"


def _frequency(f_Hz: float) -> str:
    return f"{f_Hz / 1e3:.2f} kHz" if f_Hz >= 1e4 else f"{f_Hz:.1f} Hz"


def format_peak_table(rows: list[ChannelPeaks], drive_frequency_Hz: float | None) -> str:
    """Plain-text table: one line per channel, frequency and amplitude of each peak; a
    ripple entry marked ``*`` is a band-edge maximum, not a rippling line."""
    lo, hi = RIPPLE_BAND_HZ
    header = (f"{'channel':<8} {'unit':<5} {f'ripple ({lo:.0f}-{hi:.0f} Hz)':<24} "
              f"{'drive line ' + ('-' if drive_frequency_Hz is None else _frequency(drive_frequency_Hz)):<22} other peaks (frequency amplitude)")
    lines = [header, "-" * len(header)]
    for row in rows:
        mark = "*" if row.ripple_at_edge else ""
        ripple = f"{_frequency(row.ripple.frequency_Hz):>10}  {_amount(row.ripple.amplitude) + mark:<11}"
        others = "; ".join(f"{_frequency(p.frequency_Hz)} {_amount(p.amplitude)}" for p in row.others)
        lines.append(f"{row.channel:<8} {row.unit:<5} {ripple:<24} {_amount(row.drive):<22} {others}")
    if any(row.ripple_at_edge for row in rows):
        lines.append("* band maximum at the band edge: leakage from a line outside the band or a drift, "
                     "no rippling line")
    return "\n".join(lines)


def peaks_to_dict(rows: list[ChannelPeaks]) -> dict:
    """JSON-ready mapping channel -> {unit, ripple {frequency_Hz, amplitude}, drive, others}."""
    nan_free = lambda v: None if not math.isfinite(v) else float(v)
    return {row.channel: {"unit": row.unit,
                          "ripple": {"frequency_Hz": row.ripple.frequency_Hz, "amplitude": nan_free(row.ripple.amplitude),
                                     "at_band_edge": row.ripple_at_edge},
                          "drive_line_amplitude": nan_free(row.drive),
                          "other_peaks": [{"frequency_Hz": p.frequency_Hz, "amplitude": p.amplitude} for p in row.others]}
            for row in rows}
