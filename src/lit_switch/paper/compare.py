"""Rerun stability: do two ``results.json`` of the same world (two bases ``paper.seed``) agree?

Two criteria over every cell both hold (table, task, agent):

- ``agreement``: each rerun's mean lies inside the other's 95% interval. Two exchangeable draws
  miss it now and then, since one base's interval does not hold the other base's own noise: at 5
  runs per cell, the pooled runs of two default bases dealt into random halves agree on about 77%
  of the cells (docs/protocol.md, "Rerun stability");
- ``difference_agreement``: the 95% bootstrap interval of the difference between the two means
  (runs resampled within each rerun) holds 0, the question a rerun asks.
"""

from __future__ import annotations

import numpy as np

DEFAULT_TABLES = ("table2", "table4")


def cells(res: dict, tables=DEFAULT_TABLES):
    """(table, task, agent) -> cell of every run-cell of ``tables``."""
    return {(t, task, a): c for t in tables for task, row in res["tables"].get(t, {}).items()
            for a, c in row.items() if isinstance(c, dict) and "ci95" in c}


def means_inside(x: dict, y: dict) -> bool:
    """``agreement``'s criterion for one cell: each cell's mean lies inside the other's 95% interval."""
    def inside(m, c):
        return c["ci95"][0] - 1e-12 <= m <= c["ci95"][1] + 1e-12

    return inside(x["mean"], y) and inside(y["mean"], x)


def difference_holds_zero(a: list[float], b: list[float], reps: int = 2000, seed: int = 0) -> bool:
    """Whether the 95% percentile-bootstrap interval of mean(b) - mean(a), each resampled over its
    own runs, holds 0."""
    rng = np.random.default_rng(seed)
    xa, xb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = rng.choice(xb, (int(reps), len(xb))).mean(1) - rng.choice(xa, (int(reps), len(xa))).mean(1)
    lo, hi = np.quantile(d, [0.025, 0.975])
    return bool(lo - 1e-12 <= 0.0 <= hi + 1e-12)


def _tally(a: dict, b: dict, tables, agrees, needs_runs: bool = False) -> dict:
    """``{"cells", "agree", "share", "disagree": [...]}`` of ``agrees(cell_a, cell_b)`` over the cells
    both results hold (with their runs where ``needs_runs``)."""
    ca, cb = cells(a, tables), cells(b, tables)
    common = sorted(k for k in set(ca) & set(cb) if not needs_runs or (ca[k].get("runs") and cb[k].get("runs")))
    bad = [k for k in common if not agrees(ca[k], cb[k])]
    n = len(common)
    return {"cells": n, "agree": n - len(bad), "share": (n - len(bad)) / n if n else float("nan"),
            "disagree": ["/".join(k) for k in bad]}


def agreement(a: dict, b: dict, tables=DEFAULT_TABLES) -> dict:
    """The share of the cells both results hold on which ``means_inside``."""
    return _tally(a, b, tables, means_inside)


def difference_agreement(a: dict, b: dict, tables=DEFAULT_TABLES, reps: int = 2000, seed: int = 0) -> dict:
    """``agreement``'s dict under the difference criterion, over the cells both hold with their runs."""
    def agrees(x, y):
        return difference_holds_zero([r["success"] for r in x["runs"]], [r["success"] for r in y["runs"]], reps, seed)

    return _tally(a, b, tables, agrees, needs_runs=True)
