"""The repository holds code and prose, not a run archive (issue #30, docs/repository.md).

Checks the tracked tree as git sees it: its size, that no training checkpoint or replay buffer is
tracked, that run artefacts live in results/ with a README per study, that no untested run script
hides under docs/ or results/, that the README stays a front door, and that every markdown link and
every repository path quoted in the prose names a file that exists.
"""

import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import repo_stats  # noqa: E402

MAX_TRACKED_BYTES = 20_000_000
README_MAX_LINES = 120
# Policies allowed in the tree: the shipped ones, the older ones that documented figures were made
# with, and the one docs/sample_efficiency.md's damping figure loads.
ALLOWED_PT = re.compile(r"^(ros2_ws/src/ctr_policy/policies/[^/]+\.pt"
                        r"|results/training/paper\d/policy\.pt"
                        r"|results/budget100k/cells/paper2-type4-exponential-seed2-c487f602/policy\.pt)$")
# Top-level folders whose paths the prose quotes; a quoted path under one of them must exist.
ROOTS = ("docs/", "results/", "scripts/", "benchmarks/", "tests/", "ros2_ws/src/", "experiments/", "examples/", "docker/")


def tracked():
    return repo_stats.tracked_files(ROOT)


@pytest.fixture(scope="module")
def files():
    return tracked()


def test_tracked_tree_is_at_most_20_mb(files):
    size = repo_stats.tracked_bytes(ROOT, files)
    assert size <= MAX_TRACKED_BYTES, f"tracked tree is {size / 1e6:.1f} MB, over {MAX_TRACKED_BYTES / 1e6:.0f} MB"


def test_no_checkpoints_replay_buffers_or_stray_policies(files):
    bad = [p for p in files if p.endswith(".npz") or "/checkpoints/" in p or p.endswith("checkpoint.pt")
           or os.path.islink(os.path.join(ROOT, p))]
    assert not bad, f"training checkpoints, replay buffers or links tracked: {bad[:10]}"
    stray = [p for p in files if p.endswith(".pt") and not ALLOWED_PT.match(p)]
    assert not stray, f".pt files that are neither shipped nor needed by a documented figure: {stray[:10]}"


def test_docs_hold_prose_and_figures_only(files):
    allowed = (".md", ".png", ".json")  # prose, its figures, and the tables track_shapes writes beside them
    bad = [p for p in files if p.startswith("docs/") and not p.endswith(allowed)]
    assert not bad, f"docs/ holds files that are not prose or figures: {bad[:10]}"
    nested = [p for p in files if p.startswith("docs/") and p.endswith(".json") and not p.startswith("docs/figures/")]
    assert not nested, f"run artefacts under docs/ (they belong in results/): {nested[:10]}"


def test_no_run_scripts_under_docs_or_results(files):
    bad = [p for p in files if p.startswith(("docs/", "results/")) and p.endswith((".sh", ".py"))]
    assert not bad, f"untested run scripts: {bad[:10]} (fold the command into the study's README.md)"


def test_every_study_in_results_has_a_readme(files):
    studies = {p.split("/")[1] for p in files if p.startswith("results/") and p.count("/") >= 2}
    missing = [s for s in sorted(studies) if f"results/{s}/README.md" not in files]
    assert studies and not missing, f"results/ studies without README.md: {missing}"


def test_readme_is_a_front_door(files):
    with open(os.path.join(ROOT, "README.md")) as f:
        text = f.read()
    assert len(text.splitlines()) <= README_MAX_LINES
    for needed in ("make demo", "make test", "```python", "ros2 launch"):
        assert needed in text, f"README.md lacks {needed!r}"


def markdown_links(text):
    """Targets of ``[label](target)`` and ``![alt](target)``, local ones only, without #fragment."""
    for m in re.finditer(r"!?\[[^\]]*\]\(([^)\s]+)\)", text):
        target = m.group(1).split("#")[0]
        if target and not re.match(r"[a-z]+:", target):
            yield target


def quoted_paths(text):
    """Repository paths quoted in backticks: plain ones (no pattern or placeholder such as ``paperN``,
    ``{a,b}``, ``*`` or ``tol_TOL`` in them), outside git commands (which name the history's paths)."""
    for span in re.findall(r"`([^`\n]+)`", text):
        if span.startswith("git "):
            continue
        for word in span.split():
            word = word.strip("'\",;()")
            if not word.startswith(ROOTS) or re.search(r"[{}*<>$\[\]]|N/|N\.|N_|X\.", word):
                continue
            if re.search(r"(^|[/_-])[A-Z]{2,}([/_.-]|$)", word) and not word.endswith(".md"):
                continue
            yield re.sub(r":\d+(-\d+)?$", "", word).rstrip("/.:")


def broken_references(files):
    present = set(files)
    dirs = {os.path.dirname(p) for p in files}
    dirs |= {d for p in dirs for d in [p.rsplit("/", i)[0] for i in range(p.count("/") + 1)]}
    broken = []
    for md in (p for p in files if p.endswith(".md")):
        with open(os.path.join(ROOT, md)) as f:
            text = f.read()
        for target in markdown_links(text):
            full = os.path.normpath(os.path.join(os.path.dirname(md), target))
            if full not in present and full not in dirs:
                broken.append(f"{md}: link {target}")
        if md == "README.md" or md.startswith("docs/") or md.endswith("/README.md"):
            for path in quoted_paths(text):
                if path not in present and path not in dirs:
                    broken.append(f"{md}: `{path}`")
    return broken


def test_markdown_links_and_quoted_paths_resolve(files):
    broken = broken_references(files)
    assert not broken, f"{len(broken)} broken references, e.g.:\n" + "\n".join(broken[:30])


def test_link_checker_finds_a_broken_link(tmp_path):
    # The checker must be able to fail: a tree with one good and one bad link.
    repo = tmp_path / "repo"
    (repo / "docs").mkdir(parents=True)
    (repo / "docs" / "a.md").write_text("[ok](b.md) [bad](missing.md) `docs/gone.md` `docs/b.md`\n")
    (repo / "docs" / "b.md").write_text("b\n")
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    subprocess.run(["git", "-C", str(repo), "add", "."], check=True)
    files = repo_stats.tracked_files(str(repo))
    global ROOT
    saved, ROOT = ROOT, str(repo)
    try:
        broken = broken_references(files)
    finally:
        ROOT = saved
    assert broken == ["docs/a.md: link missing.md", "docs/a.md: `docs/gone.md`"]


def test_repo_stats_reports_the_tracked_tree(files):
    lines = repo_stats.report(ROOT)
    first = lines[0]
    assert first.startswith(f"tracked: {len(files)} files, {repo_stats.tracked_bytes(ROOT, files)} bytes")
    assert any(line.startswith("| ctr_sim/ctr_sim |") for line in lines), "ctr_sim package row missing"
    out = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "repo_stats.py"), "--largest", "3"],
                         capture_output=True, text=True, check=True).stdout
    assert out.splitlines()[0] == first
