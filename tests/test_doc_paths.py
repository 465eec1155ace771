"""Module paths named in the docs exist (a moved module leaves no stale path behind)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = sorted((ROOT / "docs").glob("*.md"))


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_source_paths_in_the_docs_exist(doc):
    missing = []
    for path in sorted(set(re.findall(r"`((?:ctr_policy|ctr_sim)/[A-Za-z0-9_/]+\.py)`", doc.read_text()))):
        package = path.split("/")[0]
        # ctr_policy/x.py is the module ros2_ws/src/ctr_policy/ctr_policy/x.py; ctr_policy/test/... the package's tests
        candidates = [ROOT / "ros2_ws" / "src" / package / path, ROOT / "ros2_ws" / "src" / path]
        if not any(c.is_file() for c in candidates):
            missing.append(path)
    assert not missing, f"{doc.name} names files that do not exist: {missing}"
