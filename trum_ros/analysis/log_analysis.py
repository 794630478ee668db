"""Analysis of what a log holds: peak tables, drive line, speed, torque and power.

Works on a :class:`~trum_ros.io.published_log.LogRecord`, whatever subset of the run's topics
it holds. Each channel and mean is taken from the best series that carries it, on that
series' own samples; what is missing is named in one line per quantity.

The spectra (:mod:`~trum_ros.analysis.spectrum`) need uniform sampling. A series whose
sample intervals stay within :data:`INTERVAL_TOLERANCE` of their median is taken as
uniform at its mean rate (the sim node stamps its samples within one model step of the
publish grid); one with gaps (lost messages) or jitter beyond that is linearly interpolated
onto a uniform grid at its median interval, and a note says so. A topic sampled at ``fs``
shows lines up to ``fs / 2`` only, and point-sampled state aliases what lies above: the drive
line (~121 kHz) needs the full-rate waveform or samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trum_ros.analysis.peaks import CHANNELS, Channel, ChannelPeaks, format_peak_table, peaks_to_dict, signal_peaks
from trum_ros.analysis.spectrum import RIPPLE_BAND_HZ
from trum_ros.io.published_log import TIP_COLUMNS, LogRecord, Series, providers

#: Default settling time skipped before the analysed window (capped at half the record).
DEFAULT_START_S = 5e-3
#: Fewest samples a channel's window must hold.
MIN_SAMPLES = 16
#: Largest deviation of a sample interval from the median (relative) still taken as uniform.
INTERVAL_TOLERANCE = 0.01


class NothingToAnalyse(ValueError):
    """The log's window holds nothing that can be analysed."""


@dataclass(frozen=True)
class Sampled:
    """A uniformly sampled stretch of one series: its values by column and the rate.

    Attributes
    ----------
    series : the raw samples.
    sample_rate_Hz : the uniform rate.
    columns : column -> values at that rate (the raw ones unless ``resampled``).
    resampled : None when the raw samples were taken as uniform, else why they were
        interpolated (their largest interval deviation, their gaps).
    """

    series: Series
    sample_rate_Hz: float
    columns: dict[str, np.ndarray]
    resampled: str | None


def uniform(series: Series) -> Sampled:
    """The series on a uniform grid: its own samples when every interval lies within
    :data:`INTERVAL_TOLERANCE` of the median, else linearly interpolated onto a grid of
    about the median interval over the same span.

    Raises
    ------
    ValueError
        Most sample times repeat.
    """
    dt = np.diff(series.t_s)
    median = float(np.median(dt))
    if median <= 0:
        raise ValueError(f"{series.source}: most sample times repeat")
    deviation = float(np.max(np.abs(dt - median))) / median
    if deviation <= INTERVAL_TOLERANCE:
        return Sampled(series, series.sample_rate_Hz, series.columns, None)
    span = float(series.t_s[-1] - series.t_s[0])
    grid = np.linspace(series.t_s[0], series.t_s[-1], int(round(span / median)) + 1)
    gaps = int(np.count_nonzero(dt > 1.5 * median))
    why = (f"sample intervals deviate up to {deviation:.1%} from their median {median * 1e6:.4g} µs"
           + (f", {gaps} gaps (lost messages)" if gaps else ""))
    return Sampled(series, (grid.size - 1) / span, {c: np.interp(grid, series.t_s, v) for c, v in series.columns.items()},
                   why)


def rms_about_mean(values: np.ndarray) -> float:
    """Root mean square about the mean of raw samples (point samples of a signal not locked
    to the sampling give its RMS without bias, whatever lines alias)."""
    return float(np.sqrt(np.mean((values - values.mean()) ** 2)))


def _span(record: LogRecord) -> tuple[float, float]:
    """First and last time of the state series (of the waveform when it is all there is)."""
    series = [s for s in record.series if len(s)] or ([record.waveform] if record.waveform else [])
    if not series:
        raise NothingToAnalyse(f"{record.path} holds no message of the run's topics below {record.namespace}")
    return min(float(s.t_s[0]) for s in series), max(float(s.t_s[-1]) for s in series)


def _missing(record: LogRecord, column: str, what: str) -> str:
    names = " or ".join(providers(record.namespace, column))
    return f"no {names} in {record.path}: {what} not computed"


def drive_frequency(record: LogRecord, start_s: float, stop_s: float,
                    given_Hz: float | None) -> tuple[float | None, str]:
    """The drive frequency of the window and where it came from.

    In order: ``given_Hz``; the logged ``drive_frequency_Hz`` (electrical or samples
    topic); the ``cmd/drive`` commands (their median); else None. (It is not guessed from
    a spectrum: the arm tip's largest ultrasonic line may be a harmonic of the drive.)
    """
    if given_Hz is not None:
        return given_Hz, "given"
    source = record.source("drive_frequency_Hz")
    if source is not None:
        window = source.window(start_s, stop_s)
        if len(window):
            return float(np.median(window.columns["drive_frequency_Hz"])), source.source
    if record.drive_commands_Hz.size:
        return float(np.median(record.drive_commands_Hz)), record.topic("cmd/drive")
    return None, ""


def _channel_source(record: LogRecord, channel: Channel, start_s: float, stop_s: float,
                    f_drive: float | None) -> Sampled | None:
    """The uniformly sampled window a channel is analysed on, or None. The arm tip comes
    from the waveform when the other source has fewer than 2.5 samples per drive period."""
    source = record.source(channel.column)
    sampled = None
    if source is not None:
        window = source.window(start_s, stop_s)
        sampled = uniform(window) if len(window) >= MIN_SAMPLES else None
    if channel.column in TIP_COLUMNS and record.waveform is not None and (
            sampled is None or (f_drive is not None and sampled.sample_rate_Hz < 2.5 * f_drive)):
        wave = record.waveform.window(start_s, stop_s)
        if len(wave) > MIN_SAMPLES:
            return uniform(wave)
    return sampled


def _mean(record: LogRecord, column: str, start_s: float, stop_s: float) -> float | None:
    source = record.source(column)
    if source is None:
        return None
    window = source.window(start_s, stop_s)
    return float(window.columns[column].mean()) if len(window) else None


def run_means(record: LogRecord, start_s: float, stop_s: float) -> tuple[dict, list[str]]:
    """Mean speed, torque, powers, efficiency and stator amplitude over the window (None
    where the log lacks them), and a line per missing quantity."""
    missing = []
    omega = _mean(record, "angular_velocity_rad_s[2]", start_s, stop_s)
    torque = _mean(record, "motor_torque_Nm", start_s, stop_s)
    p_in = _mean(record, "input_power_W", start_s, stop_s)
    p_out = _mean(record, "output_power_W", start_s, stop_s)
    modal = record.source("modal_m[0]")
    amplitude = None
    if modal is not None:
        window = modal.window(start_s, stop_s)
        if len(window):
            amplitude = float(np.hypot(window.columns["modal_m[0]"], window.columns["modal_m[1]"]).mean())
    if omega is None:
        missing.append(_missing(record, "angular_velocity_rad_s[2]", "speed"))
    if torque is None:
        missing.append(_missing(record, "motor_torque_Nm", "motor torque"))
    if p_in is None:
        missing.append(_missing(record, "input_power_W", "input and output power and efficiency"))
    if amplitude is None:
        missing.append(_missing(record, "modal_m[0]", "stator amplitude"))
    return {"omega_z_rad_s": omega, "speed_rpm": None if omega is None else omega * 60 / (2 * math.pi),
            "motor_torque_Nm": torque, "input_power_W": p_in, "output_power_W": p_out,
            "efficiency": p_out / p_in if p_in is not None and p_out is not None and p_in > 0 else None,
            "stator_amplitude_m": amplitude}, missing


def _sampling_notes(record: LogRecord, sampled: dict[str, Sampled], f_drive: float | None) -> list[str]:
    """A line per interpolated topic and per topic too slow for the drive line or the band."""
    notes = [f"{topic}: {why}; interpolated linearly onto a uniform grid for the spectra"
             for topic, why in sorted({(d.series.source, d.resampled) for d in sampled.values() if d.resampled})]
    for topic, rate in sorted({(d.series.source, d.sample_rate_Hz) for d in sampled.values()}):
        if f_drive is not None and rate < 2.0 * f_drive:
            full_rate = (f"{record.topic('arm_tip/waveform')} or {record.topic('samples')}"
                         if topic.endswith("/arm_tip/vibration") else record.topic("samples"))
            notes.append(f"{topic} at {rate / 1e3:.4g} kHz shows lines up to {rate / 2e3:.4g} kHz (higher ones alias): "
                         f"the drive line ({f_drive / 1e3:.4g} kHz) of its channels needs {full_rate}")
        if rate < 2.0 * RIPPLE_BAND_HZ[1]:
            notes.append(f"{topic} at {rate:.4g} Hz covers the rippling band only up to {rate / 2:.4g} Hz")
    return notes


def analyze_record(record: LogRecord, start_s: float | None = None, stop_s: float | None = None,
                   others: int = 4, drive_frequency_Hz: float | None = None) -> tuple[dict, dict[str, Sampled]]:
    """The analysis of a log's window as a JSON-ready dict, and the samples of each channel.

    Parameters
    ----------
    record : what the log holds.
    start_s, stop_s : the window (default: from :data:`DEFAULT_START_S` after the first
        sample, at most half the record, to the end).
    others : other peaks listed per channel.
    drive_frequency_Hz : the drive frequency (default: from the log, see :func:`drive_frequency`).

    Returns
    -------
    result : ``log``, ``namespace``, ``time_origin_s`` (see
        :class:`~trum_ros.io.published_log.LogRecord`), ``window_s``, ``samples`` and ``sample_rate_Hz`` (of
        the first channel's source), ``tip_from_waveform``, ``drive_frequency_Hz`` (None when
        unknown) and its ``drive_frequency_source``, ``ripple_band_Hz``, ``means``, ``peaks``,
        ``rms`` (channel -> RMS about the mean of its raw samples, in the channel's unit),
        ``sources`` (channel -> topic, sample rate, whether resampled), ``missing`` and
        ``notes`` (one line each), ``table``.
    sampled : channel name -> the samples it was analysed on.

    Raises
    ------
    NothingToAnalyse
        Neither a channel nor a mean can be computed in the window.
    """
    t0, t1 = _span(record)
    start = min(t0 + DEFAULT_START_S, t0 + 0.5 * (t1 - t0)) if start_s is None else start_s
    stop = t1 + 1.0 if stop_s is None else stop_s
    f_drive, f_source = drive_frequency(record, start, stop, drive_frequency_Hz)
    notes = list(record.notes)
    missing = []
    rows: list[ChannelPeaks] = []
    sampled: dict[str, Sampled] = {}
    unanalysed: dict[str, list[str]] = {}
    rms: dict[str, float] = {}
    for channel in CHANNELS:
        try:
            data = _channel_source(record, channel, start, stop, f_drive)
            if data is not None:
                rows.append(signal_peaks(channel, data.columns[channel.column], data.sample_rate_Hz, f_drive, others))
        except ValueError as exc:  # sample times that do not advance, a rate below the rippling band
            notes.append(f"{channel.name} not analysed: {exc}")
            continue
        if data is None:
            held = record.source(channel.column)
            why = (f"no {' or '.join(providers(record.namespace, channel.column))} in {record.path}" if held is None
                   else f"{held.source} has under {MIN_SAMPLES} samples in the window")
            unanalysed.setdefault(why, []).append(channel.name)
            continue
        sampled[channel.name] = data
        rms[channel.name] = rms_about_mean(channel.scale * channel.prepare(data.series.columns[channel.column]))
    missing += [f"{why}: {', '.join(names)} not analysed" for why, names in unanalysed.items()]
    means, missing_means = run_means(record, start, stop)
    if not rows and all(v is None for v in means.values()):
        raise NothingToAnalyse(f"{record.path} holds nothing to analyse in the window [{start:g}, {stop:g}) s: "
                               + "; ".join(missing + missing_means))
    missing += missing_means
    if f_drive is None:
        missing.append(f"no {record.topic('electrical')}, {record.topic('samples')} or {record.topic('cmd/drive')} "
                       f"in {record.path}: no drive frequency, drive line not computed (give it with --drive-frequency)")
    notes += _sampling_notes(record, sampled, f_drive)
    first = next(iter(sampled.values()), None)
    window = first.series if first is not None else None
    result = {"log": record.path, "namespace": record.namespace, "time_origin_s": record.time_origin_s,
              "window_s": [float(window.t_s[0]), float(window.t_s[-1])] if window is not None else [start, stop],
              "samples": len(window) if window is not None else 0,
              "sample_rate_Hz": first.sample_rate_Hz if first is not None else None,
              "tip_from_waveform": record.waveform is not None and any(
                  d.series.source == record.waveform.source for d in sampled.values()),
              "drive_frequency_Hz": f_drive, "drive_frequency_source": f_source,
              "ripple_band_Hz": list(RIPPLE_BAND_HZ), "means": means, "peaks": peaks_to_dict(rows), "rms": rms,
              "sources": {name: {"topic": d.series.source, "sample_rate_Hz": d.sample_rate_Hz,
                                 "shows_up_to_Hz": 0.5 * d.sample_rate_Hz, "resampled": d.resampled is not None}
                          for name, d in sampled.items()},
              "missing": missing, "notes": notes,
              "table": format_peak_table(rows, f_drive) if rows else ""}
    return result, sampled
