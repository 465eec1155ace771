"""The layout's promises (docs/architecture.md): no import cycle, and each side imports only what it needs.

* No cycle among the modules of ctr_policy and ctr_sim, counting every import (also those inside
  functions, which would only defer a cycle, not remove it).
* The control and deployment side (``ctr_policy.control``, ``ctr_policy.deploy``) imports neither
  Gymnasium nor the learner (``ctr_policy.learning``) nor rclpy.
* The ROS-free core (learning, evaluation, experiments, control, deploy, bags) imports without rclpy.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2]  # ros2_ws/src
PACKAGES = {"ctr_policy": SRC / "ctr_policy" / "ctr_policy", "ctr_sim": SRC / "ctr_sim" / "ctr_sim"}


def _modules() -> dict[str, Path]:
    found = {}
    for package, root in PACKAGES.items():
        for path in root.rglob("*.py"):
            parts = (package,) + path.relative_to(root).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            found[name] = path
    return found


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The project modules ``name`` imports (a ``from pkg import mod`` counts as ``pkg.mod`` where that is a module)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            targets = [f"{node.module}.{alias.name}" for alias in node.names] + [node.module]
        else:
            continue
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name and not name.startswith(target + "."):  # a package's own __init__ is not a cycle
                out.add(target)
    return out


def test_no_import_cycle_between_modules():
    modules = _modules()
    assert len(modules) > 40, "the module scan found too little: wrong source root?"
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    colour, stack, cycles = {}, [], []

    def visit(node):
        colour[node] = "grey"
        stack.append(node)
        for nxt in sorted(graph[node]):
            if colour.get(nxt) == "grey":
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in colour:
                visit(nxt)
        stack.pop()
        colour[node] = "black"

    for name in sorted(graph):
        if name not in colour:
            visit(name)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_the_cycle_check_finds_a_cycle(tmp_path, monkeypatch):
    """The check above can fail: two modules that import each other are reported."""
    pkg = tmp_path / "ctr_policy"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from ctr_policy import b\n")
    (pkg / "b.py").write_text("def f():\n    from ctr_policy.a import x\n")
    monkeypatch.setitem(PACKAGES, "ctr_policy", pkg)
    monkeypatch.delitem(PACKAGES, "ctr_sim")
    modules = _modules()
    assert _imports("ctr_policy.a", modules["ctr_policy.a"], modules) == {"ctr_policy.b"}
    assert _imports("ctr_policy.b", modules["ctr_policy.b"], modules) == {"ctr_policy.a"}


_BLOCKER = """
import importlib.abc, sys
BLOCKED = {blocked!r}
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split('.')[0] in BLOCKED or any(name == b or name.startswith(b + '.') for b in BLOCKED):
            raise ImportError('blocked by the architecture test: ' + name)
sys.meta_path.insert(0, Block())
import importlib, pkgutil
for package in {packages!r}:
    mod = importlib.import_module(package)
    for info in pkgutil.walk_packages(mod.__path__, package + '.'):
        if info.name.rsplit('.', 1)[-1] != '__main__':
            importlib.import_module(info.name)
print('ok', len(sys.modules))
"""


def _import_without(packages: list[str], blocked: list[str]) -> subprocess.CompletedProcess:
    code = _BLOCKER.format(blocked=blocked, packages=packages)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_control_and_deploy_import_without_gymnasium_the_learner_or_rclpy():
    result = _import_without(["ctr_policy.control", "ctr_policy.deploy"], ["gymnasium", "ctr_policy.learning", "rclpy", "ctr_sim.envs.env"])
    assert result.returncode == 0, result.stderr[-2000:]


def test_the_ros_free_core_imports_without_rclpy():
    packages = ["ctr_policy.learning", "ctr_policy.evaluation", "ctr_policy.experiments", "ctr_policy.control", "ctr_policy.deploy",
                "ctr_policy.bags"]
    result = _import_without(packages, ["rclpy"])
    assert result.returncode == 0, result.stderr[-2000:]


@pytest.mark.parametrize("blocked", [["rclpy"]])
def test_the_blocker_really_blocks(blocked):
    """The checks above can fail: a package that needs rclpy does not import with rclpy blocked."""
    result = _import_without(["ctr_policy.nodes"], blocked)
    assert result.returncode != 0 and "blocked by the architecture test" in result.stderr


# ctr_sim's layers (issue #30): what each may import of ctr_sim; nothing in ctr_sim imports ctr_policy.
CTR_SIM_LAYERS = {
    "ctr_sim.core": ("ctr_sim.core",),  # the ROS-free model and MDP: only itself
    "ctr_sim.envs": ("ctr_sim.core", "ctr_sim.envs", "ctr_sim"),
    "ctr_sim.ros_common": ("ctr_sim.core", "ctr_sim.ros_common"),
    "ctr_sim.task": ("ctr_sim.core", "ctr_sim.ros_common", "ctr_sim.task", "ctr_sim.driver.command_validation"),
    "ctr_sim.driver": ("ctr_sim.core", "ctr_sim.ros_common", "ctr_sim.driver", "ctr_sim.task"),
}


def _layer_violations(graph: dict[str, set[str]]) -> list[str]:
    bad = []
    for name, targets in graph.items():
        if not name.startswith("ctr_sim"):
            continue
        layer = next((layer for layer in CTR_SIM_LAYERS if name == layer or name.startswith(layer + ".")), None)
        for target in targets:
            if target.startswith("ctr_policy"):
                bad.append(f"{name} -> {target}")
            elif layer and target.startswith("ctr_sim") and not any(
                    target == allowed or target.startswith(allowed + ".") for allowed in CTR_SIM_LAYERS[layer]):
                if target != "ctr_sim" or "ctr_sim" not in CTR_SIM_LAYERS[layer]:
                    bad.append(f"{name} -> {target}")
    return sorted(bad)


def test_ctr_sim_layers_import_only_what_they_may():
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    for layer in CTR_SIM_LAYERS:
        assert layer in modules, f"layer {layer} missing"
    assert _layer_violations(graph) == []


def test_the_layer_check_finds_a_violation():
    """The check above can fail: the core importing the driver, or ctr_sim importing ctr_policy."""
    graph = {"ctr_sim.core.kinematics": {"ctr_sim.driver.sim_node"}, "ctr_sim.envs.env": {"ctr_policy.learning.train"},
             "ctr_sim.envs.vector_env": {"ctr_sim.core.kinematics", "ctr_sim"}}
    assert _layer_violations(graph) == ["ctr_sim.core.kinematics -> ctr_sim.driver.sim_node", "ctr_sim.envs.env -> ctr_policy.learning.train"]


def test_the_model_core_imports_without_rclpy_or_gymnasium():
    result = _import_without(["ctr_sim.core"], ["rclpy", "gymnasium"])
    assert result.returncode == 0, result.stderr[-2000:]
