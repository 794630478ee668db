"""The head's speed from the sensed PES alone: a critically damped α-β tracker.

A controller that sees only the PES has no speed signal; the tracker predicts the position
one sample on with the speed it holds and corrects both by the prediction's residual,
α·r and β·r/T, with α = 1 − λ², β = (1 − λ)² (the critically damped gains, Kalata 1984),
λ = exp(−2π f T) for a tracking bandwidth f.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from trum_ros.model.parameter import param, validate


@dataclass
class SpeedEstimatorParams:
    """Bandwidth of the PES speed estimate."""

    bandwidth_Hz: float = param(
        4000.0, 1.0, 1e6, description="tracking bandwidth of the α-β speed estimate",
        source="measured with the PTOS law on the TRUM at 26.4 kHz (10-track seek, NSS disturbances): 1.5 kHz "
               "lags enough to make the loop ring (PES 3σ > 100 % of track), 4 and 8 kHz settle it alike")

    def __post_init__(self) -> None:
        validate(self)


class AlphaBetaSpeed:
    """Position and speed estimate from position samples every ``period_s``."""

    def __init__(self, params: SpeedEstimatorParams, period_s: float) -> None:
        decay = math.exp(-2.0 * math.pi * params.bandwidth_Hz * period_s)
        self.alpha, self.beta, self.period_s = 1.0 - decay * decay, (1.0 - decay) ** 2, period_s
        self.reset()

    def reset(self) -> None:
        """Forget the track: the next sample starts it at rest."""
        self.position = math.nan
        self.speed = 0.0

    def shift(self, offset: float) -> None:
        """The position's origin moved by ``offset`` (a new target): keep the speed."""
        self.position += offset

    def update(self, position: float) -> float:
        """Take one position sample; returns the speed estimate."""
        if math.isnan(self.position):
            self.position = position
            return self.speed
        predicted = self.position + self.speed * self.period_s
        residual = position - predicted
        self.position = predicted + self.alpha * residual
        self.speed += self.beta * residual / self.period_s
        return self.speed
