"""Pooled bases: the runs of several ``results.json`` of one world (bases ``paper.seed``) as one set of cells.

Each base of a world (``paper.seed`` = 0, 1, ...) runs Tables 2-5 on pretrainings, demos,
fine-tuning seeds and episodes of its own; pooled, a cell of Tables 2-5 holds every base's runs
(base 0's 5 runs over 2 pretrainings and base 1's: 10 runs over 4 pretrainings). Every interval is
recomputed from the runs, at two levels (``ci95``) and at one (``ci95_runs``), and so are the IQM,
the unpaired and paired probabilities of improvement over Tables 2 and 4 and the share of the
variance between pretrainings (``paper.results``). Nothing here runs a job or reads the store: only
the runs each ``results.json`` records, so a report written before these intervals existed is
re-read with them.

Layout of the pooled dict (``pooled.json``), the keys of ``results.json`` that the README block reads::

    {"preset", "worlds": [...], "bases": [0, 1], "commits": [...],
     "protocol": {"runs", "pretrainings", "episodes", "declared", "bases"},
     "tables": {"table2".."table5": {task: {agent: cell}}},
     "aggregates": {"iqm", "probability_of_improvement", "paired_probability_of_improvement", ...,
                    "best_switch", "variance_share"},
     "per_base": {"0": {"table2": {task: {agent: mean}}, ...}, ...}}
"""

from __future__ import annotations

import json
from pathlib import Path

from lit_switch.errors import UserError
from lit_switch.paper.jobs import SWITCHES
from lit_switch.paper.results import aggregates, best_switch, runs_cell, variance_shares

RUN_TABLES = ("table2", "table3", "table4", "table5")


def load(paths: list[Path]) -> list[dict]:
    """The ``results.json`` of each path (a file or the folder holding one); a UserError naming the
    first that is missing or is not one."""
    out = []
    for p in paths:
        f = Path(p) / "results.json" if Path(p).is_dir() else Path(p)
        if not f.is_file():
            raise UserError(f"{f} is not a file: give the results.json (or its folder) that `lit-switch paper` "
                            "wrote for each base")
        try:
            res = json.loads(f.read_text())
        except json.JSONDecodeError as e:
            raise UserError(f"{f} is not JSON ({e.msg}, line {e.lineno}): give a results.json written by "
                            "`lit-switch paper`") from None
        if not isinstance(res, dict) or not isinstance(res.get("tables"), dict) or "protocol" not in res:
            raise UserError(f"{f} has no 'tables' and 'protocol': give a results.json written by `lit-switch paper`")
        out.append(res)
    return out


def _check(results: list[dict]) -> None:
    if not results:
        raise UserError("no results to pool: give at least one base's results.json")
    presets = sorted({str(r.get("preset")) for r in results})
    if len(presets) > 1:
        raise UserError(f"the results come from presets {', '.join(presets)}: pool the bases of one world only")
    bases = [int(r["protocol"].get("seed", 0)) for r in results]
    if len(set(bases)) < len(bases):
        raise UserError(f"bases {bases} repeat: each results.json pooled must be a base of its own (paper.seed)")
    declared = sorted({str(r["protocol"].get("declared")) for r in results})
    if len(declared) > 1:
        raise UserError(f"the bases declare different Switch variants ({', '.join(declared)}): pool bases of one protocol")


def _stamped(res: dict, table: str) -> dict:
    """``res``'s table with each run entry stamped with its base (``protocol.seed``)."""
    base = int(res["protocol"].get("seed", 0))
    return {t: {a: [{**e, "base": base} for e in c["runs"]] for a, c in row.items() if isinstance(c, dict) and c.get("runs")}
            for t, row in res["tables"].get(table, {}).items()}


def pool(results: list[dict], boot) -> dict:
    """The pooled dict (module docstring) of ``results``, one per base of one world."""
    _check(results)
    results = sorted(results, key=lambda r: int(r["protocol"].get("seed", 0)))
    tables: dict = {}
    for name in RUN_TABLES:
        merged: dict = {}
        for res in results:
            for t, row in _stamped(res, name).items():
                for a, runs in row.items():
                    merged.setdefault(t, {}).setdefault(a, []).extend(runs)
        tables[name] = {t: {a: runs_cell(runs, boot) for a, runs in row.items()} for t, row in merged.items()}
    agents = list(dict.fromkeys(a for name in ("table2", "table4") for row in tables[name].values() for a in row))
    switches = tuple(a for a in agents if a in SWITCHES or a.startswith("switch_"))
    main = [tables[n] for n in ("table2", "table4") if tables[n]]
    aggs = aggregates(main, agents, boot, "", switches) if main else {}
    aggs["best_switch"] = {**best_switch(tables["table2"]), **best_switch(tables["table4"])}
    aggs["variance_share"] = variance_shares(tables)
    pr0 = results[0]["protocol"]
    pretrainings = {(int(e.get("base", 0)), e["pretrain_seed"]) for name in ("table2", "table4")
                    for row in tables[name].values() for c in row.values() for e in c["runs"]}
    return {
        "preset": results[0].get("preset"), "worlds": sorted({str(r.get("world")) for r in results}),
        "bases": [int(r["protocol"].get("seed", 0)) for r in results],
        "commits": sorted({c for r in results for c in r.get("commits", [])}),
        "missing": [m for r in results for m in r.get("missing", [])],
        "protocol": {"runs": sum(int(r["protocol"]["runs"]) for r in results), "pretrainings": len(pretrainings),
                     "episodes": int(pr0["episodes"]), "declared": pr0["declared"], "bases": len(results),
                     "seed": [int(r["protocol"].get("seed", 0)) for r in results]},
        "tables": tables, "aggregates": aggs,
        "per_base": {str(r["protocol"].get("seed", 0)): {n: {t: {a: c["mean"] for a, c in row.items() if isinstance(c, dict) and "mean" in c}
                                                             for t, row in r["tables"].get(n, {}).items()}
                                                         for n in RUN_TABLES} for r in results},
    }


def restat(res: dict, boot) -> dict:
    """``res`` (one base) with each Tables 2-5 cell that records its runs recomputed from them at both
    levels (``results.runs_cell``); a cell without runs is kept as it is."""
    base = int(res.get("protocol", {}).get("seed", 0))

    def again(c):
        if not (isinstance(c, dict) and c.get("runs")):
            return c
        return {**c, **runs_cell([{**e, "base": base} for e in c["runs"]], boot)}

    tables = {name: {t: {a: again(c) for a, c in row.items()} for t, row in res["tables"].get(name, {}).items()}
              for name in RUN_TABLES if name in res["tables"]}
    return {**res, "tables": {**res["tables"], **tables}}
