"""Tables 2 and 4 of the two worlds side by side, from their results.json (docs/worlds.md):
per task, each agent's mean success over runs [95% interval] in the default and the human world,
and the declared Switch's probability of improvement over GCBC and FIST in each.

    .venv/bin/python docs/notes/scripts/worlds_side_by_side.py docs/results.json docs/human/results.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

AGENTS = ("replay", "gcbc", "fist", "switch_cls", "switch_oldvae", "switch_vae")


def _cell(c: dict | None) -> str:
    if not c:
        return "–"
    return f"{100 * c['mean']:.0f}% [{100 * c['ci95'][0]:.0f}, {100 * c['ci95'][1]:.0f}] ({len(c['runs'])} runs)"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("default", type=Path)
    ap.add_argument("human", type=Path)
    args = ap.parse_args()
    worlds = {"default": json.loads(args.default.read_text()), "human": json.loads(args.human.read_text())}
    print("| task | agent | default world | human world |")
    print("|---|---|---|---|")
    for table in ("table2", "table4"):
        for task in worlds["default"]["tables"][table]:
            for a in AGENTS:
                cells = [w["tables"][table].get(task, {}).get(a) for w in worlds.values()]
                print(f"| {task} | {a} | " + " | ".join(_cell(c) for c in cells) + " |")
    for name, w in worlds.items():
        poi = w["aggregates"].get("probability_of_improvement", {})
        declared = w["protocol"]["declared"]
        parts = [f"P({declared} > {b}) = {poi[k]['value']:.2f} [{poi[k]['ci95'][0]:.2f}, {poi[k]['ci95'][1]:.2f}]"
                 for b in ("gcbc", "fist") if (k := f"{declared}>{b}") in poi]
        iqm = w["aggregates"].get("iqm", {})
        line = ", ".join(f"{a} {100 * iqm[a]['value']:.0f}%" for a in AGENTS if a in iqm)
        print(f"\n{name}: {'; '.join(parts)}; IQM over Tables 2 and 4: {line}; missing jobs: {len(w.get('missing', []))}")


if __name__ == "__main__":
    main()
