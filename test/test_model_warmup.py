"""The warm-up compiles every kernel a run of either model calls."""

from __future__ import annotations

import pytest

from trum_ros.model.averaged.contact import reapply_inputs, rhs_averaged
from trum_ros.model.averaged.rosenbrock import integrate_averaged
from trum_ros.model.averaged.samples import rebuild_samples
from trum_ros.model.outputs import output_columns, period_summary
from trum_ros.model.params import load_params
from trum_ros.model.resolved.rk4 import integrate_rk4
from trum_ros.model.warmup import main, warm_up

KERNELS = {"averaged": (rhs_averaged, reapply_inputs, integrate_averaged, rebuild_samples, period_summary),
           "resolved": (integrate_rk4, output_columns, period_summary)}


@pytest.mark.parametrize("model", sorted(KERNELS))
def test_warm_up_compiles_the_kernels_of_a_run(model):
    assert warm_up(model, load_params()) > 0
    for kernel in KERNELS[model]:
        assert kernel.signatures, f"{kernel.__name__} is not compiled"


def test_a_bad_config_is_one_line(tmp_path, capsys):
    assert main(["--config", str(tmp_path / "missing.yaml")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
