"""The uncertainty study: draws within the plausible ranges, the same numbers in process and
on a LocalCluster, sensitivities pooled over cases, the summary beside the thesis."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import params
from trum_ros.analysis.sweep import InProcessRunner, make_runner
from trum_ros.analysis.uncertainty import (OUTPUTS, draw_uncertain, pooled_rank_correlations,
                                           uncertainty_study)
from trum_ros.analysis.uncertainty_report import summary_markdown
from trum_ros.model.parameter import Plausible
from trum_ros.model.params import uncertain_parameters

RANGES = {"contact.damping_Pa_s_m": Plausible(5e4, 2e6, "decades: log-uniform"),
          "rotor.com_height_m": Plausible(0.0, 2e-3, "uniform"),
          "teeth.height_error_rms_m": Plausible(0.0, 100e-9, "uniform, with its own seed")}


@pytest.mark.parametrize("design", ["lhs", "sobol"])
def test_draws_fill_each_plausible_range_and_depend_only_on_the_seed(design):
    draws = draw_uncertain(RANGES, 16, 3, design)
    assert draws == draw_uncertain(RANGES, 16, 3, design) and draws != draw_uncertain(RANGES, 16, 4, design)
    for key, plausible in RANGES.items():
        values = np.array([d[key] for d in draws])
        assert np.all((plausible.lo <= values) & (values <= plausible.hi)), key
    # a stratified design puts one draw in each sixteenth of every range (log for the damping)
    strata = np.floor(16 * np.log(np.array([d["contact.damping_Pa_s_m"] for d in draws]) / 5e4) / np.log(40.0))
    assert sorted(strata) == list(range(16))
    assert len({d["teeth.height_error_seed"] for d in draws}) == 16


def test_pooled_ranking_sees_an_effect_that_differs_in_level_between_cases():
    rng = np.random.default_rng(0)
    x, noise = rng.uniform(size=20), rng.uniform(size=20)
    # case b is 100× case a: pooled raw values would rank the case, not x
    rows = [{"case": case, "x": x[i], "noise": noise[i], "y": scale * (x[i] + 0.05 * rng.normal())}
            for case, scale in (("a", 1.0), ("b", 100.0)) for i in range(20)]
    rho = pooled_rank_correlations(rows, ["x", "noise"], "y")
    assert list(rho) == ["x", "noise"] and rho["x"] > 0.9 and abs(rho["noise"]) < 0.5


def test_the_study_gives_the_same_numbers_in_process_and_on_a_two_worker_cluster():
    case = {"case1": params("thesis_case1", "contact.nodes_radial=1")}
    ranges = {key: uncertain_parameters()[key] for key in ("contact.damping_Pa_s_m", "spring.damping_ratio",
                                                           "teeth.height_error_rms_m")}
    kwargs = dict(samples=4, seed=2, model="averaged", warm_spin_rad_s=-100.0, on_s=2e-3, settle_s=0.5e-3,
                  off_s=1e-3, ranges=ranges)
    local = uncertainty_study(case, InProcessRunner(), **kwargs)
    with make_runner(workers=2) as runner:
        distributed = uncertainty_study(case, runner, **kwargs)
    # bit for bit: repr writes every float exactly, and NaN (no ripple line) as nan
    assert repr(distributed["rows"]) == repr(local["rows"])
    assert repr(distributed["nominal"]) == repr(local["nominal"])
    assert repr(distributed["ranking"]) == repr(local["ranking"])
    assert len(local["rows"]) == 4 * 2 and len(local["nominal"]) == 2 and local["failed"] == 0
    assert local["nominal"][0]["contact.damping_Pa_s_m"] == 2e5  # the case's own value, undrawn
    warm = [row for row in local["rows"] if row["start"] == "warm"]
    cold = [row for row in local["rows"] if row["start"] == "cold"]
    # a warm start runs near its initial speed, a cold one is still spinning up
    assert all(row["omega_z_rad_s"] < -80 for row in warm) and all(row["omega_z_rad_s"] > -60 for row in cold)
    assert all(math.isfinite(row[name]) for row in local["rows"]
               for name in ("ripple_radial_nm", "tilt_peak_urad", "off_tilt_peak_urad", "off_tilt_rate_1_s"))
    text = summary_markdown(local, "trum sweep uncertainty ...")
    assert "`contact.damping_Pa_s_m` | 2e+05 | 5e+04 – 2e+06 | log-uniform" in text
    assert all(description in text for description in OUTPUTS.values()) and "Table 6.2" in text
