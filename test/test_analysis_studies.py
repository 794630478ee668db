"""What the studies show (thesis chapters 6 and 7), on a quick motor with fewer contact nodes.

Every number here is what this model does with its documented parameters; none was tuned
toward the thesis. docs/thesis_comparison.md gives the full-resolution numbers.
"""

from __future__ import annotations

import functools

import pytest

from conftest import params, warm_start
from trum_ros.analysis.speed_torque import no_load_speed_rad_s
from trum_ros.analysis.studies import (mode_frequency_Hz, retuned, speed_torque_study, thesis_cases_study,
                                      vibration_metrics, with_values)
from trum_ros.analysis.sweep import InProcessRunner
from trum_ros.model.params import ModelParams
from trum_ros.model.stator import build_stator

QUICK = ("contact.nodes_per_tooth=4", "contact.nodes_radial=2")
#: Speed–torque points need fewer still: 72 nodes change the torque by ~5 %, not its trends.
TINY = ("contact.nodes_per_tooth=2", "contact.nodes_radial=1")
RUNNER = InProcessRunner()


@functools.lru_cache(maxsize=None)
def _preload_family() -> dict:
    """Preloads 1–4.5 N (no-load speeds measured 84, 38, 16, 8.3 rad/s: the search's guesses)."""
    return speed_torque_study(params("hdd_pull_spring", *TINY), "spring.preload_N", (1.0, 2.5, 3.5, 4.5), RUNNER,
                              speeds=5, guess_rad_s=(-80.0, -35.0, -15.0, -8.0), tolerance_rad_s=0.5)


def test_preload_up_lowers_no_load_speed_and_raises_stall_torque():
    summary = _preload_family()["summary"]
    no_load = [abs(s["no_load_speed_rad_s"]) for s in summary]
    stall = [abs(s["stall_torque_Nm"]) for s in summary]
    assert all(a > b for a, b in zip(no_load, no_load[1:])) and no_load[-1] > 0
    assert all(a < b for a, b in zip(stall, stall[1:]))


def test_efficiency_peaks_at_an_intermediate_preload_and_power_peaks_lower():
    """Below the loaded resonance a higher preload lowers the wave amplitude, so the modal
    damping loss (∝ amplitude²) falls faster than the output and the efficiency rises; near
    stall the rotor sits so deep in the wave that its contact reaches the backward-moving
    part (thesis Fig 7.10) and the output collapses. The output power peaks at a lower
    preload than the efficiency (section 7.3.1: high power is not high efficiency). With the
    teeth's inertia the efficiency still rises at 3.5 N (measured 7.3, 17.5, 19.5, 14.6 % at
    1, 2.5, 3.5, 4.5 N), so the family reaches 4.5 N to show the fall."""
    summary = _preload_family()["summary"]
    efficiency = [s["max_efficiency"] for s in summary]
    peak = max(efficiency)
    assert 0 < efficiency.index(peak) < len(efficiency) - 1
    assert peak > 1.05 * efficiency[0] and peak > 1.05 * efficiency[-1]
    power = [s["max_output_power_W"] for s in summary]
    assert all(a > b for a, b in zip(power, power[1:]))
    # every point's efficiency is τ·ω / P_in and lies in [0, 1) (the no-load point's
    # residual torque may leave it a hair below 0)
    for point in _preload_family()["points"]:
        assert -0.01 < point["efficiency"] < 1.0
        assert point["efficiency"] == pytest.approx(point["output_power_W"] / point["input_power_W"])


def test_tooth_height_up_raises_no_load_speed_at_the_same_detuning():
    """Taller teeth lengthen the lever arm but, with their inertia, lower the mode: driven the
    same 0.4 kHz below each one's own mode, 0.85 mm teeth run faster than 0.4 mm ones, but
    far less than the massless teeth of section 7.3.2 would (measured 86.6 against 82.3 rad/s;
    the crest speed at resonance: 0.88 against 0.76 m/s)."""
    def at_height(h: float) -> ModelParams:
        p = params("hdd_pull_spring", *TINY, f"teeth.height_m={h}")
        return with_values(p, {"drive.frequency_Hz": build_stator(p.stator, p.teeth).frequency_Hz - 0.4e3})
    short, tall = (no_load_speed_rad_s(at_height(h), guess, tolerance_rad_s=1.0)
                   for h, guess in ((0.4e-3, -60.0), (0.85e-3, -70.0)))
    assert abs(tall) > 1.02 * abs(short)


@functools.lru_cache(maxsize=None)
def _cases() -> dict:
    cases = {f"case{k}": params(f"thesis_case{k}", *QUICK, warm_start(f"thesis_case{k}")) for k in range(1, 5)}
    result = thesis_cases_study(cases, RUNNER, duration_s=0.012, settle_s=0.005, scatter_rms_m=10e-9, scatter_seed=7)
    return {(row["case"], row["teeth"]): row for row in result["rows"]}


def test_cylinder_spring_ripples_more_at_its_lower_radial_mode():
    rows = _cases()
    for pull, cylinder in (("case1", "case2"), ("case3", "case4")):
        p, c = rows[(pull, "perfect")], rows[(cylinder, "perfect")]
        assert c["ripple_radial_nm"] > 3 * p["ripple_radial_nm"]
        assert p["ripple_frequency_Hz"] == pytest.approx(1031.0, rel=0.1)  # √(k_r/m)/2π, Table 4.6
        assert c["ripple_frequency_Hz"] == pytest.approx(327.0, rel=0.1)


def test_drive_line_needs_broken_periodicity_and_hardly_depends_on_spring_or_case():
    """With perfect teeth the drive line is rounding noise; a 10 nm tooth-height scatter
    gives one. At 121 kHz the rotor is far above every spring mode (≤ 1 kHz), so its
    response to the scattered teeth's drive-frequency forces is set by its own mass and
    inertia and by the contact layer, the same in all four cases: spring and tilt/bias
    change the line by a few per cent at most (the thesis's cylinder-vs-pull difference
    in Table 6.6 has no counterpart here)."""
    rows = _cases()
    reference = rows[("case1", "scatter")]
    for case in ("case1", "case2", "case3", "case4"):
        perfect, scatter = rows[(case, "perfect")], rows[(case, "scatter")]
        for axis in ("ultrasonic_radial_nm", "ultrasonic_axial_nm"):
            assert perfect[axis] < 0.02 * scatter[axis], (case, axis)
            assert scatter[axis] == pytest.approx(reference[axis], rel=0.1), (case, axis)
        # the scatter hardly changes the rippling (measured: 7–11 % more in cases 1, 2 and 4,
        # 20 % of case 3's 2.2 nm, the smallest)
        assert scatter["ripple_radial_nm"] == pytest.approx(perfect["ripple_radial_nm"], rel=0.25)


def test_bias_torque_raises_the_ripple_only_once_it_outweighs_the_initial_tilt():
    """The ripple is the spring's radial mode rung by the lateral drag of a tilted rotor.
    The cases' 2e-4 N·m bias holds the rotor at a steady tilt of ~1.6 µrad against the
    contact's tilt stiffness (a steady ~1.2 mN lateral drag: a steady offset, not a ripple),
    well below the 10 µrad initial tilt whose release rings the spring: the bias shifts
    the ripple up or down depending on its direction. A bias of 3e-3 N·m dominates and
    multiplies the ripple. Measured (pull spring): tilt alone 7.2 nm, Table 6.1's +2e-4 N·m
    3.0 nm, −2e-4 N·m 12.0 nm, 3e-3 N·m 71 nm (the stator with massless teeth had case 3
    within 0.5–1.5× case 1; now the +2e-4 N·m bias takes 58 % of the tilt's ripple away)."""
    def ripple(case, bias):
        p = with_values(params(case, *QUICK, warm_start(case)), {"load.bias_torque_y_Nm": bias})
        return vibration_metrics(p, "resolved", duration_s=0.012, settle_s=0.005)["ripple_radial_nm"]

    rows = _cases()
    tilt_only = {"thesis_case1": rows[("case1", "perfect")]["ripple_radial_nm"],
                 "thesis_case2": rows[("case2", "perfect")]["ripple_radial_nm"]}
    dominating = {case: ripple(case, 3e-3) for case in tilt_only}
    for case, alone in tilt_only.items():
        assert dominating[case] > 3 * alone, case
    # Table 6.1's bias (cases 3, 4: +2e-4 N·m) and the opposite sign, pull spring: one on
    # each side of the tilt alone, both far from the dominating bias's ripple
    case3 = rows[("case3", "perfect")]["ripple_radial_nm"]
    opposite = ripple("thesis_case1", -2e-4)
    assert case3 < tilt_only["thesis_case1"] < opposite < dominating["thesis_case1"] / 3


def test_a_retuned_geometry_keeps_the_base_ratio_of_drive_to_mode_frequency():
    """Taller teeth add modal mass and lower the (0,4) mode; retuning moves the drive with it."""
    base = params("hdd_pull_spring")
    taller = with_values(base, {"teeth.height_m": 1.1e-3})
    tuned = retuned(base, taller)
    assert mode_frequency_Hz(taller) < mode_frequency_Hz(base)
    assert tuned.drive.frequency_Hz / mode_frequency_Hz(tuned) == pytest.approx(
        base.drive.frequency_Hz / mode_frequency_Hz(base), rel=1e-12)
    assert tuned.teeth.height_m == taller.teeth.height_m
