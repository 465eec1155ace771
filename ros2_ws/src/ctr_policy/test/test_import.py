"""Every module of ctr_policy imports (a module no other test imports still breaks the nodes, the CLI or
``python -m``: a stale import after a move, a missing dependency)."""

import importlib
import pkgutil

import ctr_policy


def test_ctr_policy_has_a_package_docstring():
    assert ctr_policy.__doc__, "ctr_policy/__init__.py should carry a package docstring"


def test_every_module_of_ctr_policy_imports():
    names = [m.name for m in pkgutil.walk_packages(ctr_policy.__path__, "ctr_policy.") if not m.name.endswith(".__main__")]
    assert {"ctr_policy.nodes.policy_node", "ctr_policy.learning.train", "ctr_policy.testing.processes"} <= set(names)
    failures = []
    for name in names:
        try:
            importlib.import_module(name)
        except Exception as exc:  # noqa: BLE001 - each failure is reported with its module
            failures.append(f"{name}: {exc!r}")
    assert not failures, "\n".join(failures)
