"""Every parameter at each end of its range, one at a time: both integrators run it, or it is
refused in one line before the run starts; none stops at the start as a divergence."""

import dataclasses

import pytest

from trum_ros.model.api import DivergenceError
from trum_ros.model.parameter import ParameterError, spec_of
from trum_ros.model.params import _SECTION_TYPES, load_params
from trum_ros.model.runs import run_model

#: a resolved run on a tiny contact grid (where the parameter is not the grid): the range
#: ends are about the physics, not the grid
TINY_GRID = {"contact.nodes_radial": 1, "contact.nodes_per_tooth": 2}
DURATIONS_S = {"averaged": 5e-3, "resolved": 5e-4}


def _range_ends():
    for section, cls in _SECTION_TYPES.items():
        for f in dataclasses.fields(cls):
            spec = spec_of(f)
            ends = spec.choices or tuple(v for v in (spec.lo, spec.hi) if v is not None)
            for value in ends:
                yield f"{section}.{f.name}", value


@pytest.mark.parametrize("model", ["averaged", "resolved"])
@pytest.mark.parametrize("key, value", list(_range_ends()))
def test_range_end_runs_or_is_refused_in_one_line(key, value, model):
    grid = [f"{k}={v}" for k, v in TINY_GRID.items() if k != key] if model == "resolved" else []
    try:
        p = load_params(None, grid + [f"{key}={value}"])
        traj, _ = run_model(model, p, DURATIONS_S[model])
    except ParameterError as exc:
        assert str(exc) and "\n" not in str(exc)
        return
    except DivergenceError as exc:
        pytest.fail(f"{key} = {value}: {exc}")
    assert traj.t_s[-1] <= DURATIONS_S[model] * (1 + 1e-9)
    assert traj.t_s[-1] >= DURATIONS_S[model] * 0.99
