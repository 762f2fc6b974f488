"""Rerun stability: the share of cells on which two make paper results agree.

Two `make paper` runs of the same world with two bases for the runs' seeds (other pretrainings,
demos, fine-tuning seeds and test episodes), then this script on their results.json:

    lit-switch paper preset=default paper.seed=1 paper.out=docs/rerun-seed1
    .venv/bin/python scripts/rerun_stability.py docs/results.json docs/rerun-seed1/results.json

Two criteria (paper/compare.py): a cell agrees when each base's mean lies inside the other's 95%
interval (the results protocol's target: 90% of the cells of Tables 2 and 4), and, the question a
rerun asks, when the 95% bootstrap interval of the difference of the two means holds 0. The cells'
intervals are recomputed from their runs at two levels (``paper.pool.restat``: pretrainings, then
runs); ``--one-level`` reads the runs-only interval instead. Prints the cells that disagree under
each, then as its last line one JSON object: cells, agree, share, target 0.9, met, levels, and the
same under "difference".
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from types import SimpleNamespace

from lit_switch.paper.compare import DEFAULT_TABLES, agreement, difference_agreement
from lit_switch.paper.pool import restat

TARGET = 0.9


def one_level(res: dict, tables) -> dict:
    """``res`` with each cell's ``ci95`` set to its one-level interval (``ci95_runs``)."""
    return {**res, "tables": {**res["tables"], **{t: {task: {a: {**c, "ci95": c["ci95_runs"]} for a, c in row.items()}
                                                     for task, row in res["tables"].get(t, {}).items()} for t in tables}}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--tables", default=",".join(DEFAULT_TABLES), help="comma-separated results.json table keys")
    ap.add_argument("--one-level", action="store_true", help="the runs-only interval (ci95_runs) instead of the two-level one")
    args = ap.parse_args(argv)
    for p in (args.a, args.b):
        if not p.is_file():
            print(f"rerun_stability: error: {p} is not a file: give two results.json written by `make paper`",
                  file=sys.stderr)
            return 2
    a, b, tables = json.loads(args.a.read_text()), json.loads(args.b.read_text()), tuple(args.tables.split(","))
    boot = SimpleNamespace(reps=2000, seed=0)  # the cells' own (configs/paper.yaml, paper.bootstrap)
    a, b = restat(a, boot), restat(b, boot)
    if args.one_level:
        a, b = (one_level(r, tables) for r in (a, b))
    got, diff = agreement(a, b, tables), difference_agreement(a, b, tables)
    for name in got["disagree"]:
        print(f"disagree (mean outside the other's interval): {name}")
    for name in diff["disagree"]:
        print(f"disagree (difference interval without 0): {name}")
    print(json.dumps({"name": "rerun_stability", "cells": got["cells"], "agree": got["agree"], "share": got["share"],
                      "target": TARGET, "met": bool(got["share"] >= TARGET),
                      "levels": 1 if args.one_level else 2,
                      "difference": {"cells": diff["cells"], "agree": diff["agree"], "share": diff["share"],
                                     "met": bool(diff["share"] >= TARGET)}}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
