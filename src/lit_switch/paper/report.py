"""docs/results.md from the job records: the paper's tables with our numbers beside its own.

Every cell is ``ours / paper``: ours = success [95% Wilson interval] (mean reward 0-4), over
the evaluation episodes of every fine-tuning seed (pooled; ``±sd`` across seeds when there are
several); paper = its printed success (reward). Each table names the MLflow runs it comes from.
"""

from __future__ import annotations

from collections import defaultdict

from lit_switch.kitchen.tasks import resolve_task
from lit_switch.paper import reference as ref
from lit_switch.paper.cells import cell, paper_text
from lit_switch.paper.jobs import other_metric
from lit_switch.paper.zones import skill_shares


def group(records, name: str, **match) -> list:
    return [r for r in records if r.job.group == name and r.result is not None
            and all(r.job.labels.get(k) == v for k, v in match.items())]


def _runs(rs) -> str:
    return ", ".join(f"`{r.run_id}`" for r in rs) or "–"


def _text(c) -> str:
    return "–" if c is None else c.text()


def main_table(records, tasks: list[str], agents: list[str], frozen: bool, prefix: str = "") -> list[str]:
    """Tables 2/4 (fine-tuned skills) or 3/5 (``frozen``) for ``tasks``; ``prefix="demo_"``: the
    same tables with the episodes started from the demo's own first state (``demo_main`` / ``demo_frozen``)."""
    grp, table = ("frozen", ref.FROZEN) if frozen else ("main", ref.FINETUNED)
    grp = prefix + grp
    head = "| task | " + " | ".join(ref.LABELS[a] for a in agents) + " |"
    rows = [head, "|---" * (len(agents) + 1) + "|"]
    used = []
    for t in tasks:
        rs = group(records, grp, task=t)
        used += rs
        cells = []
        for a in agents:
            p = paper_text(table, a, t) if a in table else "n/a"
            cells.append(f"{_text(cell(rs, a))} / {p}")
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    return rows + ["", f"Runs: {_runs(used)}."]


def table1(records, tasks: list[str], demos: list[int], ideal: bool) -> list[str]:
    """Table 1: FIST over datasets x demos; the subtask-local 1-demo cell is Table 2's FIST."""
    cols = [(ds, d) for ds in ["subtask_local"] + (["ideal"] if ideal else []) for d in demos]
    head = "| task | " + " | ".join(f"{d} demo{'s' if d != 1 else ''}{' (ideal)' if ds == 'ideal' else ''}"
                                    for ds, d in cols) + " |"
    rows, used = [head, "|---" * (len(cols) + 1) + "|"], []
    for t in tasks:
        cells = []
        for ds, d in cols:
            rs = group(records, "main", task=t) if (ds, d) == ("subtask_local", 1) else \
                group(records, "table1", task=t, dataset=ds, demos=d)
            used += rs
            cells.append(f"{_text(cell(rs, 'fist'))} / {paper_text(ref.TABLE1, (ds, d), t)}")
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    return rows + ["", f"Runs: {_runs(used)}."]


def agents_table(records, grp: str, tasks: list[str], agents: list[str]) -> list[str]:
    """Our numbers only (no paper counterpart): unseen orders."""
    rows = ["| sequence | " + " | ".join(ref.LABELS[a] for a in agents) + " |", "|---" * (len(agents) + 1) + "|"]
    used = []
    for t in tasks:
        rs = group(records, grp, task=t)
        used += rs
        rows.append(f"| {t} | " + " | ".join(_text(cell(rs, a)) for a in agents) + " |")
    return rows + ["", f"Runs: {_runs(used)}."]


def sensitivity_table(records, task: str) -> list[str]:
    out = []
    for param, agents in (("alpha_scale", ["switch_oldvae", "switch_vae"]), ("cls_threshold", ["switch_cls"])):
        rs = [r for r in group(records, "sensitivity", task=task) if r.job.labels["param"] == param]
        if not rs:
            continue
        if param == "alpha_scale":
            head = "| alpha / calibrated | " + " | ".join(f"{ref.LABELS[a]} alpha | {ref.LABELS[a]}" for a in agents)
            ncol = 2 * len(agents) + 1
        else:
            head = "| classifier threshold | " + " | ".join(ref.LABELS[a] for a in agents)
            ncol = len(agents) + 1
        out += [head + " |", "|---" * ncol + "|"]
        for r in rs:
            vals = []
            for a in agents:
                alpha = r.result.get("alpha", {}).get(a, {}).get("used")
                vals.append(f"{alpha:.4g}" if alpha is not None else "–") if param == "alpha_scale" else None
                vals.append(_text(cell([r], a)))
            vals = [v for v in vals if v is not None]
            rows_label = r.job.labels["value"]
            out.append(f"| {rows_label} | " + " | ".join(vals) + " |")
        out += ["", f"Runs: {_runs(rs)}.", ""]
    return out


def lookup_table(records, tasks: list[str], agents: list[str], base_metric: str) -> list[str]:
    other = other_metric(base_metric)
    rows = ["| task | " + " | ".join(f"{ref.LABELS[a]} {m}" for a in agents for m in (base_metric, other)) + " |",
            "|---" * (2 * len(agents) + 1) + "|"]
    used = []
    for t in tasks:
        base, alt = group(records, "main", task=t), group(records, "lookup", task=t)
        used += base + alt
        rows.append(f"| {t} | " + " | ".join(f"{_text(cell(base, a))} | {_text(cell(alt, a))}" for a in agents) + " |")
    return rows + ["", f"Runs: {_runs(used)}."]


def share_table(records, tasks: list[str], agents: list[str]) -> list[str]:
    rows = ["| task | " + " | ".join(f"{ref.LABELS[a]} in / out" for a in agents) + " |", "|---" * (len(agents) + 1) + "|"]
    for t in tasks:
        rs = group(records, "main", task=t) + group(records, "unseen", task=t)
        eps = defaultdict(list)
        for r in rs:
            for a in agents:
                eps[a] += (r.episodes or {}).get(a, [])
        cells = []
        for a in agents:
            s = skill_shares(eps[a]) if eps[a] else None
            cells.append("–" if s is None else
                         f"{_pct(s['in'])} / {_pct(s['out'])} ({s['steps_in']} / {s['steps_out']} steps)")
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    return rows


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.0f}%"


def task_names(tasks) -> list[str]:
    return [resolve_task(t)[0] for t in tasks]


def probe_table(records, task: str) -> list[str]:
    """The closed-loop probe of ``task``: agent x subtask, success [95% Wilson] of its trials."""
    rs = group(records, "probe", task=task)
    if not rs:
        return ["(not run)"]
    res = rs[0].result
    subs = [s["subtask"] for s in res["starts"]]
    rows = ["| agent | " + " | ".join(subs) + " |", "|---" * (len(subs) + 1) + "|"]
    for a, cells in res["agents"].items():
        rows.append(f"| {ref.LABELS.get(a, a)} | " + " | ".join(
            f"{100 * cells[s]['success_rate']:.0f}% [{100 * cells[s]['success_ci95'][0]:.0f}, "
            f"{100 * cells[s]['success_ci95'][1]:.0f}]" for s in subs) + " |")
    where = "; ".join(f"{s['subtask']} from step {s['start']} (reward at {s['reward']}, budget {s['budget']})"
                      for s in res["starts"])
    return rows + ["", f"{res['trials']} trials per cell, arm noise {res['arm_std']} rad; {where}. Run `{rs[0].run_id}`."]


def start_curves(records, tasks: list[str], agents: list[str], grp: str = "start") -> dict:
    """{(task, agent): [(sigma, cell), ...]} of the start-distance jobs of group ``grp``."""
    out: dict = defaultdict(list)
    for t in tasks:
        for r in group(records, grp, task=t):
            for a in agents:
                c = cell([r], a)
                if c is not None:
                    out[(t, a)].append((float(r.job.labels["sigma"]), c))
    return out


def start_table(records, task: str, agents: list[str]) -> list[str]:
    """Success [95% CI] (reward) per agent (rows) and sigma (columns) from the demo's own start."""
    rs = sorted(group(records, "start", task=task), key=lambda r: float(r.job.labels["sigma"]))
    if not rs:
        return ["(not run)"]
    sig = [float(r.job.labels["sigma"]) for r in rs]
    rows = ["| agent | " + " | ".join(f"sigma {x:g}" for x in sig) + " |", "|---" * (len(sig) + 1) + "|"]
    for a in agents:
        rows.append(f"| {ref.LABELS.get(a, a)} | " + " | ".join(_text(cell([r], a)) for r in rs) + " |")
    return rows + ["", f"Runs: {_runs(rs)}."]
