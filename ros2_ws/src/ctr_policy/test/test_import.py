"""The installed ctr_policy package imports (the smallest check that colcon built and installed it)."""

import importlib


def test_ctr_policy_imports_from_the_workspace():
    module = importlib.import_module("ctr_policy")
    assert module.__doc__, "ctr_policy/__init__.py should carry a package docstring"
    assert module.__name__ == "ctr_policy"
