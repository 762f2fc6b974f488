"""Rerun stability on the cells a second base has finished so far (the lab notebook's partial check).

``scripts/rerun_stability.py`` compares two complete results.json. This one reads the main
(Tables 2 and 4) fine-tuning runs that a second ``make paper`` base has logged to the store so far,
selected by their ``paper.commit`` tag. It builds those cells the way results.json does: the mean
over runs, with ``paper.aggregate.cell_interval``'s interval. It compares them with the same cells of a
results.json:

    .venv/bin/python docs/notes/scripts/partial_rerun.py docs/results.json --commit <40-hex> [--min-runs 5]

Prints each compared cell, then as the last line one JSON object (cells, agree, share).
"""

from __future__ import annotations

import argparse
import json
import re
import sqlite3
from pathlib import Path

from lit_switch.paper.aggregate import cell_interval
from lit_switch.paper.compare import agreement

JOB = re.compile(r"^main/task=(task\d)/run=(\d+)$")
TABLE = {"task1": "table2", "task2": "table2", "task3": "table2", "task4": "table4", "task5": "table4"}


def store_cells(db: Path, commit: str, episodes: int, min_runs: int) -> dict:
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    runs = con.execute("select t1.run_uuid, t1.value from tags t1 join tags t2 on t1.run_uuid = t2.run_uuid "
                       "where t1.key = 'paper.job' and t2.key = 'paper.commit' and t2.value = ?", (commit,)).fetchall()
    per: dict[tuple[str, str], list[tuple[int, float]]] = {}
    for run_id, job in runs:
        m = JOB.match(job)
        if not m:
            continue
        for key, value in con.execute("select key, value from latest_metrics where run_uuid = ? and key like '%.success_rate' "
                                      "and key not like '%ordered%'", (run_id,)):
            per.setdefault((m.group(1), key.split(".")[0]), []).append((int(m.group(2)), float(value)))
    tables: dict = {}
    for (task, agent), runs_of in sorted(per.items()):
        xs = [v for _, v in sorted(runs_of)]  # in run order: the bootstrap's draws then repeat
        if len(xs) < min_runs:
            continue
        mean, ci = cell_interval(xs, [episodes] * len(xs), 2000, 0)
        tables.setdefault(TABLE[task], {}).setdefault(task, {})[agent] = {"mean": mean, "ci95": list(ci), "n": len(xs)}
    return {"tables": tables}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", type=Path)
    ap.add_argument("--commit", required=True, help="paper.commit of the second base's runs")
    ap.add_argument("--db", type=Path, default=Path("mlruns/mlflow.db"))
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--min-runs", type=int, default=5)
    args = ap.parse_args(argv)
    a = json.loads(args.results.read_text())
    b = store_cells(args.db, args.commit, args.episodes, args.min_runs)
    for t, rows in b["tables"].items():
        for task, row in rows.items():
            for agent, c in row.items():
                o = a["tables"].get(t, {}).get(task, {}).get(agent)
                if o:
                    print(f"{task} {agent:14s} base A {100 * o['mean']:5.1f} [{100 * o['ci95'][0]:5.1f}, "
                          f"{100 * o['ci95'][1]:5.1f}]  base B {100 * c['mean']:5.1f} [{100 * c['ci95'][0]:5.1f}, "
                          f"{100 * c['ci95'][1]:5.1f}] ({c['n']} runs)")
    got = agreement(a, b)
    print(json.dumps({"name": "rerun_stability_partial", "cells": got["cells"], "agree": got["agree"],
                      "share": got["share"], "disagree": got["disagree"], "target": 0.9}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
