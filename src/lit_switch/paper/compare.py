"""Rerun stability: do two ``results.json`` of the same world (two bases ``paper.seed``) agree?

For every cell both hold (table, task, agent), the cell agrees when each rerun's mean lies inside
the other's 95% interval. The share of agreeing cells is the figure the results protocol is held
to (at least 90% on Tables 2 and 4).
"""

from __future__ import annotations

DEFAULT_TABLES = ("table2", "table4")


def cells(res: dict, tables=DEFAULT_TABLES):
    """(table, task, agent) -> cell of every run-cell of ``tables``."""
    return {(t, task, a): c for t in tables for task, row in res["tables"].get(t, {}).items()
            for a, c in row.items() if isinstance(c, dict) and "ci95" in c}


def agreement(a: dict, b: dict, tables=DEFAULT_TABLES) -> dict:
    """``{"cells", "agree", "share", "disagree": [...]}`` over the cells both results hold."""
    ca, cb = cells(a, tables), cells(b, tables)
    common = sorted(set(ca) & set(cb))

    def inside(x, c):
        return c["ci95"][0] - 1e-12 <= x <= c["ci95"][1] + 1e-12

    bad = [k for k in common if not (inside(ca[k]["mean"], cb[k]) and inside(cb[k]["mean"], ca[k]))]
    n = len(common)
    return {"cells": n, "agree": n - len(bad), "share": (n - len(bad)) / n if n else float("nan"),
            "disagree": ["/".join(k) for k in bad]}
