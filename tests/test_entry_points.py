"""Every command a user can type answers ``--help`` (and exits), and ``ctr`` is on PATH after env.sh.

The commands: every executable installed under ``ros2_ws/install/<pkg>/lib/<pkg>/`` (what ``ros2 run``
starts; node executables print their parameters instead of spinning), every ``python -m`` module
of the packages that has a ``main``, and the argparse scripts in scripts/, benchmarks/, examples/.
"""

from __future__ import annotations

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / "ros2_ws" / "install"
SRC = ROOT / "ros2_ws" / "src"


def installed_executables() -> list[Path]:
    return sorted(p for p in INSTALL.glob("*/lib/*/*") if p.is_file() and os.access(p, os.X_OK))


def _is_command(path: Path) -> bool:
    return '__name__ == "__main__"' in path.read_text()


def python_modules() -> list[str]:
    """Every ``python -m`` target of the packages: modules with a ``__main__`` guard, and packages with ``__main__.py``."""
    modules = []
    for pkg in ("ctr_sim", "ctr_policy"):
        root = SRC / pkg / pkg
        for path in sorted(root.rglob("*.py")):
            parts = (pkg,) + path.relative_to(root).with_suffix("").parts
            if path.name == "__main__.py":
                modules.append(".".join(parts[:-1]))
            elif path.name != "__init__.py" and _is_command(path):
                modules.append(".".join(parts))
    return modules


def scripts() -> list[Path]:
    found = []
    for folder in ("scripts", "benchmarks", "examples"):
        found += [p for p in sorted((ROOT / folder).glob("*.py")) if "argparse" in p.read_text() and "__main__" in p.read_text()]
    return found


def shim_targets() -> set[str]:
    """Modules whose ``main`` a thin entry point runs (``python -m ctr_policy.train`` runs ``ctr_policy.learning.train``):
    their ``--help`` is the entry point's, so it is asked once, through the entry point."""
    import re

    targets = set()
    for pkg in ("ctr_sim", "ctr_policy"):
        for path in (SRC / pkg / pkg).rglob("*.py"):
            text = path.read_text()
            match = re.search(r"^from ([\w.]+) import main$", text, re.M)
            if match and len(text.splitlines()) <= 12:
                targets.add(match.group(1))
    return targets


COMMANDS = (
    [[str(p), "--help"] for p in installed_executables()]
    + [[sys.executable, "-m", m, "--help"] for m in python_modules() if m not in shim_targets()]
    + [[sys.executable, str(p), "--help"] for p in scripts()]
)


def _run(cmd):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=ROOT)


def test_the_command_lists_are_complete():
    names = {p.name for p in installed_executables()}
    assert {"sim_node", "policy_node", "trainer_node", "recorder_node", "ctr", "ctr_cli"} <= names
    # the documented entry points, kept where the layout moved their code, and the packages' own
    documented = {"ctr_policy.train", "ctr_policy.evaluate", "ctr_policy.track_shapes", "ctr_policy.export_policy", "ctr_policy.search",
                  "ctr_policy.robustness", "ctr_policy.experiments", "ctr_policy.bags", "ctr_policy.cli", "ctr_sim.driver.cli"}
    assert documented | {"ctr_policy.learning.train", "ctr_policy.evaluation.evaluate"} <= set(python_modules())
    assert {"ctr_policy.learning.train", "ctr_policy.evaluation.evaluate", "ctr_policy.cli.ctr"} <= shim_targets()
    assert not documented & shim_targets(), "a documented entry point must itself be asked for --help"


def test_every_command_answers_help():
    # In parallel (each start imports torch or rclpy); a node that ignored --help would spin until the timeout.
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(_run, COMMANDS))
    failures = [f"{' '.join(c)} -> rc {r.returncode}: {r.stderr.strip()[-400:]}" for c, r in zip(COMMANDS, results)
                if r.returncode != 0 or "usage" not in r.stdout.lower()]
    assert not failures, "\n".join(failures)


@pytest.mark.parametrize("node, parameter", [("sim_node", "state_qos"), ("policy_node", "goal_tolerance_m"), ("trainer_node", "noise_type")])
def test_node_help_lists_its_parameters(node, parameter):
    exe = next(p for p in installed_executables() if p.name == node)
    out = _run([str(exe), "-h"]).stdout
    assert parameter in out and "--ros-args" in out


def test_train_help_keeps_its_percent_signs():
    out = _run([sys.executable, "-m", "ctr_policy.train", "--help"]).stdout
    assert "(Table 2: 29.4 %)" in " ".join(out.split())  # argparse wraps the help text


def test_ctr_is_on_path_after_sourcing_env_sh():
    env = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "CMAKE_PREFIX_PATH")}
    env["PATH"] = "/usr/bin:/bin"
    out = subprocess.run(["bash", "-c", "source scripts/env.sh && command -v ctr && command -v sim_node && ctr --help"],
                         capture_output=True, text=True, timeout=60, cwd=ROOT, env=env)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == str(INSTALL / "ctr_policy" / "lib" / "ctr_policy" / "ctr")
    assert "usage: ctr" in out.stdout
