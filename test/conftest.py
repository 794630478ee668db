"""Shared helpers of the tests: model runs cached per (config, overrides, duration), and the
node tests' ``ros`` fixture."""

from __future__ import annotations

import functools
import warnings
from pathlib import Path

import pytest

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


@pytest.fixture(scope="module")
def ros():
    """rclpy with a background executor for one test module's nodes (the node tests)."""
    from node_helpers import Ros  # (imported here: it gives the process its ROS domain)

    ros = Ros()
    yield ros
    ros.close()
    for exc in ros.errors:  # said, not hidden: the spinning went on past them
        warnings.warn(f"the test executor raised {exc!r}", stacklevel=1)
