"""#10's robustness target at 1000 goals (docs/robustness.md): held within 1 mm per case, controller, tube set, sampler and seed,
from the JSON of run.sh here; bold where the target (held >= 97 %) is met.

    python docs/robustness/targets_1000/table.py   (from the repository root)
"""

import json
from pathlib import Path

HERE = Path("docs/robustness/targets_1000")
CASES = ("nominal", "curvature x0.9", "curvature x1.1", "tip noise 0.25 mm")
TARGET_CASES = CASES[1:]
CONTROLLERS = ("policy", "jacobian", "policy+fine")


def main() -> None:
    print("| tubes | goals | seed | " + " | ".join(f"{c}: " + " / ".join(CASES) for c in CONTROLLERS) + " |")
    print("|---|---|---|" + "---|" * len(CONTROLLERS))
    met = {c: [0, 0] for c in CONTROLLERS}
    below_jacobian = []
    for n in (2, 3, 4):
        for sampler, suffix in (("joint", ""), ("workspace", "_workspace")):
            for seed in (11, 13):
                path = HERE / f"seed{seed}" / f"robustness_paper{n}{suffix}.json"
                if not path.exists():
                    continue
                rows = {r["case"]: r["results"] for r in json.loads(path.read_text())["rows"]}
                cells = []
                for c in CONTROLLERS:
                    parts = []
                    for case in CASES:
                        held = 100 * rows[case][c]["held_success_rate"]
                        text = f"{held:.1f}"
                        if case in TARGET_CASES:
                            met[c][1] += 1
                            if held >= 97.0:
                                met[c][0] += 1
                                text = f"**{text}**"
                        if c != "jacobian" and held < 100 * rows[case]["jacobian"]["held_success_rate"]:
                            below_jacobian.append(f"{n} tubes {sampler} seed {seed} {case}: {c} {held:.1f} % < jacobian "
                                                  f"{100 * rows[case]['jacobian']['held_success_rate']:.1f} %")
                        parts.append(text)
                    cells.append(" / ".join(parts))
                print(f"| {n} | {sampler} | {seed} | " + " | ".join(cells) + " |")
    print()
    for c, (ok, total) in met.items():
        print(f"- {c}: held >= 97 % in {ok} of {total} target cells (curvature x0.9 / x1.1, tip noise 0.25 mm)")
    print(f"- below the Jacobian baseline ({len(below_jacobian)} cells of the learned controllers):")
    for line in below_jacobian:
        print(f"  - {line}")


if __name__ == "__main__":
    main()
