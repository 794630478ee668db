"""Track-following figures of the PES as the NSS benchmark evaluates them, on raw samples.

``PES_PlotTD.m`` / ``evperf.m``: the PES of each servo sector over the revolutions; the
repeatable position error RPE is the per-sector mean over the revolutions, the
non-repeatable NRPE the remainder; the figures are RPEpp = max − min of the RPE and
NRPE 3σ = 3·√(mean over the sectors of the per-sector variance) (the benchmark prints
6σ/2). The PES 3σ is about its mean (``PESEval.m``). No interpolation: every sample is
counted at its own sector.

Whether the RPE is more than the NRPE's average over N revolutions (σ/√N per sector) is a
one-way analysis of variance across the sectors: the RPE's variance against the
per-sector variance over N, an F statistic ≈ 1 for a PES with no repeatable content. The test
takes the NRPE as independent from one revolution to the next: over a few revolutions a
narrow-band NRPE (the benchmark's ζ = 0.01 flutter modes ring for ≈ 2 revolutions) can
pass for repeatable; at 20 revolutions and more it does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: p-value of the F test below which the repeatable part counts as real
RRO_SIGNIFICANCE_LEVEL = 0.01


@dataclass
class FollowingMetrics:
    """Track following figures (tracks).

    Attributes
    ----------
    revolutions : revolutions the samples span (samples per sector, on average).
    pes_3sigma_track : 3σ of the PES about its mean.
    rro_3sigma_track : 3σ of the RPE across the sectors.
    nrro_3sigma_track : NRPE 3σ, 3·√(mean per-sector variance).
    rpe_pp_track : max − min of the RPE.
    pes_mean_track : mean PES (a static offset, not in the 3σ figures).
    pes_max_track : largest |PES|.
    rro_f_statistic : the RPE's variance over the NRPE's per-sector variance / N (≈ 1: no RRO;
        infinite for a PES that repeats exactly).
    rro_p_value : probability of an F this large without repeatable content.
    rro_significant : ``rro_p_value`` < :data:`RRO_SIGNIFICANCE_LEVEL`.
    """

    revolutions: int
    pes_3sigma_track: float
    rro_3sigma_track: float
    nrro_3sigma_track: float
    rpe_pp_track: float
    pes_mean_track: float
    pes_max_track: float
    rro_f_statistic: float
    rro_p_value: float
    rro_significant: bool


def pes_metrics(pes_track: np.ndarray, sector: np.ndarray, sectors_per_revolution: int) -> FollowingMetrics:
    """RPE / NRPE figures of PES samples at their sectors.

    Parameters
    ----------
    pes_track : PES samples (tracks), track following only.
    sector : each sample's servo sector, 0 … ``sectors_per_revolution`` − 1.
    sectors_per_revolution : sectors per revolution.

    Raises
    ------
    ValueError
        A sector with fewer than two samples (less than two revolutions).
    """
    pes = np.asarray(pes_track, dtype=float)
    sector = np.asarray(sector) % sectors_per_revolution
    count = np.bincount(sector, minlength=sectors_per_revolution)
    if count.min() < 2:
        raise ValueError(f"track following needs two whole revolutions; got {pes.size / sectors_per_revolution:.2f}")
    rpe = np.bincount(sector, pes, sectors_per_revolution) / count
    nrpe = pes - rpe[sector]
    variance = np.bincount(sector, nrpe * nrpe, sectors_per_revolution) / (count - 1)
    within = float(np.sum(variance * (count - 1)) / (pes.size - sectors_per_revolution))
    between = float(np.sum(count * (rpe - pes.mean()) ** 2) / (sectors_per_revolution - 1))
    # a PES with no spread at all has no repeatable content either
    f_statistic = between / within if within > 0.0 else (math.inf if between > 0.0 else 0.0)
    p_value = float(stats.f.sf(f_statistic, sectors_per_revolution - 1, pes.size - sectors_per_revolution))
    return FollowingMetrics(
        revolutions=int(round(pes.size / sectors_per_revolution)),
        pes_3sigma_track=3.0 * float(pes.std()),
        rro_3sigma_track=3.0 * float(rpe.std()),
        nrro_3sigma_track=3.0 * math.sqrt(float(variance.mean())),
        rpe_pp_track=float(np.ptp(rpe)),
        pes_mean_track=float(pes.mean()),
        pes_max_track=float(np.max(np.abs(pes))),
        rro_f_statistic=f_statistic, rro_p_value=p_value,
        rro_significant=bool(p_value < RRO_SIGNIFICANCE_LEVEL))


def sectors_of_times(t_s: np.ndarray, revolution_s: float, sectors_per_revolution: int) -> np.ndarray:
    """The nearest servo sector of each sample time, sector 0 at ``t_s[0]`` (for a servo
    rate that is not a whole multiple of the spindle's)."""
    phase = (np.asarray(t_s) - t_s[0]) / revolution_s * sectors_per_revolution
    return np.rint(phase).astype(np.int64) % sectors_per_revolution
