"""Tables 2 and 4 of one world's bases side by side (docs/worlds.md): each a results.json or a
pooled.json, labelled. Per task, GCBC, FIST, the paper's Switch (VAE), the stall variant and each
file's declared Switch (mean success over runs [95% interval]); then, per file, the declared
Switch's probability of improvement over GCBC and over FIST on both tables (unpaired, and paired
where the runs share their models), and per task where it beats both of its policies (the lower
bound of both per-task PoIs above 0.5).

    .venv/bin/python docs/notes/scripts/bases_side_by_side.py \\
        "bases 0+1=docs/human/pooled.json" "base 2=docs/human/base2/results.json"
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

AGENTS = ("gcbc", "fist", "switch_vae", "switch_vae_stall")


def _cell(c: dict | None) -> str:
    if not c:
        return "–"
    return f"{100 * c['mean']:.0f}% [{100 * c['ci95'][0]:.0f}, {100 * c['ci95'][1]:.0f}]"


def _iv(x: dict | None) -> str:
    return "–" if not x else f"{x['value']:.2f} [{x['ci95'][0]:.2f}, {x['ci95'][1]:.2f}]"


def _tasks(res: dict) -> dict:
    return {**res["tables"].get("table2", {}), **res["tables"].get("table4", {})}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", help="LABEL=PATH of a results.json or pooled.json")
    args = ap.parse_args()
    bases = {}
    for item in args.files:
        label, sep, path = item.partition("=")
        if not sep:
            raise SystemExit(f"{item!r}: give LABEL=PATH, e.g. 'base 2=docs/human/base2/results.json'")
        bases[label] = json.loads(Path(path).read_text())
    labels = list(bases)
    print("| task | agent | " + " | ".join(labels) + " |")
    print("|---|---|" + "---|" * len(labels))
    tasks = dict.fromkeys(t for r in bases.values() for t in _tasks(r))
    for task in tasks:
        for a in (*AGENTS, "declared"):
            cells = []
            for r in bases.values():
                name = r["protocol"]["declared"] if a == "declared" else a
                cells.append(_cell(_tasks(r).get(task, {}).get(name)) + (f" ({name})" if a == "declared" else ""))
            print(f"| {task} | {a} | " + " | ".join(cells) + " |")
    print()
    for label, r in bases.items():
        d, ag = r["protocol"]["declared"], r["aggregates"]
        poi, paired = ag.get("probability_of_improvement", {}), ag.get("paired_probability_of_improvement", {})
        parts = [f"P({d} > {b}) = {_iv(poi.get(f'{d}>{b}'))}, paired {_iv(paired.get(f'{d}>{b}'))}"
                 for b in ("gcbc", "fist")]
        per = ag.get("probability_of_improvement_per_task", {})
        above = [t for t, row in per.items()
                 if all((x := row.get(f"{d}>{b}")) and x["ci95"][0] > 0.5 for b in ("gcbc", "fist"))]
        beats = {b: [t for t, row in per.items() if (x := row.get(f"{d}>{b}")) and x["ci95"][0] > 0.5]
                 for b in ("gcbc", "fist")}
        print(f"- {label}: {'; '.join(parts)}; beats GCBC on {', '.join(beats['gcbc']) or 'no task'}, FIST on "
              f"{', '.join(beats['fist']) or 'no task'}, both on {', '.join(above) or 'no task'} "
              "(per-task PoI, lower bound > 0.5)")


if __name__ == "__main__":
    main()
