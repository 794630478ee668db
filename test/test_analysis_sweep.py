"""The sweep runner: in process and on a LocalCluster give the same numbers; study plumbing."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import no_load_rad_s, params
from trum_ros.analysis import studies
from trum_ros.analysis.speed_torque import torque_at_speed
from trum_ros.analysis.studies import Distribution, draw_samples, monte_carlo_study, rank_correlations
from trum_ros.analysis.sweep import InProcessRunner, held_spin_point, make_runner
from trum_ros.model.runs import MODELS
from trum_ros.cli import main
from trum_ros.model.params import ParameterError

#: Quick motor: fewer contact nodes (the physics tests use the full count).
QUICK = ("contact.nodes_per_tooth=4", "contact.nodes_radial=2", "solver.initial_spin_rad_s=-100")
DISTS = (Distribution("imperfection.initial_tilt_y_rad", "normal", 0.0, 5e-6),
         Distribution("teeth.height_error_rms_m", "uniform", 0.0, 10e-9))


def test_two_worker_local_cluster_equals_in_process():
    base = params("hdd_pull_spring", "contact.nodes_per_tooth=2", "contact.nodes_radial=1", *QUICK[2:])
    kwargs = dict(samples=3, seed=11, model="resolved", duration_s=2e-3, settle_s=0.5e-3)
    local = monte_carlo_study(base, DISTS, runner=InProcessRunner(), **kwargs)
    with make_runner(workers=2) as runner:
        assert "2 workers" in runner.description
        distributed = monte_carlo_study(base, DISTS, runner=runner, **kwargs)
        # a client of a running scheduler, as with --scheduler ADDRESS
        with make_runner(scheduler=runner.client.scheduler.address) as remote:
            remote_result = monte_carlo_study(base, DISTS, runner=remote, **kwargs)
    assert distributed["rows"] == local["rows"]  # bit for bit
    assert distributed["ranking"] == local["ranking"]
    assert remote_result["rows"] == local["rows"]


def test_draws_depend_only_on_the_seed():
    a, b, c = draw_samples(DISTS, 5, 3), draw_samples(DISTS, 5, 3), draw_samples(DISTS, 5, 4)
    assert a == b and a != c
    assert all(0.0 <= s["teeth.height_error_rms_m"] <= 10e-9 for s in a)
    assert len({s["teeth.height_error_seed"] for s in a}) == 5


def test_distribution_parsing():
    d = Distribution.parse("load.bias_torque_y_Nm=normal:0:2e-4")
    assert (d.key, d.kind, d.a, d.b) == ("load.bias_torque_y_Nm", "normal", 0.0, 2e-4)
    assert str(d) == "load.bias_torque_y_Nm=normal:0:0.0002"
    for bad in ("load.bias_torque_y_Nm", "x=gauss:0:1", "x=normal:0", "x=normal:0:-1", "x=uniform:2:1", "x=normal:a:1"):
        with pytest.raises(ParameterError):
            Distribution.parse(bad)


def test_rank_correlation_orders_by_influence():
    rng = np.random.default_rng(0)
    inputs = {"weak": rng.normal(size=50), "strong": rng.normal(size=50), "constant": np.ones(50)}
    # amplitudes grow with the size of an imperfection whatever its sign
    output = 5 * np.abs(inputs["strong"]) + np.abs(inputs["weak"]) + 0.1 * rng.normal(size=50)
    ranks = rank_correlations(inputs, output)
    assert list(ranks)[:2] == ["strong", "weak"]
    assert ranks["strong"] > 0.8 and np.isnan(ranks["constant"])


def test_with_values_validates():
    p = params()
    assert studies.with_values(p, {"spring.preload_N": 1.5}).spring.preload_N == 1.5
    with pytest.raises(ParameterError, match="unknown parameter"):
        studies.with_values(p, {"spring.nope": 1.0})
    with pytest.raises(ParameterError, match="outside the allowed range"):
        studies.with_values(p, {"spring.preload_N": -1.0})


def test_held_spin_point_is_the_speed_torque_point():
    p = params("hdd_pull_spring", *QUICK)
    point = held_spin_point(p, -80.0)
    reference = torque_at_speed(p, -80.0)
    assert point["torque_Nm"] == pytest.approx(reference["torque_Nm"], rel=1e-12)
    assert point["efficiency"] == pytest.approx(point["torque_Nm"] * -80.0 / point["input_power_W"])


def test_models():
    assert "resolved" in MODELS
    with pytest.raises(ValueError, match="nonexistent"):
        held_spin_point(params(), -80.0, "nonexistent")


def test_sweep_command_writes_csv_png_html_json(tmp_path, capsys):
    out = tmp_path / "mc"
    argv = ["sweep", "monte-carlo", "--workers", "0", "--quiet", "--samples", "2", "--seed", "5",
            "--duration", "0.003", "--settle", "0.001", "--out", str(out),
            "--dist", "imperfection.initial_tilt_y_rad=normal:0:5e-6"]
    for override in QUICK[:2]:
        argv += ["--set", override]
    assert main(argv) == 0
    assert "index.html" in capsys.readouterr().out
    for name in ("samples.csv", "ranking.csv", "results.json", "monte_carlo.png", "index.html"):
        assert (out / name).is_file(), name
    result = json.loads((out / "results.json").read_text())
    assert result["samples"] == 2 and len(result["rows"]) == 2
    assert "--seed 5" in result["command"]
    page = (out / "index.html").read_text()
    assert "monte_carlo.png" in page and "Spearman" in page
    assert (out / "samples.csv").read_text().splitlines()[0].startswith("sample,imperfection.initial_tilt_y_rad")


def test_sweep_command_rejects_bad_input(tmp_path, capsys):
    assert main(["sweep", "monte-carlo", "--workers", "0", "--out", str(tmp_path), "--dist", "x=normal:0"]) == 2
    assert "KEY=normal" in capsys.readouterr().err
    assert main(["sweep", "cases", "--workers", "0", "--model", "nonexistent", "--out", str(tmp_path)]) == 2
    assert main(["sweep", "cases", "--workers", "0", "--config", "x.yaml", "--out", str(tmp_path)]) == 2
    assert "--set, not --config" in capsys.readouterr().err


def test_either_model_evaluates_a_study_point():
    """At 0.6 of the no-load speed (measured: torque within 0.75 %, power and amplitude 0.2 %);
    near no load the torque is a small difference and its ratio says little (at −80 of
    −82 rad/s: 15 % apart)."""
    p = params("hdd_pull_spring", "contact.nodes_per_tooth=2", "contact.nodes_radial=1")
    speed = 0.6 * no_load_rad_s()
    resolved, averaged = held_spin_point(p, speed, "resolved"), held_spin_point(p, speed, "averaged")
    for key in ("torque_Nm", "input_power_W", "stator_amplitude_m"):
        assert averaged[key] == pytest.approx(resolved[key], rel=0.02), key


def test_study_options_are_keyword_only():
    """Options of one type in a row cannot be passed in the wrong slot (as a progress
    factory once landed in ``tolerance_rad_s``)."""
    p = params("hdd_pull_spring", *QUICK)
    with pytest.raises(TypeError):
        studies.speed_torque_study(p, "spring.preload_N", [1.0], InProcessRunner(), "resolved", 2)
    with pytest.raises(TypeError):
        studies.vibration_metrics(p, "resolved", 0.003, 0.001)
    with pytest.raises(TypeError):
        torque_at_speed(p, -80.0, 1e-3)
