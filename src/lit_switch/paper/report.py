"""The markdown tables of results.md, each written from a table of ``results.json`` (``paper.results``).

A cell reads ``mean [95% interval] (mean reward)`` over its runs (``paper.aggregate``: the hull of
the two-level bootstrap, pretrainings then runs, and Wilson over the pooled episodes; a one-run cell
keeps its Wilson interval over episodes);
``/ paper`` adds the paper's printed success (reward) where it has one.
"""

from __future__ import annotations

from lit_switch.kitchen.tasks import resolve_task
from lit_switch.paper import reference as ref


def pct(x) -> str:
    return "–" if x is None else f"{100 * x:.0f}%"


def text(c: dict | None) -> str:
    if c is None:
        return "–"
    lo, hi = c["ci95"]
    return f"{100 * c['mean']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}] ({c['reward']:.2f})"


def paper_text(table: dict, key, task: str) -> str:
    got = table.get(key, {}).get(task)
    return "–" if got is None else f"{got[0]:.0f}% ({got[1]:.2f})"


def _head(first: str, cols: list[str]) -> list[str]:
    return [f"| {first} | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]


def runs_line(*tables: dict) -> str:
    n = {len(c["runs"]) for t in tables for row in t.values() for c in row.values() if isinstance(c, dict) and "runs" in c}
    return f"Runs per cell: {', '.join(str(x) for x in sorted(n)) or '–'}."


def agent_table(table: dict, agents: list[str], paper: dict | None = None, best: dict | None = None) -> list[str]:
    """Rows: the tasks of ``table``; columns: ``agents`` (+ the paper's best Switch where ``best``)."""
    cols = [ref.LABELS.get(a, a) for a in agents] + (["best Switch (max of 3)"] if best is not None else [])
    rows = _head("task", cols)
    for t, row in table.items():
        cells = []
        for a in agents:
            ours = text(row.get(a))
            cells.append(f"{ours} / {paper_text(paper, a, t) if a in paper else 'n/a'}" if paper is not None else ours)
        if best is not None:
            v = best.get(t)
            cells.append("–" if v is None else f"{text(row.get(v))} ({ref.LABELS[v]})")
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    return rows + ["", runs_line(table)]


def table1(table: dict, demos: list[int], ideal: bool) -> list[str]:
    cols = [(ds, d) for ds in ["subtask_local"] + (["ideal"] if ideal else []) for d in demos]
    rows = _head("task", [f"{d} demo{'s' if d != 1 else ''}{' (ideal)' if ds == 'ideal' else ''}" for ds, d in cols])
    for t, row in table.items():
        rows.append(f"| {t} | " + " | ".join(f"{text(row.get(f'{ds}/{d}'))} / {paper_text(ref.TABLE1, (ds, d), t)}"
                                             for ds, d in cols) + " |")
    return rows + ["", runs_line(table)]


def sensitivity_table(rows: dict) -> list[str]:
    out = []
    for param, agents in (("alpha_scale", ["switch_oldvae", "switch_vae"]), ("cls_threshold", ["switch_cls"])):
        keys = [k for k in rows if k.startswith(f"{param}=")]
        if not keys:
            continue
        if param == "alpha_scale":
            out += _head("alpha / calibrated", [f"{ref.LABELS[a]} {x}" for a in agents for x in ("alpha", "success")])
        else:
            out += _head("classifier threshold", [ref.LABELS[a] for a in agents])
        for k in keys:
            vals = []
            for a in agents:
                c = rows[k].get(a)
                if param == "alpha_scale":
                    alpha = None if c is None else c.get("alpha")
                    vals.append("–" if alpha is None else f"{alpha:.4g}")
                vals.append(text(c))
            out.append(f"| {k.partition('=')[2]} | " + " | ".join(vals) + " |")
        out.append("")
    return out


def lookup_table(table: dict) -> list[str]:
    keys = list(dict.fromkeys(k for row in table.values() for k in row))
    rows = _head("task", [k.replace("/", " ") for k in keys])
    for t, row in table.items():
        rows.append(f"| {t} | " + " | ".join(text(row.get(k)) for k in keys) + " |")
    return rows + ["", runs_line(table)]


def start_table(rows: dict, agents: list[str]) -> list[str]:
    """Per agent (rows) and sigma (columns)."""
    sig = list(rows)
    out = _head("agent", [f"sigma {x}" for x in sig])
    for a in agents:
        out.append(f"| {ref.LABELS.get(a, a)} | " + " | ".join(text(rows[x].get(a)) for x in sig) + " |")
    return out


def probe_table(res: dict | None) -> list[str]:
    """The closed-loop probe of a task: agent x subtask, success [95% Wilson] of its trials."""
    if not res:
        return ["(not run)"]
    subs = [s["subtask"] for s in res["starts"]]
    rows = _head("agent", subs)
    for a, cells in res["agents"].items():
        rows.append(f"| {ref.LABELS.get(a, a)} | " + " | ".join(
            f"{100 * cells[s]['success_rate']:.0f}% [{100 * cells[s]['success_ci95'][0]:.0f}, "
            f"{100 * cells[s]['success_ci95'][1]:.0f}]" for s in subs) + " |")
    where = "; ".join(f"{s['subtask']} from step {s['start']} (reward at {s['reward']}, budget {s['budget']})"
                      for s in res["starts"])
    return rows + ["", f"{res['trials']} trials per cell, arm noise {res['arm_std']} rad; {where}."]


def share_table(table: dict, agents: list[str]) -> list[str]:
    rows = _head("task", [f"{ref.LABELS[a]} in / out" for a in agents])
    for t, row in table.items():
        cells = []
        for a in agents:
            s = row.get(a)
            cells.append("–" if s is None else
                         f"{pct(s['in'])} / {pct(s['out'])} ({s['steps_in']} / {s['steps_out']} steps)")
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    return rows


def changes_table(table: dict, agents: list[str]) -> list[str]:
    """Tasks x switches: the mean changes of policy per episode."""
    agents = [a for a in agents if any(a in row for row in table.values())]
    rows = _head("task", [ref.LABELS.get(a, a) for a in agents])
    for t, row in table.items():
        rows.append(f"| {t} | " + " | ".join("–" if (v := row.get(a)) is None else f"{v:.1f}" for a in agents) + " |")
    return rows


def iqm_table(iqm: dict) -> list[str]:
    rows = _head("agent", ["IQM of success [95% CI]"])
    for a, v in iqm.items():
        rows.append(f"| {ref.LABELS.get(a, a)} | {pct(v['value'])} [{pct(v['ci95'][0])}, {pct(v['ci95'][1])}] |")
    return rows


def improvement_table(poi: dict, per_task: dict | None = None) -> list[str]:
    """P(X > Y) with its interval, over all tasks and (``per_task``) per task."""
    tasks = list(per_task or {})
    rows = _head("comparison", ["all tasks", *tasks])
    for k, v in poi.items():
        x, _, y = k.partition(">")
        cells = [f"{v['value']:.2f} [{v['ci95'][0]:.2f}, {v['ci95'][1]:.2f}]"]
        for t in tasks:
            w = per_task[t].get(k)
            cells.append("–" if w is None else f"{w['value']:.2f} [{w['ci95'][0]:.2f}, {w['ci95'][1]:.2f}]")
        rows.append(f"| {ref.LABELS.get(x, x)} > {ref.LABELS.get(y, y)} | " + " | ".join(cells) + " |")
    return rows


def chain_section(chain: dict, agents: list[str]) -> list[str]:
    """Per table of ``chain`` (results.json's ``tables.chain``), one row per task: for each of
    ``agents``, its failed episodes over every run, the first subtask each missed and how."""
    from lit_switch.evaluation.chain import REGRESS_STEPS, STALL_STEPS
    from lit_switch.evaluation.chain import text as chain_text

    out = [f"Each failed episode of every run: the first target subtask it missed, and how (`evaluation/chain.py`): "
           f"**stall**, no new furthest demo index for {STALL_STEPS} steps; **regression**, {REGRESS_STEPS}+ demo "
           "steps back from the furthest; **time**, still advancing at the end; **wrong object**, a non-target "
           "object moved; **no index**, an agent without a demo look-up.", ""]
    for name, table in chain.items():
        out += [f"### {name}", "", *_head("task", [ref.LABELS.get(a, a) for a in agents])]
        for t, row in table.items():
            out.append(f"| {t} | " + " | ".join("–" if (r := row.get(a)) is None else chain_text(r) for a in agents) + " |")
        out.append("")
    return out


def task_names(tasks) -> list[str]:
    return [resolve_task(t)[0] for t in tasks]
