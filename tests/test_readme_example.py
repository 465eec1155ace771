"""The README's Python example runs as printed and says what it claims: the shipped 2-tube policy
reaches nearly every held-out goal within 1 mm, and drives the Gymnasium env's tip onto a new goal."""

import os
import re
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


def readme_python_block() -> str:
    with open(os.path.join(ROOT, "README.md")) as f:
        blocks = re.findall(r"```python\n(.*?)```", f.read(), flags=re.S)
    assert blocks, "README.md has no ```python example"
    return blocks[0]


def test_readme_python_example_is_short_and_runs():
    code = readme_python_block()
    lines = [line for line in code.splitlines() if line.strip()]
    assert len(lines) <= 12, f"the README's Python example has {len(lines)} lines"
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-2000:]
    rate = float(re.search(r"within 1 mm: ([0-9.]+)%", out.stdout).group(1))
    error_mm = float(re.search(r"tip error after 100 steps: ([0-9.]+) mm", out.stdout).group(1))
    assert rate >= 95.0, out.stdout
    assert error_mm <= 1.0, out.stdout
