"""Every experiment of the two worlds side by side, from their results.json (docs/worlds.md): Tables
2 and 4 per task (each agent's mean success over runs [95% interval]), IQM and the declared Switch's
probability of improvement over GCBC and FIST on them and on the held-out test sequences, Table 1
(FIST by pretraining data and demos), the unseen orders, the variants' IQM and the probe (each
agent's mean subtask success from the demo's state, over the task's subtasks).

    .venv/bin/python docs/notes/scripts/worlds_side_by_side.py docs/results.json docs/human/results.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

AGENTS = ("replay", "gcbc", "fist", "switch_cls", "switch_oldvae", "switch_vae")
VARIANTS = ("switch_cls_hyst", "switch_cls_dwell", "switch_rel")


def _cell(c: dict | None) -> str:
    if not c:
        return "–"
    return f"{100 * c['mean']:.0f}% [{100 * c['ci95'][0]:.0f}, {100 * c['ci95'][1]:.0f}] ({len(c['runs'])} runs)"


def _iv(x: dict) -> str:
    return f"{x['value']:.2f} [{x['ci95'][0]:.2f}, {x['ci95'][1]:.2f}]"


def _rows(worlds: dict, table: str, agents) -> None:
    tasks = dict.fromkeys(t for w in worlds.values() for t in w["tables"].get(table, {}))
    for task in tasks:
        for a in agents:
            cells = [w["tables"].get(table, {}).get(task, {}).get(a) for w in worlds.values()]
            if any(cells):
                print(f"| {task} | {a} | " + " | ".join(_cell(c) for c in cells) + " |")


def _aggregates(worlds: dict, prefix: str, title: str) -> None:
    print(f"\n{title}:")
    for name, w in worlds.items():
        ag, declared = w["aggregates"], w["protocol"]["declared"]
        poi = ag.get(f"{prefix}probability_of_improvement", {})
        parts = [f"P({declared} > {b}) = {_iv(poi[k])}" for b in ("gcbc", "fist") if (k := f"{declared}>{b}") in poi]
        iqm = ag.get(f"{prefix}iqm", {})
        line = ", ".join(f"{a} {100 * iqm[a]['value']:.0f}%" for a in (*AGENTS, *VARIANTS) if a in iqm)
        print(f"- {name}: {'; '.join(parts) or 'no PoI'}; IQM: {line or '–'}")


def _probe(worlds: dict) -> None:
    print("\nProbe: mean subtask success from the demo's state (over the task's subtasks), per agent:")
    print("| task | world | " + " | ".join(AGENTS[1:]) + " |")
    print("|---|---|" + "---|" * (len(AGENTS) - 1))
    for task in dict.fromkeys(t for w in worlds.values() for t in w["tables"].get("probe", {})):
        for name, w in worlds.items():
            p = w["tables"].get("probe", {}).get(task)
            if not p:
                continue
            cells = []
            for a in AGENTS[1:]:
                rates = [s["success_rate"] for s in p["agents"].get(a, {}).values()]
                cells.append(f"{100 * sum(rates) / len(rates):.0f}%" if rates else "–")
            print(f"| {task} | {name} | " + " | ".join(cells) + " |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("default", type=Path)
    ap.add_argument("human", type=Path)
    args = ap.parse_args()
    worlds = {"default": json.loads(args.default.read_text()), "human": json.loads(args.human.read_text())}
    print("| task | agent | default world | human world |")
    print("|---|---|---|---|")
    for table in ("table2", "table4"):
        _rows(worlds, table, (*AGENTS, *VARIANTS))
    _aggregates(worlds, "", "Tables 2 and 4")
    _aggregates(worlds, "heldout_", "Held-out sequences, test protocol")
    _aggregates(worlds, "heldout_dev_", "Held-out sequences, development protocol")
    print("\nTable 1 (FIST; pretraining data/demos) and the unseen orders (development protocol):")
    print("| task | cell | default world | human world |")
    print("|---|---|---|---|")
    t1 = dict.fromkeys(k for w in worlds.values() for v in w["tables"].get("table1", {}).values() for k in v)
    _rows(worlds, "table1", t1)
    _rows(worlds, "unseen", AGENTS)
    _probe(worlds)
    for name, w in worlds.items():
        print(f"\n{name}: missing jobs: {len(w.get('missing', []))}")


if __name__ == "__main__":
    main()
