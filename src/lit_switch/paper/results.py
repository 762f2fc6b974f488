"""``results.json``: every number of ``results.md`` and of the README's headline table, from the job records.

Layout (the keys other tools read)::

    {"commit": str, "commits": [...], "world": str, "preset": str,
     "protocol": {"runs": R, "pretrainings": P, "episodes": E, "declared": agent, "streams": {...}},
     "heldout": {"test": {...}, "development": {...}},
     "tables": {"table2": {task: {agent: cell}}, ..., "heldout_in_play": {sequence: {agent: cell}}, ...},
     "aggregates": {"iqm": {agent: {"value", "ci95"}}, "probability_of_improvement": {"x>y": {...}}, ...},
     "missing": [job name, ...]}  # written by pipelines.paper: the plan's jobs not done (report=partial), else []

A cell is ``{"runs": [{"run", "pretrain_seed", "demo", "finetune_seed", "run_id", "success",
"reward", "episodes", "base"}], "mean", "ci95", "ci95_runs", "reward", "episodes"}``: ``success`` of a run is
the mean over its own episodes; ``mean`` and the intervals are over runs (``paper.aggregate``): ``ci95``
at two levels (pretrainings, then runs within them), ``ci95_runs`` at one (runs alone). Nothing here
runs a job or reads the store.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
from omegaconf import DictConfig

from lit_switch.evaluation.chain import report as chain_report
from lit_switch.kitchen.tasks import short_name
from lit_switch.paper import aggregate as A
from lit_switch.paper.jobs import SWITCHES, VARIANT_GROUPS, option
from lit_switch.paper.runs import BASE_STRIDE
from lit_switch.paper.zones import skill_shares

MAIN = ("task1", "task2", "task3")
EXTRA = ("task4", "task5")
TAUS = np.linspace(0.0, 1.0, 21)
NO_LEARNING = ("replay", "nn")  # rows that learn nothing: their runs do not depend on a pretraining


def group(records, name: str, **match) -> list:
    return [r for r in records if r.job.group == name and r.result is not None
            and all(r.job.labels.get(k) == v for k, v in match.items())]


def _run_entry(r, agent: str) -> dict | None:
    eps = (r.episodes or {}).get(agent)
    if not eps:
        return None
    ps = option(r.job, "pretrain_seed", "null")
    seed = int(option(r.job, "seed", "0"))
    return {"run": r.job.labels.get("run", 0), "base": seed // BASE_STRIDE,  # paper.runs: seed 1000 b + r
            "pretrain_seed": None if ps == "null" else int(ps),
            "demo": int(option(r.job, "demo_index", "0")), "finetune_seed": seed,
            "run_id": r.run_id, "success": sum(bool(e["success"]) for e in eps) / len(eps),
            "reward": sum(float(e["reward"]) for e in eps) / len(eps), "episodes": len(eps)}


def pretraining(run: dict) -> tuple:
    """A run's pretraining key: its base and pretraining seed (base 0's first is seed None)."""
    return (int(run.get("base", 0)), run["pretrain_seed"])


def runs_cell(runs: list[dict], boot) -> dict:
    """The cell of ``runs``: the mean over them with its two-level interval (``ci95``: pretrainings,
    then runs within them) and its one-level one (``ci95_runs``), ``paper.aggregate.cell_levels``."""
    got = A.cell_levels([e["success"] for e in runs], [e["episodes"] for e in runs], [pretraining(e) for e in runs],
                        boot.reps, boot.seed)
    return {"runs": runs, **got, "reward": sum(e["reward"] for e in runs) / len(runs),
            "episodes": sum(e["episodes"] for e in runs)}


def cell(records, agent: str, boot) -> dict | None:
    """The cell of ``agent`` over ``records`` (one per run), None where no record holds it."""
    runs = [e for e in (_run_entry(r, agent) for r in records) if e is not None]
    return runs_cell(runs, boot) if runs else None


def _table(records, grp: str, tasks, agents, boot, **match) -> dict:
    out = {}
    for t in tasks:
        rs = group(records, grp, task=t, **match)
        row = {a: c for a in agents if (c := cell(rs, a, boot)) is not None}
        if row:
            out[t] = row
    return out


def _merge(table: dict, rows: dict) -> dict:
    """``table`` with the cells of ``rows`` (task -> {agent: cell}) added to its rows."""
    for t, row in rows.items():
        table.setdefault(t, {}).update(row)
    return table


def best_switch(table: dict) -> dict:
    """Per task, the paper's "best Switch": the variant with the highest mean (its max over three)."""
    out = {}
    for t, row in table.items():
        got = [(row[v]["mean"], row[v]["reward"], v) for v in SWITCHES if v in row]
        if got:
            out[t] = max(got)[2]
    return out


def _run_key(e: dict) -> tuple:
    return (int(e.get("base", 0)), e["run"])


def runs_matrix(tables: list[dict], agents: tuple[str, ...]) -> tuple[list[np.ndarray], list, np.ndarray] | None:
    """The (runs x tasks) success matrices of ``agents`` over every task of ``tables``, on the runs
    (base, run index) every task holds for every one of them (a partial plan keeps what is complete;
    two agents on the same rows are paired: one demo, one fine-tuning seed, one set of episodes per
    run), with the rows' pretraining keys and the first agent's episode counts; None where an agent
    is missing from a task."""
    rows = [row for table in tables for row in table.values()]
    if not rows or any(a not in row for row in rows for a in agents):
        return None
    common = set.intersection(*({_run_key(e) for e in row[a]["runs"]} for row in rows for a in agents))
    if not common:
        return None
    order = sorted(common)

    def pick(a, field):
        by = [{_run_key(e): e for e in row[a]["runs"]} for row in rows]
        return np.asarray([[b[k][field] for k in order] for b in by], dtype=float).T

    first = {_run_key(e): e for e in rows[0][agents[0]]["runs"]}
    return [pick(a, "success") for a in agents], [pretraining(first[k]) for k in order], pick(agents[0], "episodes")


def matrix(tables: list[dict], agent: str) -> np.ndarray | None:
    """(runs x tasks) success of ``agent`` over every task of ``tables`` (``runs_matrix``)."""
    got = runs_matrix(tables, (agent,))
    return None if got is None else got[0][0]


def aggregates(tables: list[dict], agents, boot, prefix: str = "", switches=SWITCHES) -> dict:
    """IQM per agent and the probability of improvement of each Switch in ``switches`` (the paper's
    three, and any variant beside them) over GCBC and FIST, over every task of ``tables`` together and
    per task: rliable's unpaired estimator and the paired one (``paired_probability_of_improvement``:
    X and Y compared within each run), each with its two-level ``ci95`` and one-level ``ci95_runs``
    (``paper.aggregate``)."""
    mats = {a: got for a in agents if (got := runs_matrix(tables, (a,))) is not None}
    if not mats:
        return {}
    reps, seed = boot.reps, boot.seed
    runs_iqm = A.iqm({a: m[0][0] for a, m in mats.items()}, reps, seed)
    out = {f"{prefix}iqm": {a: A.iqm_levels(m[0][0], m[1], m[2], reps, seed, tuple(runs_iqm[a]["ci95"]))
                            for a, m in mats.items()}}
    names = [(v, b) for v in switches for b in ("gcbc", "fist") if v in mats and b in mats]
    if names:
        tasks = [t for table in tables for t in table]
        paired_rows = {(v, b): runs_matrix(tables, (v, b)) for v, b in names}  # the runs both hold, once

        def poi(cols):
            one = A.probability_of_improvement({f"{v}>{b}": (mats[v][0][0][:, cols], mats[b][0][0][:, cols])
                                                for v, b in names}, reps, seed)
            got, paired = {}, {}
            for v, b in names:
                k = f"{v}>{b}"
                got[k] = A.improvement_levels(mats[v][0][0][:, cols], mats[b][0][0][:, cols], mats[v][1], mats[b][1],
                                              reps, seed, tuple(one[k]["ci95"]))
                if (pm := paired_rows[(v, b)]) is not None:
                    paired[k] = A.paired_improvement_levels(pm[0][0][:, cols], pm[0][1][:, cols], pm[1], reps, seed)
            return got, paired

        every = list(range(len(tasks)))
        out[f"{prefix}probability_of_improvement"], out[f"{prefix}paired_probability_of_improvement"] = poi(every)
        per = {t: poi([i]) for i, t in enumerate(tasks)}
        out[f"{prefix}probability_of_improvement_per_task"] = {t: g for t, (g, _) in per.items()}
        out[f"{prefix}paired_probability_of_improvement_per_task"] = {t: p for t, (_, p) in per.items()}
    out[f"{prefix}performance_profile"] = {"taus": [float(t) for t in TAUS],
                                           **A.performance_profiles({a: m[0][0] for a, m in mats.items()}, TAUS,
                                                                    reps, seed)}
    return out


def variance_shares(tables: dict, names=("table2", "table4", "table3", "table5")) -> dict:
    """Per table of ``names`` (and over Tables 2 and 4 together, ``tables2+4``), the share of the
    runs' variance that lies between pretrainings (``paper.aggregate.variance_share``), pooled over
    the table's cells (every agent and task but the no-learning rows, whose runs do not read a
    pretraining)."""
    def cells_of(table):
        return [([e["success"] for e in c["runs"]], [pretraining(e) for e in c["runs"]])
                for row in table.values() for a, c in row.items() if a not in NO_LEARNING and c.get("runs")]

    out = {n: got for n in names if (got := A.variance_share(cells_of(tables.get(n, {})))) is not None}
    both = cells_of(tables.get("table2", {})) + cells_of(tables.get("table4", {}))
    if (got := A.variance_share(both)) is not None:
        out["tables2+4"] = got
    return out


def chain_table(records, grp: str, tasks, agents, **match) -> dict:
    """Per task and agent, the chain report (``evaluation.chain``) over every run's episodes of ``grp``."""
    out = {}
    for t in tasks:
        rs = group(records, grp, task=t, **match)
        row = {a: chain_report(eps) for a in agents if (eps := [e for r in rs for e in (r.episodes or {}).get(a, [])])
               and all("tasks" in e and "completed" in e for e in eps)}
        if row:
            out[t] = row
    return out


def _sensitivity(records, task: str, boot) -> dict:
    out = {}
    for r in group(records, "sensitivity", task=task):
        lab = r.job.labels
        row = {}
        for a in (r.episodes or {}):
            c = cell([r], a, boot)
            if c is not None:
                c["alpha"] = r.result.get("alpha", {}).get(a, {}).get("used")
                row[a] = c
        out[f"{lab['param']}={lab['value']}"] = row
    return out


def _lookup(records, tasks, boot, metric: str) -> dict:
    """Per task, ``{"<agent>/<metric>": cell}`` for the configured metric (the main runs the look-up
    jobs repeat) and the other one (the look-up jobs)."""
    out = {}
    for t in tasks:
        alt = group(records, "lookup", task=t)
        if not alt:
            continue
        other, runs = alt[0].job.labels["metric"], {r.job.labels.get("run") for r in alt}
        base = [r for r in group(records, "main", task=t) if r.job.labels.get("run") in runs]
        row = {}
        for a in dict.fromkeys(a for r in alt for a in (r.episodes or {})):
            for name, rs in ((metric, base), (other, alt)):
                if (c := cell(rs, a, boot)) is not None:
                    row[f"{a}/{name}"] = c
        out[t] = row
    return out


def _start(records, tasks, agents, boot, grp: str = "start") -> dict:
    out = {}
    for t in tasks:
        by_sigma = defaultdict(list)
        for r in group(records, grp, task=t):
            by_sigma[float(r.job.labels["sigma"])].append(r)
        rows = {f"{x:g}": {a: c for a in agents if (c := cell(rs, a, boot)) is not None}
                for x, rs in sorted(by_sigma.items())}
        if rows:
            out[t] = rows
    return out


def _shares(records, tasks, agents) -> dict:
    out = {}
    for t in tasks:
        eps = defaultdict(list)
        for r in group(records, "main", task=t) + group(records, "unseen", task=t):
            for a in agents:
                eps[a] += (r.episodes or {}).get(a, [])
        row = {a: skill_shares(eps[a]) for a in agents if eps[a]}
        if row:
            out[t] = row
    return out


def policy_changes(records, tasks, agents, variants) -> dict:
    """Per task of Tables 2/4, each switch's mean changes of policy per episode over every run's
    episodes (the paper's three from the main jobs, the variants from theirs)."""
    out = {}
    for t in tasks:
        row = {}
        for grp, names in (("main", agents), (VARIANT_GROUPS["main"], variants)):
            rs = group(records, grp, task=t)
            for a in (n for n in names if n.startswith("switch_")):
                if eps := [e for r in rs for e in (r.episodes or {}).get(a, [])]:
                    row[a] = float(np.mean([int(e.get("switches", 0)) for e in eps]))
        if row:
            out[t] = row
    return out


def _table1(records, cfg: DictConfig, task_names, boot) -> dict:
    """Table 1: FIST per task over datasets x demos (the subtask-local 1-demo cell is Table 2's FIST)."""
    p, out = cfg.paper, {}
    for t in task_names(p.table1.tasks):
        row = {}
        for ds in ["subtask_local"] + (["ideal"] if p.table1.ideal else []):
            for d in p.table1.demos:
                d = int(d)
                rs = group(records, "main", task=t) if (ds, d) == ("subtask_local", 1) else \
                    group(records, "table1", task=t, dataset=ds, demos=d)
                if (c := cell(rs, "fist", boot)) is not None:
                    row[f"{ds}/{d}"] = c
        if row:
            out[t] = row
    return out


def _all_aggregates(tables: dict, agents: list[str], variants: list[str], boot) -> dict:
    """IQM and probability of improvement over Tables 2 and 4, over each protocol's held-out
    sequences and over each kind of them; the paper's best Switch per task."""
    every, switches = [*agents, *variants], (*SWITCHES, *variants)
    aggs: dict = {}
    for prefix, names in (("", ("table2", "table4")), ("heldout_", ("heldout_in_play", "heldout_not_in_play")),
                          ("heldout_dev_", ("heldout_dev_in_play", "heldout_dev_not_in_play"))):
        aggs.update(aggregates([tables[n] for n in names if tables[n]], every, boot, prefix, switches))
    for name in ("heldout_in_play", "heldout_not_in_play", "heldout_dev_in_play", "heldout_dev_not_in_play"):
        if tables[name]:  # each kind on its own as well: the claim is about the sequences play lacks
            aggs.update(aggregates([tables[name]], every, boot, f"{name}_", switches))
    aggs["best_switch"] = {**best_switch(tables["table2"]), **best_switch(tables["table4"])}
    aggs["variance_share"] = variance_shares(tables)
    return aggs


def build(cfg: DictConfig, records, *, world: str, draws: dict, sigma: float | None, task_names) -> dict:
    """The whole ``results.json`` (see the module docstring); ``task_names`` resolves task keys."""
    p, boot = cfg.paper, cfg.paper.bootstrap
    tasks = task_names(p.tasks)
    agents, frozen, variants = list(p.agents), list(p.frozen_agents), list(p.variants or [])
    t23, t45 = [t for t in tasks if t in MAIN], [t for t in tasks if t in EXTRA]
    extra = VARIANT_GROUPS["main"]
    tables: dict = {"table2": _merge(_table(records, "main", t23, agents, boot), _table(records, extra, t23, variants, boot)),
                    "table4": _merge(_table(records, "main", t45, agents, boot), _table(records, extra, t45, variants, boot)),
                    "table3": _table(records, "frozen", t23, frozen, boot),
                    "table5": _table(records, "frozen", t45, frozen, boot),
                    "table1": _table1(records, cfg, task_names, boot)}
    for grp, protocol in (("heldout", "test"), ("heldout_dev", "development")):
        for where in ("in_play", "not_in_play"):
            seqs = [short_name(s) for s in draws.get(protocol, {}).get(where, [])]
            tables[f"{grp}_{where}"] = _merge(_table(records, grp, seqs, agents, boot, where=where),
                                              _table(records, VARIANT_GROUPS[grp], seqs, variants, boot, where=where))
    tables["unseen"] = _table(records, "unseen", task_names(p.unseen), agents, boot)
    tables["sensitivity"] = {t: s for t in task_names(p.sensitivity.tasks) if (s := _sensitivity(records, t, boot))}
    tables["lookup"] = _lookup(records, tasks, boot, str(cfg.retrieval.metric))
    tables["start"] = _start(records, tasks, agents, boot)
    tables["start_dev"] = _start(records, tasks, ["replay"], boot, "start_dev")
    for grp, names, ags in (("demo_main", ("table2", "table4"), agents), ("demo_frozen", ("table3", "table5"), frozen)):
        for name, ts in zip(names, (t23, t45), strict=True):
            tables[f"demo_{name}"] = _table(records, grp, ts, ags, boot)
    tables["probe"] = {t: rs[0].result for t in tasks if (rs := group(records, "probe", task=t))}
    tables["probe_transits"] = {t: rs[0].result for t in tasks if (rs := group(records, "probe_transits", task=t))}
    tables["skill_shares"] = _shares(records, task_names([*p.tasks, *p.unseen]), ["fist", *SWITCHES])
    tables["policy_changes"] = policy_changes(records, tasks, agents, variants)
    chains = {"table2": ("main", t23, {}), "table4": ("main", t45, {}), "table3": ("frozen", t23, {}),
              "table5": ("frozen", t45, {}),
              **{f"heldout_{w}": ("heldout", [short_name(s) for s in draws.get("test", {}).get(w, [])], {"where": w})
                 for w in ("in_play", "not_in_play")}}
    tables["chain"] = {name: got for name, (grp, ts, match) in chains.items()
                       if (got := _merge(chain_table(records, grp, ts, agents, **match),  # and the variants' rows
                                         chain_table(records, VARIANT_GROUPS.get(grp, ""), ts, variants, **match)))}
    aggs = _all_aggregates(tables, agents, variants, boot)
    commits = sorted({r.commit for r in records if r.commit})
    return {
        "commit": commits[-1] if len(commits) == 1 else ("mixed" if commits else "unknown"), "commits": commits,
        "world": world, "preset": str(cfg.preset),
        "protocol": {"runs": int(p.runs), "pretrainings": int(p.pretrainings), "episodes": int(p.episodes),
                     "other_runs": int(p.other_runs), "table1_runs": int(p.table1.runs), "seed": int(p.seed),
                     "declared": str(p.declared), "reuse": str(p.reuse), "demo_sigma": sigma,
                     "streams": {"test": {"demos": "data.protocol.heldout_demo_seeds(paper.seed, sequence, demo)",
                                          "episodes": "data.protocol.heldout_episode_seeds(paper.seed, sequence, run, i)"},
                                 "development": {"demos": "targets-<task> split / custom-target stream",
                                                 "episodes": "evaluate.stream=development"}}},
        "heldout": {k: {w: [short_name(s) for s in v] for w, v in d.items()} for k, d in draws.items()},
        "tables": tables,
        "aggregates": aggs,
    }
