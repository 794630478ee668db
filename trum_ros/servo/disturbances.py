"""The NSS benchmark's disturbances as seeded sources in physical units.

Each source is defined as the benchmark's ``hdd_distparam_v1.m`` and ``Set*.m`` define it,
with its own gain and its own seed (the benchmark's seeds are 1–4, one per source):

* **repeatable runout** (:func:`repeatable_runout_m`): the 1st–3rd spindle harmonics
  (0.15, 0.03, 0.006 track) at random phases, plus the per-sector sequence written in with
  the servo pattern (``RROSequence.mat``, shipped as ``servo/data/nss_rro_sequence.txt``);
  the same every revolution. It moves the track under the head.
* **disk flutter** (:func:`flutter_m`): nine lightly damped modes, 750–5000 Hz, each
  ``A·2ζω²/(s² + 2ζωs + ω²)`` driven by white noise of unit power (``whitenoise.m``:
  randn/√(2T), held over T) and sampled at Ts; it moves the head against the track. Its
  variance is A²ζω/2 per mode (the integral of its spectrum under white noise of two-sided
  density ½ per Hz).
* **sensor noise** (:func:`sensor_noise_m`): white, σ = 0.015 track, added to the PES.
* **force disturbance** (:func:`force_disturbance_A`): white at the plant input, σ = 1e-4·√2 A
  at Tu = Ts/2 (``AmpForceDist``·whitenoise(N, Tu)), as VCM current; the TRUM gets it as
  the torque the VCM's force constant and the arm make of it
  (:func:`force_torque_Nm`).

The benchmark states its amplitudes in tracks of 254 nm; here they are metres (the pitch is
a parameter of the run, the disturbance is not) and the force is in ampere of VCM current.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from importlib import resources

import numpy as np
from scipy import signal

from trum_ros.model.parameter import ParameterError, param, validate
from trum_ros.servo.sectors import SectorTiming

DIST = "NSS/IEEJ HDD benchmark Ver.1 (hdd_distparam_v1.m)"
#: the benchmark's track pitch: its amplitudes are in these tracks
NSS_PITCH_M = 254e-9
#: the benchmark's scl = √(2 Ts) at its 220 sectors and 7200 rpm (s^½)
_SCL = math.sqrt(2.0 * 60.0 / 7200.0 / 220.0)
#: the sources, in the order of :data:`DEFAULT_SEEDS`
SOURCES = ("rro", "flutter", "noise", "force")
#: the benchmark's seeds (Seed_RRODist, Seed_FlutterDist, Seed_SensorNoise, Seed_ForceDist)
DEFAULT_SEEDS = {"rro": 4, "flutter": 3, "noise": 2, "force": 1}


def rro_sequence_track() -> np.ndarray:
    """The benchmark's written-in runout of one revolution (220 sectors, tracks of 254 nm)."""
    text = resources.files("trum_ros.servo").joinpath("data/nss_rro_sequence.txt").read_text(encoding="utf-8")
    return np.loadtxt(text.splitlines())


@dataclass
class NssDisturbanceParams:
    """Amplitudes of the benchmark's disturbances (metres, ampere) and the gain of each source."""

    rro_harmonic_amplitude_m: list = param(
        [0.15 * NSS_PITCH_M, 0.03 * NSS_PITCH_M, 0.006 * NSS_PITCH_M],
        description="amplitude of the 1st, 2nd, 3rd spindle harmonic of the runout",
        source=f"{DIST}: AmpRRO = [0.15, 0.03, 0.006] track")
    written_in_rro: bool = param(
        True, description="add the per-sector written-in runout sequence (220 sectors per revolution only)",
        source="NSS benchmark RROSequence.mat, loaded by hdd_distparam_v1.m")
    flutter_frequency_Hz: list = param(
        [750.0, 780.0, 900.0, 1020.0, 1080.0, 1230.0, 1800.0, 3000.0, 5000.0],
        description="disk flutter and suspension modes", source=f"{DIST}: FlutterFreq")
    flutter_damping: list = param(
        [0.01, 0.01, 0.01, 0.01, 0.005, 0.01, 0.005, 0.002, 0.002], unit="1",
        description="damping ratio of each flutter mode", source=f"{DIST}: FlutterFreqZeta")
    flutter_amplitude_m_sqrt_s: list = param(
        [a * NSS_PITCH_M * _SCL for a in (0.09, 0.17, 0.20, 0.17, 0.06, 0.09, 0.06, 0.06, 0.12)], unit="m·√s",
        description="AmpFlutterDist of each mode: its peak gain a times √(2 Ts); driven by white noise "
                    "randn/√(2T) at the sample period T, so the flutter's power does not depend on T",
        source=f"{DIST}: AmpFlutterDist = [0.09 … 0.12]·scl track, scl = √(2 Ts) at 220 sectors, 7200 rpm")
    sensor_noise_sigma_m: float = param(
        0.015 * NSS_PITCH_M, 0.0, 1e-6, description="1σ of the PES demodulation noise",
        source=f"{DIST}: AmpSensorNoise = 1.5e-2·scl track, times whitenoise's 1/√(2 Ts)")
    force_sigma_A_sqrt_s: float = param(
        1e-4 * _SCL, 0.0, 1.0, unit="A·√s",
        description="the force disturbance's amplitude AmpForceDist: its σ at hold period T is this/√(2T)",
        source=f"{DIST}: AmpForceDist = 1.0e-4·scl A, scl = √(2 Ts) at 220 sectors, 7200 rpm")
    rro_gain: float = param(1.0, 0.0, 1e3, unit="1", description="gain on the runout (g_rro)",
                            source="NSS example1/followdemo.m: g_rro = 1")
    flutter_gain: float = param(1.0, 0.0, 1e3, unit="1", description="gain on the flutter (g_flutter)",
                                source="NSS example1/followdemo.m: g_flutter = 1")
    noise_gain: float = param(1.0, 0.0, 1e3, unit="1", description="gain on the sensor noise (g_sensor)",
                              source="NSS example1/followdemo.m: g_sensor = 1")
    force_gain: float = param(1.0, 0.0, 1e3, unit="1", description="gain on the force disturbance (g_torque)",
                              source="NSS example1/followdemo.m: g_torque = 1")

    def __post_init__(self) -> None:
        validate(self)
        if not len(self.flutter_frequency_Hz) == len(self.flutter_damping) == len(self.flutter_amplitude_m_sqrt_s):
            raise ParameterError("flutter_frequency_Hz, flutter_damping and flutter_amplitude_m_sqrt_s need one "
                                 "value per mode")

    def gain(self, source: str) -> float:
        """The gain of one of :data:`SOURCES`."""
        return getattr(self, f"{source}_gain")


def _rng(seed: int, source: str) -> np.random.Generator:
    """One generator per source: changing one source's draws leaves the others as they were."""
    return np.random.default_rng([seed, SOURCES.index(source)])


def repeatable_runout_m(params: NssDisturbanceParams, timing: SectorTiming, samples: int, seed: int) -> np.ndarray:
    """Runout of the track at each sample (SetRRO.m): harmonics at random phases plus the
    written-in sequence, repeated every revolution."""
    sectors = timing.sectors_per_revolution
    angle = 2.0 * math.pi * np.arange(sectors) / sectors
    phases = _rng(seed, "rro").uniform(0.0, 2.0 * math.pi, len(params.rro_harmonic_amplitude_m))
    one = sum(a * np.sin((h + 1) * angle + p) for h, (a, p) in enumerate(zip(params.rro_harmonic_amplitude_m, phases)))
    if params.written_in_rro:
        sequence = rro_sequence_track()
        if sequence.size != sectors:
            raise ParameterError(f"the written-in runout has {sequence.size} sectors, the timing "
                                 f"{sectors}: set written_in_rro false")
        one = one + sequence * NSS_PITCH_M
    return params.gain("rro") * np.resize(one, samples)


def flutter_modes(params: NssDisturbanceParams) -> list[signal.TransferFunction]:
    """Each flutter mode A·2ζω²/(s² + 2ζωs + ω²) (A = AmpFlutterDist): metres per unit of
    the benchmark's white noise of unit power."""
    modes = []
    for f, zeta, amplitude in zip(params.flutter_frequency_Hz, params.flutter_damping,
                                  params.flutter_amplitude_m_sqrt_s):
        w = 2.0 * math.pi * f
        modes.append(signal.TransferFunction([amplitude * 2.0 * zeta * w * w], [1.0, 2.0 * zeta * w, w * w]))
    return modes


def flutter_filters(params: NssDisturbanceParams, timing: SectorTiming) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each flutter mode discretised exactly with the hold over Ts: (numerator, denominator)."""
    filters = []
    for mode in flutter_modes(params):
        num, den, _ = signal.cont2discrete((mode.num, mode.den), timing.sample_period_s, method="zoh")
        filters.append((np.ravel(num), np.asarray(den, dtype=float)))
    return filters


def flutter_m(params: NssDisturbanceParams, timing: SectorTiming, samples: int, seed: int,
              rng: np.random.Generator | None = None, states: list[np.ndarray] | None = None) -> np.ndarray:
    """Flutter at each sample (SetFlutterDist.m): each mode's response to its own white
    noise of unit power, randn/√(2 Ts) held over Ts, discretised exactly with the hold.

    ``rng`` (default: the source's generator of ``seed``) and ``states`` (each mode's
    filter state, advanced in place; default: at rest) continue a sequence block by block.
    """
    period = timing.sample_period_s
    rng = _rng(seed, "flutter") if rng is None else rng
    total = np.zeros(samples)
    for i, (num, den) in enumerate(flutter_filters(params, timing)):
        drive = rng.standard_normal(samples) / math.sqrt(2.0 * period)
        if states is None:
            total += signal.lfilter(num, den, drive)
        else:
            response, states[i][:] = signal.lfilter(num, den, drive, zi=states[i])
            total += response
    return params.gain("flutter") * total


def sensor_noise_m(params: NssDisturbanceParams, timing: SectorTiming, samples: int, seed: int,
                   rng: np.random.Generator | None = None) -> np.ndarray:
    """White PES demodulation noise at each sample (SetSensorNoise.m); ``rng`` as :func:`flutter_m`'s."""
    rng = _rng(seed, "noise") if rng is None else rng
    return params.gain("noise") * params.sensor_noise_sigma_m * rng.standard_normal(samples)


def force_sigma_A(params: NssDisturbanceParams, timing: SectorTiming) -> float:
    """σ of the force disturbance at the output hold period (AmpForceDist/√(2T))."""
    return params.force_sigma_A_sqrt_s / math.sqrt(2.0 * timing.hold_period_s)


def force_disturbance_A(params: NssDisturbanceParams, timing: SectorTiming, samples: int, seed: int,
                        rng: np.random.Generator | None = None) -> np.ndarray:
    """White force disturbance as VCM current, (samples, outputs per sample) (SetForceDist.m);
    ``rng`` as :func:`flutter_m`'s."""
    rng = _rng(seed, "force") if rng is None else rng
    return params.gain("force") * force_sigma_A(params, timing) * rng.standard_normal((samples, timing.outputs_per_sample))


def force_torque_Nm(current_A: np.ndarray, force_constant_N_A: float, arm_length_m: float) -> np.ndarray:
    """The torque about the actuator's pivot that pushes the head as the VCM current would:
    the force Kf·i at the head, times the arm."""
    return current_A * force_constant_N_A * arm_length_m


@dataclass(frozen=True)
class Disturbances:
    """All sources of a run, one value per sample (metres; force: ampere, per output value)."""

    runout_m: np.ndarray
    flutter_m: np.ndarray
    noise_m: np.ndarray
    force_A: np.ndarray

    @classmethod
    def nss(cls, params: NssDisturbanceParams, timing: SectorTiming, samples: int, seed: int) -> Disturbances:
        """The benchmark's four sources for ``samples`` samples."""
        return cls(repeatable_runout_m(params, timing, samples, seed), flutter_m(params, timing, samples, seed),
                   sensor_noise_m(params, timing, samples, seed), force_disturbance_A(params, timing, samples, seed))

    @classmethod
    def none(cls, timing: SectorTiming, samples: int) -> Disturbances:
        """No disturbance at all."""
        zero = np.zeros(samples)
        return cls(zero, zero, zero, np.zeros((samples, timing.outputs_per_sample)))

    def __len__(self) -> int:
        return self.runout_m.size

    def __getitem__(self, samples: slice) -> Disturbances:
        """These samples of every source."""
        return Disturbances(*(getattr(self, f.name)[samples] for f in fields(self)))

    def then(self, later: Disturbances) -> Disturbances:
        """These samples followed by ``later``'s."""
        return Disturbances(*(np.concatenate([getattr(self, f.name), getattr(later, f.name)]) for f in fields(self)))


class DisturbanceStream:
    """The NSS sources without an end, generated ahead a block at a time: what a loop that
    runs until stopped (the sim node's in-loop controller) draws from.

    Block 0 is :meth:`Disturbances.nss` of ``block_samples`` samples and ``seed``; block b
    draws its white noises from generators seeded (seed, source, b), and the flutter's
    filters and the runout's phase run on across blocks (no restart at a block's edge).

    Parameters
    ----------
    params, timing, seed : as :meth:`Disturbances.nss`; ``params`` None: no disturbance.
    block_samples : samples per block, rounded up to whole revolutions (the runout repeats).
    """

    def __init__(self, params: NssDisturbanceParams | None, timing: SectorTiming, seed: int,
                 block_samples: int = 26400) -> None:
        revolution = timing.sectors_per_revolution
        self.params, self.timing, self.seed = params, timing, seed
        self.block_samples = max(1, math.ceil(block_samples / revolution)) * revolution
        self._blocks = 0
        self._flutter_states = None if params is None else [
            np.zeros(max(len(num), len(den)) - 1) for num, den in flutter_filters(params, timing)]
        self._ahead = Disturbances.none(timing, 0)

    def _next_block(self) -> Disturbances:
        n, b, timing = self.block_samples, self._blocks, self.timing
        self._blocks += 1
        if self.params is None:
            return Disturbances.none(timing, n)

        def rng(source: str) -> np.random.Generator:
            return _rng(self.seed, source) if b == 0 else np.random.default_rng([self.seed, SOURCES.index(source), b])

        p, seed = self.params, self.seed
        return Disturbances(repeatable_runout_m(p, timing, n, seed),
                            flutter_m(p, timing, n, seed, rng("flutter"), self._flutter_states),
                            sensor_noise_m(p, timing, n, seed, rng("noise")),
                            force_disturbance_A(p, timing, n, seed, rng("force")))

    def take(self, samples: int) -> Disturbances:
        """The next ``samples`` samples of every source."""
        while len(self._ahead) < samples:
            self._ahead = self._ahead.then(self._next_block())
        taken, self._ahead = self._ahead[:samples], self._ahead[samples:]
        return taken
