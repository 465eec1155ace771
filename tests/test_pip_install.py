"""`pip install ros2_ws/src/<pkg>` into a plain fresh venv gives packages whose ROS-free part imports and runs.

Offline and fast: ``--no-deps --no-build-isolation``, with the project's pinned wheels (numpy,
gymnasium, torch, ...) made visible through one path entry to the shared virtual environment's
site-packages; the ROS wheels there are not activated (no .pth processing), and the test checks
that nothing imported rclpy. Every ``install_requires`` entry must be importable that way.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "ros2_ws" / "src"
IMPORT_NAMES = {"PyYAML": "yaml", "mcap-ros2-support": "mcap_ros2", "setuptools": "setuptools"}


def _run(cmd, env, cwd):
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd, timeout=300)
    assert out.returncode == 0, f"{' '.join(map(str, cmd))}\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}"
    return out.stdout


@pytest.fixture(scope="module")
def fresh_venv(tmp_path_factory):
    root = tmp_path_factory.mktemp("fresh")
    venv = root / "venv"
    base_python = getattr(sys, "_base_executable", sys.executable)
    # --without-pip: pip and setuptools (79, with bdist_wheel) come from the project's wheels below,
    # not from the interpreter's bundled setuptools 65, which cannot build a wheel without `wheel`.
    subprocess.run([base_python, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    site = Path(subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               capture_output=True, text=True, check=True).stdout.strip())
    # The pinned third-party wheels only: a plain path line (no site.addsitedir, so no ROS bootstrap hook).
    (site / "project_wheels.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    env = {"PATH": f"{venv / 'bin'}:/usr/bin:/bin", "HOME": str(root), "PIP_NO_INDEX": "1", "PYTHONNOUSERSITE": "1"}
    for pkg in ("ctr_sim", "ctr_policy"):
        # From a copy: setuptools writes build/ and *.egg-info into the source folder it builds.
        copy = root / "src" / pkg
        shutil.copytree(SRC / pkg, copy, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
        _run([python, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "--disable-pip-version-check", str(copy)], env, root)
    return python, env, root, venv


def test_install_requires_are_importable(fresh_venv):
    python, env, root, _ = fresh_venv
    code = ("import importlib, importlib.metadata as md, sys, re\n"
            f"names = {IMPORT_NAMES!r}\n"
            "for dist in ('ctr_sim', 'ctr_policy'):\n"
            "    for req in md.requires(dist) or []:\n"
            "        if 'extra ==' in req: continue\n"
            "        name = re.split(r'[ ;<>=!\\[]', req)[0]\n"
            "        if name in ('ctr_sim',): continue\n"
            "        importlib.import_module(names.get(name, name.replace('-', '_')))\n"
            "print('ok')\n")
    assert _run([python, "-c", code], env, root).strip() == "ok"


def test_the_ros_free_core_runs_from_the_pip_install(fresh_venv):
    python, env, root, venv = fresh_venv
    code = (
        "import sys, numpy as np, gymnasium, ctr_sim\n"
        f"assert ctr_sim.__file__.startswith({str(venv)!r}), ctr_sim.__file__\n"
        "env = gymnasium.make('CtrReach2Tube-v0'); obs, _ = env.reset(seed=0)\n"
        "for _ in range(5): obs, r, term, trunc, info = env.step(env.action_space.sample())\n"
        "v = gymnasium.make_vec('CtrReach3Tube-v0', num_envs=4); v.reset(seed=1); v.step(v.action_space.sample())\n"
        "from ctr_sim.ros_common.visualization import tip_transform\n"
        "from ctr_policy.deploy.policy_io import load_policy\n"
        "from ctr_policy.evaluation.rollout import evaluate_actions\n"
        "assert 'rclpy' not in sys.modules, 'the ROS-free core imported rclpy'\n"
        "print('ok')\n"
    )
    assert _run([python, "-c", code], env, root).strip().endswith("ok")


def test_evaluate_runs_the_shipped_policy_from_the_pip_install(fresh_venv):
    python, env, root, _ = fresh_venv
    out = _run([python, "-m", "ctr_policy.evaluation.evaluate", "--policy", str(SRC / "ctr_policy" / "policies" / "paper2.pt"),
                "--goals", "20", "--seed", "7", "--tolerance-mm", "1"], env, root)
    assert "success" in out.lower()


ROS_MODULES = {"rclpy", "rcl_interfaces", "ament_index_python", "builtin_interfaces", "action_msgs", "ctr_interfaces",
               "geometry_msgs", "nav_msgs", "sensor_msgs", "std_msgs", "visualization_msgs", "tf2_msgs", "diagnostic_msgs",
               "launch", "launch_ros"}


def _imported_top_levels(path: Path) -> set[str]:
    import ast

    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def _norm(name: str) -> str:
    return name.lower().replace("_", "-")


def _setup_requirements(pkg: str) -> tuple[set[str], dict[str, set[str]]]:
    """install_requires and extras_require of ``<pkg>/setup.py``, as normalised distribution names."""
    import ast
    import re

    call = next(n for n in ast.walk(ast.parse((SRC / pkg / "setup.py").read_text()))
                if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "setup")
    kw = {k.arg: k.value for k in call.keywords}
    name = lambda req: _norm(re.split(r"[ <>=!;\[]", req)[0])  # noqa: E731
    extras = ast.literal_eval(kw["extras_require"]) if "extras_require" in kw else {}
    return {name(r) for r in ast.literal_eval(kw["install_requires"])}, {e: {name(r) for r in reqs} for e, reqs in extras.items()}


@pytest.mark.parametrize("pkg", ["ctr_sim", "ctr_policy"])
def test_every_third_party_import_is_in_install_requires(pkg):
    """Every module of the package (subpackages included): its imports are declared in install_requires
    or an optional extra (e.g. ctr_policy[onnx]); the test harness (``testing`` modules) may also use
    the ``test`` extra (pytest), which the rest may not."""
    import importlib.metadata as md

    install, extras = _setup_requirements(pkg)
    declared = install.union(*(reqs for extra, reqs in extras.items() if extra != "test"))
    distributions = md.packages_distributions()
    package_dir = SRC / pkg / pkg
    missing = {}
    for path in sorted(package_dir.rglob("*.py")):
        harness = "testing" in path.relative_to(package_dir).with_suffix("").parts
        allowed = declared | extras.get("test", set()) if harness else declared
        imported = _imported_top_levels(path) - set(sys.stdlib_module_names) - ROS_MODULES - {pkg, "ctr_sim", "ctr_policy"}
        for module in sorted(imported):
            dists = {_norm(d) for d in distributions.get(module, [module])}
            if not dists & allowed:
                missing.setdefault(module, []).append(str(path.relative_to(package_dir)))
    assert not missing, f"{pkg}/setup.py install_requires (or extras_require) lacks what these modules import: {missing}"
    if pkg == "ctr_policy":
        assert "ctr-sim" in declared
