"""A discrete linear model of the servo plant at the servo rate, fitted to a measured FRF.

The model, from u at sample k to the head (m) read at sample k, is

    H(z) = z⁻¹·B(z⁻¹) / ((1 − z⁻¹)ⁱ·A(z⁻¹)),
    A = 1 + a₁z⁻¹ + … + a_na·z⁻ⁿᵃ,  B = b₀ + b₁z⁻¹ + … + b_nb·z⁻ⁿᵇ,

strictly proper (the head read at k has not yet felt u[k]) with ``integrators`` poles fixed
at z = 1 (the TRUM as a speed source: one). B and A are fitted to the measured lines by
linearised least squares in the frequency domain (Levy's equation error B − G·A with
G = H·(1 − z⁻¹)ⁱ·z, iterated after Sanathanan and Koerner: each pass divides by the last
pass's |A| so that it minimises the output error B/A − G), weighted by 1/|G| so that the
error is relative (what dB and degrees measure), on the lines where the coherence exceeds
a threshold. :func:`fit_lowest` tries orders from the lowest up and keeps the first whose
error is within the tolerance. The model is exported as a python-control ``StateSpace``
(:meth:`LinearPlant.system`) and as plain arrays A, B, C, D and dt in ``.npz`` or
``.json`` (:meth:`LinearPlant.save`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import control
import numpy as np

from trum_ros.model.parameter import ParameterError
from trum_ros.servo.frf import FrequencyResponse, errors_dB_deg, response_of

#: Sanathanan–Koerner passes: the output error settles within a few
_PASSES = 30


@dataclass
class LinearPlant:
    """A discrete state-space plant model and where it holds.

    Attributes
    ----------
    a, b, c, d : the state-space matrices (u one input, the head in metres one output).
    dt_s : the sample period.
    poles, zeros, integrators : the fitted orders (na, nb) and the fixed poles at z = 1.
    valid : where it holds: the input it was fitted for, the excitation RMS range, the band,
        the fit's errors and the measurement's settings (free-form, JSON-safe).
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt_s: float
    poles: int
    zeros: int
    integrators: int
    valid: dict = field(default_factory=dict)

    @classmethod
    def of(cls, system: control.LTI, poles: int, zeros: int, integrators: int, valid: dict) -> "LinearPlant":
        """From a discrete python-control system."""
        ss = control.ss(system)
        return cls(np.asarray(ss.A), np.asarray(ss.B), np.asarray(ss.C), np.asarray(ss.D), float(ss.dt),
                   poles, zeros, integrators, valid)

    def system(self) -> control.StateSpace:
        """The model as a python-control discrete ``StateSpace``."""
        return control.ss(self.a, self.b, self.c, self.d, self.dt_s)

    def response(self, frequency_Hz: np.ndarray) -> np.ndarray:
        """The model's frequency response (m per unit u)."""
        return response_of(self.system(), frequency_Hz)

    def _arrays(self) -> dict:
        return {"A": self.a, "B": self.b, "C": self.c, "D": self.d, "dt_s": self.dt_s, "poles": self.poles,
                "zeros": self.zeros, "integrators": self.integrators}

    def save(self, path: Path) -> Path:
        """Write the model to ``path``: ``.npz`` (arrays, ``valid`` as a JSON string) or
        ``.json`` (nested lists).

        Raises
        ------
        ParameterError
            Another suffix.
        """
        path = Path(path)
        if path.suffix == ".npz":
            np.savez(path, **self._arrays(), valid=json.dumps(self.valid))
        elif path.suffix == ".json":
            arrays = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self._arrays().items()}
            path.write_text(json.dumps({**arrays, "valid": self.valid}, indent=2))
        else:
            raise ParameterError(f"{path}: a linear plant is saved as .npz or .json")
        return path

    @classmethod
    def load(cls, path: Path) -> "LinearPlant":
        """Read a model :meth:`save` wrote."""
        path = Path(path)
        if path.suffix == ".npz":
            with np.load(path) as data:
                raw = {k: data[k] for k in data.files}
            valid = json.loads(str(raw.pop("valid")))
        elif path.suffix == ".json":
            raw = json.loads(path.read_text())
            valid = raw.pop("valid")
        else:
            raise ParameterError(f"{path}: a linear plant is read from .npz or .json")
        return cls(*(np.atleast_2d(np.asarray(raw[k], dtype=float)) for k in "ABCD"), float(raw["dt_s"]),
                   int(raw["poles"]), int(raw["zeros"]), int(raw["integrators"]), valid)


def _powers(frequency_Hz: np.ndarray, dt_s: float, count: int) -> np.ndarray:
    """z⁻ᵏ at each frequency, k = 0 … count − 1: (lines, count)."""
    q = np.exp(-2j * math.pi * frequency_Hz * dt_s)
    return q[:, None] ** np.arange(count)[None, :]


def fit_transfer_function(frequency_Hz: np.ndarray, response: np.ndarray, dt_s: float, poles: int, zeros: int,
                          integrators: int = 0) -> control.TransferFunction:
    """The strictly proper discrete model of the module's form fitted to ``response`` at
    ``frequency_Hz`` (the lines to fit, no others).

    Raises
    ------
    ParameterError
        Fewer lines than unknowns.
    """
    unknowns = poles + zeros + 1
    if 2 * frequency_Hz.size < unknowns:
        raise ParameterError(f"{frequency_Hz.size} lines cannot fit {unknowns} coefficients")
    q = np.exp(-2j * math.pi * frequency_Hz * dt_s)
    target = response * (1.0 - q) ** integrators / q
    qa, qb = _powers(frequency_Hz, dt_s, poles + 1)[:, 1:], _powers(frequency_Hz, dt_s, zeros + 1)
    weight = 1.0 / np.abs(target)
    a = np.zeros(poles)
    for _ in range(_PASSES):
        scale = weight / np.abs(1.0 + qa @ a)
        # B(q) − G·(a₁q + …) = G, each line's real and imaginary part
        rows = np.hstack([qb, -target[:, None] * qa]) * scale[:, None]
        rhs = target * scale
        solution = np.linalg.lstsq(np.vstack([rows.real, rows.imag]), np.concatenate([rhs.real, rhs.imag]),
                                   rcond=None)[0]
        b, a = solution[:zeros + 1], solution[zeros + 1:]
    denominator = np.convolve(np.polynomial.polynomial.polypow([1.0, -1.0], integrators), np.concatenate([[1.0], a]))
    numerator = np.concatenate([[0.0], b])
    size = max(numerator.size, denominator.size)  # both in powers of z⁻¹: pad to the same degree in z
    return control.tf(np.pad(numerator, (0, size - numerator.size)),
                      np.pad(denominator, (0, size - denominator.size)), dt_s)


def fit_errors(model: control.LTI, frf: FrequencyResponse, mask: np.ndarray) -> tuple[float, float]:
    """Largest magnitude (dB) and phase (degrees) error of ``model`` on ``frf``'s masked lines."""
    db, deg = errors_dB_deg(frf.plant[mask], response_of(model, frf.frequency_Hz[mask]))
    return float(np.max(np.abs(db))), float(np.max(np.abs(deg)))


def fit_lowest(frf: FrequencyResponse, dt_s: float, integrators: int, coherence: float = 0.9,
               tolerance_dB: float = 1.0, tolerance_deg: float = 5.0, max_order: int = 6) -> LinearPlant:
    """The lowest-order stable model (fewest poles, then zeros) within the tolerances on the
    lines where the coherence exceeds ``coherence``; if none is, the one of least error.

    Raises
    ------
    ParameterError
        No line is coherent enough.
    """
    mask = frf.band(coherence)
    if not np.any(mask):
        raise ParameterError(f"no line has a coherence above {coherence:g}")
    f, h = frf.frequency_Hz[mask], frf.plant[mask]
    best = None
    for poles in range(max_order + 1):
        for zeros in range(max_order + 1 - poles):
            model = fit_transfer_function(f, h, dt_s, poles, zeros, integrators)
            if np.any(np.abs(control.poles(model)) > 1.0 + 1e-9):
                continue
            err_db, err_deg = fit_errors(model, frf, mask)
            score = max(err_db / tolerance_dB, err_deg / tolerance_deg)
            if best is None or score < best[0]:
                best = (score, model, poles, zeros, err_db, err_deg)
            if score <= 1.0:
                break
        if best is not None and best[0] <= 1.0:
            break
    _, model, poles, zeros, err_db, err_deg = best
    valid = {"band_Hz": [float(f.min()), float(f.max())], "coherence_above": coherence,
             "fit_error_dB": err_db, "fit_error_deg": err_deg}
    return LinearPlant.of(model, poles, zeros, integrators, valid)


def holding_range(model: LinearPlant, responses: list[FrequencyResponse], fitted_rms: float,
                  tolerance_dB: float = 2.0, tolerance_deg: float = 10.0,
                  coherence: float = 0.9) -> tuple[float, float] | None:
    """The excitation RMS range, among the measured ones, over which ``model`` predicts the
    measurement within the tolerances (on the lines of coherence above ``coherence``):
    from the fitted amplitude outwards, up to the last measured amplitude within them; None
    if it misses even the fitted one."""
    scored = sorted((frf.info["excitation_rms_u"], frf) for frf in responses)
    amplitudes = [rms for rms, _ in scored]
    within = []
    for _, frf in scored:
        mask = frf.band(coherence)
        err_db, err_deg = fit_errors(model.system(), frf, mask) if np.any(mask) else (math.inf, math.inf)
        within.append(err_db <= tolerance_dB and err_deg <= tolerance_deg)
    low = high = amplitudes.index(fitted_rms)
    if not within[low]:
        return None
    while low > 0 and within[low - 1]:
        low -= 1
    while high < len(amplitudes) - 1 and within[high + 1]:
        high += 1
    return amplitudes[low], amplitudes[high]
