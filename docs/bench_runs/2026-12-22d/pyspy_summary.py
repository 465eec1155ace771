"""Share of py-spy samples per frame (inclusive) and per leaf (self) of the raw profiles beside this file."""
import collections
import re
import sys
from pathlib import Path

here = Path(__file__).parent
for name in ("policy_node", "sim_node"):
    rows = [line.rsplit(" ", 1) for line in (here / f"pyspy_{name}_raw.txt").read_text().splitlines() if line.strip()]
    total = sum(int(n) for _, n in rows)
    leaf, inclusive = collections.Counter(), collections.Counter()
    for stack, n in rows:
        frames = [re.sub(r" \(.*?\)$", "", f)[:90] for f in stack.split(";")]
        leaf[frames[-1]] += int(n)
        for f in set(frames):
            inclusive[f] += int(n)
    print(f"== {name}: {total} samples of the main thread")
    for f, n in inclusive.most_common(int(sys.argv[1]) if len(sys.argv) > 1 else 30):
        if not f.startswith("0x"):
            print(f"  {n / total * 100:5.1f} %  {f}")
    print("  self:", ", ".join(f"{f} {n / total * 100:.1f} %" for f, n in leaf.most_common(6)))
