"""The repository's shape in numbers (docs/repository.md): tracked size and file count, files per
top-level folder, modules per Python package, imports between packages and lines per module of
ros2_ws/src.

Why: issue #30 asks the tree to hold code and prose, not run artefacts (<= 20 MB tracked), and
small modules; these are the figures that say whether it does. Reads ``git ls-files`` of the
checkout it runs in, writes nothing.

    python scripts/repo_stats.py [--repo DIR] [--largest N]
"""

import argparse
import ast
import collections
import os
import subprocess
import sys


def tracked_files(repo):
    """Paths git tracks in ``repo`` that exist in the working tree (relative to ``repo``; a link counts as itself)."""
    out = subprocess.run(["git", "-C", repo, "ls-files", "-z"], check=True,
                         capture_output=True).stdout.decode()
    return [p for p in out.split("\0") if p and os.path.lexists(os.path.join(repo, p))]


def tracked_bytes(repo, paths):
    """Sum of the apparent sizes of ``paths`` in bytes, links not followed (what ``du -cb`` totals)."""
    return sum(os.lstat(os.path.join(repo, p)).st_size for p in paths)


def python_packages(paths):
    """{package dir: [module paths]} for every folder of ros2_ws/src holding an ``__init__.py``."""
    packages = {os.path.dirname(p) for p in paths
                if p.startswith("ros2_ws/src/") and p.endswith("/__init__.py")}
    modules = collections.defaultdict(list)
    for p in paths:
        if p.endswith(".py") and os.path.dirname(p) in packages and not os.path.islink(p):
            modules[os.path.dirname(p)].append(p)
    return dict(sorted(modules.items()))


def imports_between_packages(repo, packages):
    """{(from package, to package): modules of the first that import the second} over ros2_ws/src."""
    names = {pkg.split("/")[2] for pkg in packages}
    edges = collections.Counter()
    for pkg, mods in packages.items():
        src = pkg.split("/")[2]
        for m in mods:
            with open(os.path.join(repo, m), "rb") as f:
                tree = ast.parse(f.read(), m)
            targets = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
            targets |= {n.module.split(".")[0] for n in ast.walk(tree)
                        if isinstance(n, ast.ImportFrom) and n.module and n.level == 0}
            for t in targets & names - {src}:
                edges[(src, t)] += 1
    return dict(sorted(edges.items()))


def dotted(path):
    """``ros2_ws/src/ctr_sim/ctr_sim/core/mdp.py`` -> ``ctr_sim.core.mdp`` (a package's ``__init__`` -> the package)."""
    parts = path.split("/")[3:]
    parts[-1] = parts[-1][:-3]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def module_imports(repo, packages):
    """{importing module: project modules it imports} (``from a import b`` counts as ``a.b`` where that is a module)."""
    modules = {dotted(m): m for mods in packages.values() for m in mods}
    out = {}
    for name, m in modules.items():
        with open(os.path.join(repo, m), "rb") as f:
            tree = ast.parse(f.read(), m)
        targets = set()
        for n in ast.walk(tree):
            if isinstance(n, ast.Import):
                candidates = [a.name for a in n.names]
            elif isinstance(n, ast.ImportFrom) and n.module and n.level == 0:
                candidates = [f"{n.module}.{a.name}" for a in n.names] + [n.module]
            else:
                continue
            for t in candidates:
                while t and t not in modules:
                    t = t.rpartition(".")[0]
                if t and t != name:
                    targets.add(t)
        out[name] = targets
    return out


def imports_between_subpackages(repo, packages):
    """{(from subpackage, to subpackage): (importing modules, distinct imported modules)} across subpackages."""
    graph = module_imports(repo, packages)
    subpackage = {dotted(m): dotted(m).rpartition(".")[0] if not m.endswith("__init__.py") else dotted(m)
                  for mods in packages.values() for m in mods}
    users, used = collections.defaultdict(set), collections.defaultdict(set)
    for name, targets in graph.items():
        for t in targets:
            a, b = subpackage[name], subpackage[t]
            if a != b and not a.startswith(b + ".") and not b.startswith(a + "."):
                users[(a, b)].add(name)
                used[(a, b)].add(t)
    return {k: (len(users[k]), len(used[k])) for k in sorted(users)}


def line_count(repo, path):
    with open(os.path.join(repo, path), "rb") as f:
        return sum(1 for _ in f)


def report(repo, largest=10):
    """The markdown lines of the figures."""
    paths = tracked_files(repo)
    size = tracked_bytes(repo, paths)
    top = collections.Counter(p.split("/")[0] if "/" in p else "(root)" for p in paths)
    exts = collections.Counter(os.path.splitext(p)[1] or "(none)" for p in paths)
    lines = [f"tracked: {len(paths)} files, {size} bytes ({size / 1e6:.1f} MB)", "",
             "| folder | files |", "| --- | ---: |"]
    lines += [f"| {d} | {n} |" for d, n in sorted(top.items(), key=lambda kv: -kv[1])]
    lines += ["", "| extension | files |", "| --- | ---: |"]
    lines += [f"| {e} | {n} |" for e, n in exts.most_common(12)]
    packages = python_packages(paths)
    lines += ["", "| package | modules | lines | largest module (lines) |", "| --- | ---: | ---: | --- |"]
    all_modules = []
    for pkg, mods in packages.items():
        counts = {m: line_count(repo, m) for m in mods}
        all_modules += counts.items()
        big = max(counts, key=counts.get)
        lines.append(f"| {pkg.replace('ros2_ws/src/', '')} | {len(mods)} | {sum(counts.values())} "
                     f"| {os.path.basename(big)} ({counts[big]}) |")
    edges = imports_between_packages(repo, packages)
    lines += ["", "| imports between packages | modules |", "| --- | ---: |"]
    lines += [f"| {a} -> {b} | {k} |" for (a, b), k in edges.items()]
    graph = module_imports(repo, packages)
    sim_used = {t for name, targets in graph.items() if name.startswith("ctr_policy") for t in targets if t.startswith("ctr_sim")}
    lines += ["", f"distinct ctr_sim modules imported by ctr_policy: {len(sim_used)}"]
    lines += ["", "| imports between subpackages | importing modules | distinct modules imported |", "| --- | ---: | ---: |"]
    lines += [f"| {a} -> {b} | {u} | {d} |" for (a, b), (u, d) in imports_between_subpackages(repo, packages).items()
              if a.startswith("ctr_sim") or b.startswith("ctr_sim")]
    n = sorted(c for _, c in all_modules)
    if n:
        lines += ["", f"modules: {len(n)}, lines per module: median {n[len(n) // 2]}, "
                      f"max {n[-1]}, over 400 lines: {sum(c > 400 for c in n)}", "",
                  f"| largest modules | lines |", "| --- | ---: |"]
        lines += [f"| {m.replace('ros2_ws/src/', '')} | {c} |"
                  for m, c in sorted(all_modules, key=lambda mc: -mc[1])[:largest]]
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repo", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."),
                        help="git checkout to measure (default: this one)")
    parser.add_argument("--largest", type=int, default=10, help="how many of the largest modules to list")
    args = parser.parse_args(argv)
    print("\n".join(report(args.repo, args.largest)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
