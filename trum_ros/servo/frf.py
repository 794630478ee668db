"""The servo plant's frequency response, measured in the sensed loop with a multisine.

The excitation r is a random-phase multisine: one period of ``period_samples`` servo
samples excites chosen DFT lines with equal amplitude, scaled to an RMS in the units of u
(the effort on the TRUM, ampere on the VCM). ``realizations`` of it, each with its own
phases, follow one another; of each, the first ``transient_periods`` periods let the
transient die out and the next ``periods`` are kept, one block each. It is injected

* at u, the controller's output (``inject="u"``): the plant's input is u = C·e + r, so the
  plant from u to the head is H = S_yr / S_ur (closed-loop identification, unbiased by
  noise and disturbances that r does not cause), and u/r is the loop's sensitivity
  S = 1/(1 + PC) (for one input and one output the input and output sensitivities are one);
* at the PES, the controller's input (``inject="pes"``, the HDD's error-rejection
  measurement): the controller sees PES + r = S·(r + disturbances), so S = S_er / S_rr;
  this works for a multirate controller too, whose two outputs per sample have no single
  u to measure the plant from.

Open loop (``held``: u = 0, the TRUM's drive off and friction holding the rotor;
``seeking``: a constant u, the rotor at a steady speed) the "controller" is that constant
and r adds to it. y is the sensed PES (what a drive measures: the head against the track,
sensor noise included) in metres; with the target fixed it is the head's position plus the
disturbances.

H1 estimate: per excited line, the cross spectra with r averaged over the blocks,
S_xr = ⟨X·R*⟩, and the coherence γ²_xr = |S_xr|² / (S_rr·S_xx); the plant's coherence is the
smaller of y's and u's. With one realization the coherence shows noise and transients only
(a deterministic nonlinearity answers a periodic input periodically); across realizations
the nonlinear distortion, which depends on the phases, lowers it as noise does.

Every signal is differenced ``differences`` times before its DFT: ratios of spectra do not
change (the same filter on both), but a drift of that polynomial order (an integrating
plant's random walk, a seek's ramp) becomes a constant, which no excited line sees.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import control
import numpy as np

from trum_ros.model.parameter import ParameterError, param, validate
from trum_ros.servo.disturbances import Disturbances
from trum_ros.servo.plugins import Controller
from trum_ros.servo.sectors import SectorTiming
from trum_ros.servo.sensed_loop import run_sensed

#: the operating points: open loop at rest, closed loop on a track, open loop at a steady speed
OPERATING_POINTS = ("held", "tracking", "seeking")
#: where the excitation enters the loop
INJECTION_POINTS = ("u", "pes")


@dataclass
class MultisineParams:
    """The excitation and how much of it is kept."""

    period_samples: int = param(
        512, 16, 1 << 20, unit="1", description="samples per multisine period: the line spacing is the servo "
                                                "rate over this",
        source="assumed: 51.6 Hz lines at 26.4 kHz, a 19 ms period")
    f_min_Hz: float = param(0.0, 0.0, 1e7, description="lowest excited frequency (0: the first line)",
                            source="assumed: from the first line")
    f_max_Hz: float = param(0.0, 0.0, 1e7, description="highest excited frequency (0: the last line below Nyquist)",
                            source="assumed: up to the Nyquist frequency")
    lines: int = param(0, 0, 1 << 20, unit="1",
                       description="excited lines, log-spaced over the band (0: every line in it)",
                       source="assumed: every line")
    rms: float = param(1e-4, 0.0, 1e6, unit="u", description="RMS of the excitation in the units of u (the "
                                                             "TRUM's effort, the VCM's ampere)",
                       source="measured: the TRUM's effort of 1e-4 (a 0.25 m/s speed scale) moves the head "
                              "±0.5 track and holds its FRF to coherence > 0.98 (docs/frf.md)")
    realizations: int = param(3, 1, 10000, unit="1", description="random-phase multisines, one after another",
                              source="assumed: three, enough for a coherence that sees nonlinear distortion")
    transient_periods: int = param(1, 1, 10000, unit="1",
                                   description="periods of each realization run before its kept ones",
                                   source="assumed: the TRUM settles in ≈ 1 ms; the VCM's 5 kHz mode "
                                          "(ζ = 0.001, 32 ms) needs more")
    periods: int = param(1, 1, 10000, unit="1", description="periods kept of each realization (one block each)",
                         source="assumed: one; the realizations give the blocks")
    lead_s: float = param(2e-3, 0.0, 10.0, description="time at the operating point before the excitation starts",
                          source="assumed: the TRUM reaches a small steady speed in ≈ 0.3–2 ms")
    differences: int = param(1, 0, 3, unit="1", description="times every signal is differenced before its DFT",
                             source="one: an integrating plant's drift and a seek's ramp become constant")
    seed: int = param(0, 0, 2**31 - 1, unit="1", description="seed of the random phases",
                      source="assumed")

    def __post_init__(self) -> None:
        validate(self)

    @property
    def periods_per_realization(self) -> int:
        """Periods run of each realization."""
        return self.transient_periods + self.periods

    def lead_samples(self, timing: SectorTiming) -> int:
        """Samples at the operating point before the excitation."""
        return int(round(self.lead_s * timing.sample_rate_Hz))

    def total_samples(self, timing: SectorTiming) -> int:
        """Samples of the whole run."""
        return self.lead_samples(timing) + self.realizations * self.periods_per_realization * self.period_samples


def excited_lines(params: MultisineParams, sample_rate_Hz: float) -> np.ndarray:
    """The DFT lines (indices into one period's spectrum) the multisine excites.

    Raises
    ------
    ParameterError
        No line lies in the band.
    """
    n = params.period_samples
    spacing = sample_rate_Hz / n
    top = n // 2 - 1  # below the Nyquist line, whose DFT value is real
    low = max(1, math.ceil(params.f_min_Hz / spacing - 1e-9))
    high = top if params.f_max_Hz == 0.0 else min(top, math.floor(params.f_max_Hz / spacing + 1e-9))
    if high < low:
        raise ParameterError(f"no multisine line between {params.f_min_Hz:g} and {params.f_max_Hz:g} Hz "
                             f"(lines every {spacing:g} Hz)")
    if params.lines == 0 or params.lines >= high - low + 1:
        return np.arange(low, high + 1)
    return np.unique(np.round(np.geomspace(low, high, params.lines)).astype(int))


def multisine(params: MultisineParams, timing: SectorTiming) -> tuple[np.ndarray, np.ndarray]:
    """The excitation of every sample of the run (0 over the lead) and the excited lines."""
    lines = excited_lines(params, timing.sample_rate_Hz)
    n, rng = params.period_samples, np.random.default_rng(params.seed)
    parts = [np.zeros(params.lead_samples(timing))]
    for _ in range(params.realizations):
        spectrum = np.zeros(n // 2 + 1, dtype=complex)
        spectrum[lines] = np.exp(2j * math.pi * rng.random(lines.size))
        period = np.fft.irfft(spectrum, n)
        parts.append(np.tile(period * (params.rms / np.sqrt(np.mean(period ** 2))), params.periods_per_realization))
    return np.concatenate(parts), lines


class ConstantEffort:
    """The open-loop "controller": the same u every sample (0: the TRUM's drive off)."""

    def __init__(self, u: float = 0.0) -> None:
        self.u = u

    def reset(self) -> None:
        """Nothing to forget."""

    def step(self, pes_track: float, sector: int) -> float:
        return self.u


class ExcitedController:
    """``controller`` with the excitation added at its output (``at="u"``) or to the PES it
    reads (``at="pes"``), one value per sample; it runs at the controller's rate, or the
    timing's if the controller does not say."""

    def __init__(self, controller: Controller, excitation: np.ndarray, at: str, timing: SectorTiming) -> None:
        if at not in INJECTION_POINTS:
            raise ParameterError(f"inject {at!r}: one of {', '.join(INJECTION_POINTS)}")
        self.controller, self.excitation, self.at = controller, excitation, at
        self.sample_period_s = getattr(controller, "sample_period_s", timing.sample_period_s)
        self.k = 0

    def reset(self) -> None:
        self.controller.reset()
        self.k = 0

    def step(self, pes_track: float, sector: int) -> float | np.ndarray:
        r = self.excitation[self.k]
        self.k += 1
        if self.at == "pes":
            return self.controller.step(pes_track + r, sector)
        return np.asarray(self.controller.step(pes_track, sector), dtype=float) + r


@dataclass
class FrequencyResponse:
    """A measured frequency response.

    Attributes
    ----------
    frequency_Hz : the excited lines.
    plant : head position (m) per unit u at each line; NaN where u has no single value per
        sample (a multirate controller, the excitation at the PES).
    coherence : the plant's: the smaller of γ²_yr and γ²_ur.
    sensitivity : S = 1/(1 + PC) in closed loop, else None.
    sensitivity_coherence : γ² of the signal S is measured on (u or the controller's input).
    info : how it was measured (plant, operating point, amplitudes, samples, wall time).
    """

    frequency_Hz: np.ndarray
    plant: np.ndarray
    coherence: np.ndarray
    sensitivity: np.ndarray | None = None
    sensitivity_coherence: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    def band(self, threshold: float = 0.9) -> np.ndarray:
        """Mask of the lines whose plant coherence exceeds ``threshold``."""
        return self.coherence > threshold


def _blocks(signal: np.ndarray, params: MultisineParams, timing: SectorTiming, lines: np.ndarray) -> np.ndarray:
    """DFT of each kept period of ``signal`` (differenced), at ``lines``: (blocks, lines)."""
    n, d = params.period_samples, params.differences
    start0 = params.lead_samples(timing)
    out = []
    for realization in range(params.realizations):
        first = start0 + (realization * params.periods_per_realization + params.transient_periods) * n
        for p in range(params.periods):
            s = first + p * n
            out.append(np.fft.rfft(np.diff(signal[s - d:s + n], d))[lines])
    return np.array(out)


def h1(excitation: np.ndarray, output: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cross spectrum ratio S_xr / S_rr and the coherence γ²_xr of blocks (blocks, lines)."""
    s_xr = np.mean(output * excitation.conj(), axis=0)
    s_rr = np.mean(np.abs(excitation) ** 2, axis=0)
    s_xx = np.mean(np.abs(output) ** 2, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return s_xr / s_rr, np.abs(s_xr) ** 2 / (s_rr * s_xx)


def estimate(excitation: np.ndarray, u: np.ndarray | None, y: np.ndarray, sensed: np.ndarray | None,
             params: MultisineParams, timing: SectorTiming, lines: np.ndarray,
             closed_loop: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Plant, its coherence, sensitivity and its coherence from the run's signals.

    Parameters
    ----------
    excitation, y : r and the head (m), one value per sample.
    u : the plant's input per sample (None: it has no single value per sample).
    sensed : the controller's input (PES + r) when r entered at the PES, else None.
    closed_loop : whether a controller closed the loop (else no sensitivity).
    """
    r = _blocks(excitation, params, timing, lines)
    y_r, y_coherence = h1(r, _blocks(y, params, timing, lines))
    if u is None:
        plant, coherence = np.full(lines.size, np.nan + 0j), np.zeros(lines.size)
        u_r = u_coherence = None
    else:
        u_r, u_coherence = h1(r, _blocks(u, params, timing, lines))
        plant, coherence = y_r / u_r, np.minimum(y_coherence, u_coherence)
    if not closed_loop:
        return plant, coherence, None, None
    if sensed is not None:
        s, s_coherence = h1(r, _blocks(sensed, params, timing, lines))
        return plant, coherence, s, s_coherence
    return plant, coherence, u_r, u_coherence


def measure(actuator, controller: Controller | None, timing: SectorTiming, params: MultisineParams,
            inject: str = "u", bias: float = 0.0,
            disturbances: Callable[[int], Disturbances] | None = None) -> FrequencyResponse:
    """Run the sensed loop with the multisine and estimate the plant's FRF (and S).

    Parameters
    ----------
    actuator : :class:`~trum_ros.servo.sensed_loop.VcmActuator` or ``TrumActuator``.
    controller : closes the loop (tracking), or None: open loop at the constant u ``bias``.
    timing : the servo's; the target stays on track 0.
    params : the excitation.
    inject : ``"u"`` or ``"pes"`` (closed loop only).
    disturbances : makes the disturbances of a run of so many samples (None: none).

    Raises
    ------
    ParameterError
        The excitation at the PES in open loop, at u with a multirate controller, or no
        excited line.
    """
    if inject not in INJECTION_POINTS:
        raise ParameterError(f"inject {inject!r}: one of {', '.join(INJECTION_POINTS)}")
    if controller is None and inject == "pes":
        raise ParameterError("the excitation enters at the PES only with a controller in the loop")
    started = time.perf_counter()
    r, lines = multisine(params, timing)
    n = r.size
    dist = Disturbances.none(timing, n) if disturbances is None else disturbances(n)
    loop_controller = ExcitedController(ConstantEffort(bias) if controller is None else controller, r, inject,
                                        timing)
    record = run_sensed(actuator, loop_controller, timing, dist, np.zeros(n))
    u = record.u[:, 0] if np.all(record.u == record.u[:, :1]) else None
    if u is None and inject == "u":
        raise ParameterError("the controller gives two outputs per sample (a multirate output): the plant from u "
                             "needs one; inject at the PES for the sensitivity")
    y = record.pes_track * timing.track_pitch_m
    sensed = record.pes_track + r if inject == "pes" else None
    plant, coherence, s, s_coherence = estimate(r, u, y, sensed, params, timing, lines, controller is not None)
    info = {"sample_rate_Hz": timing.sample_rate_Hz, "inject": inject, "bias_u": bias,
            "excitation_rms_u": params.rms, "excitation_peak_u": float(np.max(np.abs(r))),
            "u_rms": None if u is None else float(np.std(u[params.lead_samples(timing):])),
            "head_span_m": float(np.ptp(y)), "period_samples": params.period_samples,
            "realizations": params.realizations, "periods": params.periods,
            "transient_periods": params.transient_periods, "samples": n, "simulated_s": n * timing.sample_period_s,
            "wall_s": time.perf_counter() - started}
    return FrequencyResponse(lines * timing.sample_rate_Hz / params.period_samples, plant, coherence, s,
                             s_coherence, info)


def response_of(system: control.LTI, frequency_Hz: np.ndarray) -> np.ndarray:
    """A discrete SISO system's frequency response at ``frequency_Hz`` (z = e^{jωT})."""
    z = np.exp(2j * math.pi * np.asarray(frequency_Hz) * system.dt)
    return np.asarray(system(z), dtype=complex).reshape(-1)


def errors_dB_deg(measured: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Magnitude error (dB) and phase error (degrees, wrapped to ±180°) of ``measured``
    against ``reference``."""
    ratio = measured / reference
    return 20.0 * np.log10(np.abs(ratio)), np.degrees(np.angle(ratio))
