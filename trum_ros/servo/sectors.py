"""Servo sectors and timing of the sensed loop: sample rate, hold, multirate output, delay.

A disk carries ``sectors_per_revolution`` servo bursts per track; the head reads one per
sector, so the servo rate is sectors × rpm / 60 (the NSS benchmark: 220 × 7200 / 60 =
26.4 kHz, Ts = 37.88 µs). The controller's output is held (zero-order hold) over Ts, or, with
``multirate_output``, over each half of it (the benchmark allows twice the rate at the plant
input, Tu = Ts/2). The computation delay is the time from reading a sector to the new
output reaching the actuator (the benchmark's 10 µs input delay).
"""

from __future__ import annotations

from dataclasses import dataclass

from trum_ros.model.parameter import ParameterError, param, validate

#: the benchmark's source, cited by the defaults
NSS = "NSS/IEEJ HDD benchmark Ver.1 (hdd_plantparam_v1.m)"


@dataclass
class SectorTiming:
    """Sectors, spindle speed, output hold and computation delay of the servo."""

    sectors_per_revolution: int = param(
        220, 1, 100000, unit="1", description="servo sectors per track (samples per revolution)",
        source=f"{NSS}: num_servo = 220")
    spindle_rpm: float = param(7200.0, 1.0, 1e5, description="spindle speed", source=f"{NSS}: rpm = 7200")
    multirate_output: bool = param(
        True, description="the output is held over half a sample (Tu = Ts/2) rather than a whole one",
        source=f"{NSS}: Tu = Ts/2 (the example's notch filters run at Ts/2)")
    computation_delay_s: float = param(
        10e-6, 0.0, 1.0, description="from reading a sector to the new output acting on the actuator",
        source=f"{NSS}: Td = 10 µs input delay")
    track_pitch_m: float = param(
        254e-9, 1e-9, 1e-5, description="track pitch: the unit of the PES",
        source=f"{NSS}: Tp = 2.54e-7 m (100 kTPI)")

    def __post_init__(self) -> None:
        validate(self)
        if self.computation_delay_s >= self.hold_period_s:
            raise ParameterError(f"computation_delay_s = {self.computation_delay_s:g} must be below the output "
                                 f"hold period {self.hold_period_s:g} s")

    @property
    def sample_rate_Hz(self) -> float:
        """Servo rate: sectors per second."""
        return self.sectors_per_revolution * self.spindle_rpm / 60.0

    @property
    def sample_period_s(self) -> float:
        """Ts, one sector."""
        return 1.0 / self.sample_rate_Hz

    @property
    def outputs_per_sample(self) -> int:
        """Output values per sample: 2 with the multirate output, else 1."""
        return 2 if self.multirate_output else 1

    @property
    def hold_period_s(self) -> float:
        """How long each output value is held (Ts or Ts/2)."""
        return self.sample_period_s / self.outputs_per_sample

    @property
    def revolution_s(self) -> float:
        """One spindle revolution."""
        return 60.0 / self.spindle_rpm

    @property
    def samples_per_revolution(self) -> int:
        """Samples per revolution: one per sector."""
        return self.sectors_per_revolution
