"""launch/sim.launch.py: valid Python that declares the documented arguments and starts the
installed executables with parameters the sim node has. (``launch`` is not on the package
index, so ``ros2 launch`` itself cannot run here; where it is installed, the description is
built too.)"""

from __future__ import annotations

import ast
import dataclasses
import importlib.util
import py_compile
import re
from pathlib import Path

import pytest

from trum_ros.nodes.sim.parameters import SimSettings

REPO = Path(__file__).resolve().parents[1]
LAUNCH = REPO / "launch" / "sim.launch.py"
DOCUMENTED = {"config", "model", "timing", "record", "log", "namespace"}


def _tree() -> ast.Module:
    return ast.parse(LAUNCH.read_text(), filename=str(LAUNCH))


def _constant(name: str):
    """The literal value the launch file assigns to ``name``."""
    for node in _tree().body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == name for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError(f"no {name} in the launch file")


def _calls(name: str) -> list[ast.Call]:
    return [n for n in ast.walk(_tree()) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == name]


def test_compiles_and_defines_the_entry_point():
    py_compile.compile(str(LAUNCH), doraise=True, cfile=None)
    assert any(isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description" for n in _tree().body)


def test_declares_the_documented_arguments():
    arguments = _constant("ARGUMENTS")
    assert set(arguments) == DOCUMENTED
    assert len(_calls("DeclareLaunchArgument")) == 1  # one per ARGUMENTS entry, in a comprehension
    docs = (REPO / "docs" / "ros_nodes.md").read_text()
    for name in arguments:
        assert re.search(rf"`{name}`", docs), f"launch argument {name} is not in docs/ros_nodes.md"


def test_starts_installed_executables_with_sim_parameters():
    setup = (REPO / "setup.py").read_text()
    executables = {ast.literal_eval(k.value) for call in _calls("Node") for k in call.keywords if k.arg == "executable"}
    assert executables == {"sim", "record"}
    for name in executables:
        assert f"'{name} = trum_ros.cli.ros_entry:{name}'" in setup
    passed = set(_constant("SIM_PARAMETERS"))
    assert passed <= {f.name for f in dataclasses.fields(SimSettings)} and passed <= set(_constant("ARGUMENTS"))


@pytest.mark.skipif(importlib.util.find_spec("launch_ros") is None,
                    reason="launch and launch_ros are not installable from the package index")
def test_builds_the_description():
    spec = importlib.util.spec_from_file_location("sim_launch", LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    description = module.generate_launch_description()
    assert {a.name for a in description.get_launch_arguments()} == DOCUMENTED
