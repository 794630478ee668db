"""Shared helpers of the tests: model runs cached per (config, overrides, duration), and the
node tests' ``ros`` fixture."""

from __future__ import annotations

import functools
import warnings
from pathlib import Path

import pytest

from trum_ros.analysis.speed_torque import no_load_speed_rad_s
from trum_ros.model.params import ModelParams, load_params
from trum_ros.model.resolved import ResolvedRun, simulate_resolved
from trum_ros.model.system import MotorSystem

CONFIG_DIR = Path(__file__).resolve().parent.parent / "config"


def config(name: str) -> Path:
    return CONFIG_DIR / f"{name}.yaml"


def params(name: str = "hdd_pull_spring", *overrides: str) -> ModelParams:
    return load_params(config(name), list(overrides))


@functools.lru_cache(maxsize=None)
def run(name: str, overrides: tuple[str, ...], duration_s: float) -> tuple[MotorSystem, ResolvedRun]:
    """Integrate a config (cached: several tests read the same run)."""
    system = MotorSystem.from_params(params(name, *overrides))
    return system, simulate_resolved(system, duration_s)


@functools.lru_cache(maxsize=None)
def no_load_rad_s(name: str = "hdd_pull_spring") -> float:
    """The config's no-load speed by the averaged model (within 3 % of the resolved one, see
    test_model_averaged; seconds against minutes)."""
    guess = -50.0  # clockwise at the default +90° phase; the search widens it by 30 % steps
    return no_load_speed_rad_s(params(name), guess, tolerance_rad_s=0.5, model="averaged")


#: the usual warm start's fraction of the no-load speed (:func:`warm_start`)
WARM_FRACTION = 0.8


def warm_start(name: str = "hdd_pull_spring", fraction: float = WARM_FRACTION) -> str:
    """The override starting ``name`` spinning at ``fraction`` (< 1) of its no-load speed.

    Below the no-load speed the wave drives the rotor; a rotor started above it overruns
    the wave, slides on it and grows a tilt whirl (≈ 3 kHz). 0.8 leaves a short spin-up;
    closer to 1 keeps the spin-up out of a window that starts a few ms in.
    """
    return f"solver.initial_spin_rad_s={fraction * no_load_rad_s(name):.2f}"


@pytest.fixture(scope="module")
def ros():
    """rclpy with a background executor for one test module's nodes (the node tests)."""
    from node_helpers import Ros  # (imported here: it gives the process its ROS domain)

    ros = Ros()
    yield ros
    ros.close()
    for exc in ros.errors:  # said, not hidden: the spinning went on past them
        warnings.warn(f"the test executor raised {exc!r}", stacklevel=1)
