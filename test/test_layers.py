"""The layer rule of the design brief, checked on the source of every module.

Layers, each importing only the ones below it in this list::

    model -> io -> analysis -> servo -> nodes -> cli

(model imports no other layer; io imports model; analysis model and io; servo model, io
and analysis; nodes everything but cli; only cli imports cli). The package's top-level
helpers, ``trum_ros`` itself (its version), :mod:`trum_ros.progress` and
:mod:`trum_ros.resources`, sit below every layer: any layer may import them and they
import no layer. Imports inside functions count too (a lazy import still couples the
layers). New modules are found by walking the package, so they are checked too.
"""

from __future__ import annotations

import ast
import json
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import trum_ros

PACKAGE = "trum_ros"
ROOT = Path(trum_ros.__file__).resolve().parent
#: Each layer -> the layers it may import (itself included).
ALLOWED = {
    "model": {"model"},
    "io": {"io", "model"},
    "analysis": {"analysis", "model", "io"},
    "servo": {"servo", "model", "io", "analysis"},
    "nodes": {"nodes", "model", "io", "analysis", "servo"},
    "cli": {"cli", "model", "io", "analysis", "servo", "nodes"},
}
#: Importable from every layer; they import no layer themselves.
HELPERS = {PACKAGE, f"{PACKAGE}.progress", f"{PACKAGE}.resources"}
#: The layers that run without ROS.
ROS_FREE = ("model", "io", "analysis", "servo")
#: Top-level names of the ROS client library and the ROS message packages.
ROS_MODULES = ("rclpy", "rcl_interfaces", "std_srvs")


def _is_ros(name: str) -> bool:
    top = name.split(".")[0]
    return top in ROS_MODULES or top.endswith("_msgs")


def _modules() -> dict[str, Path]:
    """Every module of the package (dotted name -> source file), found by walking it."""
    found = {PACKAGE: ROOT / "__init__.py"}
    for info in pkgutil.walk_packages([str(ROOT)], prefix=f"{PACKAGE}."):
        spec = info.module_finder.find_spec(info.name.rsplit(".", 1)[-1])
        if spec is not None and spec.origin and spec.origin.endswith(".py"):
            found[info.name] = Path(spec.origin)
    return found


MODULES = _modules()


def _layer(module: str) -> str | None:
    """The layer of a trum_ros module (None: a top-level helper or the package itself)."""
    parts = module.split(".")
    if len(parts) >= 2 and parts[1] in ALLOWED:
        return parts[1]
    return None


def _imports(module: str, *, top_level_only: bool = False) -> set[str]:
    """The trum_ros modules and the ROS modules that ``module`` imports.

    ``from a.b import c`` counts as importing ``a.b.c`` where that is a module, else ``a.b``;
    relative imports are resolved. ``top_level_only`` leaves out imports inside functions
    and classes (those that do not run on import).
    """
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    nodes = _module_level(tree) if top_level_only else ast.walk(tree)
    names: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            for alias in node.names:
                full = f"{base}.{alias.name}"
                names.add(full if full in MODULES else base)
    return {n for n in names if n == PACKAGE or n.startswith(f"{PACKAGE}.") or _is_ros(n)}


def _module_level(tree: ast.Module):
    """The statements that run on import: the module's body and the blocks inside it
    (if, try, with), not function or class bodies."""
    pending = list(tree.body)
    while pending:
        node = pending.pop()
        yield node
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            pending.extend(child for child in ast.iter_child_nodes(node) if isinstance(child, ast.stmt))


def _resolve(name: str) -> str:
    """The module an imported name lives in (the longest known module prefix)."""
    while name not in MODULES and "." in name:
        name = name.rpartition(".")[0]
    return name


def test_the_walk_finds_every_layer():
    for layer in ALLOWED:
        assert f"{PACKAGE}.{layer}" in MODULES, layer
    assert set(HELPERS) <= set(MODULES)
    assert len(MODULES) > 40


def test_each_layer_imports_only_the_layers_below_it():
    wrong = []
    for module in sorted(MODULES):
        layer = _layer(module)
        for imported in sorted(_imports(module)):
            if _is_ros(imported):
                continue
            target = _layer(_resolve(imported))
            if layer is None and target is not None:
                wrong.append(f"{module} (a top-level helper) imports {imported}")
            elif layer is not None and target is not None and target not in ALLOWED[layer]:
                wrong.append(f"{module} ({layer}) imports {imported} ({target})")
    assert not wrong, "layer rule broken:\n" + "\n".join(wrong)


def test_only_the_cli_imports_the_cli():
    wrong = [f"{module} imports {imported}" for module in sorted(MODULES) if _layer(module) != "cli"
             for imported in sorted(_imports(module)) if _layer(_resolve(imported)) == "cli"]
    assert not wrong, "\n".join(wrong)


def test_the_ros_free_layers_name_no_ros_module():
    wrong = [f"{module} imports {imported}" for module in sorted(MODULES) if _layer(module) in ROS_FREE
             for imported in sorted(_imports(module)) if _is_ros(imported)]
    assert not wrong, "\n".join(wrong)


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` (a list of modules, first = last), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return path[path.index(nxt):] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        path.pop()
        state[node] = 2
        return None

    for start in sorted(graph):
        if start not in state and (found := visit(start)):
            return found
    return None


@pytest.mark.parametrize("layer", list(ALLOWED))
def test_no_import_cycle_within_a_layer(layer):
    """Module-level imports only: a cycle among them can fail at import time depending on
    which module is imported first; an import inside a function runs later."""
    members = [m for m in MODULES if _layer(m) == layer]
    graph = {m: {_resolve(i) for i in _imports(m, top_level_only=True) if _layer(_resolve(i)) == layer} - {m}
             for m in members}
    cycle = _cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


#: Imports every module of the ROS-free layers with ROS made unimportable.
_WITHOUT_ROS = """
import importlib, json, pkgutil, sys

class NoRos:
    def find_spec(self, name, path=None, target=None):
        top = name.split(".")[0]
        if top in {ros!r} or top.endswith("_msgs"):
            raise ImportError(f"{{name}} is made unimportable by this test")
        return None

sys.meta_path.insert(0, NoRos())
imported = []
for layer in {layers!r}:
    package = importlib.import_module("trum_ros." + layer)
    imported.append(package.__name__)
    for info in pkgutil.walk_packages(package.__path__, prefix=package.__name__ + "."):
        importlib.import_module(info.name)
        imported.append(info.name)
loaded = sorted(m for m in sys.modules if m.split(".")[0] in {ros!r} or m.split(".")[0].endswith("_msgs"))
print(json.dumps({{"imported": imported, "ros_loaded": loaded}}))
"""


def test_the_ros_free_layers_import_without_ros():
    code = _WITHOUT_ROS.format(ros=ROS_MODULES, layers=ROS_FREE)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                          cwd=ROOT.parent)
    assert proc.returncode == 0, proc.stderr[-4000:]
    result = json.loads(proc.stdout.strip().splitlines()[-1])
    assert result["ros_loaded"] == []
    expected = {m for m in MODULES if _layer(m) in ROS_FREE}
    assert set(result["imported"]) == expected
