"""Instabilities of the rotor's tilt: the averaged model grows (or damps) a seeded tilt as the
resolved model does, and the switch-off flutter is the contact layer's doing.

A growth rate is the slope of log |tilt| over a window that starts after the seed's first
transient; the seed is far below anything that changes the motion, so the rate is the
linear mode's.
"""

import numpy as np
import pytest

from conftest import params
from trum_ros.model.api import DriveCommand
from trum_ros.model.averaged import AveragedStepper
from trum_ros.model.resolved import ResolvedStepper

#: 4 circumferential nodes per tooth in the resolved model: the rates with 8 agree to 1 %
COARSE = "contact.nodes_per_tooth=4"
SEED = "imperfection.initial_tilt_x_rad=1e-9"
#: the drive off, the rotor sliding at 120 rad/s over the still teeth, seated in the
#: contact layer from the start (no bounce)
SLIDING = ("drive.amplitude_A_V=0", "drive.amplitude_B_V=0", "solver.initial_spin_rad_s=-120", SEED, COARSE)
#: the drive on under 1.2 mN·m (≈ 2/3 of stall), started at its steady speed (−64.7 rad/s,
#: averaged): the friction's tilt moment drives the tilt whirl
DRIVEN = ("load.torque_z_Nm=0.0012", "solver.initial_spin_rad_s=-64.7", SEED, COARSE)


def growth_rate(tr, start_s: float) -> float:
    """Slope of log |tilt| from ``start_s`` to the end of ``tr`` (1/s)."""
    tilt = np.hypot(*tr.tilt_rad.T)
    keep = tr.t_s >= start_s
    return float(np.polyfit(tr.t_s[keep], np.log(tilt[keep]), 1)[0])


@pytest.mark.parametrize("overrides, duration_s, start_s, rel", [
    # measured: 622.6 /s resolved, 612.5 /s averaged (1.6 %; before the averaged step
    # resolved the rotor's modes: −190 /s)
    pytest.param(SLIDING, 8e-3, 2e-3, 0.05, id="sliding"),
    # measured: 133.5 /s resolved, 125.3 /s averaged (6 %)
    pytest.param(DRIVEN, 15e-3, 5e-3, 0.15, id="driven"),
])
def test_the_averaged_model_grows_a_seeded_tilt_as_the_resolved_one(overrides, duration_s, start_s, rel):
    p = params("hdd_pull_spring", *overrides)
    resolved, averaged = (growth_rate(cls(p).advance(duration_s), start_s) for cls in (ResolvedStepper, AveragedStepper))
    assert resolved > 50.0  # a growing mode: the test would pass on two decaying ones too
    assert averaged == pytest.approx(resolved, rel=rel)


def _switch_off_growth_rate(stepper_class, *overrides: str) -> float:
    """The tilt's growth rate over the first 1.6 ms after the drive is switched off at
    120 rad/s (1e-12 rad seed): the rotor falls onto the still teeth and bounces on the
    contact layer."""
    stepper = stepper_class(params("hdd_pull_spring", "solver.initial_spin_rad_s=-120",
                                   "imperfection.initial_tilt_x_rad=1e-12", COARSE, *overrides))
    stepper.advance(2e-3)
    stepper.set_drive(DriveCommand.off(121e3))
    tr = stepper.advance(1.8e-3)
    return growth_rate(tr, tr.t_s[0] + 0.2e-3)


@pytest.mark.parametrize("stepper_class", [ResolvedStepper, AveragedStepper], ids=["resolved", "averaged"])
def test_the_switch_off_flutter_is_parametric_pumping_by_the_elastic_contact_layer(stepper_class):
    """The bouncing rotor switches the contact's tilt stiffness on and off at the ≈ 25 kHz
    axial mode, which the default layer (c_V/k_R = 0.1 µs: ζ ≈ 0.008 there) hardly damps:
    the tilt grows at ≈ 10,000 /s (measured over this window: resolved 10,230 /s, averaged
    11,030 /s). Ten times the damping (ζ ≈ 0.08) stops the bounce, and with it the flutter
    (measured: resolved −1,360 /s, averaged −2,590 /s)."""
    default = params().contact.damping_Pa_s_m
    assert _switch_off_growth_rate(stepper_class) > 5e3
    assert _switch_off_growth_rate(stepper_class, f"contact.damping_Pa_s_m={10 * default}") < 0.0
