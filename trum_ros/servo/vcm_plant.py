"""The NSS benchmark's voice-coil-motor (VCM) actuator: the plant and its variants, sampled
exactly with the hold and the input delay.

``hdd_plantparam_v1.m`` / ``make_plant.m``: the arm as an equivalent mass (m = 1 g, force
constant Kf = 0.9512 N/A, rotary actuator treated as translational) whose head position
answers the coil current through a sum of modes g·/(s² + 2ζωs + ω²): the rigid body (with
a 90 Hz pivot, ζ = 0.5) and resonances at 4.1, 8.2, 12.3, 16.4 kHz (ζ = 0.02) and 3 and
5 kHz (the small 0.01 and 0.03 modes). The benchmark's variants move the resonances by
±5–15 % and flip the 3/5 kHz modes' sign (``pert_idx``, 10 plants), and scale the loop gain
by 0, +10, −10 % (``DeltaKp``): 30 cases. The plant is sampled at the output hold period
with a zero-order hold and the computation delay (``SetPlantModel.m`` sets it as the
plant's InputDelay, ``evperf.m`` samples it at Tu = Ts/2): exact, the delay shorter than
the hold adds one state, the input of the period before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from trum_ros.model.parameter import ParameterError, param, validate
from trum_ros.servo.sectors import SectorTiming

PLANT = "NSS/IEEJ HDD benchmark Ver.1 (hdd_plantparam_v1.m)"
#: nominal modes (MechFn0, MechZeta0, MechGain0)
MODE_FREQUENCY_HZ = (90.0, 4100.0, 8200.0, 12300.0, 16400.0, 3000.0, 5000.0)
MODE_DAMPING = (0.5, 0.02, 0.02, 0.02, 0.02, 0.005, 0.001)
MODE_GAIN = (1.0, -1.0, 1.0, -1.0, 1.0, 0.01, 0.03)
#: multiplicative frequency shifts (DeltaFn rows) and gain changes (DeltaGain rows)
_DELTA_FN = np.array([[0, 0, 0, 0, 0, 0, 0], [0, 15, 15, 10, 10, 5, 5], [0, -15, -15, -10, -10, -5, -5],
                      [0, 15, -15, -10, 10, 5, 5], [0, -15, 15, 10, -10, -5, -5]]) / 100.0
_DELTA_GAIN = np.array([[0, 0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, -200, -200]]) / 100.0
#: the variants' (DeltaFn row, DeltaGain row) (pert_idx, zero-based; variant 0 is nominal)
VARIANTS = tuple((fn, gain) for fn in range(5) for gain in range(2))
#: loop-gain perturbations (DeltaKp)
LOOP_GAINS = (1.0, 1.1, 0.9)


@dataclass
class VcmParams:
    """The VCM's physical constants and which benchmark variant it is."""

    mass_kg: float = param(1e-3, 1e-9, 10.0, description="equivalent mass of the head actuator",
                           source=f"{PLANT}: m = 1e-3 kg")
    force_constant_N_A: float = param(0.9512, 1e-6, 1e3, unit="N/A", description="equivalent force constant",
                                      source=f"{PLANT}: Kf = 0.9512 N/A")
    variant: int = param(0, 0, len(VARIANTS) - 1, unit="1",
                         description="resonance variant: 0 nominal, 1–9 the benchmark's perturbed plants",
                         source=f"{PLANT}: pert_idx (10 plants)")
    loop_gain: float = param(1.0, 0.1, 10.0, unit="1", description="gain perturbation of the plant",
                             source=f"{PLANT}: DeltaKp = [0, 10, -10] %")
    full_order: bool = param(True, description="all modes (Pf); false: the rigid body only (Pn)",
                             source="NSS evperf.m simulates the full-order plants Pfpert")

    def __post_init__(self) -> None:
        validate(self)

    def modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(frequency Hz, damping, gain) of this variant's modes (MechFn, MechZeta, MechGain)."""
        fn_row, gain_row = VARIANTS[self.variant]
        count = len(MODE_FREQUENCY_HZ) if self.full_order else 1
        freq = np.array(MODE_FREQUENCY_HZ) * (1.0 + _DELTA_FN[fn_row])
        gain = np.array(MODE_GAIN) * (1.0 + _DELTA_GAIN[gain_row])
        return freq[:count], np.array(MODE_DAMPING)[:count], gain[:count]


def continuous_plant(params: VcmParams) -> control.StateSpace:
    """Head position (m) per coil current (A): Kg·Σ g/(s² + 2ζωs + ω²), Kg = Kf/m, times the
    loop gain (make_plant.m, SetPlantModel.m)."""
    scale = params.loop_gain * params.force_constant_N_A / params.mass_kg
    total = None
    for f, zeta, g in zip(*params.modes()):
        w = 2.0 * math.pi * f
        mode = control.ss([[0.0, 1.0], [-w * w, -2.0 * zeta * w]], [[0.0], [g * scale]], [[1.0, 0.0]], [[0.0]])
        total = mode if total is None else control.parallel(total, mode)
    return total


def sampled_plant(plant: control.StateSpace, period_s: float, delay_s: float) -> control.StateSpace:
    """``plant`` behind a zero-order hold of ``period_s`` and an input delay ``delay_s`` <
    ``period_s``, sampled exactly: over the first ``delay_s`` of a period the previous input
    still acts (one more state holds it)."""
    if not 0.0 <= delay_s < period_s:
        raise ParameterError(f"delay {delay_s:g} s must be in [0, {period_s:g}) s")
    if delay_s == 0.0:
        return control.c2d(plant, period_s, method="zoh")
    late = control.c2d(plant, period_s - delay_s, method="zoh")
    early = control.c2d(plant, delay_s, method="zoh")
    n = plant.nstates
    a = np.zeros((n + 1, n + 1))
    a[:n, :n] = late.A @ early.A
    a[:n, n:] = late.A @ early.B
    b = np.vstack([late.B, [[1.0]]])
    c = np.hstack([plant.C, [[0.0]]])
    return control.ss(a, b, c, [[0.0]], period_s)


def vcm_plant(params: VcmParams, timing: SectorTiming) -> control.StateSpace:
    """The VCM at the output hold period, with the computation delay: metres per ampere."""
    return sampled_plant(continuous_plant(params), timing.hold_period_s, timing.computation_delay_s)


def vcm_plant_held_over_sample(params: VcmParams, timing: SectorTiming) -> control.StateSpace:
    """The VCM at the sample period Ts with its input held over the whole sample (a
    single-rate controller's u, both halves of the multirate output alike) and the
    computation delay: the reference of its FRF from u measured at Ts."""
    return sampled_plant(continuous_plant(params), timing.sample_period_s, timing.computation_delay_s)
