"""A measured frequency response as CSV and as a Bode plot (PNG), side by side.

The CSV holds one row per excited line: the plant's magnitude (dB re 1 m per unit u),
phase (degrees, unwrapped), real and imaginary parts and coherence, the sensitivity's when
it was measured, and any reference or model responses at the same lines. The plot shows
the same with the coherence below.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trum_ros.analysis.report import write_csv
from trum_ros.servo.frf import FrequencyResponse


@dataclass
class Curve:
    """One line of a Bode plot: a response at frequencies, its coherence (None: an analytic
    or fitted one, drawn as a line) and its label."""

    label: str
    frequency_Hz: np.ndarray
    response: np.ndarray
    coherence: np.ndarray | None = None


def _db(h: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(h))


def _deg(h: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(np.angle(h)))


def write_frf_csv(path: Path, frf: FrequencyResponse, others: dict[str, np.ndarray] | None = None) -> Path:
    """``frf`` (plant, sensitivity) and ``others`` (name → response at its lines) as CSV."""
    columns = {"frequency_Hz": frf.frequency_Hz, "plant_dB": _db(frf.plant), "plant_deg": _deg(frf.plant),
               "plant_re": frf.plant.real, "plant_im": frf.plant.imag, "coherence": frf.coherence}
    if frf.sensitivity is not None:
        columns.update(sensitivity_dB=_db(frf.sensitivity), sensitivity_deg=_deg(frf.sensitivity),
                       sensitivity_coherence=frf.sensitivity_coherence)
    for name, response in (others or {}).items():
        columns.update({f"{name}_dB": _db(response), f"{name}_deg": _deg(response)})
    keys = list(columns)
    return write_csv(path, [{k: float(columns[k][i]) for k in keys} for i in range(frf.frequency_Hz.size)])


def plot_bode(curves: list[Curve], title: str, path: Path, unit: str = "m/u") -> Path:
    """Magnitude, phase and (for the measured curves) coherence of ``curves``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (mag, phase, coh) = plt.subplots(3, 1, figsize=(8, 8), sharex=True,
                                          gridspec_kw={"height_ratios": [3, 3, 1.4]})
    for curve in curves:
        style = {"ls": "none", "marker": ".", "ms": 4} if curve.coherence is not None else {"lw": 1.2}
        mag.semilogx(curve.frequency_Hz, _db(curve.response), label=curve.label, **style)
        phase.semilogx(curve.frequency_Hz, _deg(curve.response), **style)
        if curve.coherence is not None:
            coh.semilogx(curve.frequency_Hz, curve.coherence, ".", ms=3)
    mag.set_ylabel(f"magnitude (dB re 1 {unit})")
    phase.set_ylabel("phase (°)")
    coh.set_ylabel("coherence")
    coh.set_ylim(0.0, 1.05)
    coh.axhline(0.9, color="k", ls=":", lw=0.8)
    coh.set_xlabel("frequency (Hz)")
    for ax in (mag, phase, coh):
        ax.grid(True, which="both", alpha=0.3)
    mag.legend(fontsize=8)
    mag.set_title(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
