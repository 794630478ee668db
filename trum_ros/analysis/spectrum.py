"""Amplitude spectra and peak picking of uniformly sampled signals."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: The rippling band of the thesis's spectra (chapter 6).
RIPPLE_BAND_HZ = (100.0, 3000.0)


@dataclass(frozen=True)
class Peak:
    """One spectral line: frequency and single-sided amplitude (signal units)."""

    frequency_Hz: float
    amplitude: float


def amplitude_spectrum(signal: np.ndarray, sample_rate_Hz: float, padding: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum with a Hann window, mean removed, on ``padding``
    times the record's bins (zero-padded: the same resolution, sampled finer).

    A sinusoid of amplitude A on a bin reads A; between bins the Hann window's scalloping
    loses at most 15 %, which :func:`peak_in_band` recovers by interpolation.
    """
    x = np.asarray(signal, dtype=float)
    x = x - x.mean()
    window = np.hanning(x.size)
    n = padding * x.size
    spectrum = np.abs(np.fft.rfft(x * window, n)) * 2.0 / window.sum()
    return np.fft.rfftfreq(n, 1.0 / sample_rate_Hz), spectrum


def peak_in_band(signal: np.ndarray, sample_rate_Hz: float, band_Hz: tuple[float, float], padding: int = 1) -> Peak:
    """Largest line of ``signal`` within ``band_Hz``, refined by Hann-window interpolation,
    or with ``padding`` > 1 read off the zero-padded spectrum (a decaying line, which the
    interpolation of a steady sinusoid misplaces by up to a bin, measured 8 % on a 25 ms
    record of a 330 Hz ring).

    Raises
    ------
    ValueError
        The band holds no frequency bin of this record.
    """
    freq, spec = amplitude_spectrum(signal, sample_rate_Hz, padding)
    inside = np.flatnonzero((freq >= band_Hz[0]) & (freq <= band_Hz[1]))
    if inside.size == 0:
        raise ValueError(f"band {band_Hz} Hz holds no bin: record of {signal.size} samples at {sample_rate_Hz} Hz")
    k = int(inside[np.argmax(spec[inside])])
    if padding == 1 and 0 < k < spec.size - 1 and spec[k] > 0:
        # Hann window: the ratio of neighbouring bins gives the offset d in bins.
        left, right = spec[k - 1], spec[k + 1]
        if right >= left:
            ratio = right / spec[k]
            d = (2 * ratio - 1) / (ratio + 1)
        else:
            ratio = left / spec[k]
            d = -(2 * ratio - 1) / (ratio + 1)
        d = float(np.clip(d, -0.5, 0.5))
        correction = 1.0 if d == 0 else abs(np.pi * d * (1 - d * d) / np.sin(np.pi * d))
        df = freq[1] - freq[0]
        return Peak(float(freq[k] + d * df), float(spec[k] * correction))
    return Peak(float(freq[k]), float(spec[k]))


def line_phasor(signal: np.ndarray, sample_rate_Hz: float, frequency_Hz: float) -> complex:
    """Complex amplitude c of the line at a known frequency, signal ≈ Re(c·e^{iωt}) + a + b·t.

    Hann-weighted least squares on cos, sin, a constant and a ramp: exact for a record
    holding that sinusoid whatever its length, unbiased by a slow drift (a rotor still
    settling), and the weighting suppresses leakage from strong lines elsewhere (a tilt
    ringing at kHz a thousand times larger than the drive line).
    """
    x = np.asarray(signal, dtype=float)
    t = np.arange(x.size) / sample_rate_Hz
    basis = np.column_stack([np.cos(2 * np.pi * frequency_Hz * t), np.sin(2 * np.pi * frequency_Hz * t),
                             np.ones_like(t), t - t.mean()])
    weight = np.sqrt(np.hanning(x.size) + 1e-12)[:, None]
    coef, *_ = np.linalg.lstsq(basis * weight, x * weight[:, 0], rcond=None)
    return complex(coef[0], -coef[1])


def line_amplitude(signal: np.ndarray, sample_rate_Hz: float, frequency_Hz: float) -> float:
    """Amplitude of the line at a known frequency (see :func:`line_phasor`)."""
    return abs(line_phasor(signal, sample_rate_Hz, frequency_Hz))
