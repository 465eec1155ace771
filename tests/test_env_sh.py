"""scripts/env.sh: every shell of one workspace joins one ROS domain (two terminals see each other)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _domain(extra_env: dict | None = None) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID", "CTR_DOMAIN_PER_SHELL")}
    env.update(extra_env or {})
    run = subprocess.run(["bash", "-c", "source scripts/env.sh >/dev/null 2>&1; echo $ROS_DOMAIN_ID $ROS_AUTOMATIC_DISCOVERY_RANGE"],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=60, check=True)
    return run.stdout.strip()


def test_two_shells_of_one_workspace_share_a_domain_and_an_exported_one_wins():
    first, second = _domain(), _domain()  # two bash processes: two PIDs
    assert first == second, (first, second)
    domain, discovery = first.split()
    assert 1 <= int(domain) <= 100 and discovery == "LOCALHOST"
    assert _domain({"ROS_DOMAIN_ID": "217"}) == "217 LOCALHOST"
    assert 1 <= int(_domain({"CTR_DOMAIN_PER_SHELL": "1"}).split()[0]) <= 100
