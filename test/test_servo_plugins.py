"""Controllers by name: the built-ins, the ``trum_ros.controllers`` entry-point group, and
``module:attr``; a name that resolves to nothing is one ParameterError."""

from __future__ import annotations

from importlib.metadata import EntryPoint, EntryPoints
from pathlib import Path

import pytest

from trum_ros.model.parameter import ParameterError
from trum_ros.servo import plugins
from trum_ros.servo.plugins import ENTRY_POINT_GROUP, ControllerContext, LtiController, load_controller
from trum_ros.servo.sectors import SectorTiming

CONTEXT = ControllerContext(SectorTiming())


def _registered(monkeypatch, *points: EntryPoint) -> None:
    """Pretend an installed package registered ``points`` in the group."""
    def fake(**select):
        return EntryPoints(points).select(**select)
    monkeypatch.setattr(plugins, "entry_points", fake)


def test_a_controller_registered_as_an_entry_point_loads_by_name(monkeypatch):
    _registered(monkeypatch, EntryPoint("their-pid", "trum_ros.servo.plugins:nss_pid", ENTRY_POINT_GROUP))
    assert isinstance(load_controller("their-pid", CONTEXT), LtiController)
    with pytest.raises(ParameterError, match="their-pid.*entry point"):
        load_controller("no-such", CONTEXT)


def test_an_entry_point_that_does_not_import_is_one_error(monkeypatch):
    _registered(monkeypatch, EntryPoint("broken", "no_such_module_xyz:thing", ENTRY_POINT_GROUP))
    with pytest.raises(ParameterError, match="controller 'broken'"):
        load_controller("broken", CONTEXT)


def test_setup_registers_every_built_in():
    setup = (Path(__file__).resolve().parents[1] / "setup.py").read_text(encoding="utf-8")
    for name, factory in plugins.BUILTINS.items():
        assert f"'{name} = trum_ros.servo.plugins:{factory.__name__}'" in setup
