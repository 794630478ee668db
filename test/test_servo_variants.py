"""A controller across plant variants: the VCM's benchmark variants and TRUM Monte Carlo
imperfections, the same numbers in process and on a LocalCluster."""

from __future__ import annotations

import pytest

from trum_ros.analysis.sweep import make_runner
from trum_ros.servo.benchmark_run import BenchmarkSetup
from trum_ros.servo.variants import FIGURES, sweep_variants, trum_variants, vcm_variants


def _small() -> list:
    """Three VCM plants and two drawn TRUMs, two revolutions each."""
    vcm = vcm_variants(BenchmarkSetup(plant="vcm-nss", revolutions=2))
    trum = trum_variants(BenchmarkSetup(plant="trum", revolutions=2), samples=2, seed=3)
    return [vcm[0], vcm[4], vcm[29], *trum]


def test_the_benchmark_has_thirty_vcm_plants_and_the_draws_differ():
    vcm = vcm_variants(BenchmarkSetup())
    assert len(vcm) == 30 and len({(s.vcm.variant, s.vcm.loop_gain) for _, s in vcm}) == 30
    a, b = trum_variants(BenchmarkSetup(plant="trum"), samples=2, seed=3)
    assert a[1].motor.imperfection != b[1].motor.imperfection


def test_variant_sweep_in_process_equals_the_local_cluster():
    pytest.importorskip("distributed")
    variants = _small()
    with make_runner(workers=0) as runner:
        local = sweep_variants(variants, runner)
    with make_runner(workers=2) as runner:
        cluster = sweep_variants(variants, runner)
    assert cluster == local
    rows = local["rows"]
    assert [r.get("loop_gain") for r in rows[:3]] == [1.0, 1.1, 0.9]
    for name in FIGURES:
        values = [r[name] for r in rows]
        assert local["statistics"][name]["worst"] == max(values) > 0.0
        assert min(values) <= local["statistics"][name]["mean"] <= max(values)
    # the perturbed plants differ from the nominal one
    assert rows[1]["pes_3sigma_percent"] != rows[0]["pes_3sigma_percent"]
    assert rows[3]["pes_3sigma_percent"] != rows[4]["pes_3sigma_percent"]
